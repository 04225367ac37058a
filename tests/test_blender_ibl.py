"""The fisheye import in Blender: world texture and lamps built, re-import leaks nothing, a bad
picture leaves the scene untouched. Compared with: the core import's own numbers (what the
operator must hand over unchanged) and gensky's sun (direction of the lamp in the scene)."""

import json
import math

import numpy as np
import pytest

from skylight_addon.core.ibl.fisheye_sky import render_sky_fisheye
from skylight_addon.core.imageio import write_hdr
from skylight_addon.core.sky import GenskySky

pytestmark = pytest.mark.blender


@pytest.fixture
def ibl_registered(blank_blender):
    from skylight_addon.blender import ibl_ops, register_modules, site_props, unregister_modules

    register_modules([site_props, ibl_ops])
    yield blank_blender
    unregister_modules([site_props, ibl_ops])


@pytest.fixture(scope="module")
def sky_file(tmp_path_factory):
    sky = GenskySky("+s", 30.3, 229.3)
    rgb, model, header = render_sky_fisheye(sky, 128, "equidistant", supersample=1)
    path = tmp_path_factory.mktemp("ibl") / "sky.hdr"
    write_hdr(path, rgb, header, view=model.radiance_view())
    return path, sky


def test_import_builds_world_and_lamps_and_reimport_replaces(ibl_registered, sky_file):
    """The operator, called from a script with the command line's options, builds the world and
    one lamp per source (the brightest toward gensky's sun, strength E_n / K); importing again
    leaves the same number of images, lights and objects."""
    bpy = ibl_registered
    path, sky = sky_file
    scene = bpy.context.scene
    options = dict(filepath=str(path), texture_width=64, use_site_time=False,
                   selection="THRESHOLD", threshold_cd_m2=1e6)
    assert bpy.ops.skylight.import_fisheye_hdr(**options) == {"FINISHED"}
    suns = [o for o in scene.objects if o.type == "LIGHT"]
    assert len(suns) == 1
    axis = suns[0].matrix_world.to_3x3() @ __import__("mathutils").Vector((0, 0, 1))
    angle = math.degrees(math.acos(min(1.0, float(np.dot(axis.normalized(), sky.sun_direction)))))
    assert angle < 0.5
    assert suns[0].data.energy == pytest.approx(sky.direct_normal_lux / 179.0, rel=0.01)
    counts = (len(bpy.data.images), len(bpy.data.lights), len(bpy.data.objects),
              len(bpy.data.worlds))
    assert bpy.ops.skylight.import_fisheye_hdr(**options) == {"FINISHED"}
    assert (len(bpy.data.images), len(bpy.data.lights), len(bpy.data.objects),
            len(bpy.data.worlds)) == counts
    assert "skylight ibl preview" in bpy.data.images
    assert json.loads(scene.world["skylight_metadata"])["import"]["sources"] == 1


def test_given_image_circle_overrides_the_header(ibl_registered, sky_file):
    """A given image circle (centre and radius in pixels) reaches the import in place of the
    VIEW= header's inscribed circle of the 128-pixel picture (centre 64, 64, radius 64)."""
    bpy = ibl_registered
    path, _ = sky_file
    assert bpy.ops.skylight.import_fisheye_hdr(
        filepath=str(path), texture_width=64, use_site_time=False,
        centre_px=(63.0, 65.5), radius_px=60.0) == {"FINISHED"}
    report = json.loads(bpy.context.scene.world["skylight_metadata"])["import"]
    assert report["circle_px"] == [63.0, 65.5, 60.0]
    assert report["geometry"] == "VIEW= header + given circle"


def test_bad_picture_is_refused_and_scene_untouched(ibl_registered, tmp_path):
    """An all-black picture: the operator reports the pixel check and builds nothing."""
    bpy = ibl_registered
    path = tmp_path / "black.hdr"
    write_hdr(path, np.zeros((32, 32, 3)))
    before = (len(bpy.data.images), len(bpy.data.lights), len(bpy.data.worlds))
    with pytest.raises(RuntimeError, match="pixel check"):
        bpy.ops.skylight.import_fisheye_hdr(filepath=str(path))
    assert (len(bpy.data.images), len(bpy.data.lights), len(bpy.data.worlds)) == before
