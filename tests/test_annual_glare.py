"""Imageless annual glare (``core.annual.glare``) against evalglare on hourly fisheye renders,
and its year's summary against its own definition on known DGP series.

The reference: for several hours of the Chicago year, a 180-degree angular fisheye (Radiance
-vta) rendered with Cycles from the sample office's eye camera under that hour's sky (each
Reinhart patch at the sky matrix's value, as a world texture, and the sun as a Sun lamp of
its normal illuminance), its luminance given to evalglare (pyradiance) with the same fixed
source threshold, 2000 cd/m2 (-b 2000): its DGP must be within 0.02 of the annual job's for
the hour. The hours are chosen with the sun behind the facade (no sunlit surface in view,
which the imageless method leaves out of the sources: module docstring) or cloudy, and a
bright sky through the window, so that the sky's sources and E_v are what is compared.
Reduced case: 4 workplane sensors and the eye, MF 1, 4 passes of 256 samples.
"""

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
pytest.importorskip("dask.distributed")

from skylight_addon.blender.annual_rays import ray_camera_available  # noqa: E402
from skylight_addon.core.annual import glare  # noqa: E402
from tests.glare_peer import evalglare_binary, grey_picture, run_evalglare  # noqa: E402

TOLERANCE = 0.02
SIZE = 192


def test_year_summary_from_known_series():
    """Shares at 0.35/0.40/0.45 and EN 17037's class from series whose counts are known."""
    occupied = np.ones(100, dtype=bool)
    dgp = np.concatenate([np.full(90, 0.30), np.full(4, 0.37), np.full(3, 0.42),
                          np.full(3, 0.50)])
    summary = glare.glare_summary(dgp, occupied)
    assert summary["dgp_0.35_share"] == pytest.approx(0.10)
    assert summary["dgp_0.40_share"] == pytest.approx(0.06)
    assert summary["dgp_0.45_share"] == pytest.approx(0.03)
    assert summary["en17037_glare_protection"] == "minimum"  # > 0.40 in 6 %, > 0.45 in 3 %
    assert glare.glare_summary(np.full(100, 0.2), occupied)["en17037_glare_protection"] == "high"
    assert glare.glare_summary(np.full(100, 0.5), occupied)["en17037_glare_protection"] == \
        "not met"


def test_cells_cover_the_front_hemisphere():
    """The cells' solid angles add up to 2 pi and they are all in front of the eye."""
    cells, omega = glare.view_cells([1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    assert omega.sum() == pytest.approx(2 * np.pi)
    assert np.all(cells @ [1.0, 0.0, 0.0] > 0)
    assert np.mean(cells, axis=0) @ [1.0, 0.0, 0.0] == pytest.approx(0.5, abs=1e-3)


def test_uniform_source_dgp_against_the_formula():
    """A view into a uniform sky of 5000 cd/m2 filling the front hemisphere: the contrast term
    is the sum over cells of L^2 omega / P^2, E_v = pi L, as Wienold and Christoffersen's
    formula gives (computed directly)."""
    from skylight_addon.core.glare.indices import dgp as picture_dgp
    from skylight_addon.core.glare.position import position_index

    look, up = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    cells, omega = glare.view_cells(look, up, rings=16, sectors=64)
    index = position_index(cells, look, up)
    lum = 5000.0
    ours = glare.annual_dgp([np.pi * lum], np.full((1, 146), lum), np.zeros(len(cells), int),
                            np.ones(len(cells)), omega, index, [0.0], [0.0], [1.0])[0]
    assert ours == pytest.approx(picture_dgp(np.pi * lum, np.full(len(cells), lum), omega, index),
                                 abs=1e-12)


@pytest.mark.slow
@pytest.mark.blender
@pytest.mark.skipif(evalglare_binary() is None, reason="pyradiance's evalglare is missing")
@pytest.mark.skipif(not ray_camera_available(), reason="annual glare needs custom cameras "
                    "(Blender 4.5+)")
def test_hours_against_evalglare(tmp_path):
    from annual_scene import EPW, reduced_office
    from skylight_addon.blender.annual_job import run_annual
    from skylight_addon.cli.annual import bake_task
    from skylight_addon.core.annual.settings import AnnualSettings

    if not EPW.is_file():
        pytest.skip(f"the weather file is not at {EPW} (the shared data beside the checkout)")
    blend = reduced_office(tmp_path, step=4)
    result = run_annual(blend, EPW, tmp_path / "out", bake_task,
                        AnnualSettings(mf=1, samples=256, workers=2, sensor_objects=["workplane"],
                                       glare_views=[]))
    record = result["summary"]["glare"]["eye"]
    dgp = result["glare_dgp"]["eye"]
    assert set(record) >= {"dgp_0.35_share", "en17037_glare_protection"}
    hours = _chosen_hours(dgp, record, EPW)
    compared = []
    for hour in hours:
        theirs = _evalglare_dgp(blend, EPW, hour, tmp_path)
        compared.append((hour, dgp[hour], theirs))
        print(f"hour {hour}: annual DGP {dgp[hour]:.3f}, evalglare {theirs:.3f}")
    for hour, ours, theirs in compared:
        assert abs(ours - theirs) <= TOLERANCE, (hour, ours, theirs)


def _chosen_hours(dgp, record, epw):
    """Three occupied hours with the sun behind the viewer or hidden by cloud, at the 50th,
    80th and 98th percentile of their DGP."""
    from skylight_addon.core.annual.sky_matrix import sky_matrix
    from skylight_addon.core.weather import read_weather

    sky = sky_matrix(read_weather(epw), 1)
    look = np.array(record["line_of_sight"])
    behind = (sky.sun_normal_lux <= 0) | (sky.sun_direction @ look < -0.2)
    hour_of_day = np.arange(len(dgp)) % 24
    candidates = np.flatnonzero(behind & (hour_of_day >= 9) & (hour_of_day <= 17)
                                & (sky.diffuse_horizontal_lux > 5000))
    order = candidates[np.argsort(dgp[candidates])]
    return [int(order[int(q * (len(order) - 1))]) for q in (0.5, 0.8, 0.98)]


def _evalglare_dgp(blend, epw, hour, folder):
    """evalglare's DGP of the fisheye rendered at the eye under ``hour``'s sky and sun."""
    from skylight_addon.blender import annual_bake, sensor_grids
    from skylight_addon.blender.blendfile import open_blend
    from skylight_addon.blender.cameras import camera_view, set_projection
    from skylight_addon.blender.render_setup import configure_measurement_render
    from skylight_addon.blender.sensor_probe import render_rgb
    from skylight_addon.blender.world import apply_world
    from skylight_addon.core.annual import reinhart
    from skylight_addon.core.annual.sky_matrix import sky_matrix
    from skylight_addon.core.weather import read_weather
    from skylight_addon.core.world import SunLamp, WorldLighting

    sky = sky_matrix(read_weather(epw), 1)
    width = 512
    texture = sum(value * reinhart.patch_texture(1, patch, width)
                  for patch, value in enumerate(sky.sky[hour]))
    lamps = ([SunLamp("sun", sky.sun_direction[hour], float(sky.sun_normal_lux[hour]))]
             if sky.sun_normal_lux[hour] > 0 else [])
    open_blend(blend)
    scene = bpy.context.scene
    annual_bake._lamps_off(scene)
    for grid in sensor_grids.sensor_grids(scene):
        grid.hide_render = True
    configure_measurement_render(scene, 64, seed=hour, threads=2, resolution=(SIZE, SIZE))
    north = float(getattr(getattr(scene, "skylight_site", None), "north_offset_deg", 0.0))
    apply_world(scene, WorldLighting(np.repeat(texture[..., None], 3, axis=2).astype(np.float32),
                                     lamps, {"sky": f"hour {hour}"}, north), pack=False)
    settings = scene.render.image_settings
    if hasattr(settings, "media_type"):
        settings.media_type = "IMAGE"
    settings.file_format, settings.color_depth, settings.color_mode = "OPEN_EXR", "32", "RGB"
    scene.render.use_compositing = False
    camera = scene.camera
    set_projection(camera, "fisheye-equidistant")
    view = camera_view(camera, SIZE, SIZE)
    rgb = render_rgb(scene)
    options = ("-vta -vp {} {} {} -vd {} {} {} -vu {} {} {} -vh 180 -vv 180".format(
        *view["position_m"], *view["direction"], *view["up"]))
    picture = folder / f"hour_{hour}.hdr"
    grey_picture(picture, rgb, options)
    summary, _ = run_evalglare(picture, threshold=glare.DEFAULT_THRESHOLD_CD_M2)
    return float(summary["dgp"])
