"""Light portals for every window: a portal per pane, or many panes merged into few; none left out.

References: the panes' own corners (every pane lies inside a portal of its plane; the bounding
rectangle of a grid of panes is known in closed form), and, for the render, the exact sky
component of a black room lit through 20 clear panes under the traditional CIE overcast sky
(numerical integration over the panes, as tests/test_sensor_precision.py does for one opening):
the readings with the merged portals and without any portal both equal it within their noise.
"""

import math
import time

import numpy as np
import pytest

from skylight_addon.core.window_portals import MAX_PORTALS, plan_portals

#: A 5 x 4 grid of panes in the south wall (y = 0) of a 4 x 4 x 3 m room: its glazed area
#: x 0.6..3.4 m, z 0.8..2.6 m, mullions 0.08 m wide.
ROOM = 4.0, 4.0, 3.0
GLAZED_X, GLAZED_Z, MULLION = (0.6, 3.4), (0.8, 2.6), 0.08
COLUMNS, ROWS = 5, 4
ZENITH_LUMINANCE = 6000.0  # cd/m2


def _pane_edges(lo, hi, count):
    width = (hi - lo - (count - 1) * MULLION) / count
    return [(lo + k * (width + MULLION), lo + k * (width + MULLION) + width) for k in range(count)]


def _panes():
    """The 20 panes as (x0, x1, z0, z1) [m]."""
    return [(x0, x1, z0, z1) for z0, z1 in _pane_edges(*GLAZED_Z, ROWS)
            for x0, x1 in _pane_edges(*GLAZED_X, COLUMNS)]


def _rectangle(centre, u, v, width, height):
    u, v = np.asarray(u, float), np.asarray(v, float)
    return np.asarray(centre, float), u, v, np.cross(u, v), float(width), float(height)


def _wall_rectangles(panes, y=0.0, turn=0.0):
    """Panes of a vertical wall at distance ``y`` from the origin, turned by ``turn`` [deg]
    about the vertical axis."""
    c, s = math.cos(math.radians(turn)), math.sin(math.radians(turn))
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return [_rectangle(rot @ [(x0 + x1) / 2, y, (z0 + z1) / 2], rot @ [1, 0, 0], rot @ [0, 0, 1],
                       x1 - x0, z1 - z0) for x0, x1, z0, z1 in panes]


def _inside(rectangle, portals, tol=1e-9):
    """Whether every corner of ``rectangle`` lies in one portal's plane and rectangle."""
    centre, u, v, normal, width, height = rectangle
    corners = [centre + a * width / 2 * u + b * height / 2 * v for a in (-1, 1) for b in (-1, 1)]
    for p_centre, pu, pv, pn, pw, ph in portals:
        rel = np.array(corners) - p_centre
        if (np.all(np.abs(rel @ pn) < 1e-6) and np.all(np.abs(rel @ pu) <= pw / 2 + tol)
                and np.all(np.abs(rel @ pv) <= ph / 2 + tol)):
            return True
    return False


def test_twenty_panes_get_a_portal_each_or_one_merged():
    """20 panes with mullions and a roof light: a portal each (21, said); with at most 16 the
    adjacent panes merge, 2 portals, the facade's the bounding rectangle of its panes
    (2.8 x 1.8 m, centred on the glazed area); every pane inside one either way."""
    roof = _rectangle((2.0, 2.0, 3.0), (1, 0, 0), (0, 1, 0), 1.0, 1.0)
    rectangles = _wall_rectangles(_panes()) + [roof]
    portals, report = plan_portals(rectangles)
    assert (report["portals"], report["merge"], report["portal_lamps"]) == (21, "none", 42)
    assert "21 glazing faces in 2 planes -> 21 portals (42 lamps), one per pane" in report["text"]
    assert all(_inside(r, portals) for r in rectangles)
    portals, report = plan_portals(rectangles, max_portals=16)
    assert (report["glazing_faces"], report["planes"], report["portals"]) == (21, 2, 2)
    assert report["merge"] == "adjacent panes" and report["portal_lamps"] == 4
    facade = next(p for p in portals if abs(p[3][1]) > 0.99)
    np.testing.assert_allclose(facade[0], [2.0, 0.0, 1.7], atol=1e-9)
    assert sorted((facade[4], facade[5])) == pytest.approx([1.8, 2.8])
    assert all(_inside(r, portals) for r in rectangles)


def test_many_windows_on_many_facades_are_merged_by_plane_none_left_out():
    """80 windows 1 m apart on four turned facades (more than MAX_PORTALS, apart): each plane
    becomes one portal; 70 separate skylights of roofs at different heights keep one portal
    each (more than MAX_PORTALS, said in the text); tiny panes (under 0.05 m2) are merged
    rather than left out; every pane lies inside a portal."""
    windows = [(x, x + 0.8, 1.0, 2.2) for x in np.arange(20) * 1.8]
    rectangles = [r for k in range(4) for r in _wall_rectangles(windows, y=-5.0, turn=90 * k)]
    portals, report = plan_portals(rectangles)
    assert report["merge"] == "whole planes" and report["portals"] == 4
    assert all(_inside(r, portals) for r in rectangles)
    skylights = [_rectangle((3.0 * k, 0.0, 3.0 + 0.5 * k), (1, 0, 0), (0, 1, 0), 1.0, 1.0)
                 for k in range(70)]
    portals, report = plan_portals(skylights)
    assert report["portals"] == 70 > MAX_PORTALS and f"more than {MAX_PORTALS}" in report["text"]
    assert all(_inside(r, portals) for r in skylights)
    tiny = [(x, x + 0.15, z, z + 0.15) for x in np.arange(8) * 0.2 for z in 1 + np.arange(4) * 0.2]
    portals, report = plan_portals(_wall_rectangles(tiny))
    assert report["portals"] == 1 and report["dropped_small"]["count"] == 0
    assert all(_inside(r, portals) for r in _wall_rectangles(tiny))


def _overcast(cos_zenith):
    return ZENITH_LUMINANCE * (1.0 + 2.0 * cos_zenith) / 3.0


def _sky_component(point, normal, n=120):
    """Exact illuminance [lx] at ``point`` facing ``normal`` from the overcast sky through the
    20 panes (the room black): the sum over the panes of the integral of
    L cos(theta_sensor) cos(theta_pane) / r^2 dA, midpoint rule on n x n cells each."""
    total = 0.0
    u = (np.arange(n) + 0.5) / n
    for x0, x1, z0, z1 in _panes():
        x, z = np.meshgrid(x0 + (x1 - x0) * u, z0 + (z1 - z0) * u)
        d = np.stack([x - point[0], np.full_like(x, -point[1]), z - point[2]], axis=-1)
        r = np.linalg.norm(d, axis=-1)
        w = d / r[..., None]
        cos_sensor = np.clip(w @ np.asarray(normal, float), 0.0, None)
        total += float(np.sum(_overcast(w[..., 2]) * cos_sensor * -w[..., 1] / r ** 2)
                       * (x1 - x0) * (z1 - z0) / n ** 2)
    return total


def _room_scene(bpy):
    """The black room, its south wall glazed with 20 clear panes between black mullions."""
    from skylight_addon.blender.world import apply_world
    from skylight_addon.core.lighting import world_from_spec

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    apply_world(scene, world_from_spec("cie:overcast", None, None, width=512,
                                       zenith_luminance=ZENITH_LUMINANCE))

    def material(name, node, colour):
        m = bpy.data.materials.new(name)
        if bpy.app.version < (5, 0, 0):
            m.use_nodes = True
        m.node_tree.nodes.clear()
        bsdf = m.node_tree.nodes.new(node)
        bsdf.inputs["Color"].default_value = (*colour, 1.0)
        out = m.node_tree.nodes.new("ShaderNodeOutputMaterial")
        m.node_tree.links.new(bsdf.outputs[0], out.inputs["Surface"])
        return m

    def quads_object(name, quads, mat):
        mesh = bpy.data.meshes.new(name)
        verts = [v for q in quads for v in q]
        mesh.from_pydata(verts, [], [tuple(range(4 * k, 4 * k + 4)) for k in range(len(quads))])
        mesh.materials.append(mat)
        obj = bpy.data.objects.new(name, mesh)
        scene.collection.objects.link(obj)

    x1, y1, z1 = ROOM
    (gx0, gx1), (gz0, gz1) = GLAZED_X, GLAZED_Z

    def south(a0, a1, b0, b1):  # facing +y, into the room
        return ((a0, 0, b0), (a0, 0, b1), (a1, 0, b1), (a1, 0, b0))

    black = material("black", "ShaderNodeBsdfDiffuse", (0.0, 0.0, 0.0))
    opaque = [((0, 0, 0), (x1, 0, 0), (x1, y1, 0), (0, y1, 0)),             # floor, up
              ((0, 0, z1), (0, y1, z1), (x1, y1, z1), (x1, 0, z1)),         # ceiling, down
              ((0, 0, 0), (0, y1, 0), (0, y1, z1), (0, 0, z1)),             # west, +x
              ((x1, 0, 0), (x1, 0, z1), (x1, y1, z1), (x1, y1, 0)),         # east, -x
              ((0, y1, 0), (x1, y1, 0), (x1, y1, z1), (0, y1, z1)),         # north, -y
              south(0, x1, 0, gz0), south(0, x1, gz1, z1), south(0, gx0, gz0, gz1),
              south(gx1, x1, gz0, gz1)]
    xs, zs = _pane_edges(*GLAZED_X, COLUMNS), _pane_edges(*GLAZED_Z, ROWS)
    opaque += [south(a[1], b[0], gz0, gz1) for a, b in zip(xs, xs[1:])]    # mullions
    opaque += [south(gx0, gx1, a[1], b[0]) for a, b in zip(zs, zs[1:])]    # transoms
    quads_object("room", opaque, black)
    clear = material("clear", "ShaderNodeBsdfTransparent", (1.0, 1.0, 1.0))
    quads_object("panes", [south(a0, a1, b0, b1) for a0, a1, b0, b1 in _panes()], clear)
    return scene


def _measure(scene, points, settings, seed):
    from skylight_addon.blender.sensor_bake import measure_sensors
    from skylight_addon.core.sensor_batches import SamplingPlan

    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    started = time.perf_counter()
    steps = measure_sensors(scene, points, normals, SamplingPlan.fixed(16 * 64), seed=seed,
                            settings=settings)
    try:
        while True:
            next(steps)
    except StopIteration as done:
        return done.value, time.perf_counter() - started


@pytest.mark.blender
@pytest.mark.slow
def test_a_room_of_twenty_panes_reads_the_same_with_its_portals_at_lower_noise(monkeypatch):
    """The 20-pane room: the bake adds a portal per pane (40 lamps), or, made to merge, one
    rectangle over the grid (2 lamps); with either and without portals every sensor is within
    4.5 standard errors of the exact sky component, and the grid means with portals within 3
    combined standard errors of the one without; at the same samples the portals' median
    relative error is under half of the no-portal one's."""
    import functools

    bpy = pytest.importorskip("bpy")
    from skylight_addon.blender import bake_portals
    from skylight_addon.blender.render_setup import configure_measurement_render
    from skylight_addon.blender.bake_portals import window_portal_plan
    from skylight_addon.blender.bake_sampling import BakeSettings

    scene = _room_scene(bpy)
    configure_measurement_render(scene, 16, seed=0)
    _, report = window_portal_plan(scene)
    assert (report["glazing_faces"], report["portals"], report["portal_lamps"]) == (20, 20, 40)
    points = np.array([(x, y, 0.001) for x in (0.8, 2.0, 3.2) for y in (0.8, 2.0, 3.2)])
    exact = np.array([_sky_component(p, (0, 0, 1)) for p in points])
    results = {}
    merged = functools.partial(plan_portals, max_portals=1)
    for name, settings, planner in (("portals", BakeSettings(), plan_portals),
                                    ("merged", BakeSettings(), merged),
                                    ("none", BakeSettings(window_portals=False), plan_portals)):
        monkeypatch.setattr(bake_portals, "plan_portals", planner)
        if name == "merged":
            assert window_portal_plan(scene)[1]["portal_lamps"] == 2
        sampling, seconds = _measure(scene, points, settings, seed=11)
        lux, err = np.asarray(sampling.lux), np.asarray(sampling.lux_stderr)
        assert np.all(np.abs(lux - exact) <= 4.5 * err), (name, lux, exact, err)
        results[name] = (lux, err, seconds)
    ln, en, _ = results["none"]
    for name in ("portals", "merged"):
        lp, ep, _ = results[name]
        mean_error = math.hypot(*(np.sqrt(np.sum(e ** 2)) / len(e) for e in (ep, en)))
        assert abs(lp.mean() - ln.mean()) <= 3 * mean_error, name
        assert np.median(ep / lp) < np.median(en / ln) / 2, name


@pytest.mark.blender
def test_the_render_says_what_it_did_with_the_panes(tmp_path):
    """A render job of the 20-pane room: summary.json records the plan (20 faces, 1 plane, 20
    portals, 40 lamps, one per pane) and the same sentence is one of its notes (which
    the command line prints on stderr)."""
    import json

    bpy = pytest.importorskip("bpy")
    from skylight_addon.blender import render_job

    scene = _room_scene(bpy)
    points = tmp_path / "points.csv"
    points.write_text("1,1,0,0,0,1\n2,2,0,0,0,1\n")
    render_job.render_scene(scene, tmp_path / "out", images=False, sensor_objects=[],
                            sensor_points_csv=str(points), samples=1, sensor_samples=64,
                            seed=1)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    plan = summary["render"]["sensor_bake"]["window_portal_plan"]
    assert (plan["glazing_faces"], plan["planes"], plan["portals"], plan["portal_lamps"],
            plan["merge"]) == (20, 1, 20, 40, "none")
    assert summary["render"]["sensor_bake"]["window_portals"] == 40
    assert plan["text"] in summary["notes"]
