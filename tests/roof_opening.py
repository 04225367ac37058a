"""The roof-opening room of the sky-component tests (after the CIE 171:2006 test of a roof
opening) and its exact sky component.

A black 4 x 4 x 3 m room with a square opening of side ``opening_m`` in the middle of its roof,
under the traditional CIE overcast sky of zenith luminance ``ZENITH_LUMINANCE``. A sensor's
reading is then the sky component alone, which :func:`sky_component` computes by numerical
integration of the sky's luminance over the opening (the solid angle it subtends, as the
integral of L cos(theta_sensor) cos(theta_opening) / r^2 over its area).
"""

import bpy
import numpy as np

from skylight_addon.blender.world import apply_world
from skylight_addon.core.lighting import world_from_spec

ZENITH_LUMINANCE = 6000.0  # cd/m2
ROOM = 4.0, 4.0, 3.0  # x, y, z [m]
#: A sensor sees the opening at a shallow angle below this elevation of its centre [degrees].
GRAZING_ELEVATION_DEG = 40.0


def overcast(cos_zenith):
    """The traditional CIE overcast sky's luminance [cd/m2] (Moon and Spencer's 1 + 2 cos Z
    over 3) at ``ZENITH_LUMINANCE``."""
    return ZENITH_LUMINANCE * (1.0 + 2.0 * cos_zenith) / 3.0


def opening_bounds(opening_m):
    """((x0, x1), (y0, y1)) [m] of a centred square roof opening of side ``opening_m``."""
    half = 0.5 * float(opening_m)
    cx, cy = 0.5 * ROOM[0], 0.5 * ROOM[1]
    return (cx - half, cx + half), (cy - half, cy + half)


def sky_component(point, normal, opening_m=1.0, luminance=overcast, n=400):
    """The exact illuminance [lx] at ``point`` facing ``normal`` from a sky of ``luminance`` (a
    function of cos Z) seen through the opening: the integral over the opening of
    L cos(theta_sensor) cos(theta_opening) / r^2 dA, by the midpoint rule on n x n cells."""
    (x0, x1), (y0, y1) = opening_bounds(opening_m)
    u = (np.arange(n) + 0.5) / n
    x, y = np.meshgrid(x0 + (x1 - x0) * u, y0 + (y1 - y0) * u)
    d = np.stack([x - point[0], y - point[1], np.full_like(x, ROOM[2] - point[2])], axis=-1)
    r = np.linalg.norm(d, axis=-1)
    w = d / r[..., None]
    cos_sensor = np.clip(w @ np.asarray(normal, float), 0.0, None)
    area = (x1 - x0) * (y1 - y0) / n ** 2
    return float(np.sum(luminance(w[..., 2]) * cos_sensor * w[..., 2] / r ** 2) * area)


def grazing_points(opening_m=1.0, count=48, lift_m=0.001):
    """``count`` sensors (points [m] (N, 3), normals (N, 3)) that see the opening at a shallow
    angle (the direction to its centre less than ``GRAZING_ELEVATION_DEG`` above the roof's
    plane), on the walls facing into the room and on the floor facing up, ``lift_m`` off the
    surfaces, spread evenly (a fixed order: the same points every call)."""
    centre = np.array([0.5 * ROOM[0], 0.5 * ROOM[1], ROOM[2]])
    candidates = []
    grid = np.linspace(0.15, 3.85, 12)
    for x in grid:
        for y in grid:
            candidates.append(((x, y, lift_m), (0.0, 0.0, 1.0)))
    heights = np.linspace(1.6, 2.85, 6)
    along = np.linspace(0.3, 3.7, 8)
    for z in heights:
        for a in along:
            candidates += [((lift_m, a, z), (1.0, 0.0, 0.0)),
                           ((ROOM[0] - lift_m, a, z), (-1.0, 0.0, 0.0)),
                           ((a, lift_m, z), (0.0, 1.0, 0.0)),
                           ((a, ROOM[1] - lift_m, z), (0.0, -1.0, 0.0))]
    chosen = []
    for point, normal in candidates:
        to_centre = centre - np.asarray(point)
        sin_elevation = to_centre[2] / np.linalg.norm(to_centre)
        if (sin_elevation < np.sin(np.radians(GRAZING_ELEVATION_DEG))
                and sky_component(point, normal, opening_m, n=40) > 0.0):
            chosen.append((point, normal))
    picks = np.linspace(0, len(chosen) - 1, min(count, len(chosen))).round().astype(int)
    points = np.array([chosen[i][0] for i in picks], dtype=np.float64)
    normals = np.array([chosen[i][1] for i in picks], dtype=np.float64)
    return points, normals


def _quad_mesh(name, quads, material):
    mesh = bpy.data.meshes.new(name)
    vertices = [v for quad in quads for v in quad]
    mesh.from_pydata(vertices, [], [tuple(range(4 * k, 4 * k + 4)) for k in range(len(quads))])
    mesh.materials.append(material)
    mesh.update()
    return bpy.data.objects.new(name, mesh)


def _material(name, node, colour):
    material = bpy.data.materials.new(name)
    if bpy.app.version < (5, 0, 0):
        material.use_nodes = True
    nodes = material.node_tree.nodes
    nodes.clear()
    bsdf = nodes.new(node)
    bsdf.inputs["Color"].default_value = (*colour, 1.0)
    output = nodes.new("ShaderNodeOutputMaterial")
    material.node_tree.links.new(bsdf.outputs[0], output.inputs["Surface"])
    return material


def room_scene(opening_m=1.0, glazed=False):
    """The room in a fresh scene, faces towards the room, the sky set; with ``glazed`` a clear
    pane (Transparent BSDF, transmittance 1) closes the opening."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    apply_world(scene, world_from_spec("cie:overcast", None, None, width=1024,
                                       zenith_luminance=ZENITH_LUMINANCE))
    black = _material("black", "ShaderNodeBsdfDiffuse", (0.0, 0.0, 0.0))
    (x1, y1, z1), ((a0, a1), (b0, b1)) = ROOM, opening_bounds(opening_m)
    quads = [((0, 0, 0), (x1, 0, 0), (x1, y1, 0), (0, y1, 0)),            # floor, up
             ((0, 0, 0), (0, y1, 0), (0, y1, z1), (0, 0, z1)),            # west wall, +x
             ((x1, 0, 0), (x1, 0, z1), (x1, y1, z1), (x1, y1, 0)),        # east wall, -x
             ((0, 0, 0), (0, 0, z1), (x1, 0, z1), (x1, 0, 0)),            # south wall, +y
             ((0, y1, 0), (x1, y1, 0), (x1, y1, z1), (0, y1, z1))]        # north wall, -y
    roof = [((0, 0), (x1, b0)), ((0, b1), (x1, y1)), ((0, b0), (a0, b1)), ((a1, b0), (x1, b1))]
    for (u0, v0), (u1, v1) in roof:                                       # roof, facing down
        if u1 - u0 > 1e-9 and v1 - v0 > 1e-9:
            quads.append(((u0, v0, z1), (u0, v1, z1), (u1, v1, z1), (u1, v0, z1)))
    scene.collection.objects.link(_quad_mesh("room", quads, black))
    if glazed:
        clear = _material("clear", "ShaderNodeBsdfTransparent", (1.0, 1.0, 1.0))
        pane = ((a0, b0, z1), (a0, b1, z1), (a1, b1, z1), (a1, b0, z1))
        scene.collection.objects.link(_quad_mesh("pane", [pane], clear))
    return scene
