"""One vocabulary for the command line, the operators and the Python API, and the spellings of the
earlier release still accepted for one release: each old spelling gives the same options as the
new one, stated here value by value, with one deprecation note (stderr, the operator's report,
or a DeprecationWarning)."""

import argparse

import pytest

from skylight_addon.core.errors import SkylightError


def test_merge_old_lens_and_meter_flags_give_the_new_options(monkeypatch, capsys):
    """skylight merge --lens equisolid:170 --meter vertical reaches the assembly as
    --projection equisolid --fov 170 --meter-orientation vertical does, with one deprecation
    line on stderr per old flag."""
    from skylight_addon.cli import merge
    from tests.test_blender_hdr import _captured_options

    seen = _captured_options(monkeypatch)
    for argv in (["--lens", "equisolid:170", "--meter", "vertical"],
                 ["--projection", "equisolid", "--fov", "170", "--meter-orientation", "vertical"]):
        parser = argparse.ArgumentParser()
        merge.add_parser(parser.add_subparsers(dest="command"))
        args = parser.parse_args(["merge", "f.jpg", "--out", "x.hdr", "--calibrate-lux", "1e4",
                                  *argv])
        with pytest.raises(SkylightError, match="recorded"):
            args.func(args)
    old, new = seen
    for options in (old, new):
        assert (options.lens.projection, options.lens.fov_deg,
                options.calibration.meter_orientation) == ("equisolid", 170.0, "vertical")
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all("deprecated" in line and "skylight merge" in line for line in err)


def test_import_hdr_old_lens_flag_is_the_lens_calibration(monkeypatch, capsys):
    """import-hdr --lens FILE is --lens-calibration FILE, with one deprecation line."""
    from skylight_addon.cli import import_hdr

    for argv in (["--lens", "kb.txt"], ["--lens-calibration", "kb.txt"]):
        parser = argparse.ArgumentParser()
        import_hdr.add_parser(parser.add_subparsers(dest="command"))
        args = parser.parse_args(["import-hdr", "sky.hdr", "--out", ".", *argv])
        assert import_hdr._options(args).lens.lens_calibration == "kb.txt"
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--lens-calibration" in err[0]


def test_python_api_old_names_warn_and_mean_the_new_ones():
    """AssembleOptions(lens='PROJECTION:FOV', centre, radius), ImportOptions(lens=FILE,
    gray_card_region, gray_card_cd_m2) and an hdr: spec's lens= each raise a DeprecationWarning
    and set the new fields (the LensGeometry and the CalibrationRequest): the row-column card
    region (10, 20, 30, 50) is x, y, w, h (30, 10, 20, 10)."""
    from skylight_addon.core.fisheye import LensGeometry
    from skylight_addon.core.hdr.pipeline import AssembleOptions
    from skylight_addon.core.ibl.importer import ImportOptions, parse_hdr_spec

    with pytest.warns(DeprecationWarning) as caught:
        old = AssembleOptions(frames=[], out="x.hdr", lens="stereographic:190",
                              centre=(10.0, 12.0), radius=9.0)
    assert len(caught) == 3
    assert old.lens == LensGeometry(projection="stereographic", fov_deg=190.0,
                                    centre_px=(10.0, 12.0), radius_px=9.0)
    assert (old.centre, old.radius) == (None, None)
    with pytest.warns(DeprecationWarning) as caught:
        imp = ImportOptions(lens="kb.txt", gray_card_region=(10, 20, 30, 50), gray_card_cd_m2=80.0)
    assert len(caught) == 3 and len(imp.notes) == 3
    assert (imp.lens.lens_calibration, imp.calibration.region,
            imp.calibration.luminance_cd_m2) == ("kb.txt", (30, 10, 20, 10), 80.0)
    with pytest.warns(DeprecationWarning, match="lens_calibration"):
        _, spec = parse_hdr_spec("sky.hdr,lens=kb.txt,fov=185")
    assert spec.lens.lens_calibration == "kb.txt" and spec.lens.fov_deg == 185.0 and spec.notes
    _, spec = parse_hdr_spec("sky.hdr,lens_calibration=kb.txt")
    assert spec.lens.lens_calibration == "kb.txt" and not spec.notes


@pytest.mark.blender
def test_settings_saved_under_old_names_are_used_with_a_note(blank_blender, tmp_path):
    """A .blend of the earlier release keeps the Assemble HDR panel's Lens 'equisolid:170',
    Circle radius 40 and centre (41, 42): they reach the options as Projection equisolid, 170
    degrees, radius 40 at (41, 42), each with a deprecation note. (The image-based sky's options
    are the import operator's own now, never saved in a .blend.)"""
    from skylight_addon.blender import hdr_ops, register_modules, unregister_modules

    bpy = blank_blender
    register_modules([hdr_ops])
    try:
        hdr = bpy.context.scene.skylight_hdr
        hdr["lens"] = "equisolid:170"
        hdr["circle_radius_px"], hdr["circle_centre_px"] = 40.0, (41.0, 42.0)
        hdr.output_path = str(tmp_path / "sky.hdr")
        hdr.calibration = "LUX"
        notes = []
        options = hdr_ops.options_from_settings(hdr, [str(tmp_path)], notes)
        assert (options.lens.projection, options.lens.fov_deg) == ("equisolid", 170.0)
        assert (options.lens.centre_px, options.lens.radius_px) == ((41.0, 42.0), 40.0)
        assert len(notes) == 2 and all("deprecated" in n for n in notes)
    finally:
        unregister_modules([hdr_ops])


def test_png_writers_take_the_earlier_dict_of_metadata(tmp_path):
    """write_png, write_falsecolor and write_heatmap given a dict of metadata (the earlier
    spelling) warn and record it, K and the version included, as Pillow reads the chunks."""
    import json

    import numpy as np
    from PIL import Image

    from skylight_addon.core.constants import K_LM_PER_W
    from skylight_addon.core.imageio.png import write_png
    from skylight_addon.core.pictures.falsecolor import write_falsecolor
    from skylight_addon.core.pictures.heatmap import write_heatmap

    with pytest.warns(DeprecationWarning, match="write_png"):
        write_png(tmp_path / "a.png", Image.new("L", (4, 4)), {"sky": "cie:3"})
    with pytest.warns(DeprecationWarning, match="write_falsecolor"):
        write_falsecolor(tmp_path / "b.png", np.full((8, 8), 100.0), metadata={"sky": "cie:4"})
    with pytest.warns(DeprecationWarning, match="write_heatmap"):
        write_heatmap(tmp_path / "c.png", np.array([[0.0, 0.0, 0.8], [1.0, 0.0, 0.8]]),
                      np.array([100.0, 200.0]), metadata={"sky": "cie:5"})
    for name, sky in (("a", "cie:3"), ("b", "cie:4"), ("c", "cie:5")):
        record = json.loads(Image.open(tmp_path / f"{name}.png").text["skylight"])
        assert record["sky"] == sky and record["K_lm_per_W"] == K_LM_PER_W


def test_render_old_projection_flag_is_the_camera_projection(capsys):
    """skylight render --projection fisheye-equisolid (a camera's projection under a lens's
    word) asks for the camera projection --camera-projection fisheye-equisolid asks for, with
    one deprecation line; neither flag leaves the camera's own."""
    from skylight_addon.cli import build_parser
    from skylight_addon.cli.render import camera_projection

    parser = build_parser()
    read = {flag: camera_projection(parser.parse_args(["render", "--out", "o", flag,
                                                       "fisheye-equisolid"]))
            for flag in ("--projection", "--camera-projection")}
    assert read == {"--projection": "fisheye-equisolid", "--camera-projection": "fisheye-equisolid"}
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "deprecated" in err[0] and "--camera-projection" in err[0]
    assert camera_projection(parser.parse_args(["render", "--out", "o"])) is None
