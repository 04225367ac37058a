"""Sensors on surfaces and inside solids.

Without Blender (core.sensor_placement): a ray caster written here (Moller-Trumbore over the
triangles of a floor plane, a closed box and a box closed by a glazing face) against the
positions the rules give by construction. With Blender: a render job over a slab, a wall and a
desk built in the test, under a uniform sky, whose sensor on the slab reads pi L (analytic)
instead of 0, whose sensor in the wall is an error naming it, and whose lifted positions are the
ones the rule gives.
"""

import math

import numpy as np
import pytest

from skylight_addon.core.errors import SkylightError
from skylight_addon.core.sensor_placement import SURFACE_OFFSET_M, place_sensors


def _box(lo, hi, outward=True):
    """The 12 triangles (vertices (12, 3, 3)) of an axis-aligned box, facing out (or in)."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    c = np.array([[x, y, z] for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)])
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = []
    for a, b, cc, d in quads:
        for t in ((a, b, cc), (a, cc, d)):
            tris.append(c[list(t if outward else t[::-1])])
    return np.array(tris, dtype=np.float64)


def _caster(groups):
    """A ray caster over named triangle groups: [(name, triangles (T, 3, 3), transmits)]."""
    tris = np.concatenate([t for _, t, _ in groups])
    names = [n for n, t, _ in groups for _ in range(len(t))]
    transmits = [g for _, t, g in groups for _ in range(len(t))]
    e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    normals = np.cross(e1, e2)
    normals /= np.linalg.norm(normals, axis=1)[:, None]

    def cast(origin, direction, distance):
        d = np.asarray(direction, float)
        p = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, p)
        ok = np.abs(det) > 1e-15
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = np.asarray(origin, float) - tris[:, 0]
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = (q @ d) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= distance)
        if not hit.any():
            return None
        k = int(np.argmin(np.where(hit, t, np.inf)))
        return float(t[k]), normals[k], names[k], transmits[k]
    return cast


FLOOR = ("floor", np.array([[[-5, -5, 0], [5, -5, 0], [5, 5, 0]],
                            [[-5, -5, 0], [5, 5, 0], [-5, 5, 0]]], dtype=np.float64), False)


def test_sensors_on_a_surface_are_lifted_by_the_offset():
    """On the floor plane (facing up): measured 1 mm above it; 0.4 mm below its top: 1 mm above
    it too; 0.5 m above, or facing up 2 mm above: left where they are. The notes name the
    set, the count and the surface."""
    points = np.array([[0, 0, 0], [1, 1, -0.0004], [2, 0, 0.5], [0, 2, 0.002]], dtype=np.float64)
    normals = np.tile([0.0, 0.0, 1.0], (4, 1))
    labels = [("grid", k + 1) for k in range(4)]
    placement = place_sensors(points, normals, _caster([FLOOR]), labels)
    expected = points.copy()
    expected[0, 2] = expected[1, 2] = SURFACE_OFFSET_M
    np.testing.assert_allclose(placement.points, expected, atol=1e-12)
    assert [m["number"] for m in placement.lifted] == [1, 2]
    (note,) = placement.notes(labels)
    assert "2 sensors of 'grid'" in note and "'floor'" in note and "1 mm above" in note


def test_a_sensor_inside_a_solid_is_an_error_naming_it():
    """A point inside a closed box whose faces point out is refused, the message naming the
    sensor, its set and the solid; a point inside a box facing in (a room) is fine, and so is
    one inside a box closed by a transmitting face (glazing is no wall)."""
    desk = ("desk", _box((0, 0, 0), (1, 1, 0.7)), False)
    with pytest.raises(SkylightError, match=r"sensor 2 of 'grid' .* inside the solid 'desk'"):
        place_sensors([[3, 3, 1], [0.5, 0.5, 0.3]], [[0, 0, 1]] * 2, _caster([desk]),
                      [("grid", 1), ("grid", 2)])
    room = ("room", _box((-2, -2, 0), (2, 2, 3), outward=False), False)
    assert place_sensors([[0, 0, 1]], [[0, 0, 1]], _caster([room]), [("grid", 1)]).lifted == []
    shell = _box((0, 0, 0), (1, 1, 1))
    glazed = [("cabinet", shell[2:], False), ("glass", shell[:2], True)]  # the bottom transmits
    inside = place_sensors([[0.5, 0.5, 0.5]], [[0, 0, 1]], _caster(glazed), [("grid", 1)])
    assert inside.lifted == []


@pytest.mark.blender
def test_render_job_lifts_sensors_on_a_slab_and_refuses_one_in_a_wall(tmp_path):
    """Under a uniform sky of 1000 cd/m2 (the whole sphere), a sensor on a slab's top face
    reads pi L (analytic: nothing hides any of the sky from it; 0 lx before this rule) like a
    sensor 0.5 m above, and the outputs put it 1 mm up with a note; a sensor in the middle of a
    wall built next is a SkylightError naming it, and nothing is written."""
    bpy = pytest.importorskip("bpy")
    from skylight_addon.blender import render_job, sensor_grids
    from skylight_addon.blender.world import apply_world
    from skylight_addon.core.constants import K_LM_PER_W
    from skylight_addon.core.world import WorldLighting

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    texture = np.full((32, 64, 3), 1000.0 / K_LM_PER_W, dtype=np.float32)
    apply_world(scene, WorldLighting(texture=texture))

    def add_box(name, lo, hi):
        mesh = bpy.data.meshes.new(name)
        corners = _box(lo, hi).reshape(-1, 3)
        mesh.from_pydata(corners.tolist(), [], np.arange(len(corners)).reshape(-1, 3).tolist())
        mesh.update()
        scene.collection.objects.link(bpy.data.objects.new(name, mesh))

    add_box("slab", (-1, -1, -0.2), (1, 1, 0.0))
    grid = sensor_grids.create_sensor_grid(scene, "points", [(0, 0, 0.0), (0.5, 0, 0.5)],
                                      [(0, 0, 1), (0, 0, 1)], cell_size_m=0.1)
    result = render_job.render_scene(scene, tmp_path / "ok", samples=1, sensor_samples=64,
                                     images=False, seed=1)
    rows = np.genfromtxt(tmp_path / "ok" / "illuminance.csv", delimiter=",", skip_header=1)
    np.testing.assert_allclose(rows[:, 6], math.pi * 1000.0, rtol=1e-3)
    assert rows[0, 2] == pytest.approx(SURFACE_OFFSET_M, abs=1e-7) and rows[1, 2] == 0.5
    assert any("lie on a surface ('slab')" in n for n in result["summary"]["notes"])
    add_box("wall", (2, -1, 0), (2.3, 1, 1))
    grid.data.vertices.foreach_set("co", (np.array(
        [v.co[:] for v in grid.data.vertices]) + [2.15, 0, 0.4]).ravel())  # one into the wall
    grid.data.update()
    with pytest.raises(SkylightError, match=r"sensor \d of 'points' .* inside the solid 'wall'"):
        render_job.render_scene(scene, tmp_path / "bad", samples=1, sensor_samples=64,
                                images=False)
    assert not (tmp_path / "bad").exists()
