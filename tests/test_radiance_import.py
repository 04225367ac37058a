"""Importing Radiance scenes into Blender: the operator, the command line, and the proof that an
imported model renders as Radiance renders the original.

References: Radiance's ``getbbox`` (pyradiance) bounds the original scene (its ``!xform`` lines
run by Radiance); Radiance's ``rtrace`` on the original files under gensky's sky gives the
sensor grid the imported model must reproduce (grid mean within 3 %); the north and scale
options against the analytic rotation.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scripts.validation.rooms import SKIES, rtrace_grid, skylight_grid, write_room

pytestmark = pytest.mark.blender
bpy = pytest.importorskip("bpy")

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "skylight.py"


@pytest.fixture
def importer(blank_blender):
    from skylight_addon.blender import radiance_import, register_modules, unregister_modules

    register_modules([radiance_import])
    yield blank_blender
    unregister_modules([radiance_import])


def _radiance_bbox(scene_rad):
    from scripts.validation.radiance import radiance_dir

    folder = radiance_dir()
    if folder is None:
        pytest.skip("pyradiance is not installed")
    env = dict(os.environ, PATH=os.pathsep.join((str(folder / "bin"), os.environ["PATH"])))
    out = subprocess.run([str(folder / "bin" / "getbbox"), "-h", scene_rad.name],
                         cwd=scene_rad.parent, env=env, check=True, capture_output=True,
                         text=True).stdout.split()
    x0, x1, y0, y1, z0, z1 = map(float, out)
    return np.array([x0, y0, z0]), np.array([x1, y1, z1])


def _imported_bbox(bpy, objects):
    corners = np.array([v.co[:] for name in objects for v in bpy.data.objects[name].data.vertices])
    return corners.min(axis=0), corners.max(axis=0)


def test_operator_imports_scene_and_sensors(importer, tmp_path):
    """File > Import > Radiance Scene with the .rad and .pts picked together: one object per
    material around its Radiance node group, a sensor grid of the file's 20 points, light
    portals over the glass pane (two, one facing each way), and the geometry's bounds equal to
    Radiance's getbbox of the original (to the 5 mm tolerance)."""
    bpy = importer
    scene_rad, points = write_room(tmp_path, "glass_metal")
    result = bpy.ops.skylight.import_radiance(
        filepath=str(scene_rad), directory=str(tmp_path),
        files=[{"name": scene_rad.name}, {"name": points.name}])
    assert result == {"FINISHED"}
    objects = [o.name for o in bpy.data.collections["scene"].objects
               if "skylight_radiance_material" in o]
    kinds = {bpy.data.objects[n].active_material.node_tree.nodes[0].node_tree.name
             for n in objects}
    assert kinds == {"Radiance plastic", "Radiance glass", "Radiance metal"}
    grid = bpy.data.objects["sensors"]
    assert grid.get("skylight_sensor") and len(grid.data.polygons) == 20
    from skylight_addon.blender.bake_portals import window_portal_plan

    portals, report = window_portal_plan(bpy.context.scene)
    assert len(portals) == 1 and report["portal_lamps"] == 2  # the pane's glass, in its group
    low, high = _radiance_bbox(scene_rad)
    ours_low, ours_high = _imported_bbox(bpy, objects)
    np.testing.assert_allclose(ours_low, low, atol=0.005)
    np.testing.assert_allclose(ours_high, high, atol=0.005)


def test_bad_scene_is_refused_and_scene_untouched(importer, tmp_path):
    """A bad file is an ERROR report naming the file and line, and nothing is added."""
    bpy = importer
    (tmp_path / "bad.rad").write_text("void plastic m 0 0 5 .5 .5 .5 0 0\nm sphere s 0 0 3 0 0 0\n")
    before = len(bpy.data.objects), len(bpy.data.collections)
    with pytest.raises(RuntimeError, match="bad.rad:2: sphere s has 3 real arguments"):
        bpy.ops.skylight.import_radiance(filepath=str(tmp_path / "bad.rad"))
    assert (len(bpy.data.objects), len(bpy.data.collections)) == before


def test_north_and_scale_place_the_model(blank_blender, tmp_path):
    """--north 90 (the model's north along its +X) turns the model by 90 degrees about +Z so
    that its north is +Y: a point (x, y) lands at scale (-y, x) (analytic), sensors too."""
    from skylight_addon.blender.radiance_import import import_radiance

    bpy = blank_blender
    (tmp_path / "a.rad").write_text("void plastic m 0 0 5 .5 .5 .5 0 0\n"
                                    "m polygon p 0 0 9 1000 0 0 1000 2000 0 0 2000 0\n")
    (tmp_path / "a.pts").write_text("1000 2000 500 0 1 0\n")
    import_radiance(bpy.context.scene, [str(tmp_path / "a.rad")], [str(tmp_path / "a.pts")],
                    scale=0.001, north_deg=90.0)
    vertices = np.array([v.co[:] for v in bpy.data.objects["m"].data.vertices])
    np.testing.assert_allclose(vertices, [[0, 1, 0], [-2, 1, 0], [-2, 0, 0]], atol=1e-6)
    face = bpy.data.objects["a"].data.polygons[0]
    np.testing.assert_allclose(face.center[:], [-2, 1, 0.5], atol=1e-6)
    np.testing.assert_allclose(face.normal[:], [-1, 0, 0], atol=1e-6)


def _run(*args):
    result = subprocess.run([sys.executable, str(SCRIPT), "import-rad", *map(str, args)],
                            capture_output=True, text=True, cwd=ROOT)
    return result


def test_command_line_writes_a_blend_and_one_json_line(tmp_path):
    """skylight import-rad: one JSON line on stdout, the notes on stderr, an atomic .blend;
    an existing output without --overwrite, or a bad scene, exit 2 with one line naming it."""
    scene_rad, points = write_room(tmp_path, "trans_mirror")
    (tmp_path / "extra.rad").write_text("!gensky 3 21 12 +s\n")
    out = tmp_path / "room.blend"
    result = _run(scene_rad, tmp_path / "extra.rad", points, "--out", out)
    assert result.returncode == 0, result.stderr
    lines = [text for text in result.stdout.splitlines() if text.startswith("{")]
    assert len(lines) == 1, result.stdout
    line = json.loads(lines[0])
    assert line["materials"]["pane_mat"] == "trans" and line["materials"]["mirror_mat"] == \
        "mirror"
    assert line["sensor_grids"] == {"sensors": 20} and out.is_file()
    assert "extra.rad:1: the command '!gensky 3 21 12 +s' is not run" in result.stderr
    again = _run(scene_rad, "--out", out)
    assert again.returncode == 2 and "{" not in again.stdout
    assert len(again.stderr.strip().splitlines()) == 1 and "exists" in again.stderr
    (tmp_path / "lamp.rad").write_text("void light bulb 0 0 3 100 100 100\n"
                                       "bulb sphere b 0 0 4 0 0 2 0.1\n")
    refused = _run(tmp_path / "lamp.rad", "--out", tmp_path / "lamp.blend")
    assert refused.returncode == 2
    assert "lamp.rad:1: light bulb is a light source" in refused.stderr
    assert not (tmp_path / "lamp.blend").exists()


def test_imported_model_renders_as_rtrace_renders_the_original(tmp_path):
    """The proof on a model skylight did not make: the hand-written multi-file room (``!xform``
    with an array of metal fins, Radiance glass, metal, plastic, a cylinder, a sensor file),
    imported and measured by skylight under its gensky sky with an oblique sun, against rtrace
    on the original .rad files under gensky's sky: grid means within 3 %."""
    scene_rad, points = write_room(tmp_path, "glass_metal")
    theirs = rtrace_grid(scene_rad, points, SKIES["clear_sun"], ad=2048)
    ours, _, result = skylight_grid(scene_rad, points, SKIES["clear_sun"], samples=8192)
    assert set(result["materials"].values()) == {"plastic", "glass", "metal"}
    assert ours.mean() == pytest.approx(theirs.mean(), rel=0.03)


@pytest.mark.long
@pytest.mark.parametrize("case", ["glass_metal", "trans_mirror"])
@pytest.mark.parametrize("sky", ["clear_sun", "overcast"])
def test_each_material_in_a_room_matches_rtrace(tmp_path, case, sky):
    """The Radiance materials in a room (glass, metal fins and shelf, plastic with a specular
    part; trans, rough metal, mirror) under an oblique sun with a clear sky and under an
    overcast sky, against rtrace on the original files (six independent runs): the level, grid
    means within 2 %; the pattern, per sensor skylight's reading against rtrace's scaled by the
    grid means' ratio, over the combined standard error of skylight's three seeds and rtrace's
    runs, inside the Student-t limit that noise alone passes 999 times in 1,000 (about 4.4), and
    within 2 for 80 % of the sensors.
    ``scripts/validate_radiance_import.py`` runs the same at full size, seed by seed."""
    from scripts.validation.rooms import compare_case

    r = compare_case(tmp_path, case, sky, samples=8192, ad=4096, rtrace_runs=6, seeds=(0, 1, 2))
    assert r["mean_ratio"] == pytest.approx(1.0, abs=0.02), r
    assert r["max_abs_z"] <= r["z_limit"] and r["share_within_2_sigma"] >= 0.8, r
