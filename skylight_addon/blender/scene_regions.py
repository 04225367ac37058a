"""Regions of a picture from scene objects: which object each pixel sees first.

The ray of every pixel centre inside the image circle (its direction is the picture's
``core.fisheye.FisheyeModel``'s) leaves the camera position and meets the scene's meshes, as
the camera of a matched render sees them: objects hidden from renders or from camera rays and
sensor grids (invisible to every ray but their own) are left out, the rest (glazing included)
block what is behind them. One BVH tree (``mathutils.bvhtree``) holds every mesh's evaluated
polygons in world space.
"""

import bpy
import numpy as np
from mathutils import Vector
from mathutils.bvhtree import BVHTree

from ..core.errors import SkylightError
from . import sensor_grids


def _seen_by_cameras(obj):
    return (obj.type == "MESH" and not obj.hide_render and getattr(obj, "visible_camera", True)
            and not sensor_grids.is_sensor_grid(obj))


def object_labels(scene, model, position_m, groups, progress=None):
    """The label map of ``groups`` seen through ``model`` from ``position_m``.

    Parameters
    ----------
    scene : bpy.types.Scene
    model : core.fisheye.FisheyeModel
        The picture's geometry, oriented in scene axes.
    position_m : (3,) float
        The camera's position [m].
    groups : sequence of (str, sequence of str)
        Region names and the objects of each.
    progress : callable, optional
        ``progress(fraction)`` every few rows; an exception it raises cancels.

    Returns
    -------
    ndarray (H, W) int32
        k + 1 where a pixel's ray meets an object of ``groups[k]`` first, 0 elsewhere.
    """
    seen = {obj.name: obj for obj in scene.objects if _seen_by_cameras(obj)}
    label_of = {}
    for k, (region, names) in enumerate(groups):
        for name in names:
            if name not in seen:
                meshes = ", ".join(sorted(seen)) or "none"
                raise SkylightError(f"region {region!r}: no mesh object {name!r} that cameras "
                                    f"see in the scene (meshes: {meshes})")
            label_of[name] = k + 1
    depsgraph = bpy.context.evaluated_depsgraph_get()
    vertices, polygons, owners = [], [], []
    for name, obj in seen.items():
        evaluated = obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        try:
            matrix, base = obj.matrix_world, len(vertices)
            vertices.extend(matrix @ v.co for v in mesh.vertices)
            for polygon in mesh.polygons:
                polygons.append([base + i for i in polygon.vertices])
                owners.append(label_of.get(name, 0))
        finally:
            evaluated.to_mesh_clear()
    labels = np.zeros((model.height, model.width), dtype=np.int32)
    if not polygons:
        return labels
    tree = BVHTree.FromPolygons(vertices, polygons)
    directions, inside = model.pixel_directions()
    origin = Vector(tuple(float(v) for v in position_m))
    owners = np.asarray(owners, dtype=np.int32)
    for row in range(model.height):
        for col in np.flatnonzero(inside[row]):
            _, _, index, _ = tree.ray_cast(origin, Vector(directions[row, col]))
            if index is not None:
                labels[row, col] = owners[index]
        if progress is not None and row % 16 == 15:
            progress((row + 1) / model.height)
    return labels
