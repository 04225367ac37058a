"""Rays against the scene's render geometry, for the sensors.

Sensors on surfaces: before measuring, a sensor lying on a surface (or within 1 mm of one along
its normal) is moved 1 mm above it, with a note, and a sensor inside a solid is an error naming
it (``core.sensor_placement``, against the scene's render geometry: :func:`place_sensors`).
"""

import bpy
import numpy as np
from mathutils import Vector
from mathutils.bvhtree import BVHTree

from ..core.sensor_placement import place_sensors as place_on_surfaces
from .glazing import glazing_slots
from .sensor_grids import is_sensor_grid


def render_geometry(scene):
    """World-space triangles of everything the sensors' rays can meet: (vertices (V, 3) [m],
    triangles (T, 3), object name of each triangle, whether each triangle transmits light).

    Meshes (and curves, text ... as meshes) visible to diffuse rays, instances included; sensor
    grids and objects hidden from rendering are left out.
    """
    depsgraph = bpy.context.evaluated_depsgraph_get()
    vertices, triangles, names, transmits = [], [], [], []
    offset = 0
    for instance in depsgraph.object_instances:
        obj = instance.object
        original = obj.original
        if (obj.type not in {"MESH", "CURVE", "SURFACE", "FONT", "META"} or
                is_sensor_grid(original) or original.hide_render or not obj.visible_diffuse):
            continue
        mesh = obj.to_mesh()
        try:
            mesh.calc_loop_triangles()
            count = len(mesh.loop_triangles)
            if count == 0:
                continue
            co = np.empty(3 * len(mesh.vertices), dtype=np.float64)
            mesh.vertices.foreach_get("co", co)
            tris = np.empty(3 * count, dtype=np.int64)
            mesh.loop_triangles.foreach_get("vertices", tris)
            material_index = np.empty(count, dtype=np.int64)
            mesh.loop_triangles.foreach_get("material_index", material_index)
            glazing = np.array(glazing_slots(obj) or [False])
            matrix = np.array(instance.matrix_world, dtype=np.float64)
            co = co.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3]
            vertices.append(co)
            triangles.append(tris.reshape(-1, 3) + offset)
            names.extend([original.name] * count)
            transmits.append(glazing[np.clip(material_index, 0, len(glazing) - 1)])
            offset += len(co)
        finally:
            obj.to_mesh_clear()
    if not vertices:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), [], np.zeros(0, dtype=bool)
    return (np.concatenate(vertices), np.concatenate(triangles), names,
            np.concatenate(transmits))


def ray_caster(scene):
    """``core.sensor_placement``'s ray caster over the scene's render geometry."""

    vertices, triangles, names, transmits = render_geometry(scene)
    if len(triangles) == 0:
        return lambda origin, direction, distance: None
    tree = BVHTree.FromPolygons(vertices.tolist(), triangles.tolist(), all_triangles=True,
                                epsilon=0.0)

    def cast(origin, direction, distance):
        location, normal, index, hit = tree.ray_cast(Vector(origin), Vector(direction),
                                                     float(distance))
        if location is None:
            return None
        return float(hit), np.array(normal), names[index], bool(transmits[index])
    return cast


def place_sensors(scene, points_m, normals, labels):
    """``core.sensor_placement.place_sensors`` against the scene's render geometry: sensors on
    surfaces lifted, sensors inside solids refused (SkylightError naming the sensor)."""
    return place_on_surfaces(points_m, normals, ray_caster(scene), labels)
