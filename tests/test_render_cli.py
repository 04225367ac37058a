"""``skylight render`` end to end (subprocess, as a user runs it) and the Render panel's operator
(background mode: it blocks and writes the same outputs). Checked against the analytic
relation of a sensor table to its summary, and against the spec's 64 + 1 sensors."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.blender, pytest.mark.slow]
bpy = pytest.importorskip("bpy")

ROOT = Path(__file__).resolve().parent.parent
OFFICE = ROOT / "sample_blends" / "office.blend"
BASE = ["--site", "47.6,-122.3", "--time", "2026-03-21T15:00-08:00"]


def _skylight(*args):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), "render", *args],
                          capture_output=True, text=True, cwd=ROOT)


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "office"
    run = _skylight("--blend", str(OFFICE), "--sky", "cie:overcast", *BASE, "--out", str(out),
                    "--samples", "2", "--sensor-samples", "128", "--resolution", "32x24", "--seed", "3")
    return run, out


def test_cli_writes_every_output(cli_run):
    """Exit 0; the seven files; the CSV's 65 rows (64 workplane + 1 vertical, per the spec) and
    summary.json's mean equal the CSV's workplane mean, its median relative error the median of
    the CSV's lux_stderr / lux; K = 179 and the sky are recorded."""
    run, out = cli_run
    assert run.returncode == 0, run.stderr
    names = {p.name for p in out.iterdir()}
    assert names == {"luminance.exr", "luminance.hdr", "falsecolor.png", "illuminance.csv",
                     "illuminance.png", "illuminance_error.png", "summary.json"}
    rows = np.genfromtxt(out / "illuminance.csv", delimiter=",", skip_header=1)
    assert rows.shape == (65, 8)
    summary = json.loads((out / "summary.json").read_text())
    workplane = rows[rows[:, 5] > 0.9]
    assert summary["illuminance"]["mean_lux"] == pytest.approx(workplane[:, 6].mean(), rel=1e-5)
    assert summary["illuminance"]["median_relative_error"] == pytest.approx(
        np.median(workplane[:, 7] / workplane[:, 6]), rel=1e-3)
    assert summary["K_lm_per_W"] == 179.0 and summary["sky"] == "cie:overcast"
    assert summary["render"]["samples"] == 2 and summary["render"]["denoising"] is False
    # A smooth sky (no sun in its texture) is sampled by the sensors' diffuse rays, and says so.
    assert summary["render"]["sensor_sky_sampling"] == "diffuse rays"
    # stdout is the one JSON line (Blender's own notes silenced), with each grid's
    # figures as summary.json has them.
    lines = run.stdout.splitlines()
    assert len(lines) == 1, run.stdout
    printed = json.loads(lines[0])["grids"]
    assert set(printed) == set(summary["illuminance"]["grids"])
    for name, figures in printed.items():
        assert figures["mean_lux"] == summary["illuminance"]["grids"][name]["mean_lux"] > 0


def test_cli_sensor_selection_and_points(tmp_path):
    """--sensors picks one grid, --sensor-points adds a CSV's points after it, in the file's
    order; --no-images writes no picture. The two sensors at the eye point facing west (the grid's
    and the CSV's copy of it) read the same illuminance within noise (10 %)."""
    points = tmp_path / "points.csv"
    points.write_text("x,y,z,nx,ny,nz\n4.2,2.2,1.2,-1,0,0\n2.0,2.0,0.8,0,0,1\n")
    out = tmp_path / "out"
    run = _skylight("--blend", str(OFFICE), "--sky", "cie:overcast", *BASE, "--out", str(out),
                    "--no-images", "--sensors", "vertical sensor", "--sensor-points", str(points),
                    "--sensor-samples", "4096")
    assert run.returncode == 0, run.stderr
    assert {p.name for p in out.iterdir()} == {"illuminance.csv", "illuminance.png",
                                               "illuminance_error.png", "summary.json"}
    rows = np.genfromtxt(out / "illuminance.csv", delimiter=",", skip_header=1)
    np.testing.assert_allclose(rows[:, :6], [[4.2, 2.2, 1.2, -1, 0, 0], [4.2, 2.2, 1.2, -1, 0, 0],
                                             [2.0, 2.0, 0.8, 0, 0, 1]], atol=1e-6)
    assert rows[1, 6] == pytest.approx(rows[0, 6], rel=0.1)


@pytest.mark.parametrize("args, message", [
    (["--sky", "cie:99", *BASE], "cie:99"),
    (["--sky", "cie:12"], "--site"),
    (["--sensors", "no such grid"], "no object"),
    (["--resolution", "640x480", "--camera-projection", "fisheye-equidistant"], "square"),
    (["--falsecolor-range", "0,1000"], "MIN > 0"),
    (["--falsecolor-range", "900,10", "--falsecolor-scale", "linear"], "MIN < MAX"),
    (["--falsecolor-range", "ten"], "MIN,MAX"),
    (["--precision", "2%", "--sensor-samples", "64"], "not both"),
    (["--precision", "150%"], "between 0 and 100 %"),
    (["--precision-quantile", "1.5"], "quantile"),
    (["--time-limit", "0"], "--time-limit"),
    (["--dv", "100"], "give the sky too"),
    (["--sky", "cie:overcast"], "--dv LUX or --lz"),
])
def test_cli_bad_input_is_one_line_exit_2(tmp_path, args, message):
    """User errors: exit status 2, one error line on stderr (after any progress lines) naming the
    problem, no traceback, no outputs."""
    run = _skylight("--blend", str(OFFICE), "--out", str(tmp_path / "out"), *args)
    assert run.returncode == 2, run.stderr
    errors = [line for line in run.stderr.splitlines() if line.startswith("skylight render: error:")]
    assert len(errors) == 1 and message in errors[0] and "Traceback" not in run.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_render_operator_blocks_in_background(tmp_path):
    """The Render panel's operator with Scene.skylight_render / skylight_site settings writes the
    sensor outputs before returning (bpy.app.background), and reports bad input as CANCELLED;
    "Add sensor grid" lays out the lattice over the floor (counted: 9 x 8 at 0.5 m) and "Sensor
    grid from CSV" reports a missing file."""
    from skylight_addon.blender import (passes, register_modules, render_ops, sensor_grids, sensors,
                                        site_props, unregister_modules)

    modules = (site_props, sensors, render_ops, passes)
    bpy.ops.wm.open_mainfile(filepath=str(OFFICE))
    register_modules(modules)
    try:
        scene = bpy.context.scene
        props = scene.skylight_render
        props.out_dir = str(tmp_path / "ui")
        props.images = False
        props.sensor_precision = 0.0  # a fixed number of samples
        props.sensor_samples = 64
        scene.skylight_site.sky_kind = "CIE_OVERCAST"
        props.sky_source = "GENERATE"  # the office has no world: make the Sky panel's sky
        assert bpy.app.background
        assert bpy.ops.skylight.render() == {"FINISHED"}
        assert (tmp_path / "ui" / "illuminance.csv").exists()
        assert bpy.context.window_manager.skylight_render_state.mean_lux > 0
        props.out_dir = str(tmp_path / "ui")  # same folder, overwrite off: refused
        with pytest.raises(RuntimeError, match="already holds"):
            bpy.ops.skylight.render()
        # "Add sensor grid" over the floor (4.5 x 4.4 m) at 0.8 m, 0.5 m apart: 9 x 8 sensors.
        floor = scene.objects["floor"]
        for obj in bpy.context.selected_objects:
            obj.select_set(False)
        floor.select_set(True)
        bpy.context.view_layer.objects.active = floor
        assert bpy.ops.skylight.add_sensor_grid(height=0.8, spacing=0.5) == {"FINISHED"}
        grid = scene.objects["floor sensors"]
        points, normals = sensor_grids.sensor_points(grid)
        assert len(points) == 72 and np.allclose(points[:, 2], 0.8) and np.allclose(normals[:, 2], 1)
        # "Sensor grid from CSV" reports a missing file as the operator's error.
        with pytest.raises(RuntimeError, match="not found"):
            bpy.ops.skylight.sensor_grid_from_csv(filepath=str(tmp_path / "missing.csv"))
        # The panel's false-colour settings reach the job as the CLI's do; a log scale from 0
        # is refused before anything renders.
        props.falsecolor_scale, props.falsecolor_auto_range = "LINEAR", False
        props.falsecolor_min, props.falsecolor_max = 0.0, 400.0
        _, options = render_ops.job_options(bpy.context)
        assert options["falsecolor_log"] is False and options["falsecolor_range"] == (0.0, 400.0)
        # The precision setting reaches the job as --precision does (a fraction, not percent).
        props.sensor_precision, props.precision_quantile, props.sensor_time_limit = 1.5, 0.9, 60
        assert (options["sensor_samples"], "precision" in options) == (64, False)
        _, options = render_ops.job_options(bpy.context)
        assert options["precision"] == pytest.approx(0.015) and "sensor_samples" not in options
        assert options["precision_quantile"] == pytest.approx(0.9)
        assert options["time_limit_s"] == 60
        props.falsecolor_scale = "LOG"
        with pytest.raises(RuntimeError, match="positive lower end"):
            bpy.ops.skylight.render()
    finally:
        unregister_modules(modules)


def test_cli_unreadable_blend_is_one_line_exit_2(tmp_path):
    """A file Blender cannot read (here: not a .blend at all, as a 5.0 file is to Blender 4.2)
    gives exit status 2 and one error line that names the file, not Blender's traceback."""
    bad = tmp_path / "broken.blend"
    bad.write_bytes(b"this is not a blend file\n")
    run = _skylight("--blend", str(bad), "--out", str(tmp_path / "out"), "--no-images")
    assert run.returncode == 2, run.stderr
    errors = [line for line in run.stderr.splitlines() if line.startswith("skylight render: error:")]
    assert len(errors) == 1 and "broken.blend" in errors[0] and "Traceback" not in run.stderr


def test_cli_renders_under_an_image_sky_without_site_or_time(tmp_path):
    """``--sky hdr:IMAGE`` needs no site or time (they only add the orientation checks): a
    gensky overcast fisheye made by ``skylight sky --format fisheye`` lights the
    office's vertical sensor; compared with the same sensor under the gensky model itself (the
    image's world and extracted sources carry the sky's illuminance), within Monte Carlo noise."""
    fisheye = tmp_path / "overcast.hdr"
    made = subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), "sky",
                           "--sky", "gensky:-c", *BASE, "--format", "fisheye", "--projection",
                           "equidistant", "--width", "128", "--out", str(fisheye)],
                          capture_output=True, text=True, cwd=ROOT)
    assert made.returncode == 0, made.stderr
    reads = {}
    for name, sky, extra in (("ibl", f"hdr:{fisheye}", []), ("pbr", "gensky:-c", BASE)):
        out = tmp_path / name
        run = _skylight("--blend", str(OFFICE), "--sky", sky, *extra, "--out", str(out),
                        "--no-images", "--sensors", "vertical sensor", "--sensor-samples", "2048")
        assert run.returncode == 0, run.stderr
        reads[name] = np.genfromtxt(out / "illuminance.csv", delimiter=",", skip_header=1)[6]
    assert reads["ibl"] == pytest.approx(reads["pbr"], rel=0.05)


def _workplane_and_sun(tmp_path, name, sky, *extra):
    out = tmp_path / name
    run = _skylight("--blend", str(OFFICE), "--sky", sky, "--out", str(out), "--no-images",
                    "--sensors", "workplane", "--sensor-samples", "1024", *extra)
    assert run.returncode == 0, run.stderr
    rows = np.genfromtxt(out / "illuminance.csv", delimiter=",", skip_header=1)
    return rows[:, 6], json.loads((out / "summary.json").read_text())["sun"]


def test_north_offset_turns_the_sky_not_the_building(tmp_path):
    """--north 90 (true north along world -X) under a sun at compass azimuth A lights the office as
    a sun at A - 90 does with no offset: the same sky seen from a building turned by 90 degrees
    (gensky's -ang fixes the sun; its azimuth counts west of south). summary.json reports the
    sun's compass azimuth, not the world one. A sun at A with no offset, which shines in through
    the west window, lights the workplane quite differently, so the comparison can fail."""
    altitude, compass = 31.0, 230.0  # the sample site's March 21 15:00 sun, roughly
    gensky = f"gensky:+s -ang {altitude} {{}}"
    turned, sun = _workplane_and_sun(tmp_path, "turned", gensky.format(compass - 180), "--north",
                                     "90")
    same, _ = _workplane_and_sun(tmp_path, "same", gensky.format(compass - 90 - 180))
    unturned, _ = _workplane_and_sun(tmp_path, "unturned", gensky.format(compass - 180))
    assert sun["azimuth_deg"] == pytest.approx(compass, abs=0.01)
    assert sun["zenith_deg"] == pytest.approx(90 - altitude, abs=0.01)
    assert turned.mean() == pytest.approx(same.mean(), rel=0.03)
    assert np.mean(np.abs(turned - same) / same) < 0.05
    assert abs(unturned.mean() / same.mean() - 1) > 0.5


def test_cli_falsecolor_linear_scale_and_given_range(tmp_path):
    """--falsecolor-scale linear --falsecolor-range 0,400: each pixel of falsecolor.png has the
    colour of band min(floor(8 L / 400), 7) of luminance.exr's Y (arithmetic), and the PNGs' text
    chunks record the scale and range, the sky, site, time and samples."""
    from PIL import Image

    from skylight_addon.core.imageio import read_exr
    from skylight_addon.core.pictures.draw import scale_colours

    out = tmp_path / "out"
    run = _skylight("--blend", str(OFFICE), "--sky", "cie:overcast", *BASE, "--out", str(out),
                    "--samples", "1", "--sensor-samples", "16", "--resolution", "16x12",
                    "--falsecolor-scale", "linear", "--falsecolor-range", "0,400")
    assert run.returncode == 0, run.stderr
    image = Image.open(out / "falsecolor.png")
    record = json.loads(image.text["skylight"])
    assert record["falsecolor"]["scale"] == "linear"
    assert record["falsecolor"]["range_cd_m2"] == [0.0, 400.0]
    assert record["sky"] == "cie:overcast" and record["render"]["samples"] == 1
    assert record["site"] == "47.6,-122.3,0" and record["time"].startswith("2026-03-21T15:00")
    heat = json.loads(Image.open(out / "illuminance.png").text["skylight"])
    assert heat["sky"] == "cie:overcast" and heat["render"]["sensor_samples"] == 16
    lum = read_exr(out / "luminance.exr")[0]["Y"]
    zoom = -(-360 // lum.shape[0])
    picture = np.asarray(image.convert("RGB"))
    bands = np.minimum(np.floor(8 * np.clip(lum, 0, 400) / 400), 7)
    expected = scale_colours(bands / 7)
    centres = picture[zoom // 2::zoom, zoom // 2::zoom][:lum.shape[0], :lum.shape[1]]
    np.testing.assert_array_equal(centres, expected)


def test_equisolid_render_header_reads_back_as_its_geometry(tmp_path):
    """An equisolid fisheye render (no Radiance view type exists for it) carries skylight's
    FISHEYE= line and the site: the fisheye model read from the file alone is equisolid, 180
    degrees, looking along the camera's axis (-X, west, at the sample office's eye point)."""
    from skylight_addon.core.fisheye import picture_model
    from skylight_addon.core.imageio import read_hdr

    out = tmp_path / "out"
    run = _skylight("--blend", str(OFFICE), "--sky", "cie:overcast", *BASE, "--out", str(out),
                    "--samples", "1", "--sensor-samples", "16", "--resolution", "32x32",
                    "--camera-projection", "fisheye-equisolid")
    assert run.returncode == 0, run.stderr
    picture = read_hdr(out / "luminance.hdr")
    assert "SKYLIGHT_SITE= 47.6,-122.3,0" in picture.header
    model = picture_model(picture)
    assert model.projection.name == "equisolid" and model.projection.fov_deg == pytest.approx(180)
    np.testing.assert_allclose(model.axis, [-1, 0, 0], atol=1e-6)


def test_sensor_points_add_to_every_grid_by_default(tmp_path):
    """--sensor-points without --sensors: every grid of the file (the spec's 64 + 1 sensors) and
    then the CSV's points, as the issue's default for --sensors says."""
    from skylight_addon.blender.render_job import render_scene
    from skylight_addon.core.site import parse_site, parse_time

    points = tmp_path / "points.csv"
    points.write_text("2.0,2.0,0.8,0,0,1\n")
    bpy.ops.wm.open_mainfile(filepath=str(OFFICE))
    render_scene(bpy.context.scene, tmp_path / "out", sky="cie:overcast", site=parse_site(BASE[1]),
                 when=parse_time(BASE[3]), sensor_points_csv=str(points), images=False, samples=1,
                 sensor_samples=1)
    rows = np.genfromtxt(tmp_path / "out" / "illuminance.csv", delimiter=",", skip_header=1)
    assert rows.shape == (66, 8)
    np.testing.assert_allclose(rows[-1, :6], [2.0, 2.0, 0.8, 0, 0, 1])


def test_a_file_that_appears_during_the_render_is_not_replaced(tmp_path):
    """A user file that appears in the output folder while the render runs (checked against the
    file system, not the job's state) survives: the job stops before moving anything, says where
    its outputs are kept, and those are complete."""
    from skylight_addon.blender.render_job import render_steps
    from skylight_addon.core.errors import SkylightError
    from skylight_addon.core.site import parse_site, parse_time

    bpy.ops.wm.open_mainfile(filepath=str(OFFICE))
    out = tmp_path / "out"
    steps = render_steps(bpy.context.scene, out, sky="cie:overcast", site=parse_site(BASE[1]),
                         when=parse_time(BASE[3]), samples=1, sensor_samples=16, images=False)
    for _, message in steps:
        if message == "writing outputs":
            break
    (out / "summary.json").write_text("the user's own file")
    with pytest.raises(SkylightError, match="appeared in") as caught:
        next(steps)
    assert (out / "summary.json").read_text() == "the user's own file"
    assert not (out / "illuminance.csv").exists()
    kept = Path(str(caught.value).rsplit("kept in ", 1)[1])
    assert {p.name for p in kept.iterdir()} >= {"summary.json", "illuminance.csv"}


def test_glare_needs_a_fisheye_camera(tmp_path):
    """``--glare`` with a perspective camera: exit status 2, one line saying what to render
    instead, and no output folder content."""
    out = tmp_path / "out"
    run = _skylight("--blend", str(OFFICE), "--sky", "cie:overcast", *BASE, "--out", str(out),
                    "--camera-projection", "perspective", "--glare", "--resolution", "32x24")
    assert run.returncode == 2, run.stderr
    errors = [line for line in run.stderr.splitlines() if line.startswith("skylight render:")]
    assert len(errors) == 1 and "fisheye" in errors[0], run.stderr
    assert not out.exists() or not any(out.iterdir())


def test_cli_renders_skies_that_need_no_site_and_prints_their_levels(tmp_path):
    """Without --site and --time: cie:overcast at --dv 12000 and cie:12 with its sun given
    render, and the printed line gives the sky's Dv and the sun's E_n; a sensor over the roof
    facing up (nothing above it) reads Dv + E_n sin(altitude) (the analytic unobstructed
    horizontal illuminance) within 4 of its standard errors plus 0.5 %."""
    roof = tmp_path / "roof.csv"
    roof.write_text("2.25,2.2,5.0,0,0,1\n")
    for name, sky, level, altitude in (("overcast", "cie:overcast", ["--dv", "12000"], 0.0),
                                       ("clear", "cie:12,sun=40,180", [], 40.0)):
        out = tmp_path / name
        run = _skylight("--blend", str(OFFICE), "--sky", sky, *level, "--out", str(out),
                        "--no-images", "--sensors", "vertical sensor", "--sensor-points",
                        str(roof))
        assert run.returncode == 0, run.stderr
        line = json.loads(run.stdout.strip().splitlines()[-1])
        dv, en = line["sky_diffuse_horizontal_lux"], line["sun_normal_lux"]
        if level:
            assert dv == pytest.approx(12000.0) and en == 0.0
        assert line["precision_reached"] is True
        lux, stderr = np.genfromtxt(out / "illuminance.csv", delimiter=",", skip_header=1)[-1, 6:8]
        expected = dv + en * np.sin(np.radians(altitude))
        assert abs(lux - expected) <= 4 * stderr + 0.005 * expected, (name, lux, expected)
