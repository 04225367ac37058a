"""core.fisheye.LensGeometry: one lens geometry, read from a picture's header or from the
options, gives every pixel the direction of the analytic lens mappings.

The reference is the projections' closed forms written out here, not the fisheye model: for an
upward picture with north at the top (east on the left, as Radiance's ``-vta -vu 0 1 0``
renders a sky), image point (a, b) at normalised radius rho has polar angle
theta = rho theta_max (equidistant), theta = 2 asin(rho sin(theta_max / 2)) (equisolid) or
theta = rho_px / f (an OpenCV Kannala-Brandt lens with k = 0), and direction
(-sin theta a / rho, sin theta b / rho, cos theta), turned about the zenith by north.
"""

import math

import numpy as np
import pytest

from skylight_addon.cli import build_parser
from skylight_addon.cli.arguments import lens_from_arguments
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.fisheye import LensGeometry, model_for_image, picture_model, read_lens
from skylight_addon.core.imageio import HdrImage

W, H = 80, 60            # a picture wider than its circle
CX, CY, R = 40.5, 30.0, 28.0


def _analytic(theta_of_rho, north_deg=0.0, cx=CX, cy=CY, r=R, width=W, height=H):
    """Unit directions (height, width, 3) of the pixel centres and the inside mask, in closed
    form."""
    col, row = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    a, b = (col - cx) / r, (cy - row) / r
    rho = np.hypot(a, b)
    theta = theta_of_rho(np.minimum(rho, 1.0))
    s = np.where(rho > 0, np.sin(theta) / np.where(rho > 0, rho, 1.0), 0.0)
    x, y = -s * a, s * b                      # east on the left, north at the top
    n = math.radians(north_deg)               # the top of the picture faces azimuth north_deg
    east = x * math.cos(n) + y * math.sin(n)
    north = -x * math.sin(n) + y * math.cos(n)
    return np.stack([east, north, np.cos(theta)], axis=-1), rho <= 1.0


def _equisolid(fov_deg):
    half = math.radians(fov_deg) / 2
    return lambda rho: 2 * np.arcsin(rho * math.sin(half / 2))


def _equidistant(fov_deg):
    return lambda rho: rho * math.radians(fov_deg) / 2


def _close(model, expected, inside):
    ours, ours_inside = model.pixel_directions()
    assert np.array_equal(ours_inside, inside)
    assert np.max(np.abs(ours[inside] - expected[inside])) < 1e-12


def test_equisolid_lens_from_a_fisheye_header_and_from_options_is_the_analytic_mapping():
    """An equisolid 186-degree lens, once from a picture's FISHEYE= line (written out by hand)
    and once from the options: both give the analytic equisolid directions to 1e-12, and the
    options' north 30 degrees turns them about the zenith as the closed form does."""
    line = (f"FISHEYE= projection=equisolid fov=186 axis=0,0,1 up=0,1,0 mirrored=0 "
            f"centre={CX},{CY} radius={R},{R} size={W}x{H}")
    picture = HdrImage(rgb=np.ones((H, W, 3), np.float32), header=[line])
    expected, inside = _analytic(_equisolid(186.0))
    from_header = read_lens(picture)
    assert from_header.found_circle is None          # the header fixes the circle: none looked for
    _close(model_for_image((H, W), from_header), expected, inside)
    options = LensGeometry(projection="equisolid", fov_deg=186.0, centre_px=(CX, CY),
                           radius_px=R, view="up")
    _close(model_for_image((H, W, 3), options), expected, inside)
    turned, _ = _analytic(_equisolid(186.0), north_deg=30.0)
    _close(model_for_image((H, W), LensGeometry(**{**options.__dict__, "north_deg": 30.0})),
           turned, inside)
    assert model_for_image((H, W), from_header).assumed == ()


def test_equidistant_lens_from_a_radiance_view_and_from_options_is_the_analytic_mapping():
    """Radiance's -vta 180-degree view of a square picture and the same lens stated as options
    give theta = rho pi / 2 for every pixel (1e-12); with no header and no options the circle
    is found once in the pixels and the defaults (equidistant, 180 degrees) are said."""
    expected, inside = _analytic(_equidistant(180.0), cx=32.0, cy=32.0, r=32.0, width=64,
                                 height=64)
    view = "-vta -vp 0 0 0 -vd 0 0 1 -vu 0 1 0 -vh 180 -vv 180"
    rgb = np.where(inside[..., None], 1.0, 0.0).astype(np.float32) * np.ones(3, np.float32)
    _close(picture_model(HdrImage(rgb=rgb, view=view)), expected, inside)
    _close(model_for_image(rgb.shape, LensGeometry(projection="equidistant", fov_deg=180,
                                                   centre_px=(32, 32), radius_px=32)),
           expected, inside)
    found = read_lens(HdrImage(rgb=rgb))
    assert found.found_circle == pytest.approx((32.0, 32.0, 32.0), abs=0.5)
    model = model_for_image(rgb.shape, found)
    assert len(model.assumed) == 3 and model.source.startswith("detected circle")


def test_lens_calibration_with_no_distortion_is_the_equidistant_mapping(tmp_path):
    """An OpenCV fisheye calibration with k1..k4 = 0 is theta = r / f around the principal
    point (OpenCV's pixel centres at integers, so the centre is cx + 0.5): the LensGeometry
    naming the file gives that for every pixel (1e-12), and a picture of another size is
    refused."""
    f = 20.0
    path = tmp_path / "kb.txt"
    path.write_text(f"image_size: {W} {H}\nK: {f} 0 {CX - 0.5} 0 {f} {CY - 0.5} 0 0 1\n"
                    "D: 0 0 0 0\n")
    lens = LensGeometry(lens_calibration=str(path))
    expected, inside = _analytic(lambda rho: rho * math.pi / 2, cx=CX, cy=CY, r=f * math.pi / 2)
    _close(model_for_image((H, W), lens), expected, inside)
    with pytest.raises(SkylightError, match="is for 80x60 pictures"):
        model_for_image((H, W + 2), lens)


def test_every_picture_command_reads_the_same_lens_from_the_same_flags():
    """import-hdr, glare, illuminance and compare take the lens flags from one place: the same
    argv gives each the same LensGeometry, whose values are those typed."""
    lens_flags = ["--projection", "equisolid", "--fov", "186", "--centre", "40.5,30",
                  "--radius", "28", "--view", "west", "--north", "10", "--mirror"]
    commands = {"import-hdr": ["p.hdr", "--out", "o"], "glare": ["p.hdr"],
                "illuminance": ["p.hdr"], "compare": ["p.hdr", "r.hdr", "--out", "o"]}
    parser = build_parser()
    read = {name: lens_from_arguments(parser.parse_args([name, *argv, *lens_flags]))
            for name, argv in commands.items()}
    expected = LensGeometry(projection="equisolid", fov_deg=186.0, centre_px=(40.5, 30.0),
                            radius_px=28.0, view="west", north_deg=10.0, mirrored=True)
    assert all(lens == expected for lens in read.values())


@pytest.mark.blender
def test_one_lens_group_for_the_hdr_and_capture_panels(blank_blender, tmp_path):
    """The HDR Assembly and the Capture settings each hold a SkylightLensGeometry (registered
    once for both, gone when the last goes); the HDR one reaches the assembly as the
    LensGeometry its values say, and a .blend of the earlier release, whose lens settings sat
    flat on the HDR settings (projection stored as its enum index 1, equisolid; 170 degrees;
    a circle of radius 40 at 41, 42), gives that lens with one deprecation note."""
    from skylight_addon.blender import (
        capture_ui,
        hdr_ops,
        lens,
        register_modules,
        unregister_modules,
    )

    bpy = blank_blender
    register_modules([hdr_ops, capture_ui])
    try:
        assert lens.SkylightLensGeometry.is_registered
        hdr, capture = bpy.context.scene.skylight_hdr, bpy.context.scene.skylight_capture
        assert isinstance(hdr.lens_geometry, lens.SkylightLensGeometry)
        assert isinstance(capture.lens_geometry, lens.SkylightLensGeometry)
        hdr.output_path = str(tmp_path / "sky.hdr")
        hdr.calibration = "LUX"
        hdr.lens_geometry.projection = "stereographic"
        hdr.lens_geometry.view_mode, hdr.lens_geometry.view_azimuth = "HORIZONTAL", math.pi
        options = hdr_ops.options_from_settings(hdr, [str(tmp_path)], [])
        got = options.lens
        assert (got.projection, got.view, got.north_deg, got.centre_px) == (
            "stereographic", "180", 0.0, None)
        assert got.fov_deg == pytest.approx(180.0, rel=1e-6)    # a float property's float32
        hdr["projection"], hdr["field_of_view"] = 1, math.radians(170.0)
        hdr["radius_px"], hdr["centre_px"] = 40.0, (41.0, 42.0)
        notes = []
        options = hdr_ops.options_from_settings(hdr, [str(tmp_path)], notes)
        assert (options.lens.projection, options.lens.fov_deg) == ("equisolid",
                                                                    pytest.approx(170.0))
        assert (options.lens.centre_px, options.lens.radius_px) == ((41.0, 42.0), 40.0)
        assert len(notes) == 1 and "deprecated" in notes[0]
        unregister_modules([capture_ui])
        assert lens.SkylightLensGeometry.is_registered   # the HDR settings still hold one
    finally:
        unregister_modules([hdr_ops])
    assert not lens.SkylightLensGeometry.is_registered
