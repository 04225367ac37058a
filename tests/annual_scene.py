"""A reduced sample office for the annual job's tests: its workplane grid thinned to a few
sensors, saved as a .blend (the bpy module)."""

import bpy
import numpy as np

from conftest import REPO_ROOT, SHARED_DATA

EPW = SHARED_DATA / "weather" / "USA_IL_Chicago-OHare.725300_TMY3.epw"
BLEND = REPO_ROOT / "sample_blends" / "office.blend"


def reduced_office(folder, step=4):
    """The sample office with every ``step``-th row and column of its workplane grid (8 x 8
    sensors), saved in ``folder``; its path."""
    from skylight_addon.blender.blendfile import open_blend
    from skylight_addon.blender.sensor_grids import create_sensor_grid, find_sensor_grid, sensor_points

    open_blend(BLEND)
    scene = bpy.context.scene
    grid = find_sensor_grid(scene, "workplane")
    points, normals = sensor_points(grid)
    xs, ys = np.unique(points[:, 0].round(6)), np.unique(points[:, 1].round(6))
    keep = (np.isin(points[:, 0].round(6), xs[::step])
            & np.isin(points[:, 1].round(6), ys[::step]))
    bpy.data.objects.remove(grid)
    create_sensor_grid(scene, "workplane", points[keep], normals[keep], cell_size_m=0.45)
    path = folder / f"office_{int(keep.sum())}.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True)
    return path
