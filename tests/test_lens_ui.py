"""One definition of the lens settings in Blender: the HDR Assembly and Capture panels hold
them as the same ``SkylightLensGeometry`` property group, Import Fisheye HDR, Fit Sky and Match
Photograph as their own properties of the same definition, and the geometry they give is the
command line's for the same values.

References: the command line's own reading of the same flags (``cli.arguments``, parsed by
argparse, an independent path from the properties), and the closed form of an equidistant lens,
r / R = theta / theta_max: a 180-degree lens maps its image circle's edge to 90 degrees off the
axis and half the radius to 45 degrees; a vertical fisheye facing azimuth 270 (west) looks along
(-1, 0, 0) in east-north-up axes.
"""

import math
import re

import numpy as np
import pytest

from skylight_addon.cli import build_parser
from skylight_addon.cli import fit_sky as fit_sky_cli
from skylight_addon.cli.arguments import lens_from_arguments
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.fisheye import LensGeometry, model_for_image

pytestmark = pytest.mark.blender

#: The same lens as flags and as the group's values (angles in radians there).
FLAGS = ["--projection", "equisolid", "--fov", "186", "--centre", "40.5,30", "--radius", "28",
         "--view", "270", "--north", "10", "--mirror"]
VALUES = {"projection": "equisolid", "field_of_view": math.radians(186.0),
          "centre_px": (40.5, 30.0), "radius_px": 28.0, "view_mode": "HORIZONTAL",
          "view_azimuth": math.radians(270.0), "north": math.radians(10.0), "mirrored": True}
#: A property of a panel or operator named for a lens option (outside the shared group).
LENS_OPTION = re.compile(r"^(projection|fov|fov_deg|field_of_view|centre\w*|center\w*|radius_px|"
                         r"view_mode|view_azimuth|mirrored|coefficients)$")


@pytest.fixture(scope="module")
def addon():
    """Every module of skylight registered on an empty scene; yields (bpy, blender package)."""
    bpy = pytest.importorskip("bpy")
    from skylight_addon import blender

    bpy.ops.wm.read_factory_settings(use_empty=True)
    modules = blender._modules()
    blender.register_modules(modules)
    yield bpy, blender
    blender.unregister_modules(modules)
    bpy.ops.wm.read_factory_settings(use_empty=True)


def _rna(bpy, cls):
    if issubclass(cls, bpy.types.Operator):
        group, name = cls.bl_idname.split(".")
        return getattr(getattr(bpy.ops, group), name).get_rna_type()
    return cls.bl_rna


def _set(group, values):
    for name, value in values.items():
        setattr(group, name, value)


def _stopped_calls(monkeypatch, module, name):
    """Replace ``module.name`` (what an operator calls with its options) by a stand-in that
    keeps each call's arguments and stops the operator with an error it reports; returns the
    list of the calls' argument tuples."""
    calls = []

    def stop(*args, **kwargs):
        calls.append(args)
        raise SkylightError("stopped after the options")

    monkeypatch.setattr(module, name, stop)
    return calls


def _signature(prop):
    """What defines an RNA property for a user: its kind, label, tooltip, default, range,
    subtype, unit and choices."""
    keys = ("type", "name", "description", "subtype", "unit", "hard_min", "hard_max",
            "array_length")
    sign = {key: getattr(prop, key, None) for key in keys}
    sign["default"] = (tuple(prop.default_array) if getattr(prop, "is_array", False)
                       else getattr(prop, "default", None))
    if prop.type == "ENUM":
        sign["items"] = [(i.identifier, i.name, i.description) for i in prop.enum_items]
    return sign


#: The operators with lens options.
LENS_OPERATORS = ("skylight.import_fisheye_hdr", "skylight.fit_sky", "skylight.match_photograph")


def _operator_rna(bpy, idname):
    group, name = idname.split(".")
    return getattr(getattr(bpy.ops, group), name).get_rna_type()


def test_every_lens_option_has_the_one_definition(addon):
    """The HDR and Capture settings' ``lens_geometry`` point to one registered struct,
    ``SkylightLensGeometry``; the import, Fit Sky and Match Photograph hold each of its
    settings as their own, with the same kind, label, tooltip, default, range and choices; no
    other registered class of skylight has a property named for a lens option; and the
    render's and the eye camera's camera projection is ``camera_projection``, not
    ``projection``."""
    bpy, blender = addon
    from skylight_addon.blender.lens import SkylightLensGeometry

    shared = SkylightLensGeometry.bl_rna
    scene = bpy.types.Scene.bl_rna.properties
    for settings in ("skylight_hdr", "skylight_capture"):
        assert scene[settings].fixed_type.properties["lens_geometry"].fixed_type == shared
    names = [p.identifier for p in shared.properties
             if p.identifier not in ("rna_type", "name")]
    assert len(names) == 9
    for idname in LENS_OPERATORS:
        rna = _operator_rna(bpy, idname).properties
        assert {n: _signature(rna[n]) for n in names} == {
            n: _signature(shared.properties[n]) for n in names}, idname
    strays = []
    for module in blender._modules():
        for cls in getattr(module, "classes", ()):
            if not hasattr(cls, "bl_rna"):
                continue
            rna = _rna(bpy, cls)
            own = [p.identifier for p in rna.properties
                   if LENS_OPTION.match(p.identifier) or p.identifier == "projection"]
            if cls is SkylightLensGeometry or getattr(cls, "bl_idname", "") in LENS_OPERATORS:
                own = [name for name in own if name not in names]
            strays += [f"{cls.__name__}.{name}" for name in own]
    assert strays == []
    render = scene["skylight_render"].fixed_type
    assert render.properties["camera_projection"].name == "Camera Projection"
    eye = bpy.ops.skylight.add_eye_camera.get_rna_type()
    assert eye.properties["camera_projection"].name == "Camera Projection"


def test_the_import_reads_the_lens_the_command_line_reads(addon, monkeypatch):
    """Import Fisheye HDR with its lens set (header use off) hands the import the
    LensGeometry ``skylight import-hdr`` builds from the same values as flags; with the
    defaults (lens and view from the file) it hands over a lens that states nothing, as the
    command without lens flags does."""
    bpy, _ = addon
    from skylight_addon.blender import ibl_ops

    seen = _stopped_calls(monkeypatch, ibl_ops, "import_fisheye")
    parser = build_parser()
    with pytest.raises(RuntimeError, match="stopped after the options"):
        bpy.ops.skylight.import_fisheye_hdr(filepath="p.hdr", use_file_lens=False,
                                            use_file_view=False, **VALUES)
    cli = lens_from_arguments(parser.parse_args(["import-hdr", "p.hdr", "--out", "o", *FLAGS]))
    assert seen[-1][1].lens == cli
    assert cli == LensGeometry(projection="equisolid", fov_deg=186.0, centre_px=(40.5, 30.0),
                               radius_px=28.0, view="270", north_deg=10.0, mirrored=True)
    with pytest.raises(RuntimeError, match="stopped after the options"):
        bpy.ops.skylight.import_fisheye_hdr(filepath="p.hdr")
    plain = lens_from_arguments(parser.parse_args(["import-hdr", "p.hdr", "--out", "o"]))
    assert seen[-1][1].lens == plain == LensGeometry()


def test_fit_sky_reads_the_lens_the_command_line_reads(addon, monkeypatch):
    """Fit Sky with its lens set hands the fit the projection, field of view and north of
    ``skylight fit-sky --projection --fov --north`` for the same values; a lens set to look
    sideways is refused before any fit (a fit is of an upward sky)."""
    bpy, _ = addon
    from skylight_addon.blender import fit_sky_ops

    seen = _stopped_calls(monkeypatch, fit_sky_ops, "fit_sky")
    upward = dict(VALUES, view_mode="UP", mirrored=False)
    with pytest.raises(RuntimeError, match="stopped after the options"):
        bpy.ops.skylight.fit_sky(filepath="p.hdr", use_file_lens=False, use_file_view=False,
                                 **upward)
    args = build_parser().parse_args(["fit-sky", "p.hdr", "--projection", "equisolid",
                                      "--fov", "186", "--north", "10"])
    cli = fit_sky_cli._options(args)
    ours = seen[-1][1]
    assert (ours.lens.projection, ours.lens.fov_deg, ours.lens.north_deg) == (
        cli.lens.projection, cli.lens.fov_deg, cli.lens.north_deg)
    assert (cli.lens.projection, cli.lens.fov_deg, cli.lens.north_deg) == ("equisolid", 186.0,
                                                                          10.0)
    count = len(seen)
    with pytest.raises(RuntimeError, match="upward"):
        bpy.ops.skylight.fit_sky(filepath="p.hdr", use_file_view=False, **VALUES)
    assert len(seen) == count


def test_the_panels_map_their_lens_as_the_command_line_does(addon, tmp_path):
    """The HDR Assembly's lens group reaches the assembly as ``skylight import-hdr``'s flags
    give it (the same mapping function), and the Capture panel's as its projection and field
    of view."""
    bpy, _ = addon
    from skylight_addon.blender import hdr_ops
    from skylight_addon.blender.lens import lens_of_settings

    scene = bpy.context.scene
    _set(scene.skylight_hdr.lens_geometry, VALUES)
    _set(scene.skylight_capture.lens_geometry, VALUES)
    cli = lens_from_arguments(build_parser().parse_args(["import-hdr", "p.hdr", "--out", "o",
                                                         *FLAGS]))
    assert hdr_ops.lens_from_settings(scene.skylight_hdr) == cli
    capture = lens_of_settings(scene.skylight_capture, "Capture", "lens_projection",
                               circle=False, orientation=False)
    assert capture == LensGeometry(projection=cli.projection, fov_deg=cli.fov_deg)


def test_an_equidistant_half_sphere_lens_maps_the_edge_to_90_degrees(addon):
    """The group set to an equidistant 180-degree lens (circle at 50, 50, radius 40 on a
    100 x 100 picture, facing west): the model of its LensGeometry puts the circle's edge 90
    degrees and half the radius 45 degrees off the axis, and the axis points west."""
    bpy, _ = addon
    from skylight_addon.blender.lens import lens_geometry

    group = bpy.context.scene.skylight_hdr.lens_geometry
    _set(group, {"projection": "equidistant", "field_of_view": math.pi, "radius_px": 40.0,
                 "centre_px": (50.0, 50.0), "view_mode": "HORIZONTAL",
                 "view_azimuth": math.radians(270.0), "north": 0.0, "mirrored": False})
    model = model_for_image((100, 100), lens_geometry(group))
    axis = np.asarray(model.axis)
    np.testing.assert_allclose(axis, (-1.0, 0.0, 0.0), atol=1e-12)
    rays, inside = model.directions_from_coords(np.array([1.0, 0.0, 0.5]),
                                                np.array([0.0, 1.0, 0.0]))
    assert inside.all()
    off_axis = np.degrees(np.arccos(np.clip(rays @ axis, -1.0, 1.0)))
    np.testing.assert_allclose(off_axis, (90.0, 90.0, 45.0), atol=1e-9)


class _OperatorSelf:
    """``self`` of an operator's draw: its last-run properties, with a recording layout."""

    def __init__(self, properties, layout):
        self._properties, self.layout = properties, layout

    def __getattr__(self, name):
        return getattr(self._properties, name)


def test_the_operators_draw_the_shared_settings(addon, monkeypatch):
    """The import's options (its File > Import side panel), Fit Sky's redo panel and Match
    Photograph's side panel draw the lens settings through ``blender.lens.draw_lens`` beside
    Lens from File (and View or North from File), with no RNA problem (the recording layout
    of tests/layout_recorder.py checks each drawn property exists)."""
    bpy, _ = addon
    from skylight_addon.blender import fit_sky_ops, ibl_ops, lens, match_ops
    from tests.layout_recorder import Recording, RecordingLayout

    for module, name in ((ibl_ops, "import_fisheye"), (fit_sky_ops, "fit_sky"),
                         (match_ops, "match_scene_camera")):
        _stopped_calls(monkeypatch, module, name)
    drawn_by_helper = []
    real_draw = lens.draw_lens

    def draw_lens(layout, props, *args, **kwargs):
        drawn_by_helper.append(props)
        return real_draw(layout, props, *args, **kwargs)

    for module in (lens, ibl_ops, match_ops):  # lens: draw_from_file's own draw_lens
        monkeypatch.setattr(module, "draw_lens", draw_lens)
    bpy.context.scene.camera = bpy.data.objects.new("eye", bpy.data.cameras.new("eye"))
    wm = bpy.context.window_manager
    both = {"use_file_lens": False, "use_file_view": False}
    operators = {
        "skylight.import_fisheye_hdr": (both, lambda op: ibl_ops.draw_import_options(op.layout,
                                                                                     op)),
        "skylight.fit_sky": (both, lambda op: fit_sky_ops.SKYLIGHT_OT_fit_sky.draw(
            op, bpy.context)),
        "skylight.match_photograph": ({"use_file_lens": False}, lambda op: (
            match_ops.SKYLIGHT_OT_match_photograph.draw(op, bpy.context)))}
    drawn = {}
    for idname, (toggles, draw) in operators.items():
        group, name = idname.split(".")
        with pytest.raises(RuntimeError, match="stopped"):
            getattr(getattr(bpy.ops, group), name)(filepath="p.hdr", **toggles)
        recording = Recording(idname)
        drawn_by_helper.clear()
        draw(_OperatorSelf(wm.operator_properties_last(idname),
                           RecordingLayout(bpy, recording)))
        assert recording.problems == []
        assert drawn_by_helper
        drawn[idname] = {prop for _, prop, _ in recording.props}
        assert set(toggles) <= drawn[idname]
    settings = {"projection", "field_of_view", "lens_calibration"}
    assert settings | {"radius_px", "centre_px", "view_mode", "north", "mirrored"} <= drawn[
        "skylight.import_fisheye_hdr"]
    assert settings | {"north"} <= drawn["skylight.fit_sky"]
    assert "view_mode" not in drawn["skylight.fit_sky"]
    assert settings | {"radius_px", "centre_px"} <= drawn["skylight.match_photograph"]


def test_lens_settings_left_unused_by_from_file_are_said(addon, monkeypatch, capfd):
    """A script that gives Projection but leaves Lens from File on gets the file's lens (a
    LensGeometry that states nothing, as the command without lens flags) and a warning in the
    operator's report naming the setting and the toggle to turn off; with nothing given, no
    warning."""
    bpy, _ = addon
    from skylight_addon.blender import ibl_ops

    seen = _stopped_calls(monkeypatch, ibl_ops, "import_fisheye")
    capfd.readouterr()
    with pytest.raises(RuntimeError, match="stopped"):
        bpy.ops.skylight.import_fisheye_hdr(filepath="p.hdr", projection="equisolid")
    assert seen[-1][1].lens == LensGeometry()
    warnings = [line for line in capfd.readouterr().out.splitlines() if "given but" in line]
    assert len(warnings) == 1 and "projection" in warnings[0]
    assert "use_file_lens=False" in warnings[0]
    with pytest.raises(RuntimeError, match="stopped"):
        bpy.ops.skylight.import_fisheye_hdr(filepath="p.hdr")
    assert "given but" not in capfd.readouterr().out


def test_a_lens_calibration_file_is_read_as_the_command_line_reads_it(addon, monkeypatch,
                                                                       tmp_path):
    """A Lens Calibration file named in the group reaches the import, Fit Sky and Match
    Photograph as ``--lens-calibration FILE --fov 180`` does (the file in place of the
    projection), with the image circle for the import and the match."""
    bpy, _ = addon
    from skylight_addon.blender import fit_sky_ops, ibl_ops, match_ops

    path = tmp_path / "kb.txt"
    path.write_text("image_size: 80 60\nK: 20 0 40 0 20 29.5 0 0 1\nD: 0 0 0 0\n")
    calls = {"import": _stopped_calls(monkeypatch, ibl_ops, "import_fisheye"),
             "fit": _stopped_calls(monkeypatch, fit_sky_ops, "fit_sky"),
             "match": _stopped_calls(monkeypatch, match_ops, "match_scene_camera")}
    lens = {"lens_calibration": str(path), "field_of_view": math.pi, "radius_px": 28.0,
            "centre_px": (40.5, 30.0)}
    scene = bpy.context.scene
    scene.camera = bpy.data.objects.new("eye", bpy.data.cameras.new("eye"))
    for call in (bpy.ops.skylight.import_fisheye_hdr, bpy.ops.skylight.fit_sky,
                 bpy.ops.skylight.match_photograph):
        with pytest.raises(RuntimeError, match="stopped after the options"):
            call(filepath="p.hdr", use_file_lens=False, **lens)
    parser = build_parser()
    flags = ["--lens-calibration", str(path), "--fov", "180", "--centre", "40.5,30",
             "--radius", "28"]
    cli = lens_from_arguments(parser.parse_args(["import-hdr", "p.hdr", "--out", "o", *flags]))
    assert cli.lens_calibration == str(path) and cli.projection is None
    assert calls["import"][-1][1].lens == cli
    assert calls["match"][-1][2] == cli
    fit = fit_sky_cli._options(parser.parse_args(["fit-sky", "p.hdr", *flags[:4]]))
    ours = calls["fit"][-1][1]
    assert ours.lens == fit.lens
    assert (fit.lens.lens_calibration, fit.lens.projection, fit.lens.fov_deg) == (
        str(path), None, 180.0)


def test_a_render_projection_saved_by_the_earlier_release_moves_to_camera_projection(addon):
    """A .blend of the earlier release holds the Render panel's camera projection as
    ``projection`` (its enum index, 2: fisheye-equidistant in the list it had): the render
    reads it as that camera projection, moves it to ``camera_projection`` once and says so in
    one deprecation note."""
    bpy, _ = addon
    from skylight_addon.blender import render_ops

    props = bpy.context.scene.skylight_render
    props["projection"] = 2
    notes = []
    assert render_ops.camera_projection_of(props, notes) == "fisheye-equidistant"
    assert props.camera_projection == "fisheye-equidistant" and "projection" not in props
    assert len(notes) == 1 and "deprecated" in notes[0]
    assert render_ops.camera_projection_of(props, notes) == "fisheye-equidistant"
    assert len(notes) == 1
    props.camera_projection = "CAMERA"
    assert render_ops.camera_projection_of(props) is None
