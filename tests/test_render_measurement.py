"""Calibrated renders: sensors against analytic illuminances, pixels against known radiance,
the Radiance picture against Radiance's own tools (getinfo, evalglare, pvalue), and the render
job's handling of bad input. Renders are tiny and seeded; each scene is rendered once per module.
"""

import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.blender
bpy = pytest.importorskip("bpy")

from skylight_addon.blender import render_job, sensor_bake, sensor_grids  # noqa: E402
from skylight_addon.blender.render_setup import configure_measurement_render  # noqa: E402
from skylight_addon.blender.world import apply_world  # noqa: E402
from skylight_addon.core.constants import K_LM_PER_W  # noqa: E402
from skylight_addon.core.equirect import texel_directions  # noqa: E402
from skylight_addon.core.errors import SkylightError  # noqa: E402
from skylight_addon.core.world import SunLamp, WorldLighting  # noqa: E402

SENSOR_SAMPLES = 256


def _radiance_bin(name):
    pyradiance = pytest.importorskip("pyradiance")
    return str(Path(pyradiance.__file__).parent / "bin" / name)


def _fresh_scene(texture, suns=()):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    apply_world(scene, WorldLighting(texture=np.asarray(texture, np.float32), suns=list(suns)))
    configure_measurement_render(scene, SENSOR_SAMPLES, seed=1)
    bpy.context.view_layer.update()
    return scene


def _grey(luminance_cd_m2):
    return np.repeat((np.asarray(luminance_cd_m2) / K_LM_PER_W)[..., None], 3, axis=-1)


def _tilted(direction, angles_deg):
    """Unit normals at ``angles_deg`` from ``direction`` (rotated about a perpendicular axis)."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    p = np.cross(d, [0.0, 0.0, 1.0])
    p /= np.linalg.norm(p)
    q = np.cross(p, d)
    a = np.radians(angles_deg)[:, None]
    return np.cos(a) * d + np.sin(a) * q


@pytest.fixture(scope="module")
def sky_sensors():
    """Sensor readings [lx] under a uniform sky, the traditional overcast sky and a lone sun."""
    out = {}
    # Uniform sky of 1000 cd/m2 over the whole sphere: every sensor sees pi L.
    scene = _fresh_scene(_grey(np.full((64, 128), 1000.0)))
    normals = np.array([[0, 0, 1], [1, 0, 0], [0, -0.6, 0.8]], float)
    out["uniform"] = sensor_bake.measure_illuminance(scene, np.zeros((3, 3)), normals)
    # Traditional CIE overcast, Lz = 2000 cd/m2, black below the horizon: horizontal 7 pi Lz / 9.
    d = texel_directions(512, 256)
    overcast = np.where(d[..., 2] > 0, 2000.0 * (1 + 2 * d[..., 2]) / 3, 0.0)
    scene = _fresh_scene(_grey(overcast))
    out["overcast"] = sensor_bake.measure_illuminance(scene, np.zeros((1, 3)), [[0, 0, 1]])
    # A sun of 100 klx normal illuminance, black sky, sensors tilted by i from the sun.
    to_sun = np.array([0.3, -0.5, 0.81])
    to_sun /= np.linalg.norm(to_sun)
    angles = np.array([0.0, 25.0, 50.0, 70.0])
    scene = _fresh_scene(np.zeros((16, 32, 3)), [SunLamp("sun", to_sun, 100000.0)])
    tilted = _tilted(to_sun, angles)
    # A big sensor grid right between the sun and the sensors must not shadow them.
    sensor_grids.create_sensor_grid(scene, "blocker", [to_sun * 0.5], [-to_sun], cell_size_m=2.0)
    out["sun"] = sensor_bake.measure_illuminance(scene, np.zeros((len(angles), 3)), tilted)
    out["sun_angles"] = angles
    return out


def test_uniform_sky_gives_pi_l(sky_sensors):
    """Uniform sky L = 1000 cd/m2: E = pi L on any sensor (analytic), within 1 %."""
    np.testing.assert_allclose(sky_sensors["uniform"], math.pi * 1000.0, rtol=0.01)


def test_traditional_overcast_gives_7_pi_lz_over_9(sky_sensors):
    """Moon-Spencer overcast L = Lz (1 + 2 cos Z) / 3: horizontal E = 7 pi Lz / 9 (analytic), 1 %."""
    np.testing.assert_allclose(sky_sensors["overcast"], 7 * math.pi * 2000.0 / 9, rtol=0.01)


def test_sun_gives_en_cos_i_and_sensors_cast_no_shadow(sky_sensors):
    """Sun of E_n = 100 klx: E = E_n cos(i) on sensors tilted by i (analytic), within 1 %, with a
    sensor grid placed between them and the sun (sensors cast no shadows)."""
    expected = 100000.0 * np.cos(np.radians(sky_sensors["sun_angles"]))
    np.testing.assert_allclose(sky_sensors["sun"], expected, rtol=0.01)


def _emitter_scene(radiance_rgb, strength):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    apply_world(scene, WorldLighting(texture=_grey(np.full((8, 16), 50.0)).astype(np.float32)))
    mesh = bpy.data.meshes.new("emitter")
    mesh.from_pydata([(-5, 4, -5), (5, 4, -5), (5, 4, 5), (-5, 4, 5)], [], [(0, 1, 2, 3)])
    material = bpy.data.materials.new("emitter")
    if bpy.app.version < (5, 0, 0):
        material.use_nodes = True
    nodes = material.node_tree.nodes
    nodes.clear()
    emission = nodes.new("ShaderNodeEmission")
    emission.inputs["Color"].default_value = (*radiance_rgb, 1.0)
    emission.inputs["Strength"].default_value = strength
    output = nodes.new("ShaderNodeOutputMaterial")
    material.node_tree.links.new(emission.outputs[0], output.inputs["Surface"])
    mesh.materials.append(material)
    obj = bpy.data.objects.new("emitter", mesh)
    scene.collection.objects.link(obj)
    camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    camera.rotation_euler = (math.pi / 2, 0.0, 0.0)  # looks along +Y
    scene.collection.objects.link(camera)
    scene.camera = camera
    # A transparent sensor grid in front of the emitter must not change the pixels.
    sensor_grids.create_sensor_grid(scene, "in view", [(0, 2, 0)], [(0, -1, 0)], cell_size_m=1.0)
    return scene


@pytest.fixture(scope="module")
def emitter_render(tmp_path_factory):
    """An emitter of radiance (0.8, 1.0, 0.6) x 5 W/(sr m2) filling a perspective view."""
    scene = _emitter_scene((0.8, 1.0, 0.6), 5.0)
    out = tmp_path_factory.mktemp("emitter")
    result = render_job.render_scene(scene, out, samples=4, resolution=(16, 12), seed=1)
    return out, result


def test_pixels_are_exact_luminance(emitter_render):
    """Emitter of known radiance: the EXR's Y and summary read K * Y(rgb) [cd/m2] within 0.5 %."""
    from skylight_addon.core.imageio import read_exr

    out, result = emitter_render
    expected = K_LM_PER_W * 5.0 * (0.2126 * 0.8 + 0.7152 * 1.0 + 0.0722 * 0.6)
    channels, _ = read_exr(out / "luminance.exr")
    np.testing.assert_allclose(channels["Y"], expected, rtol=0.005)
    np.testing.assert_allclose(channels["G"], 5.0, rtol=0.005)
    assert abs(result["summary"]["luminance"]["mean_cd_m2"] / expected - 1) < 0.005


def test_radiance_picture_reads_in_radiance(emitter_render):
    """Radiance's pvalue decodes luminance.hdr: 179 x its brightness (Radiance weights) equals the
    emitter's luminance within 0.5 % plus RGBE rounding; getinfo shows VIEW= -vtv and EXPOSURE=."""
    out, _ = emitter_render
    header = subprocess.run([_radiance_bin("getinfo"), str(out / "luminance.hdr")],
                            capture_output=True, text=True, check=True).stdout
    assert "VIEW= -vtv" in header and "-vh 39.5978" in header and "EXPOSURE=" in header
    assert "PRIMARIES=" in header
    values = subprocess.run([_radiance_bin("pvalue"), "-h", "-H", "-d", "-o", str(out / "luminance.hdr")],
                            capture_output=True, text=True, check=True).stdout
    rgb = np.array([[float(v) for v in line.split()] for line in values.strip().splitlines()])
    np.testing.assert_allclose(rgb.mean(axis=0), [4.0, 5.0, 3.0], rtol=0.006)


def _gradient_sky():
    d = texel_directions(128, 64)
    lum = np.where(d[..., 2] > 0, 3000.0 * (1 + 2 * d[..., 2]) / 3, 1000.0)
    return _grey(lum * (1 + 0.5 * np.clip(d[..., 0], 0, 1)))


@pytest.fixture(scope="module", params=["fisheye-equidistant", "fisheye-equisolid"])
def fisheye_render(request, tmp_path_factory):
    """A 180-degree fisheye looking east from the origin with a vertical sensor beside it."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    apply_world(scene, WorldLighting(texture=_gradient_sky().astype(np.float32)))
    camera = bpy.data.objects.new("fisheye", bpy.data.cameras.new("fisheye"))
    camera.rotation_euler = (math.pi / 2, 0.0, -math.pi / 2)  # looks along +X
    scene.collection.objects.link(camera)
    scene.camera = camera
    sensor_grids.create_sensor_grid(scene, "vertical", [(0, 0, 0)], [(1, 0, 0)], cell_size_m=0.01)
    out = tmp_path_factory.mktemp(request.param)
    result = render_job.render_scene(scene, out, samples=8, sensor_samples=1024,
                                     resolution=(96, 96), seed=2,
                                     camera_projection=request.param)
    return request.param, out, result


def test_fisheye_vertical_illuminance_matches_radiance_evalglare(fisheye_render):
    """evalglare -V (Radiance's glare tool) on the equidistant .hdr gives the vertical illuminance
    skylight's sensor reports, within 2 %; getinfo reads the -vta view."""
    projection, out, result = fisheye_render
    sensor_lux = result["summary"]["illuminance"]["mean_lux"]
    hdr = str(out / "luminance.hdr")
    header = subprocess.run([_radiance_bin("getinfo"), hdr], capture_output=True, text=True).stdout
    if projection != "fisheye-equidistant":
        assert "VIEW=" not in header and "SKYLIGHT_PROJECTION= fisheye-equisolid" in header
        return
    assert "VIEW= -vta" in header and "-vh 180 -vv 180" in header
    run = subprocess.run([_radiance_bin("evalglare"), "-V", hdr], capture_output=True, text=True)
    evalglare_lux = float(run.stdout.split()[0])
    assert abs(evalglare_lux / sensor_lux - 1) < 0.02, (evalglare_lux, sensor_lux)


def test_fisheye_pixels_integrate_to_sensor(fisheye_render):
    """Sum of L cos(theta) dOmega over the fisheye's pixels (the projection's analytic solid
    angles) equals the vertical sensor's illuminance within 2 %."""
    from skylight_addon.core.imageio import read_exr

    projection, out, result = fisheye_render
    channels, _ = read_exr(out / "luminance.exr")
    lum = channels["Y"].astype(np.float64)
    n = lum.shape[0]
    y, x = np.mgrid[0:n, 0:n]
    u, v = (x + 0.5) / n * 2 - 1, (y + 0.5) / n * 2 - 1
    r = np.hypot(u, v)
    inside = r <= 1
    pixel_area = (2.0 / n) ** 2
    if projection == "fisheye-equisolid":
        theta = 2 * np.arcsin(np.clip(r, 0, 1) * math.sin(math.pi / 4))
        solid_angle = 2.0 * pixel_area  # equal-area: dOmega = 4 sin^2(45 deg) dA
    else:
        theta = r * math.pi / 2
        solid_angle = pixel_area * (math.pi / 2) ** 2 * np.sinc(theta / math.pi)
    illuminance = float(np.sum((lum * np.cos(theta) * solid_angle)[inside]))
    sensor_lux = result["summary"]["illuminance"]["mean_lux"]
    assert abs(illuminance / sensor_lux - 1) < 0.02, (illuminance, sensor_lux)


def test_sensor_table_and_pass_in_grid_order(fisheye_render):
    """illuminance.csv lists x,y,z,nx,ny,nz,lux,lux_stderr in the grid's order (here the one
    vertical sensor); the error is the summary's relative error times the reading."""
    _, out, result = fisheye_render
    lines = (out / "illuminance.csv").read_text().splitlines()
    assert lines[0] == "x,y,z,nx,ny,nz,lux,lux_stderr"
    row = [float(v) for v in lines[1].split(",")]
    np.testing.assert_allclose(row[:6], [0, 0, 0, 1, 0, 0], atol=1e-6)
    figures = result["summary"]["illuminance"]
    assert row[6] == pytest.approx(figures["mean_lux"], rel=1e-5)
    assert row[7] == pytest.approx(figures["max_relative_error"] * row[6], rel=1e-3)
    assert (out / "illuminance.png").stat().st_size > 1000 and (out / "falsecolor.png").exists()


def test_bad_input_leaves_no_outputs(tmp_path):
    """No camera and no sensors, an unwritable folder, a bad sky, existing outputs: each is a
    SkylightError and the output folder holds no new file (one the job made is removed)."""
    from skylight_addon.core.site import parse_site, parse_time

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    with pytest.raises(SkylightError, match="no camera and no sensor"):
        render_job.render_scene(scene, tmp_path / "a", samples=1)
    assert not (tmp_path / "a").exists()
    camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(camera)
    scene.camera = camera
    with pytest.raises(SkylightError, match="cie:99"):
        render_job.render_scene(scene, tmp_path / "b", samples=1, sky="cie:99",
                                site=parse_site("47.6,-122.3"), when=parse_time("2026-03-21T15:00-08:00"))
    assert not (tmp_path / "b").exists()
    (tmp_path / "plain_file").write_text("")
    with pytest.raises(SkylightError, match="is a file, not a folder"):
        render_job.render_scene(scene, tmp_path / "plain_file" / "out", samples=1)
    if os.geteuid() != 0:  # root may write anywhere
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        with pytest.raises(SkylightError, match="not writable"):
            render_job.render_scene(scene, locked, samples=1)
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "summary.json").write_text("{}")
    with pytest.raises(SkylightError, match="already holds"):
        render_job.render_scene(scene, tmp_path / "c", samples=1)
    assert (tmp_path / "c" / "summary.json").read_text() == "{}"


def test_measurement_settings_read_back_from_the_scene(blank_blender):
    """configure_measurement_render on a factory scene (AgX/Filmic view, clamp 10, 4 diffuse and
    8 transparent bounces, denoiser on by default): the values Blender holds afterwards, read
    from the scene itself, are the measurement set-up of issue 3 section 1."""
    scene = blank_blender.context.scene
    configure_measurement_render(scene, 3, seed=7)
    cycles, view = scene.cycles, scene.view_settings
    assert view.view_transform == "Standard" and view.look == "None"
    assert view.exposure == 0.0 and view.gamma == 1.0
    assert cycles.sample_clamp_direct == 0.0 and cycles.sample_clamp_indirect == 0.0
    assert not cycles.use_denoising
    assert cycles.diffuse_bounces >= 6 and cycles.transparent_max_bounces >= 32
    assert cycles.max_bounces >= cycles.diffuse_bounces
    assert cycles.seed == 7 and not cycles.use_animated_seed and cycles.samples == 3
    assert not cycles.use_adaptive_sampling
    configure_measurement_render(scene, 3, seed=None, adaptive_threshold=0.02)
    assert cycles.use_adaptive_sampling and cycles.adaptive_threshold == pytest.approx(0.02)
    assert cycles.seed == 7  # seed=None leaves the scene's seed


def test_outputs_record_the_measurement_settings(emitter_render):
    """summary.json and luminance.exr's metadata state the settings the render ran with: view
    Standard, look None, exposure 0, gamma 1, no clamping, no denoiser, >= 6 diffuse and >= 32
    transparent bounces, the seed given (1), no adaptive sampling, the sample count (4)."""
    import json

    from skylight_addon.core.imageio import read_exr

    out, _ = emitter_render
    recorded = json.loads((out / "summary.json").read_text())["render"]
    _, metadata = read_exr(out / "luminance.exr")
    in_exr = json.loads(metadata["skylight:render"])
    for settings in (recorded, in_exr):
        assert settings["view_transform"] == "Standard" and settings["look"] == "None"
        assert settings["exposure"] == 0.0 and settings["gamma"] == 1.0
        assert settings["clamp_direct"] == 0.0 and settings["clamp_indirect"] == 0.0
        assert settings["denoising"] is False and settings["adaptive_sampling"] is False
        assert settings["diffuse_bounces"] >= 6 and settings["transparent_bounces"] >= 32
        assert settings["seed"] == 1 and settings["samples"] == 4


def test_fisheye_render_header_reads_back_as_its_geometry(fisheye_render):
    """luminance.hdr alone tells import-hdr's geometry reader (core.fisheye.picture_model) what
    it is: Radiance's VIEW= -vta for the equidistant render, skylight's FISHEYE= line for the
    equisolid one (Radiance has no view type for it). Projection, 180 degrees, axis +X, zenith up;
    the picture's vertical illuminance by Eq. 1 on that geometry equals the sensor beside the
    camera within 2 %."""
    from skylight_addon.core.fisheye import illuminance_lux, picture_model
    from skylight_addon.core.imageio import read_image

    projection, out, result = fisheye_render
    picture = read_image(out / "luminance.hdr")
    model = picture_model(picture)
    assert model.projection.name == projection.removeprefix("fisheye-")
    assert model.projection.fov_deg == pytest.approx(180.0, abs=1e-4)
    np.testing.assert_allclose(model.axis, [1, 0, 0], atol=1e-6)
    right, up, _ = model.frame
    np.testing.assert_allclose(up, [0, 0, 1], atol=1e-6)
    np.testing.assert_allclose(right, [0, -1, 0], atol=1e-6)  # looking east, south is right
    lux = illuminance_lux(model, picture.rgb, (1.0, 0.0, 0.0))
    sensor_lux = result["summary"]["illuminance"]["mean_lux"]
    assert abs(lux / sensor_lux - 1) < 0.02, (lux, sensor_lux)


@pytest.mark.parametrize("fit, shift, size", [
    ("AUTO", (0.0, 0.0), (8, 6)), ("AUTO", (0.2, -0.1), (8, 6)), ("AUTO", (0.1, 0.3), (6, 8)),
    ("HORIZONTAL", (0.1, 0.2), (6, 8)), ("VERTICAL", (0.15, 0.1), (8, 6)),
])
def test_view_options_give_blenders_pixel_rays_in_radiance(fit, shift, size):
    """The VIEW= options of a perspective camera (its FisheyeModel's), lens shift and sensor fit
    included, make
    Radiance's vwrays cast each pixel's ray where Blender's own camera frame
    (``Camera.view_frame``) puts that pixel's centre, within 0.05 degrees."""
    from skylight_addon.blender import cameras
    from skylight_addon.core.camera_view import camera_model

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    width, height = size
    scene.render.resolution_x, scene.render.resolution_y = width, height
    camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(camera)
    camera.location, camera.rotation_euler = (1.0, 2.0, 3.0), (1.2, 0.1, 0.7)
    camera.data.sensor_fit = fit
    camera.data.shift_x, camera.data.shift_y = shift
    bpy.context.view_layer.update()
    # view_frame's corners, camera space: top right, bottom right, bottom left, top left.
    top_right, _, bottom_left, top_left = (
        np.array(camera.matrix_world.to_3x3() @ v) for v in camera.data.view_frame(scene=scene))
    j, i = np.mgrid[0:height, 0:width]  # scanline order: top row first
    u, v = ((i + 0.5) / width)[..., None], ((j + 0.5) / height)[..., None]
    expected = (top_left + u * (top_right - top_left) + v * (bottom_left - top_left)).reshape(-1, 3)
    expected /= np.linalg.norm(expected, axis=1)[:, None]
    view = cameras.camera_view(camera, width, height)
    options = camera_model(view, width, height).radiance_view(position=view["position_m"])
    out = subprocess.run([_radiance_bin("vwrays"), "-fa", "-pa", "0", "-pj", "0", "-x", str(width),
                          "-y", str(height), *options.split()],
                         capture_output=True, text=True, check=True).stdout
    rays = np.array(out.split(), dtype=np.float64).reshape(-1, 6)[:, 3:]
    rays /= np.linalg.norm(rays, axis=1)[:, None]
    error_deg = np.degrees(np.arccos(np.clip(np.sum(rays * expected, axis=1), -1.0, 1.0)))
    assert error_deg.max() < 0.05, error_deg.max()


def test_unlit_sensors_give_strict_json(tmp_path):
    """Under a black sky every sensor reads 0 lx and the uniformity min / mean is undefined:
    summary.json is still JSON by its standard (no NaN; Python's reader told to refuse the
    non-standard constants), with the uniformity null and the mean 0."""
    import json

    scene = _fresh_scene(np.zeros((8, 16, 3)))
    sensor_grids.create_sensor_grid(scene, "dark", [(0.0, 0.0, 0.0)], [(0.0, 0.0, 1.0)])
    render_job.render_scene(scene, tmp_path, samples=1, sensor_samples=1, images=False)

    def refuse(constant):
        raise ValueError(f"{constant} is not JSON")

    summary = json.loads((tmp_path / "summary.json").read_text(), parse_constant=refuse)
    assert summary["illuminance"]["mean_lux"] == 0.0
    assert summary["illuminance"]["uniformity_min_mean"] is None


def test_measurement_keeps_the_scenes_bake_settings():
    """A measurement leaves the user's own bake settings (margin, clearing, target) as they were
    and reads the uniform sky's pi L (analytic) all the same, within 1 %."""
    scene = _fresh_scene(_grey(np.full((8, 16), 500.0)))
    bake = scene.render.bake
    bake.margin, bake.use_clear, bake.target = 5, False, "VERTEX_COLORS"
    lux = sensor_bake.measure_illuminance(scene, np.zeros((1, 3)), [[0, 0, 1]], samples=4)
    assert (bake.margin, bake.use_clear, bake.target) == (5, False, "VERTEX_COLORS")
    assert lux[0] == pytest.approx(math.pi * 500.0, rel=0.01)


def test_fisheye_with_lens_shift_is_refused_or_centred(tmp_path):
    """Cycles moves a fisheye's image circle by the lens shift, which the picture's geometry
    (VIEW=, FISHEYE=, the circle mask) does not describe: a shifted fisheye camera is a
    SkylightError before anything renders, and overriding a shifted perspective camera's
    projection renders it centred, its shift given back afterwards."""
    from skylight_addon.blender import cameras

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(camera)
    scene.camera = camera
    camera.data.shift_x = 0.2
    state = cameras.projection_state(camera)
    cameras.set_projection(camera, "fisheye-equidistant")
    assert (camera.data.shift_x, camera.data.shift_y) == (0.0, 0.0)
    camera.data.shift_y = 0.1
    with pytest.raises(SkylightError, match="Shift X"):
        render_job.render_scene(scene, tmp_path / "out", samples=1, resolution=(8, 8))
    assert not (tmp_path / "out").exists()
    cameras.restore_projection(camera, state)
    assert camera.data.type == "PERSP" and camera.data.shift_x == pytest.approx(0.2)
    assert camera.data.shift_y == 0.0
