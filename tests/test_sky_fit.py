"""skylight fit-sky: every CIE sky made by skylight recognised as its own type at its level, the
sun and its direct illuminance taken from the picture, the Perez sky's coefficients recovered,
robustness to calibration and north errors, the masks, the outputs, ``fit:`` worlds and bad
input.

References: the skies' own definitions (CIE S 011/E:2003 table of ``core.sky.cie``, checked
against the standard's published values in tests/test_sky_cie.py), rendered into fisheye
pictures by an independent path (skylight's equirectangular sky texture, footprint means over
texels, looked up per fisheye pixel through Cycles' equirect mapping), so that the fit, which
evaluates the patterns at pixel centres, meets a discretisation it did not make; the luminous
turbidity model's sun (core.sky.levels) for the extracted direct illuminance.
"""

import json
import math

import numpy as np
import pytest

from skylight_addon.core.equirect import direction_to_uv
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.fisheye import (FisheyeModel, LensGeometry, Projection, geometry_header,
                                         oriented)
from skylight_addon.core.hdr.output import write_merged
from skylight_addon.core.ibl.fisheye_sky import fisheye_picture
from skylight_addon.core.imageio import write_hdr
from skylight_addon.core.imageio.image import HdrImage
from skylight_addon.core.lighting import world_from_spec
from skylight_addon.core.sky import CIESky, sky_luminance_map
from skylight_addon.core.skyfit import CANDIDATES, FitOptions, fit_sky

SUN = (40.0, 150.0)          # altitude, azimuth [deg]
LZ = 5000.0                  # zenith luminance of the test skies [cd/m2]
TYPES = list(range(1, 16)) + ["overcast"]


def _write_exr_as_is(path, rgb, view):
    """An EXR holding ``rgb`` as it is, NaN included, written by OpenImageIO itself (skylight's
    own writer refuses a non-finite pixel), with its Radiance view attribute."""
    import OpenImageIO as oiio

    spec = oiio.ImageSpec(rgb.shape[1], rgb.shape[0], 3, "float")
    spec.attribute("skylight:view", view)
    out = oiio.ImageOutput.create(str(path))
    out.open(str(path), spec)
    out.write_image(np.ascontiguousarray(rgb, dtype=np.float32))
    out.close()


def texture_fisheye(sky, size=200, texture_width=1024, north_deg=0.0):
    """A fisheye picture (looking up, north at the top) of ``sky`` made from its equirect
    texture: each pixel's direction looked up bilinearly in the footprint-mean texels."""
    lum = sky_luminance_map(sky, texture_width).astype(np.float64)
    h, w = lum.shape
    model = oriented(FisheyeModel(size, size, Projection("equidistant", 180.0)), "up",
                     north_deg, False, source="rendered")
    d, inside = model.pixel_directions()
    u, v = direction_to_uv(d)
    x = u * w - 0.5
    y = (1.0 - v) * h - 0.5
    x0, y0 = np.floor(x).astype(int), np.clip(np.floor(y).astype(int), 0, h - 2)
    fx, fy = x - x0, np.clip(y - y0, 0.0, 1.0)
    xa, xb = np.mod(x0, w), np.mod(x0 + 1, w)
    val = ((1 - fx) * (1 - fy) * lum[y0, xa] + fx * (1 - fy) * lum[y0, xb]
           + (1 - fx) * fy * lum[y0 + 1, xa] + fx * fy * lum[y0 + 1, xb])
    rgb = np.repeat((np.where(inside, val, 0.0) / 179.0)[..., None], 3, axis=-1)
    view, geometry = geometry_header(model)
    return HdrImage(rgb=rgb.astype(np.float32), header=tuple(geometry), view=view)


def model_picture(sky, size=200):
    """skylight's own footprint-mean fisheye of ``sky`` (``skylight sky --format fisheye``),
    the sun's disk in it."""
    rgb, model, _ = fisheye_picture(sky, size, supersample=2)
    view, geometry = geometry_header(model)
    return HdrImage(rgb=rgb, header=tuple(geometry), view=view)


@pytest.mark.parametrize("kind", TYPES)
def test_every_cie_sky_from_the_texture_is_its_own_type(kind):
    """Each of the 15 CIE general skies and the traditional overcast, from skylight's sky
    texture at sun altitude 40 deg (the sun's position known, as from a site and time), ranks
    first with its zenith luminance within 1 % and every other pattern at least 5 times its
    residual away."""
    sky = CIESky(kind, 90.0 - SUN[0], SUN[1], zenith_luminance_cd_m2=LZ, direct_normal_lux=0.0)
    result = fit_sky(texture_fisheye(sky), FitOptions(sun=SUN), perez=False)
    assert result.best.label == sky.kind.label
    assert result.best.zenith_luminance_cd_m2 == pytest.approx(LZ, rel=0.01)
    assert result.best.diffuse_horizontal_lux == pytest.approx(sky.diffuse_horizontal_lux,
                                                               rel=0.01)
    assert result.ranking[1].rms_log > 5 * result.best.rms_log


@pytest.mark.long
@pytest.mark.parametrize("altitude", [10.0, 25.0, 60.0, 80.0])
def test_every_cie_sky_is_its_own_type_at_other_sun_altitudes(altitude):
    """As above with the sun at 10, 25, 60 and 80 deg (160-pixel pictures): every type first,
    Lz within 1 %, the runner-up at least 5 times the best residual away."""
    for kind in TYPES:
        sky = CIESky(kind, 90.0 - altitude, SUN[1], zenith_luminance_cd_m2=LZ,
                     direct_normal_lux=0.0)
        result = fit_sky(texture_fisheye(sky, 160), FitOptions(sun=(altitude, SUN[1])),
                         perez=False)
        assert result.best.label == sky.kind.label, kind
        assert result.best.zenith_luminance_cd_m2 == pytest.approx(LZ, rel=0.01)
        assert result.ranking[1].rms_log > 5 * result.best.rms_log


def test_clear_sky_sun_found_in_the_picture_with_its_direct_illuminance():
    """cie:12 with its sun (luminous turbidity model, 0.53 deg disk) in skylight's own fisheye:
    with no site or time the sun is the extracted source, within 0.3 deg of the true one; its
    normal illuminance within 2 % of the model's; cie:12 ranks first, level within 1 %."""
    sky = CIESky(12, 90.0 - SUN[0], SUN[1], zenith_luminance_cd_m2=LZ)
    result = fit_sky(model_picture(sky), FitOptions(), perez=False)
    sun = result.observation.sun
    assert sun.found_by == "extracted source"
    assert math.degrees(math.acos(min(1.0, float(sun.direction @ sky.sun_direction)))) < 0.3
    assert sun.direct_normal_lux == pytest.approx(sky.direct_normal_lux, rel=0.02)
    assert result.best.label == "cie:12"
    assert result.best.zenith_luminance_cd_m2 == pytest.approx(LZ, rel=0.01)


def test_perez_fit_recovers_the_cie_clear_sky_coefficients():
    """The CIE clear sky is a Perez distribution: a = -1, b = -0.32, and, normalised to 1 + c'
    exp(d chi) + e' cos^2 chi, c' = 10 / f0, d = -3, e' = 0.45 / f0 with f0 = 1 - 10 exp(-3 pi /
    2) (CIE S 011 type 12); the free five-coefficient fit finds them, and the zenith level."""
    sky = CIESky(12, 90.0 - SUN[0], SUN[1], zenith_luminance_cd_m2=LZ, direct_normal_lux=0.0)
    result = fit_sky(texture_fisheye(sky), FitOptions(sun=SUN))
    free = result.perez.parameters["free_fit"]
    f0 = 1.0 - 10.0 * math.exp(-1.5 * math.pi)
    want = {"a": -1.0, "b": -0.32, "c": 10.0 / f0, "d": -3.0, "e": 0.45 / f0}
    for key, value in want.items():
        assert free["coefficients"][key] == pytest.approx(value, rel=0.03, abs=0.01), key
    assert free["zenith_luminance_cd_m2"] == pytest.approx(LZ, rel=0.01)
    assert result.perez.rms_log < 0.1
    assert 1.0 <= result.perez.parameters["epsilon"] <= 12.01


@pytest.mark.parametrize("kind", [3, 7, 12, "overcast"])
def test_a_five_percent_calibration_error_scales_the_level_only(kind):
    """A picture 5 % too bright: the same ranking, every level 5 % higher (the patterns are
    relative, so the ranking cannot change)."""
    sky = CIESky(kind, 90.0 - SUN[0], SUN[1], zenith_luminance_cd_m2=LZ, direct_normal_lux=0.0)
    img = texture_fisheye(sky)
    base = fit_sky(img, FitOptions(sun=SUN), perez=False)
    bright = HdrImage(rgb=img.rgb * np.float32(1.05), header=img.header, view=img.view)
    off = fit_sky(bright, FitOptions(sun=SUN), perez=False)
    assert [f.label for f in off.ranking] == [f.label for f in base.ranking]
    assert off.best.zenith_luminance_cd_m2 == pytest.approx(1.05 * LZ, rel=0.01)


@pytest.mark.parametrize("kind", [2, 8, 12, 15])
def test_a_two_degree_north_error_keeps_the_type(kind):
    """The picture's north taken 2 deg wrong (the sun's azimuth known from the site and time,
    so the pattern is turned 2 deg against it): the right type still ranks first, its level
    within 1 %."""
    sky = CIESky(kind, 90.0 - SUN[0], SUN[1], zenith_luminance_cd_m2=LZ, direct_normal_lux=0.0)
    result = fit_sky(texture_fisheye(sky), FitOptions(sun=SUN, lens=LensGeometry(north_deg=2.0)), perez=False)
    assert result.best.label == sky.kind.label
    assert result.best.zenith_luminance_cd_m2 == pytest.approx(LZ, rel=0.01)


def test_obstruction_mask_and_altitude_cut(tmp_path):
    """A mask picture covering the western half and an altitude cut of 20 deg leave the patches
    outside them only (Tregenza's rows above 24 deg hold 24 + 24 + 18 + 12 + 6 + 1 = 85
    patches, half of them east, a few more along the cut), and the type is still found."""
    from PIL import Image

    sky = CIESky(10, 90.0 - SUN[0], SUN[1], zenith_luminance_cd_m2=LZ, direct_normal_lux=0.0)
    img = texture_fisheye(sky, 200)
    mask = np.zeros((200, 200), dtype=np.uint8)
    mask[:, 100:] = 255        # east is on the left of an upward picture: the right is west
    path = tmp_path / "mask.png"
    Image.fromarray(mask).save(path)
    result = fit_sky(img, FitOptions(sun=SUN, mask=str(path), min_altitude_deg=20.0,
                                     sun_mask_deg=0.0), perez=False)
    alt, az = result.observation.patch_altitude_azimuth_deg
    used = result.observation.valid
    assert not np.any(used & (alt < 20.0))
    assert not np.any(used & (az > 190.0) & (az < 350.0))
    assert 40 <= used.sum() <= 85 // 2 + 6
    assert result.best.label == "cie:10"


def test_every_candidate_is_fitted_or_says_why():
    """Without the sun's position (an overcast picture with no sun in it), only the patterns
    that do not depend on the sun are fitted; the others say what is missing."""
    sky = CIESky(3, None, None, zenith_luminance_cd_m2=LZ, direct_normal_lux=0.0)
    result = fit_sky(model_picture(sky), FitOptions())
    fitted = {f.label for f in result.ranking}
    assert fitted == {"cie:1", "cie:3", "cie:5", "cie:overcast"}
    assert result.best.label == "cie:3"
    assert len(result.unfitted) == len(CANDIDATES) - 4
    assert all("sun" in f.reason for f in result.unfitted)
    assert not result.perez.fitted


def test_fit_world_is_the_best_sky_at_its_level_with_the_pictures_sun(tmp_path):
    """``fit:SKY.hdr`` as a world: the texture equals the fitted CIE sky's (the model at the
    fitted level) within 1 %, and the sun lamp is the picture's extracted sun."""
    sky = CIESky(12, 90.0 - SUN[0], SUN[1], zenith_luminance_cd_m2=LZ)
    img = model_picture(sky)
    path = tmp_path / "sky.hdr"
    write_hdr(path, img.rgb, img.header, view=img.view)
    lighting = world_from_spec(f"fit:{path},sun_mask=8", None, None, width=128)
    assert lighting.metadata["fitted_sky"] == "cie:12"
    ref = sky_luminance_map(CIESky(12, 90.0 - SUN[0], SUN[1], zenith_luminance_cd_m2=LZ), 128)
    got = 179.0 * lighting.texture[..., 1]
    np.testing.assert_allclose(got[:32], ref[:32], rtol=0.01)
    assert got[-1, 0] == pytest.approx(ref[-1, 0], rel=0.01)    # the ground, lit by the sun
    assert len(lighting.suns) == 1
    assert lighting.suns[0].normal_illuminance_lux == pytest.approx(sky.direct_normal_lux,
                                                                    rel=0.02)
    with pytest.raises(SkylightError, match="level from the photograph"):
        world_from_spec(f"fit:{path}", None, None, diffuse_horizontal_lux=1e4, width=128)
    with pytest.raises(SkylightError, match="unknown option"):
        world_from_spec(f"fit:{path},colour=1", None, None, width=128)


def test_intermediate_and_perez_worlds(tmp_path):
    """gensky's intermediate sky (skylight's gensky model, checked against the gensky binary in
    tests/test_sky_gensky.py) in a fisheye: fitted as ``intermediate``, and its world's zenith is
    the gensky sky's zenith luminance within 1 %; ``model=perez`` makes the fitted Perez sky's
    world, whose zenith is the Perez fit's Lz."""
    from skylight_addon.core.sky import GenskySky

    sky = GenskySky("-i", SUN[0], SUN[1])
    img = model_picture(sky)
    path = tmp_path / "sky.hdr"
    write_hdr(path, img.rgb, img.header, view=img.view)
    spec = f"fit:{path},sun={SUN[0]:g}:{SUN[1]:g},min_altitude=12"
    world = world_from_spec(spec, None, None, width=128)
    assert world.metadata["fitted_sky"] == "intermediate"
    zenith = 179.0 * float(world.texture[0, :, 1].mean())
    assert zenith == pytest.approx(sky.zenith_luminance_cd_m2, rel=0.01)
    perez = world_from_spec(spec + ",model=perez", None, None, width=128)
    assert perez.metadata["fitted_sky"] == "perez"
    assert 179.0 * float(perez.texture[0, :, 1].mean()) == pytest.approx(
        perez.metadata["zenith_luminance_cd_m2"], rel=0.01)


def _run(argv, capsys):
    from skylight_addon.cli import main

    status = main(argv)
    out, err = capsys.readouterr()
    return status, out, err


def test_cli_writes_fit_json_and_figures(tmp_path, capsys):
    """``skylight fit-sky SKY.hdr --out DIR``: one JSON line naming cie:7 (the sky it was made
    of) with its level, fit.json with all 17 patterns ranked or not fitted, two PNG figures."""
    sky = CIESky(7, 90.0 - SUN[0], SUN[1], zenith_luminance_cd_m2=LZ)
    img = model_picture(sky, 160)
    path = tmp_path / "sky.hdr"
    write_hdr(path, img.rgb, img.header, view=img.view)
    out = tmp_path / "fit"
    status, stdout, _ = _run(["fit-sky", str(path), "--sun", "40,150", "--out", str(out),
                              "--no-perez"], capsys)
    assert status == 0
    line = json.loads(stdout.strip().splitlines()[-1])
    assert len(stdout.strip().splitlines()) == 1
    assert line["best"] == "cie:7"
    assert line["zenith_luminance_cd_m2"] == pytest.approx(LZ, rel=0.01)
    doc = json.loads((out / "fit.json").read_text())
    assert len(doc["ranking"]) + len(doc["not_fitted"]) == len(CANDIDATES)
    assert doc["ranking"][0]["sky"] == "cie:7"
    assert len(doc["patches"]["luminance_cd_m2"]) == 145
    from PIL import Image

    assert Image.open(out / "fit.png").size[0] > Image.open(out / "residual.png").size[0]


def test_cli_refuses_bad_input_with_one_line(tmp_path, capsys):
    """A non-fisheye picture (no lens header), uncalibrated merges, NaN pixels, an all-masked
    sky and an output folder that is the input: exit 2, one line on stderr, nothing written."""
    from PIL import Image

    sky = CIESky(12, 90.0 - SUN[0], SUN[1], zenith_luminance_cd_m2=LZ)
    img = model_picture(sky, 96)
    good = tmp_path / "sky.hdr"
    write_hdr(good, img.rgb, img.header, view=img.view)
    flat = tmp_path / "flat.hdr"
    write_hdr(flat, np.full((32, 64, 3), 30.0, dtype=np.float32))
    relative = tmp_path / "relative.hdr"
    write_hdr(relative, img.rgb, list(img.header) + [
        "SKYLIGHT_PIXEL_UNITS= relative radiance (uncalibrated: response / t)"], view=img.view)
    merged = tmp_path / "merged.exr"       # an uncalibrated merge says so in an EXR attribute
    write_merged(merged, img.rgb, np.zeros(img.rgb.shape[:2], bool), {}, view=img.view)
    nan = tmp_path / "nan.exr"
    bad = img.rgb.copy()
    bad[40, 40] = np.nan
    _write_exr_as_is(nan, bad, img.view)  # skylight's writer refuses NaN: OpenImageIO's
    white = tmp_path / "white.png"
    Image.fromarray(np.full((96, 96), 255, dtype=np.uint8)).save(white)
    out = tmp_path / "out"
    original = good.read_bytes()
    cases = [([str(flat)], "no fisheye"), ([str(relative)], "not calibrated"),
             ([str(merged)], "not calibrated"), ([str(nan)], "NaN"),
             ([str(good), "--mask", str(white)], "masked"),
             ([str(good), "--out", str(good)], "input"),
             ([str(good), "--sun", "40"], "ALT,AZ"),
             ([str(good), "--sun-mask", "nan"], "sun mask")]
    for argv, words in cases:
        status, stdout, err = _run(["fit-sky", *argv, "--out", str(out)] if "--out" not in argv
                                   else ["fit-sky", *argv], capsys)
        assert status == 2, argv
        assert len(err.strip().splitlines()) == 1 and words in err, (argv, err)
        assert stdout == ""
        assert not out.exists()
    assert good.read_bytes() == original          # the input untouched
