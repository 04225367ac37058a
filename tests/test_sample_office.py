"""The committed sample office is what scripts/build_sample_office.py builds from the spec, and
its geometry, materials, sensors and camera carry the spec's numbers (../shared office spec)."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.blender, pytest.mark.slow]
bpy = pytest.importorskip("bpy")

ROOT = Path(__file__).resolve().parent.parent
SPEC = json.loads((ROOT / "scripts" / "office_spec.json").read_text())


def _describe(path):
    """Per object: type, world-space vertices (sorted), face count, material colours, props."""
    bpy.ops.wm.open_mainfile(filepath=str(path))
    scene = bpy.context.scene
    objects = {}
    for obj in scene.objects:
        entry = {"type": obj.type, "matrix": np.array(obj.matrix_world).round(6).tolist()}
        if obj.type == "MESH":
            verts = np.array([tuple(obj.matrix_world @ v.co) for v in obj.data.vertices])
            entry["verts"] = np.round(verts[np.lexsort(verts.T)], 5).tolist()
            entry["faces"] = len(obj.data.polygons)
            entry["area_m2"] = round(sum(p.area for p in obj.data.polygons), 5)
            mats = []
            for m in obj.data.materials:
                nodes = {(n.node_tree.name if n.bl_idname == "ShaderNodeGroup" else n.bl_idname):
                         {i.name: np.round(np.atleast_1d(i.default_value), 5).tolist()
                          for i in n.inputs if hasattr(i, "default_value")}
                         for n in m.node_tree.nodes if n.inputs}
                mats.append((m.name, sorted(nodes.items())))
            entry["materials"] = mats
            entry["sensor"] = bool(obj.get("skylight_sensor", False))
        if obj.type == "CAMERA":
            entry["angle"] = round(obj.data.angle, 6)
        objects[obj.name] = entry
    return objects, (scene.render.resolution_x, scene.render.resolution_y)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("office") / "office.blend"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "build_sample_office.py"), "--out",
                    str(out)], check=True, capture_output=True)
    rebuilt = _describe(out)
    committed = _describe(ROOT / "sample_blends" / "office.blend")
    return rebuilt, committed


def test_committed_blend_is_what_the_script_builds(built):
    """Rebuilding from the spec gives the committed file's objects, geometry and materials."""
    rebuilt, committed = built
    assert rebuilt == committed


def test_office_carries_the_spec(built):
    """Against the spec: floor area, window (glazing) area, reflectances (Radiance plastic),
    transmittance 0.73 (Radiance trans),
    64 upward workplane sensors at z = 0.8, the vertical sensor and the 90-degree camera."""
    objects, resolution = built[1]
    room = SPEC["room"]
    floor_area = (room["x"][1] - room["x"][0]) * (room["y"][1] - room["y"][0])
    assert objects["floor"]["area_m2"] == pytest.approx(floor_area)
    w = SPEC["window"]
    assert objects["glazing"]["area_m2"] == pytest.approx((w["y"][1] - w["y"][0]) * (w["z"][1] - w["z"][0]))
    colours = {name: dict(nodes) for o in objects.values() for name, nodes in o.get("materials", [])}
    glazing = colours["glazing"]["Radiance trans"]  # Radiance's trans 0.73 0.73 0.73 0 0 1 1
    assert glazing["Color"][:3] == [0.73] * 3
    assert (glazing["Specularity"], glazing["Transmissivity"],
            glazing["Transmitted Specular"]) == ([0.0], [1.0], [1.0])
    for name in ("floor", "ceiling_tiles", "west_wall_concrete", "other_walls_plaster", "desk"):
        rho = SPEC["materials"][name]["diffuse"]
        plastic = colours[name]["Radiance plastic"]
        assert plastic["Color"][:3] == pytest.approx([rho] * 3)
        assert plastic["Specularity"] == [0.0]
    workplane = objects["workplane"]
    assert workplane["sensor"] and workplane["faces"] == 64
    z = np.array(workplane["verts"])[:, 2]
    np.testing.assert_allclose(z, SPEC["sensors"]["workplane"]["z"])
    assert objects["vertical sensor"]["sensor"] and objects["vertical sensor"]["faces"] == 1
    assert objects["eye"]["angle"] == pytest.approx(math.radians(SPEC["camera"]["horizontal_fov_deg"]))
    assert list(resolution) == SPEC["camera"]["resolution"]
    # Walls are thick: the outer shell lies wall_thickness outside the room.
    shell = np.array(objects["exterior"]["verts"])
    assert shell[:, 0].min() == pytest.approx(room["x"][0] - room["wall_thickness"])


def test_build_refuses_to_overwrite_and_leaves_no_backup(tmp_path):
    """An existing --out file is kept byte for byte without --overwrite (exit 2, one line saying
    to add --overwrite); with it the file is replaced and no office.blend1 backup is left."""
    out = tmp_path / "office.blend"
    out.write_bytes(b"a user's file")
    script = [sys.executable, str(ROOT / "scripts" / "build_sample_office.py"), "--out", str(out)]
    run = subprocess.run(script, capture_output=True, text=True)
    errors = [line for line in run.stderr.splitlines() if "error" in line]
    assert run.returncode == 2 and len(errors) == 1 and "--overwrite" in errors[0]
    assert out.read_bytes() == b"a user's file"
    run = subprocess.run([*script, "--overwrite"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert out.read_bytes()[:4] == b"\x28\xb5\x2f\xfd"  # a zstd-compressed .blend
    assert sorted(p.name for p in tmp_path.iterdir()) == ["office.blend"]
