"""An annual metric shown on a sensor grid: the face colours are the heat map's.

A 4 x 3 grid gets DA values; each face's colour attribute, encoded back to sRGB by the
standard's formula (IEC 61966-2-1, written out here), must equal the colour of that sensor's
cell in the PNG heat map drawn for the same values (core.pictures.heatmap, read with Pillow), and
the value attribute the values.
"""

import numpy as np
import pytest

pytestmark = pytest.mark.blender


def _srgb_encode(linear):
    linear = np.asarray(linear, dtype=np.float64)
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)


def test_metric_colours_match_heat_map(blank_blender, tmp_path):
    from skylight_addon.blender.annual_grid import show_metric
    from skylight_addon.blender.sensor_grids import create_sensor_grid
    from skylight_addon.core.pictures.heatmap import heatmap_image

    bpy = blank_blender
    xs, ys = np.meshgrid([0.5, 1.5, 2.5, 3.5], [0.5, 1.5, 2.5])
    points = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, 0.8)], axis=1)
    grid = create_sensor_grid(bpy.context.scene, "workplane", points,
                              np.tile([0.0, 0.0, 1.0], (len(points), 1)), cell_size_m=0.9)
    da = np.linspace(0.05, 0.95, len(points))
    value_name, colour_name = show_metric(grid, "da", da, (0.0, 1.0))
    values = np.empty(len(points), dtype=np.float32)
    grid.data.attributes[value_name].data.foreach_get("value", values)
    assert np.allclose(values, da, atol=1e-6)
    rgba = np.empty(4 * len(grid.data.loops), dtype=np.float32)
    grid.data.attributes[colour_name].data.foreach_get("color", rgba)
    first_corner = [p.loop_start for p in grid.data.polygons]
    ours = np.round(255 * _srgb_encode(rgba.reshape(-1, 4)[first_corner, :3]))
    picture = np.asarray(heatmap_image(points, 100 * da, log=False, value_range=(0.0, 100.0),
                                       unit="%", quantity="DA"))
    # the plan's cells: 1 m pitch, 640 px across 4 m, margins of 60 px and a 28 px heading;
    # sampled a third of a cell from the centre, away from the printed value
    scale = 640.0 / 4.0
    for (x, y, _), colour in zip(points, ours):
        column = int(60 + (x - 0.2) * scale)
        row = int(60 + 28 + (3.0 - y - 0.3) * scale)
        assert np.abs(picture[row, column].astype(float) - colour).max() <= 1.0
