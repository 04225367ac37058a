"""Light through windows during a sensor bake: where the scene has glazing (faces whose material transmits: a
Transparent, Glass or Refraction BSDF, or a Principled BSDF with transmission) and no light
portals of its own, the bake adds Cycles light portals over the glazing (two per rectangle, one
facing each way, since a portal serves the points in front of it): every glazing face gets
one, a portal per pane up to 64 panes, beyond that the panes of a facade merged into few
rectangles (``core.window_portals``: adjacent panes of a plane joined, whole planes where that
still leaves more than 64), and what was done is in the render's record and notes
(:func:`window_portal_plan`). A room of 20 panes reads the same with its portals, merged or
not, as without any, at lower noise (tests/test_window_portals.py).
Next-event estimation then aims shadow rays at the sky through the window from every bounce,
instead of waiting for a diffuse ray to find it. A portal needs the world as a lamp, so a
diffuse-sampled sky gets an importance map of ``PORTAL_MAP_RESOLUTION`` pixels during the bake
(set-up in milliseconds; Cycles' automatic map would take the texture's full size). Portals
change how light is sampled, not what arrives (Cycles weighs portal and BSDF samples by multiple
importance sampling): under a clear pane closing a roof opening the readings stay within 0.3 %
of the exact sky component while their noise falls 35-fold (tests/test_sensor_precision.py).
They cut the office's noise most where the sky through the window dominates (overcast, 3 times
faster to 2 %) and cost a little where the sun patch's interreflections do
(benchmarks/bench_render.py). A refracting glass blocks shadow rays, so a portal behind one
only costs time.
"""

import bpy
import numpy as np
from mathutils import Matrix

from ..core.window_portals import plan_portals
from .bake_sampling import BakeSettings
from .glazing import glazing_slots
from .sensor_grids import is_sensor_grid


#: Importance map of a diffuse-sampled sky while portals are in the scene [px] (module doc).
PORTAL_MAP_RESOLUTION = 32


def glazing_rectangles(scene):
    """Rectangles over the scene's glazing faces (materials that transmit): (centre, axis u,
    axis v, normal, width, height) in world space."""
    rectangles = []
    depsgraph = bpy.context.evaluated_depsgraph_get()
    for instance in depsgraph.object_instances:
        obj = instance.object
        if obj.type != "MESH" or is_sensor_grid(obj.original) or obj.original.hide_render:
            continue
        glazing = glazing_slots(obj)
        if not any(glazing):
            continue
        matrix = np.array(instance.matrix_world, dtype=np.float64)
        mesh = obj.to_mesh()
        try:
            for poly in mesh.polygons:
                if not glazing[min(poly.material_index, len(glazing) - 1)]:
                    continue
                corners = np.array([mesh.vertices[v].co for v in poly.vertices], dtype=np.float64)
                rectangle = _bounding_rectangle(corners @ matrix[:3, :3].T + matrix[:3, 3])
                if rectangle is not None:
                    rectangles.append(rectangle)
        finally:
            obj.to_mesh_clear()
    return rectangles


def window_portal_plan(scene, settings=BakeSettings()):
    """The portal rectangles the sensors' bake adds over the glazing and the report of how the
    panes were merged (``core.window_portals.plan_portals``); none where the scene has portals
    of its own or the settings add none (the report says which)."""
    if not settings.window_portals:
        return [], {"portals": 0, "portal_lamps": 0, "text": "window portals off"}
    if scene_has_portals(scene):
        return [], {"portals": 0, "portal_lamps": 0,
                    "text": "the scene's own light portals are used, none added"}
    return plan_portals(glazing_rectangles(scene))


def _bounding_rectangle(corners):
    """The rectangle in a planar polygon's plane that bounds it, along its longest edge:
    (centre, u, v, normal, width, height), or None for a degenerate polygon."""
    centre = corners.mean(axis=0)
    normal = np.zeros(3)
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):  # twice the area, along the normal
        normal += np.cross(a - centre, b - centre)
    length = np.linalg.norm(normal)
    if length < 1e-12:
        return None
    normal /= length
    edges = np.roll(corners, -1, axis=0) - corners
    u = edges[np.argmax(np.linalg.norm(edges, axis=1))]
    u = u - normal * (u @ normal)
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    a, b = (corners - centre) @ u, (corners - centre) @ v
    centre = centre + u * 0.5 * (a.max() + a.min()) + v * 0.5 * (b.max() + b.min())
    return centre, u, v, normal, float(a.max() - a.min()), float(b.max() - b.min())


def add_portals(scene, rectangles):
    """Two portal lamps per rectangle, one facing each side (a portal serves the points in
    front of it; which side is the room is not known). Returns the objects made."""
    made = []
    for centre, u, v, normal, width, height in rectangles:
        for side in (1.0, -1.0):
            light = bpy.data.lights.new("skylight portal", "AREA")
            light.shape = "RECTANGLE"
            light.size, light.size_y = width, height
            light.cycles.is_portal = True
            obj = bpy.data.objects.new("skylight portal", light)
            z = -side * normal  # an area lamp (and a portal) faces its local -Z
            x = u
            y = np.cross(z, x)
            matrix = np.identity(4)
            matrix[:3, 0], matrix[:3, 1], matrix[:3, 2], matrix[:3, 3] = x, y, z, centre
            obj.matrix_world = Matrix(matrix.tolist())
            scene.collection.objects.link(obj)
            made.append(obj)
    return made


def scene_has_portals(scene):
    return any(obj.type == "LIGHT" and obj.data.type == "AREA" and obj.data.cycles.is_portal
               and not obj.hide_render for obj in scene.objects)
