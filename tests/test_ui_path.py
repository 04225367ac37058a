"""The architect's path through the Daylight tab's operators, under the bpy module: import a
fisheye sky, render it, see the readings on the grids, the viewport exposed, glare.

What each test compares against:

- the render's own record (summary.json, written by ``core.outputs``) and illuminance.csv: the
  sky rendered is the imported picture, and each grid's viewport values are the CSV's rows;
- two renders with the same seed, the viewport exposure apart by 3 EV: identical readings and
  pixels (the view transform never reaches the calibrated outputs), while the scene's view is
  AgX at the exposure of a 50 % grey surface at a 5 % daylight factor under the sky's
  illuminance (the analytic value, log2(0.18 pi K / (0.025 E_h)));
- glare of the eye camera: the DGP class of the DGP the job recorded, by Wienold's bounds.
"""

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.blender
bpy = pytest.importorskip("bpy")

REPO = Path(__file__).resolve().parent.parent
OFFICE = REPO / "sample_blends" / "office.blend"
K = 179.0


@pytest.fixture(scope="module")
def addon():
    from skylight_addon import blender
    from skylight_addon.blender import register_modules, unregister_modules

    modules = blender._modules()
    register_modules(modules)
    yield blender
    unregister_modules(modules)
    bpy.ops.wm.read_factory_settings(use_empty=True)


@pytest.fixture(scope="module")
def fisheye(tmp_path_factory):
    path = tmp_path_factory.mktemp("sky") / "sky.hdr"
    made = subprocess.run([sys.executable, str(REPO / "scripts" / "skylight.py"), "sky",
                           "--sky", "cie:12", "--site", "47.6,-122.3", "--time",
                           "2026-03-21T15:00-08:00", "--format", "fisheye", "--width", "128",
                           "--out", str(path)], capture_output=True, text=True)
    assert made.returncode == 0, made.stderr
    return path


@pytest.fixture
def office(addon, fisheye):
    """The office with the fisheye imported as its sky, renders made small."""
    bpy.ops.wm.open_mainfile(filepath=str(OFFICE))
    assert bpy.ops.skylight.import_fisheye_hdr(filepath=str(fisheye)) == {"FINISHED"}
    props = bpy.context.scene.skylight_render
    props.sensor_precision, props.sensor_samples, props.images = 0.0, 32, False
    props.overwrite = True
    return bpy.context.scene


def _render(scene, out):
    scene.skylight_render.out_dir = str(out)
    assert bpy.ops.skylight.render() == {"FINISHED"}
    return json.loads((out / "summary.json").read_text())


def _csv_lux(path):
    with open(path, newline="") as handle:
        return np.array([float(row["lux"]) for row in csv.DictReader(handle)])


def test_render_renders_the_imported_picture_and_keeps_it(office, tmp_path):
    """By default the render keeps the world: its record's sky is the imported picture, the
    world is still that picture afterwards, and each grid's viewport values are its rows of
    illuminance.csv, in the summary's grid order."""
    world_status = sys.modules["skylight_addon.blender.world_status"]
    results = sys.modules["skylight_addon.blender.results"]
    before = office.world.name
    summary = _render(office, tmp_path / "render")
    assert summary["sky"].startswith("hdr:") and summary["sky"].endswith("sky.hdr")
    assert office.world.name == before and world_status.is_image_sky(office.world)
    assert world_status.world_line(office.world).startswith("Image sky sky.hdr")
    lux = _csv_lux(tmp_path / "render" / "illuminance.csv")
    start = 0
    for name, figures in summary["illuminance"]["grids"].items():
        result = results.grid_result(office.objects[name])
        np.testing.assert_allclose(result.values, lux[start:start + figures["sensors"]],
                                   rtol=1e-5)
        start += figures["sensors"]
    assert start == lux.size


def test_generate_first_over_an_image_sky_is_refused(office, tmp_path):
    """"Make CIE 12 First" over an imported picture: the render is refused with a message that
    says what to do, and the picture stays the world."""
    world_status = sys.modules["skylight_addon.blender.world_status"]
    office.skylight_render.sky_source = "GENERATE"
    office.skylight_render.out_dir = str(tmp_path / "refused")
    with pytest.raises(RuntimeError, match="World as It Is"):
        bpy.ops.skylight.render()
    assert world_status.is_image_sky(office.world)
    assert not (tmp_path / "refused" / "summary.json").exists()


def test_viewport_exposure_never_reaches_the_outputs(office, tmp_path):
    """Viewport Exposure 0 and +3 EV, same seed: identical readings; summary.json records the
    Standard view; afterwards the scene's view is AgX at the analytic exposure plus the
    offset."""
    viewport = sys.modules["skylight_addon.blender.viewport"]
    office.skylight_site.viewport_exposure = 0.0
    first = _render(office, tmp_path / "a")
    office.skylight_site.viewport_exposure = 3.0
    second = _render(office, tmp_path / "b")
    np.testing.assert_array_equal(_csv_lux(tmp_path / "a" / "illuminance.csv"),
                                  _csv_lux(tmp_path / "b" / "illuminance.csv"))
    for summary in (first, second):
        assert summary["render"]["view_transform"] == "Standard"
        assert summary["render"]["exposure"] == 0.0
    horizontal = viewport.sky_horizontal_lux(office.world)
    imported = json.loads(office.world["skylight_metadata"])["import"]["illuminance_lux"]
    assert horizontal == pytest.approx(imported)
    expected = math.log2(0.18 * math.pi * K / (0.5 * 0.05 * horizontal)) + 3.0
    assert office.view_settings.view_transform == "AgX"
    assert office.view_settings.exposure == pytest.approx(expected, abs=1e-4)


def test_glare_of_the_eye_camera_gives_its_dgp_class(office, tmp_path):
    """Add Eye Camera, Evaluate Glare at a small size: the DGP recorded in summary.json and its
    class by Wienold's bounds (0.35, 0.40, 0.45) are what the panel keeps for the viewport."""
    results = sys.modules["skylight_addon.blender.results"]
    office.cursor.location = (2.0, 2.0, 0.0)
    assert bpy.ops.skylight.add_eye_camera(resolution=64) == {"FINISHED"}
    settings = office.skylight_glare
    settings.out_dir, settings.samples, settings.resolution = str(tmp_path / "glare"), 4, 64
    assert bpy.ops.skylight.evaluate_glare() == {"FINISHED"}
    dgp = json.loads((tmp_path / "glare" / "summary.json").read_text())["glare"]["dgp"]
    bounds = ((0.35, "imperceptible"), (0.40, "perceptible"), (0.45, "disturbing"))
    expected = next((name for bound, name in bounds if dgp < bound), "intolerable")
    record = results.glare_record(office)
    assert record["dgp"] == pytest.approx(dgp) and record["dgp_class"] == expected
    assert record["camera"] == office.camera.name


@pytest.mark.long
def test_annual_from_the_panel_colours_the_grid(addon, shared_data, tmp_path):
    """Run Annual on a reduced office (the workplane cut to 4 sensors, MF 1, 16 samples, one
    local Dask worker): the grid shows DA in % from the job's own metrics.csv (each sensor's
    value its row's, found by position), and the verdict line is metrics.json's sDA and ASE."""
    import bmesh

    results = sys.modules["skylight_addon.blender.results"]
    bpy.ops.wm.open_mainfile(filepath=str(OFFICE))
    scene = bpy.context.scene
    grid = scene.objects["workplane"]
    mesh = bmesh.new()
    mesh.from_mesh(grid.data)
    bmesh.ops.delete(mesh, geom=list(mesh.faces)[4:], context="FACES")
    mesh.to_mesh(grid.data)
    mesh.free()
    bpy.data.objects.remove(scene.objects["vertical sensor"])
    scene.skylight_site.weather_file = str(shared_data / "weather" /
                                           "USA_IL_Chicago-OHare.725300_TMY3.epw")
    settings = scene.skylight_annual
    settings.out_dir, settings.samples, settings.workers = str(tmp_path / "annual"), 16, 1
    assert bpy.ops.skylight.run_annual() == {"FINISHED"}
    rows = list(csv.DictReader(open(tmp_path / "annual" / "metrics.csv", newline="")))
    result = results.grid_result(scene.objects["workplane"])
    assert result.unit == "%" and len(result.values) == 4 == len(rows)
    centres = [tuple(grid.matrix_world @ p.center) for p in grid.data.polygons]
    for value, centre in zip(result.values, centres):
        row = min(rows, key=lambda r: sum((float(r[k]) - c) ** 2 for k, c in zip("xyz", centre)))
        assert value == pytest.approx(100.0 * float(row["da"]))
    grid_metrics = json.loads((tmp_path / "annual" / "metrics.json").read_text())["grid"]
    line = bpy.context.window_manager.skylight_render_state.annual_summary
    assert line.startswith(f"sDA {grid_metrics['sda_percent']:.0f} %, "
                           f"ASE {grid_metrics['ase_percent']:.0f} %")


def test_generate_sky_line_names_the_model_and_pvlibs_sun(addon):
    """Generate Sky on the office (CIE 12, Seattle, 2026-03-21 15:00 UTC-8): the world's line is
    "CIE 12, Dv ... lx, sun A° up, Z°" with the sun where pvlib's SPA puts it (within 0.1°)."""
    import re

    import pandas as pd
    import pvlib

    world_status = sys.modules["skylight_addon.blender.world_status"]
    bpy.ops.wm.open_mainfile(filepath=str(OFFICE))
    scene = bpy.context.scene
    scene.skylight_site.texture_width = 128
    assert bpy.ops.skylight.generate_sky() == {"FINISHED"}
    line = world_status.world_line(scene.world)
    found = re.fullmatch(r"CIE 12, Dv (\d+) lx, sun ([\d.]+)\u00b0 up, (\d+)\u00b0", line)
    assert found, line
    when = pd.DatetimeIndex([pd.Timestamp("2026-03-21 15:00", tz="Etc/GMT+8")])
    sun = pvlib.solarposition.spa_python(when, 47.6, -122.3, altitude=0.0)
    assert float(found.group(2)) == pytest.approx(float(sun["apparent_elevation"].iloc[0]),
                                                  abs=0.1)
    assert float(found.group(3)) == pytest.approx(float(sun["azimuth"].iloc[0]), abs=0.6)
