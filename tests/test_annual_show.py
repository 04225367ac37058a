"""Show Annual Metric: an annual job's metrics.csv shown on the scene's sensor grids.

Reference: a metrics.csv made here from the office's own workplane sensors in a shuffled order
with known values (each sensor's value its own index), so every face must get the value of the
sensor at its centre, whatever the file's order.
"""

import numpy as np
import pytest

pytestmark = pytest.mark.blender
bpy = pytest.importorskip("bpy")


@pytest.fixture
def office(tmp_path):
    from pathlib import Path

    from skylight_addon import blender

    bpy.ops.wm.open_mainfile(filepath=str(Path(__file__).resolve().parent.parent
                                          / "sample_blends" / "office.blend"))
    modules = blender._modules()
    blender.register_modules(modules)
    yield bpy.context.scene
    blender.unregister_modules(modules)
    bpy.ops.wm.read_factory_settings(use_empty=True)


def test_metric_lands_on_the_face_of_its_sensor(office, tmp_path):
    from skylight_addon.blender.sensor_grids import sensor_points

    grid = office.objects["workplane"]
    points, normals = sensor_points(grid)
    order = np.random.default_rng(3).permutation(len(points))
    path = tmp_path / "metrics.csv"
    rows = ["x,y,z,nx,ny,nz,da,direct_sun_hours"]
    rows += [",".join(f"{v:.9g}" for v in (*points[i], *normals[i], k / len(points), 10.0 * k))
             for k, i in enumerate(order)]
    path.write_text("\n".join(rows) + "\n")
    assert bpy.ops.skylight.show_annual_metric(filepath=str(path), metric="da") == {"FINISHED"}
    shown = np.empty(len(points), dtype=np.float32)
    grid.data.attributes["skylight_da"].data.foreach_get("value", shown)
    expected = np.empty(len(points))
    expected[order] = 100.0 * np.arange(len(points)) / len(points)
    np.testing.assert_allclose(shown, expected, rtol=1e-6)
    assert grid.data.color_attributes.active_color.name == "skylight_da_colour"
    assert "vertical sensor" not in bpy.context.window_manager.skylight_render_state.annual_metric


def test_a_file_of_another_scene_is_refused(office, tmp_path):
    """Sensors that are not the scene's: one error line, nothing shown."""
    path = tmp_path / "metrics.csv"
    path.write_text("x,y,z,nx,ny,nz,da\n100,100,0,0,0,1,0.5\n")
    with pytest.raises(RuntimeError, match="none of the scene's sensor grids"):
        bpy.ops.skylight.show_annual_metric(filepath=str(path), metric="da")
    assert "skylight_da" not in office.objects["workplane"].data.attributes
