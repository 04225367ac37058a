"""Add Eye Camera: where it stands and where it looks.

References: the eye heights of EN 17037 and the DGP study (1.2 m seated, 1.6 m standing), the
The manual's north offset (90 degrees puts true north along world -X), and Cycles' own camera
convention (a camera looks along its local -Z, +Y up)."""

import math

import numpy as np
import pytest

pytestmark = pytest.mark.blender
bpy = pytest.importorskip("bpy")


@pytest.fixture
def registered(blank_blender):
    from skylight_addon.blender import eye_camera, register_modules, site_props, unregister_modules

    register_modules([site_props, eye_camera])
    yield blank_blender
    unregister_modules([site_props, eye_camera])


def _sight_and_up(camera):
    from mathutils import Vector

    rotation = camera.matrix_world.to_3x3()
    return np.array(rotation @ Vector((0, 0, -1))), np.array(rotation @ Vector((0, 1, 0)))


@pytest.mark.parametrize("posture, height, azimuth, north, sight", [
    ("SEATED", 1.2, 270.0, 0.0, (-1.0, 0.0, 0.0)),    # west, north along +Y
    ("STANDING", 1.6, 0.0, 90.0, (-1.0, 0.0, 0.0)),   # north, north along -X
    ("SEATED", 1.2, 90.0, 90.0, (0.0, 1.0, 0.0)),     # east, so along +Y
])
def test_eye_camera_stands_and_looks(registered, posture, height, azimuth, north, sight):
    """Above the 3D cursor by the posture's eye height, looking horizontally toward the compass
    azimuth under the north offset, head up, as a square 180-degree equidistant fisheye that is
    the scene's camera."""
    scene = bpy.context.scene
    scene.skylight_site.north_offset = math.radians(north)
    scene.cursor.location = (2.0, 3.0, 0.1)
    assert bpy.ops.skylight.add_eye_camera(posture=posture,
                                           azimuth=math.radians(azimuth)) == {"FINISHED"}
    camera = scene.camera
    np.testing.assert_allclose(tuple(camera.location), (2.0, 3.0, 0.1 + height), atol=1e-6)
    looking, up = _sight_and_up(camera)
    np.testing.assert_allclose(looking, sight, atol=1e-6)
    np.testing.assert_allclose(up, (0.0, 0.0, 1.0), atol=1e-6)
    from skylight_addon.blender.cameras import projection_of

    assert projection_of(camera) == "fisheye-equidistant"
    assert scene.render.resolution_x == scene.render.resolution_y == 800


def test_eye_camera_takes_its_camera_projection(registered):
    """Camera Projection fisheye-equisolid makes the eye an equal-area fisheye (Blender's own
    FISHEYE_EQUISOLID panorama type), with a square picture."""
    from skylight_addon.blender.cameras import panorama_settings

    assert bpy.ops.skylight.add_eye_camera(camera_projection="fisheye-equisolid",
                                           resolution=96) == {"FINISHED"}
    camera = bpy.context.scene.camera
    assert camera.data.type == "PANO"
    assert panorama_settings(camera.data).panorama_type == "FISHEYE_EQUISOLID"
    assert bpy.context.scene.render.resolution_x == bpy.context.scene.render.resolution_y == 96
