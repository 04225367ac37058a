"""The "Assemble HDR" operator and Scene.skylight_hdr, through the bpy module.

The operator's calibrated output is read back and compared with the reading it was given (a gray
target's luminance, K * mean Y over its region); errors are compared with the bad input's file.
"""

import glob
import shutil

import numpy as np
import pytest

from skylight_addon.core.constants import K_LM_PER_W, LUMINANCE_WEIGHTS

pytestmark = pytest.mark.blender


@pytest.fixture
def hdr_ui(blank_blender):
    """The HDR settings, operators and panel registered (as the add-on registers them)."""
    from skylight_addon.blender import hdr_ops, register_modules, unregister_modules

    register_modules([hdr_ops])
    yield blank_blender
    unregister_modules([hdr_ops])


def test_assemble_folder_calibrated_to_gray_target(hdr_ui, shared_data, tmp_path):
    """frobisher_001 as a capture folder, calibrated to 120 cd/m2 on a region: the written .hdr's
    K * mean Y there is 120 cd/m2 (within RGBE rounding), with the mask and record beside it.
    "Import as sky" is on, and the image-based-sky importer cannot find a fisheye circle in this
    room picture: the assembly still finishes (a warning), the picture stays."""
    from skylight_addon.blender import ibl_ops, register_modules, unregister_modules
    from skylight_addon.core.imageio import read_hdr

    bpy = hdr_ui
    register_modules([ibl_ops])
    folder = tmp_path / "capture"
    folder.mkdir()
    for p in glob.glob(str(shared_data / "brackets/frobisher_001/*.jpg")):
        shutil.copy(p, folder)
    s = bpy.context.scene.skylight_hdr
    s.frames_folder = str(folder)
    s.output_path = str(tmp_path / "room.hdr")
    s.calibration = "LUMINANCE"
    s.calibrate_luminance = 120.0
    s.region = (300, 200, 20, 20)
    s.reading_time = "2015-09-19T03:40:00+01:00"
    s.import_as_sky = True
    try:
        assert bpy.ops.skylight.assemble_hdr(use_folder=True) == {"FINISHED"}
    finally:
        unregister_modules([ibl_ops])
    assert s.last_output == str(tmp_path / "room.hdr")
    img = read_hdr(tmp_path / "room.hdr")
    y = img.rgb[200:220, 300:320] @ np.asarray(LUMINANCE_WEIGHTS)
    assert K_LM_PER_W * y.mean() == pytest.approx(120.0, rel=0.01)
    assert (tmp_path / "room.saturated.png").is_file() and (tmp_path / "room.merge.json").is_file()


def test_assemble_reports_bad_input_and_writes_nothing(hdr_ui, tmp_path):
    """A folder with one frame: the operator fails with the single-frame message (bpy raises the
    report as RuntimeError in background mode) and no output appears."""
    bpy = hdr_ui
    folder = tmp_path / "one"
    folder.mkdir()
    import OpenImageIO as oiio
    spec = oiio.ImageSpec(8, 8, 3, "uint8")
    spec.attribute("ExposureTime", 0.01)
    out = oiio.ImageOutput.create(str(folder / "a.jpg"))
    out.open(str(folder / "a.jpg"), spec)
    out.write_image(np.full((8, 8, 3), 128, np.uint8))
    out.close()
    s = bpy.context.scene.skylight_hdr
    s.frames_folder = str(folder)
    s.output_path = str(tmp_path / "x.hdr")
    with pytest.raises(RuntimeError, match="at least two exposures"):
        bpy.ops.skylight.assemble_hdr(use_folder=True)
    assert not list(tmp_path.glob("x*"))
