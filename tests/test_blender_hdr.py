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


@pytest.mark.slow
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
    assert bpy.context.window_manager.skylight_hdr_state.last_output == str(tmp_path / "room.hdr")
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


def _captured_options(monkeypatch):
    """Replace the assembly by a recorder of its AssembleOptions (it then stops with an error,
    so that nothing is merged or written)."""
    from skylight_addon.cli import merge
    from skylight_addon.core.errors import SkylightError
    from skylight_addon.core.hdr import pipeline

    seen = []

    def record(options, progress=None):
        seen.append(options)
        raise SkylightError("recorded")

    # where it is defined and where the command and the operator took it from
    for module in (pipeline, merge, *_hdr_operator_modules()):
        monkeypatch.setattr(module, "assemble_hdr", record)
    return seen


def _hdr_operator_modules():
    """The HDR panel's module where bpy is here (the CLI's tests run without it too)."""
    try:
        from skylight_addon.blender import hdr_ops
    except ImportError:
        return []
    return [hdr_ops]


def _cli_options(monkeypatch, argv):
    """The AssembleOptions that ``skylight merge ARGV`` hands to the assembly."""
    import argparse

    from skylight_addon.cli import merge

    seen = _captured_options(monkeypatch)
    parser = argparse.ArgumentParser()
    merge.add_parser(parser.add_subparsers())
    args = parser.parse_args(["merge", *argv])
    with pytest.raises(Exception, match="recorded"):
        args.func(args)
    return seen[0]


def _fields(options):
    """The options as a dict, without the command line (it names the program that ran)."""
    import dataclasses

    fields = dataclasses.asdict(options)
    fields.pop("command")
    fields["frames"] = [str(f) for f in fields["frames"]]
    return fields


@pytest.mark.parametrize("nd_colour, white_balance, cli", [
    ("CHART", "CUSTOM", ["--nd-chart", "{chart}",
                         "--chart-corners", "12,30.5,610,28,612,420,10,424",
                         "--white-balance", "2.125,1,1.5,1"]),
    ("PATCHES", "daylight", ["--nd-colour-patches", "{patches}", "--white-balance", "daylight"]),
])
def test_nd_colour_and_white_balance_reach_the_assembly_as_from_the_cli(
        hdr_ui, monkeypatch, tmp_path, nd_colour, white_balance, cli):
    """The ND colour correction (chart picture with corners, or patch values) and the RAW white
    balance set on the scene reach AssembleOptions as ``skylight merge`` passes the same inputs
    given on its command line: the operator's options equal the CLI's, field by field."""
    bpy = hdr_ui
    folder, chart, patches = tmp_path / "capture", tmp_path / "chart.exr", tmp_path / "patches.csv"
    folder.mkdir()
    s = bpy.context.scene.skylight_hdr
    s.frames_folder = str(folder)
    s.output_path = str(tmp_path / "sky.hdr")
    s.nd_colour = nd_colour
    s.nd_chart_image = str(chart)
    s.chart_corners_px = " 12, 30.5, 610,28, 612,420, 10,424"
    s.nd_colour_patches = str(patches)
    s.white_balance = white_balance
    s.white_balance_multipliers = (2.125, 1.0, 1.5, 1.0)
    seen = _captured_options(monkeypatch)
    with pytest.raises(RuntimeError, match="recorded"):
        bpy.ops.skylight.assemble_hdr(use_folder=True)
    argv = [str(folder), "--out", str(tmp_path / "sky.hdr"), "--recover",
            *(a.format(chart=chart, patches=patches) for a in cli)]
    expected = _fields(_cli_options(monkeypatch, argv))
    assert _fields(seen[0]) == expected
    if nd_colour == "CHART":
        assert expected["chart_corners"] == (12.0, 30.5, 610.0, 28.0, 612.0, 420.0, 10.0, 424.0)
        assert expected["white_balance"] == "2.125,1,1.5,1"
    else:
        assert expected["nd_colour_patches"] == str(patches) and expected["nd_chart_image"] is None


@pytest.mark.parametrize("corners", ["12,30,610,28,612,420,10", "12;30;610;28;612;420;10;424",
                                     "top-left"])
def test_bad_chart_corners_are_reported_and_nothing_written(hdr_ui, tmp_path, corners):
    """A corner string that is not eight comma-separated numbers: the operator reports it with
    the expected format (bpy raises the ERROR report in background mode), is CANCELLED before
    the assembly starts, and writes nothing."""
    from skylight_addon.blender import hdr_ops
    from skylight_addon.core.errors import SkylightError

    bpy = hdr_ui
    folder = tmp_path / "capture"
    folder.mkdir()
    s = bpy.context.scene.skylight_hdr
    s.frames_folder = str(folder)
    s.output_path = str(tmp_path / "sky.hdr")
    s.nd_colour = "CHART"
    s.nd_chart_image = str(tmp_path / "chart.exr")
    s.chart_corners_px = corners
    with pytest.raises(SkylightError, match="expected 8 comma-separated numbers"):
        hdr_ops.options_from_settings(s, [str(folder)])
    with pytest.raises(RuntimeError, match=r"Chart corners .*expected 8 comma-separated numbers"):
        bpy.ops.skylight.assemble_hdr(use_folder=True)
    assert bpy.context.window_manager.skylight_hdr_state.last_output == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["capture"]
    assert not list(folder.iterdir())
