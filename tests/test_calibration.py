"""The one calibration (core.calibration) and its callers, merge and import-hdr.

Compared with analytic values (the overcast sky's horizontal illuminance 7 pi Lz / 9, a uniform
sky's E / pi, a card of known luminance) and with pixel solid angles from an independent 2-D
Gauss-Legendre quadrature of the projection's density, not with the fisheye model's own
Green's-theorem geometry.
"""

import math

import numpy as np
import pytest

from skylight_addon.core import calibration as cal
from skylight_addon.core.constants import K_LM_PER_W, LUMINANCE_WEIGHTS
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.fisheye import FisheyeModel, Projection
from skylight_addon.core.ibl.fisheye_sky import render_sky_fisheye
from tests.test_fisheye import Overcast, _density


def _quadrature_solid_angle(model, row, col, n=24):
    """A pixel's solid angle [sr] by n x n Gauss-Legendre quadrature of the density."""
    x, w = np.polynomial.legendre.leggauss(n)
    a0, a1 = (col - model.cx) / model.rx, (col + 1 - model.cx) / model.rx
    b0, b1 = (model.cy - row - 1) / model.ry, (model.cy - row) / model.ry
    a = (a0 + a1) / 2 + (a1 - a0) / 2 * x
    b = (b0 + b1) / 2 + (b1 - b0) / 2 * x
    dens = _density(model.projection, a[None, :], b[:, None])
    return (w[:, None] * w[None, :] * dens).sum() * (a1 - a0) * (b1 - b0) / 4


def test_illuminance_factor_is_the_measured_over_the_analytic_integral():
    """The factor to a measured illuminance is E_measured / E_image with E_image the overcast
    sky's analytic 7 pi Lz / 9 (to the rendered fisheye's accuracy)."""
    rgb, model, _ = render_sky_fisheye(Overcast(1000.0), 120, "equidistant", supersample=2)
    record = cal.calibrate_to_illuminance(model, rgb, 1.3 * 7 * math.pi * 1000.0 / 9)
    assert record.factor == pytest.approx(1.3, rel=1e-4)
    assert record.method == "illuminance" and record.unit == "lx"
    assert record.as_dict()["K_lm_per_W"] == K_LM_PER_W


def test_uniform_sky_calibrated_to_a_horizontal_reading_gives_e_over_pi():
    """A uniform sky dome calibrated to a horizontal 20000 lx: every pixel's K * Y is E / pi
    (Eq. 2 of the seed paper), to the model's pixel integration; the reading and its time are
    kept."""
    model = FisheyeModel(96, 96, Projection("equidistant", 180.0))
    rgb = np.ones((96, 96, 3), np.float32) * 3.0
    normal = cal.meter_normal(model, "horizontal")
    record = cal.calibrate_to_illuminance(model, rgb, 20000.0, normal, "2026-06-21T12:00Z")
    cal.apply_calibration(rgb, record)
    lum = K_LM_PER_W * (rgb @ np.asarray(LUMINANCE_WEIGHTS))
    assert lum.mean() == pytest.approx(20000.0 / np.pi, rel=1e-3)
    assert record.reading == 20000.0 and record.reading_time == "2026-06-21T12:00Z"


def test_gray_target_mean_is_weighted_by_solid_angle():
    """A target near the edge of an equidistant circle with luminance rising across it: the
    region's luminance is sum(L omega) / sum(omega) with omega from an independent quadrature
    (1e-9), clearly apart from the plain mean (which the solid angles' spread there moves by
    more than 1 %), and the factor makes that weighted mean the reading."""
    model = FisheyeModel(40, 40, Projection("equidistant", 180.0))
    rgb = np.zeros((40, 40, 3))
    x, y, w, h = 2, 14, 8, 12
    values = 10.0 + np.arange(w)[None, :] * 3.0 + np.arange(h)[:, None] * 0.5  # [cd/m2]
    rgb[y:y + h, x:x + w] = (values / K_LM_PER_W)[..., None]
    omega = np.array([[_quadrature_solid_angle(model, r, c) for c in range(x, x + w)]
                      for r in range(y, y + h)])
    weighted = float((values * omega).sum() / omega.sum())
    assert abs(weighted / values.mean() - 1) > 0.01
    assert cal.region_luminance_cd_m2(model, rgb, (x, y, w, h)) == pytest.approx(weighted,
                                                                                rel=1e-9)
    record = cal.calibrate_to_luminance(model, rgb, 250.0, (x, y, w, h), "2026-06-21T12:00Z")
    assert record.factor == pytest.approx(250.0 / weighted, rel=1e-9)
    assert record.details["weighting"] == "solid angle"
    assert record.details["region_xywh"] == [x, y, w, h]


def test_without_a_lens_every_pixel_weighs_the_same():
    """No lens geometry: K * mean Y over the region equals the reading after calibration."""
    rgb = np.random.default_rng(1).random((40, 50, 3)).astype(np.float32)
    record = cal.calibrate_to_luminance(None, rgb, 250.0, (10, 5, 8, 6))
    cal.apply_calibration(rgb, record)
    block = rgb[5:11, 10:18] @ np.asarray(LUMINANCE_WEIGHTS)
    assert K_LM_PER_W * block.mean() == pytest.approx(250.0, rel=1e-6)
    assert record.details["weighting"] == "equal (no lens geometry)"


def test_bad_regions_say_what_is_wrong():
    """Outside the picture (a negative x, which a slice would wrap to the saturated right
    edge), saturated, outside the image circle, or not X,Y,W,H: each error names the problem."""
    rgb = np.ones((40, 50, 3), np.float32)
    saturated = np.zeros((40, 50), bool)
    saturated[:, 40:] = True
    with pytest.raises(SkylightError, match="not inside the 50x40 picture"):
        cal.calibrate_to_luminance(None, rgb, 100.0, (-8, 0, 4, 4), saturated=saturated)
    with pytest.raises(SkylightError, match="saturated in every frame"):
        cal.calibrate_to_luminance(None, rgb, 100.0, (42, 0, 4, 4), saturated=saturated)
    model = FisheyeModel(50, 40, Projection("equidistant", 180.0))
    with pytest.raises(SkylightError, match="outside the image circle"):
        cal.calibrate_to_luminance(model, rgb, 100.0, (0, 0, 2, 2))
    for text in ("10,5,8", "10,5,8,6,1", "a,b,c,d", "10.5,5,8,6"):
        with pytest.raises(SkylightError, match="X,Y,W,H"):
            cal.parse_region(text)
    assert cal.parse_region(" 10,5, 8,6") == (10, 5, 8, 6)
    with pytest.raises(SkylightError, match=r"meter reading \(in cd/m2\) -1.0: give a positive"):
        cal.calibrate_to_luminance(None, rgb, -1.0, (0, 0, 4, 4))


def _fisheye_with_card(tmp_path):
    """An overcast sky dome as a Radiance fisheye (VIEW= header) with a 40 cd/m2 card in it."""
    from skylight_addon.core.imageio import write_hdr

    rgb, model, _ = render_sky_fisheye(Overcast(1000.0), 96, "equidistant", supersample=2)
    rgb = np.array(rgb)
    rgb[40:50, 30:50] = 40.0 / K_LM_PER_W
    path = tmp_path / "sky.hdr"
    write_hdr(path, rgb, view=model.radiance_view())
    return path


def test_import_hdr_gray_target_new_and_old_spellings(tmp_path, capsys):
    """skylight import-hdr --calibrate-luminance 60 --region X,Y,W,H on a 40 cd/m2 card gives
    the factor 1.5 (to RGBE rounding); the old --gray-card ROW0,ROW1,COL0,COL1:60 gives the
    same record and one deprecation line on stderr."""
    import json

    from skylight_addon.cli import main as cli_main

    path = _fisheye_with_card(tmp_path)
    records = []
    for name, argv in (("new", ["--calibrate-luminance", "60", "--region", "30,40,20,10"]),
                       ("old", ["--gray-card", "40,50,30,50:60"])):
        out = tmp_path / name
        out.mkdir()
        assert cli_main(["import-hdr", str(path), "--out", str(out), "--width", "64",
                         *argv]) == 0
        err = capsys.readouterr().err
        assert (err.count("deprecated") == 1) == (name == "old"), err
        records.append(json.loads((out / "import.json").read_text())["calibration"])
    assert records[0]["factor"] == pytest.approx(1.5, rel=1e-2)
    assert records[0] == records[1]
    assert records[0]["details"]["region_xywh"] == [30, 40, 20, 10]


@pytest.mark.parametrize("text, kept", [
    ("", True), ("2026-06-21T12:00-07:00", True), ("2026-06-21T12:00Z", True),
    ("2026-06-21T12:00:00.125+00:00/2026-06-21T12:03:10+00:00", True),
    ("garbage", False), ("2026-06-21T12:00", False),  # no UTC offset
    ("2026-06-21T12:05Z/2026-06-21T12:00Z", False),   # the interval ends before it starts
    ("2026-06-21T12:00Z/2026-06-21T12:01Z/2026-06-21T12:02Z", False), ("2026-13-40T99:00Z", False),
    ("x" * 5000, False),
])
def test_reading_time_is_an_iso_8601_time_or_interval(text, kept):
    """What each calibration records as its reading time, against Python's own ISO 8601 parser
    (``datetime.fromisoformat``, with a UTC offset, START <= END): kept as given, or one
    SkylightError line (the issue's ``merge --reading-time garbage`` was recorded)."""
    import datetime as dt

    def oracle(value):
        try:
            times = [dt.datetime.fromisoformat(part) for part in value.split("/")]
        except ValueError:
            return False
        return (len(times) <= 2 and all(t.utcoffset() is not None for t in times)
                and times == sorted(times))

    assert kept == (text == "" or oracle(text))
    model = FisheyeModel(32, 32, Projection("equidistant", 180.0))
    rgb = np.ones((32, 32, 3), np.float32)
    calls = (lambda: cal.calibrate_by_factor(1.5, text),
             lambda: cal.calibrate_to_illuminance(model, rgb, 1000.0, None, text),
             lambda: cal.calibrate_to_luminance(model, rgb, 100.0, (12, 12, 4, 4), text))
    for call in calls:
        if kept:
            assert call().reading_time == text
        else:
            with pytest.raises(SkylightError) as err:
                call()
            assert "\n" not in str(err.value) and len(str(err.value)) < 300


def test_one_request_one_way():
    """A CalibrationRequest refuses two readings at once, a luminance without its region and a
    factor's source without the factor, each in one line, before any picture is read."""
    for given in ({"lux": 1000.0, "luminance_cd_m2": 50.0, "region": (0, 0, 2, 2)},
                  {"lux": 1000.0, "factor": 1.2}):
        with pytest.raises(SkylightError, match="calibrate one way only"):
            cal.CalibrationRequest(**given)
    with pytest.raises(SkylightError, match="needs the gray target's --region"):
        cal.CalibrationRequest(luminance_cd_m2=50.0)
    with pytest.raises(SkylightError, match="give the factor with --scale"):
        cal.CalibrationRequest(factor_from="hdrgen")
    assert cal.calibrate(None, np.ones((4, 4, 3)), cal.CalibrationRequest()) is None


def test_driver_leaves_clipped_target_pixels_out_of_the_mean():
    """A gray target of 40 cd/m2 with a quarter of its pixels clipped at a lower value (a
    saturated merge's lower bounds): calibrate() with the mask gives reading / 40 (the
    unclipped pixels' mean, by hand), where without the mask the clipped pixels pull the mean
    to 0.75 * 40 + 0.25 * 10 = 32.5 cd/m2; solid-angle weighted, the factor is the reading over
    sum(L omega) / sum(omega) of the unclipped pixels, omega by independent quadrature."""
    rgb = np.ones((40, 50, 3)) * (5.0 / K_LM_PER_W)
    x, y, w, h = 10, 8, 8, 8
    rgb[y:y + h, x:x + w] = 40.0 / K_LM_PER_W
    saturated = np.zeros((40, 50), bool)
    saturated[y:y + 2, x:x + w] = True                 # the top quarter of the target clipped
    rgb[saturated] = 10.0 / K_LM_PER_W
    request = cal.CalibrationRequest(luminance_cd_m2=60.0, region=(x, y, w, h))
    masked = cal.calibrate(None, rgb, request, saturated)
    assert masked.factor == pytest.approx(60.0 / 40.0, rel=1e-12)
    assert masked.details["saturated_pixels_left_out"] == 16
    assert cal.calibrate(None, rgb, request).factor == pytest.approx(60.0 / 32.5, rel=1e-12)
    model = FisheyeModel(50, 40, Projection("equidistant", 180.0))
    rgb[y + 2:y + h, x:x + w] = (40.0 + np.arange(w) * 2.0)[None, :, None] / K_LM_PER_W
    omega = np.array([[_quadrature_solid_angle(model, r, c) for c in range(x, x + w)]
                      for r in range(y + 2, y + h)])
    values = np.broadcast_to(40.0 + np.arange(w) * 2.0, omega.shape)
    weighted = float((values * omega).sum() / omega.sum())
    assert cal.calibrate(model, rgb, request, saturated).factor == pytest.approx(
        60.0 / weighted, rel=1e-9)
    saturated[y:y + h, x:x + w] = True
    with pytest.raises(SkylightError, match="saturated in every frame"):
        cal.calibrate(None, rgb, request, saturated)


def test_driver_counts_clipped_pixels_in_an_illuminance():
    """An overcast sky (7 pi Lz / 9 analytic) with a clipped patch the mask marks: the factor
    to 1.3 times the analytic illuminance stays 1.3 (the clipped pixels stay in Eq. 1: the
    meter saw their light), and the record counts them and warns that the factor is then an
    upper bound."""
    rgb, model, _ = render_sky_fisheye(Overcast(1000.0), 120, "equidistant", supersample=2)
    saturated = np.zeros(rgb.shape[:2], bool)
    saturated[58:62, 58:62] = True
    record = cal.calibrate(model, rgb, cal.CalibrationRequest(
        lux=1.3 * 7 * math.pi * 1000.0 / 9, meter_orientation="horizontal"), saturated)
    assert record.factor == pytest.approx(1.3, rel=1e-4)
    assert record.details["saturated_pixels_in_integral"] == 16
    assert "lower bound" in record.details["warning"]
    assert record.details["meter_orientation"] == "horizontal"


def test_merge_and_import_give_one_factor_for_one_picture_and_request(tmp_path, capsys):
    """A bracket merged without calibration into an EXR, then calibrated to 5000 lx twice: by
    the merge (skylight merge --calibrate-lux 5000) and by the import of the uncalibrated
    picture (skylight import-hdr --calibrate-lux 5000 with its texture at 64 texels): the one
    driver gives the one factor (1e-6, float32 pixels), 5000 lx over the picture's Eq. 1
    illuminance, which the calibrated merge then holds (skylight illuminance, 1e-5)."""
    import json

    from skylight_addon.cli import main as cli_main
    from tests.test_lens_header import _merge, _sky_frames

    paths, rsp = _sky_frames(tmp_path, "equisolid", 186.0)
    lens = ["--projection", "equisolid", "--fov", "186", "--centre", "121.5,79",
            "--radius", "76"]
    bare, calibrated = tmp_path / "bare.exr", tmp_path / "calibrated.exr"
    assert _merge(paths, rsp, bare, *lens) == 0
    assert _merge(paths, rsp, calibrated, *lens, "--calibrate-lux", "5000") == 0
    capsys.readouterr()
    merged = json.loads((tmp_path / "calibrated.merge.json").read_text())["calibration"]
    assert cli_main(["import-hdr", str(bare), "--out", str(tmp_path / "imported"), "--width",
                     "64", "--kind", "sky", "--calibrate-lux", "5000"]) == 0
    imported = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert imported["calibration_factor"] == pytest.approx(merged["factor"], rel=1e-6)
    assert cli_main(["illuminance", str(calibrated), "--direction", "up"]) == 0
    record = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert record["illuminance_lux"] == pytest.approx(5000.0, rel=1e-5)
