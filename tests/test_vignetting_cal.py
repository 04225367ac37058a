"""Vignetting from other tools' files: Radiance .cal files as pcomb applies them, and tables.

Compared with: Radiance's pcomb (pyradiance) evaluating the same .cal text on a picture; the
analytic fall-off a table or a .cal describes, mapped through the projections' r(theta); a
uniform sky seen through a known fall-off, flat again after the merge's correction.
"""

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from skylight_addon.cli import main as cli_main
from skylight_addon.core import calc
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.fisheye import FisheyeModel, Projection
from skylight_addon.core.hdr.vignetting import VignettingPicture, load_vignetting
from skylight_addon.core.imageio import read_hdr, write_hdr

#: A pcomb vignetting correction as an hdrgen-based pipeline writes it: the radius from the
#: picture's centre, 1 at its inscribed circle (a 180-degree equidistant picture), and a
#: polynomial fall-off V(r) whose inverse multiplies each channel.
PIPELINE_CAL = """{ vignetting correction, f/5.6 }
xc : xres/2; yc : yres/2;
sq(v) : v*v;
r = sqrt(sq(x + .5 - xc) + sq(y + .5 - yc)) / xc;
fall = 1 - 0.08*r^2 - 0.21*r^4 + 0.02*r^6;
corr = if(1 - r, 1/fall, 1);
ro = ri(1)*corr; go = gi(1)*corr; bo = bi(1)*corr*1.02;
"""


def _fall(r):
    return 1 - 0.08 * r ** 2 - 0.21 * r ** 4 + 0.02 * r ** 6


#: A pixel value RGBE holds exactly as Radiance decodes it, (128 + 0.5) / 128.
UNIT = 128.5 / 128


def _pcomb(tmp_path, text, size):
    """pcomb -f FILE on a uniform picture of size x size whose pixels pcomb reads as UNIT: its
    ro, go, bo divided by UNIT [-]."""
    pyradiance = pytest.importorskip("pyradiance")
    bin_dir = Path(pyradiance.__file__).parent / "bin"
    ones = tmp_path / "ones.hdr"
    write_hdr(ones, np.full((size, size, 3), UNIT, np.float32), overwrite=True)
    cal = tmp_path / "v.cal"
    cal.write_text(text)
    out = tmp_path / "pcomb.hdr"
    with open(out, "wb") as handle:
        subprocess.run([str(bin_dir / "pcomb"), "-f", str(cal), str(ones)], stdout=handle,
                       check=True)
    return read_hdr(out).rgb / UNIT


def test_calc_expressions_match_pcomb(tmp_path):
    """Radiance's calc rules as pcomb evaluates them, per pixel of a 12 x 8 picture: ^ right-
    associative, unary minus above ^, if (positive test), select, min/max, a user function,
    constants with ':', nested comments, PI, and pcomb's x (from the left), y (from the bottom),
    xres, yres. Within RGBE's rounding (0.4 %)."""
    expressions = ["2^3^2/256 + x", "-2^2 + y*3", "if(x - 5.5, sqrt(x), exp(-y))",
                   "select(2, 7, 3 + x/2, 9)", "max(x, y, 4) - min(x/2, 3)", "f(x, y) + PI",
                   "k*x + xres - yres { a { nested } comment }", "atan2(y + 1, x + 1)*log10(100)",
                   "floor(x/3) + ceil(y/3) + acos(.5)"]
    for text in expressions:
        definitions = f"f(a, b) : a*b + 1;\nk : 3;\nv = {text};\nro = v; go = v; bo = v;\n"
        theirs = _pcomb(tmp_path, definitions, 12)[:8] * UNIT
        x, y = np.meshgrid(np.arange(12.0), 11.0 - np.arange(12.0))
        ev = calc.Evaluator(calc.parse(definitions), {"x": x, "y": y, "xres": 12.0,
                                                      "yres": 12.0})
        ours = np.broadcast_to(ev.value("ro"), x.shape)[:8]
        np.testing.assert_allclose(ours, theirs[..., 0], rtol=5e-3, atol=1e-3, err_msg=text)


def test_cal_vignetting_equals_pcomb_on_its_own_picture(tmp_path):
    """The pipeline's .cal read as a vignetting correction for frames in the very picture it was
    written for (square, equidistant 180, circle inscribed): each pixel's filter, per channel,
    is what pcomb makes of a unit picture, within RGBE's rounding (half a mantissa step, 0.4 %)."""
    size = 48
    theirs = _pcomb(tmp_path, PIPELINE_CAL, size)
    (tmp_path / "vig.cal").write_text(PIPELINE_CAL)
    vig = load_vignetting(tmp_path / "vig.cal", picture=VignettingPicture("equidistant", 180, size))
    model = FisheyeModel(size, size, Projection("equidistant", 180.0))
    ours = vig.gain_rows(5.6, model, 0, size)
    inside = model.inside_mask()
    np.testing.assert_allclose(ours[inside], theirs[inside], rtol=4e-3)
    assert not vig.notes  # the picture was given: nothing assumed


def test_cal_in_equidistant_picture_applied_to_an_equisolid_wide_frame(tmp_path):
    """Frames of a 186-degree equisolid lens in a wide frame, with the .cal written for the
    equidistant picture an hdrgen-based pipeline crops to the lens's circle: with nothing given
    the picture has the lens's own 186-degree field, so a pixel at angle theta from the axis
    gets 1 / V(r) with r = theta / 93 degrees (analytic, the .cal's own formula); with
    --vignetting-fov 180 given, r = theta / 90, held just inside its circle beyond 90 degrees.
    What was assumed is said in a note and recorded."""
    (tmp_path / "vig.cal").write_text(PIPELINE_CAL)
    model = FisheyeModel(300, 200, Projection("equisolid", 186.0), cx=151.0, cy=99.0, rx=95.0,
                         ry=95.0)
    theta = model.angle_from_axis_deg()
    inside = np.isfinite(theta)
    for picture, half_field in ((None, 93.0), (VignettingPicture("equidistant", 180.0), 90.0)):
        vig = load_vignetting(tmp_path / "vig.cal", picture=picture)
        gain = vig.gain_rows(5.6, model, 0, 200)
        r = np.minimum(np.where(inside, theta, 0) / half_field, 1.0 - 1e-9)
        expected = 1.0 / _fall(r)
        np.testing.assert_allclose(gain[inside, 0], expected[inside], rtol=2e-3)
        np.testing.assert_allclose(gain[inside, 2], 1.02 * expected[inside], rtol=2e-3)
        assert np.all(gain[~inside] == 1.0)
        assert vig.describe()["picture"]["fov_deg"] == 2 * half_field
    default = load_vignetting(tmp_path / "vig.cal")
    assert len(default.notes) == 1 and "the lens's own field of view" in default.notes[0]
    default.gain_rows(5.6, model, 0, 8)
    assert default.describe()["picture"]["assumed"] == [
        "equidistant projection", "the lens's own 186-degree field of view (the merge's lens)"]


def test_tables_of_radii_and_corrections_equal_the_angle_pairs(tmp_path):
    """A table of r (in the 180-degree equidistant picture) and correction 1 / V, and a table of
    angles and V separated by spaces, both give the fall-off V(theta = 90 r) (analytic, a
    quartic the fit recovers to 1e-6)."""
    def fall(a):
        return 1 - 0.08 * a ** 2 - 0.19 * a ** 4

    r = np.linspace(0.0, 1.0, 19)
    table = tmp_path / "vig.csv"
    table.write_text("r,correction\n" + "".join(f"{a:.6f},{1 / fall(a):.10f}\n" for a in r))
    from_table = load_vignetting(table, picture=VignettingPicture("equidistant", 180.0))
    spaced = tmp_path / "vig.txt"
    spaced.write_text("angle_deg relative_luminance\n"
                      + "".join(f"{90 * a:.6f} {fall(a):.10f}\n" for a in r))
    from_angles = load_vignetting(spaced)
    theta = np.linspace(0.0, 90.0, 50)
    for vig in (from_table, from_angles):
        np.testing.assert_allclose(1.0 / vig.filter(8.0, theta), fall(theta / 90.0), rtol=1e-6)
    assert not from_table.notes
    assumed = load_vignetting(table)
    assert len(assumed.notes) == 1 and "assumed" in assumed.notes[0]


def test_merge_with_a_cal_flattens_a_vignetted_sky(tmp_path, capsys):
    """A uniform sky photographed through V(r) in a square 180-degree equidistant picture,
    merged with --vignetting vig.cal: flat inside the circle within 2 % (8-bit JPEG codes), and
    the record names the file and its picture."""
    import OpenImageIO as oiio

    size = 96
    model = FisheyeModel(size, size, Projection("equidistant", 180.0))
    theta = model.angle_from_axis_deg()
    inside = np.isfinite(theta)
    seen = np.where(inside, _fall(np.where(inside, theta, 0) / 90.0), 0.0)
    paths = []
    for k, t in enumerate((1 / 400, 1 / 100, 1 / 25)):
        x = np.clip(5.0 * t * seen, 0, 1)[..., None] * np.array([1.0, 1.0, 1 / 1.02])
        codes = np.round(255 * x ** (1 / 2.2)).astype(np.uint8)
        path = tmp_path / f"sky{k}.jpg"
        spec = oiio.ImageSpec(size, size, 3, "uint8")
        spec.attribute("ExposureTime", t)
        spec.attribute("FNumber", 5.6)
        spec.attribute("Exif:PhotographicSensitivity", 100)
        spec.attribute("Compression", "jpeg:100")
        out = oiio.ImageOutput.create(str(path))
        out.open(str(path), spec)
        out.write_image(codes)
        out.close()
        paths.append(path)
    (tmp_path / "vig.cal").write_text(PIPELINE_CAL)
    z = np.arange(256) / 255.0
    rsp = tmp_path / "gamma.rsp"
    rsp.write_text(" ".join(["6"] + [f"{c:.10g}" for c in np.polyfit(z, z ** 2.2, 6)]) + "\n"
                   * 1)
    rsp.write_text(rsp.read_text() * 3)
    out = tmp_path / "sky.hdr"
    status = cli_main(["merge", *map(str, paths), "--profile", str(rsp), "--vignetting",
                       str(tmp_path / "vig.cal"), "--vignetting-projection", "equidistant",
                       "--vignetting-fov", "180", "--projection", "equidistant", "--centre",
                       f"{size / 2},{size / 2}", "--radius", str(size / 2), "--out", str(out)])
    assert status == 0, capsys.readouterr().err
    rgb = read_hdr(out).rgb
    ok = inside & (theta < 85)
    for c in range(3):
        level = np.median(rgb[ok, c])
        assert np.percentile(np.abs(rgb[ok, c] / level - 1), 95) < 0.02
    record = json.loads((tmp_path / "sky.merge.json").read_text())
    assert record["vignetting"]["source"] == "vig.cal"
    assert record["vignetting"]["picture"]["projection"] == "equidistant"


@pytest.mark.parametrize("text, message", [
    ("ro = ri(2); go = gi(1); bo = bi(1);", "input 2"),
    ("ro = ri(1, 1, 0); go = gi(1); bo = bi(1);", "neighbouring pixel"),
    ("ro = ri(1)*ri(1); go = gi(1); bo = bi(1);", "not proportional"),
    ("ro = ri(1)*k; go = gi(1); bo = bi(1);", "k is not defined"),
    ("ro = ri(1)*system(1); go = gi(1); bo = bi(1);", r"system\(\) is not a function"),
    ("ro = ri(1); go = gi(1);", "defines no bo"),
    ("ro = ri(1) *; go = gi(1); bo = bi(1);", "line 1"),
    ("{ never closed\nro = ri(1);", "never closed"),
    ("a = b; b = a; ro = ri(1)*a; go = gi(1); bo = bi(1);", "defined through itself"),
])
def test_bad_cal_files_are_refused_in_one_line(tmp_path, text, message):
    """Files that are not a per-pixel linear correction, or not the calc language, are refused
    with one line naming the problem (nothing of the file is executed)."""
    path = tmp_path / "bad.cal"
    path.write_text(text)
    model = FisheyeModel(16, 16, Projection("equidistant", 180.0))
    with pytest.raises(SkylightError, match=message) as caught:
        load_vignetting(path).gain_rows(5.6, model, 0, 16)
    assert "\n" not in str(caught.value)
