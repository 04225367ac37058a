"""Calibrated passes in the render result: the compositor's Luminance [cd/m2] against an emitter
of known radiance, and the Illuminance AOV [lx] on a sensor grid's face, read from the multilayer
EXR the File Output node saves on a render."""

import numpy as np
import pytest

pytestmark = pytest.mark.blender
bpy = pytest.importorskip("bpy")

from skylight_addon.blender import sensor_grids  # noqa: E402
from skylight_addon.blender.passes import setup_calibrated_passes  # noqa: E402
from skylight_addon.blender.render_setup import configure_measurement_render  # noqa: E402
from skylight_addon.core.constants import K_LM_PER_W  # noqa: E402
from skylight_addon.core.imageio import read_exr  # noqa: E402

from test_render_measurement import _emitter_scene  # noqa: E402


def test_luminance_and_illuminance_passes(tmp_path):
    """Luminance = K * Y(0.8, 1.0, 0.6) x 5 (analytic) within 0.5 %; Illuminance = the lux stored
    on the visible sensor face, 0 elsewhere; the Image pass is the emitter's radiance."""
    scene = _emitter_scene((0.8, 1.0, 0.6), 5.0)
    configure_measurement_render(scene, 4, seed=1, resolution=(16, 12))
    sensor_grids.store_illuminance(scene.objects["in view"], [1234.0])
    setup_calibrated_passes(scene, str(tmp_path) + "/")
    scene.render.filepath = str(tmp_path / "still.png")
    bpy.ops.render.render(write_still=True)
    (exr,) = tmp_path.glob("*.exr")
    channels, _ = read_exr(exr)
    expected = K_LM_PER_W * 5.0 * (0.2126 * 0.8 + 0.7152 * 1.0 + 0.0722 * 0.6)
    np.testing.assert_allclose(channels["Luminance.V"], expected, rtol=0.005)
    np.testing.assert_allclose(channels["Image.G"], 5.0, rtol=0.005)
    illuminance = channels["Illuminance.V"]
    assert np.isclose(illuminance.max(), 1234.0) and illuminance.min() == 0.0
    # The grid face (1 m at 2 m, 50 deg lens) covers the image centre, not the corners.
    assert illuminance[6, 8] == pytest.approx(1234.0) and illuminance[0, 0] == 0.0
