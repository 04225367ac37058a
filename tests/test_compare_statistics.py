"""``skylight compare`` without Blender: Table 1 of known pictures against numpy on the pixels
as Radiance's pvalue decodes them, regions from masks and rectangles against hand-made masks,
the figures and files, and the bad inputs that are one-line errors."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from skylight_addon.core.compare.regions import (mask_region, outline, parse_region_specs,
                                                 rectangle_region)
from skylight_addon.core.compare.report import CompareOptions, compare_pictures
from skylight_addon.core.compare.table import ROWS
from skylight_addon.core.constants import K_LM_PER_W, LUMINANCE_WEIGHTS
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.fisheye import FisheyeModel, Projection, fisheye_header_line
from skylight_addon.core.imageio import write_hdr

ROOT = Path(__file__).resolve().parent.parent
W, H = 96, 72
CX, CY, R = 49.3, 35.2, 33.0
MODEL = FisheyeModel(W, H, Projection("equidistant", 180), cx=CX, cy=CY, rx=R, ry=R,
                     axis=(-1.0, 0.0, 0.0), up_hint=(0.0, 0.0, 1.0))


def _circle():
    """The image circle by hand: pixel centres within R of the centre."""
    j, i = np.mgrid[0:H, 0:W] + 0.5
    return np.hypot(i - CX, j - CY) <= R


def _picture(path, seed, scale=1.0):
    """A coloured picture of log-normal luminance inside the circle (0 outside), with the
    circle's FISHEYE= line; returns the path."""
    rng = np.random.default_rng(seed)
    rgb = rng.lognormal(0.0, 1.5, (H, W, 3)) * scale
    rgb[~_circle()] = 0.0
    write_hdr(path, rgb.astype(np.float32), [fisheye_header_line(MODEL, (4.2, 2.2, 1.2))])
    return path


def _pvalue_luminance(path):
    """Luminance [cd/m2] of a picture as Radiance's pvalue decodes its pixels (float RGB, the
    exposure undone), with the Rec.709 weights of a picture without PRIMARIES=."""
    import pyradiance

    tool = Path(pyradiance.__file__).parent / "bin" / "pvalue"
    raw = subprocess.run([str(tool), "-h", "-H", "-o", "-df", str(path)], capture_output=True,
                         check=True).stdout
    rgb = np.frombuffer(raw, dtype=np.float32).reshape(H, W, 3).astype(np.float64)
    return K_LM_PER_W * rgb @ np.asarray(LUMINANCE_WEIGHTS)


def _numpy_statistics(values):
    return {"min_cd_m2": np.min(values), "max_cd_m2": np.max(values),
            "mean_cd_m2": np.mean(values), "median_cd_m2": np.median(values),
            "std_cd_m2": np.std(values)}


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    pytest.importorskip("pyradiance")
    folder = tmp_path_factory.mktemp("compare")
    captured = _picture(folder / "captured.hdr", 1)
    renders = [_picture(folder / "ibl.hdr", 2, 0.9), _picture(folder / "cie.hdr", 3, 2.0)]
    desk = np.zeros((H, W), dtype=np.uint8)
    j, i = np.mgrid[0:H, 0:W]
    desk[(j > 40) & (j < 55) & (i > 2 * (55 - j)) & (i < 80)] = 255   # a hand-made trapezoid
    Image.fromarray(desk).save(folder / "desk.png")
    regions = [mask_region("desk", folder / "desk.png", (H, W)),
               rectangle_region("window", (60, 20, 25.5, 18), (H, W))]
    result = compare_pictures(captured, renders, folder / "out", regions,
                              CompareOptions(labels=("HDR", "IBL", "CIE")))
    masks = {"image circle": _circle(), "desk": _circle() & (desk > 0),
             "window": _circle() & np.pad(np.ones((18, 26), bool), ((20, H - 38), (60, W - 86)))}
    return folder, result, [captured] + renders, masks


def test_table_one_is_numpy_on_the_pixels_radiance_decodes(compared):
    """Every statistic of Table 1 (minimum, maximum, mean, median, standard deviation) of every
    picture over the image circle and each region equals numpy's on the pixels as pvalue
    decodes them, over the hand-made masks (1e-6), and the pixel counts are the masks'."""
    folder, result, paths, masks = compared
    table = json.loads((folder / "out" / "table1.json").read_text())
    columns = {(c["picture"], c["region"]): c for c in table["columns"]}
    assert table["rows"] == [name for _, name in ROWS] == ["Minimum", "Maximum", "Mean",
                                                           "Median", "Std"]
    for label, path in zip(("HDR", "IBL", "CIE"), paths):
        luminance = _pvalue_luminance(path)
        for region, mask in masks.items():
            column = columns[(label, region)]
            expected = _numpy_statistics(luminance[mask])
            for key, value in expected.items():
                assert column[key] == pytest.approx(value, rel=1e-6), (label, region, key)
            assert column["pixels"] == mask.sum()


def test_table_csv_and_png_hold_the_same_table(compared):
    """table1.csv has the paper's rows, a column per picture and region, the JSON's values
    (to 6 figures) after its '#' lines; the PNG and the other figures exist and record K."""
    folder, result, _, _ = compared
    out = folder / "out"
    lines = (out / "table1.csv").read_text().splitlines()
    comments = [ln for ln in lines if ln.startswith("#")]
    assert any("K_lm_per_W: 179" in ln for ln in comments)
    body = [ln.split(",") for ln in lines if not ln.startswith("#")]
    assert body[0][1:4] == ["HDR", "IBL", "CIE"] and "HDR: desk" in body[0]
    assert [row[0] for row in body[1:6]] == ["Minimum", "Maximum", "Mean", "Median", "Std"]
    table = json.loads((out / "table1.json").read_text())
    mean_hdr = next(c for c in table["columns"] if (c["picture"], c["region"]) == (
        "HDR", "image circle"))["mean_cd_m2"]
    assert float(body[3][1]) == pytest.approx(mean_hdr, rel=1e-5)
    for name in ("table1.png", "falsecolor.png", "ratio.png", "distributions.png",
                 "regions.png"):
        record = json.loads(Image.open(out / name).text["skylight"])
        assert record["K_lm_per_W"] == 179.0 and len(record["inputs"]) == 3


def test_region_means_ratios_and_illuminance(compared):
    """The regions' means are Table 1's, their ratios the means' ratios (the renders are the
    captured picture's pattern scaled by 0.9 and 2, so near those), and the illuminance at the
    lens is the seed paper's Eq. 1 by numpy over the exact pixel moments."""
    folder, result, paths, masks = compared
    summary = result["summary"]
    for region in masks:
        row = summary["region_means_cd_m2"][region]
        for label in ("IBL", "CIE"):
            assert summary["ratio_of_means"][region][label] == pytest.approx(
                row[label] / row["HDR"], rel=1e-12)
    csv_rows = [ln.split(",") for ln in (folder / "out" / "regions.csv").read_text().splitlines()
                if not ln.startswith("#")]
    assert [r[0] for r in csv_rows[1:]] == ["image circle", "desk", "window"]
    _, moment = MODEL.geometry()
    for label, path in zip(("HDR", "IBL", "CIE"), paths):
        lum = _pvalue_luminance(path)
        expected = float(np.sum(lum * np.clip(moment @ np.array([-1.0, 0, 0]), 0, None)))
        assert summary["illuminance_at_lens_lux"][label] == pytest.approx(expected, rel=1e-6)


def test_masks_and_rectangles_against_hand_made_ones(tmp_path):
    """A rectangle is the pixels whose centres lie in it (numpy slices); a PNG's white pixels
    and an RGBA PNG's opaque ones are the region; a folder gives one region per PNG, named by
    its file; the outline is the region's pixels next to others."""
    rect = rectangle_region("r", (10, 5, 7, 3), (H, W)).mask
    expected = np.zeros((H, W), bool)
    expected[5:8, 10:17] = True
    np.testing.assert_array_equal(rect, expected)
    half = rectangle_region("h", (10.5, 5.5, 2, 2), (H, W)).mask   # [10.5, 12.5) x [5.5, 7.5)
    assert np.argwhere(half).tolist() == [[5, 10], [5, 11], [6, 10], [6, 11]]
    grey = np.zeros((H, W), np.uint8)
    grey[30:40, 20:25] = 200
    Image.fromarray(grey).save(tmp_path / "a.png")
    alpha = np.zeros((H, W, 4), np.uint8)
    alpha[1:3, 4:9, 3] = 255
    Image.fromarray(alpha, "RGBA").save(tmp_path / "b.png")
    np.testing.assert_array_equal(mask_region("a", tmp_path / "a.png", (H, W)).mask, grey > 0)
    np.testing.assert_array_equal(mask_region("b", tmp_path / "b.png", (H, W)).mask,
                                  alpha[..., 3] > 0)
    specs = parse_region_specs([str(tmp_path), "w=1,2,3,4", "walls=west_wall+other_walls"])
    assert [(s.name, s.kind) for s in specs] == [("a", "mask"), ("b", "mask"),
                                                 ("w", "rectangle"), ("walls", "objects")]
    assert specs[-1].value == ("west_wall", "other_walls")
    ring = outline(expected)
    assert ring.sum() == 2 * 7 + 2 * 1 and not ring[6, 11]


@pytest.mark.parametrize("make, message", [
    (lambda d: ["--labels", "A,B,C"], "labels for 2 pictures"),
    (lambda d: ["--regions", f"x={d / 'missing.png'}"], "does not exist"),
    (lambda d: ["--regions", "x=0,0,2,2"], "no pixel inside the image circle"),
    (lambda d: ["--regions", "desk"], "--blend"),
    (lambda d: ["--regions", "a=1,1,2,2", "a=3,3,2,2"], "two regions are named"),
    (lambda d: ["--falsecolor-range", "0,100"], "MIN > 0"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, make, message):
    """Exit status 2, one error line on stderr (after any progress lines) saying what to do,
    no traceback, no outputs."""
    captured = _picture(tmp_path / "c.hdr", 1)
    render = _picture(tmp_path / "s.hdr", 2)
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), "compare",
                          str(captured), str(render), "--out", str(tmp_path / "out"),
                          *make(tmp_path)], capture_output=True, text=True)
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert message in lines[-1] and lines[-1].startswith("skylight compare: error:"), run.stderr
    assert all(line.startswith("[") for line in lines[:-1]), run.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_pictures_of_other_sizes_are_refused(tmp_path):
    """A render of another size than the captured picture is an error naming --match."""
    captured = _picture(tmp_path / "c.hdr", 1)
    small = tmp_path / "small.hdr"
    write_hdr(small, np.ones((10, 12, 3), np.float32), [])
    with pytest.raises(SkylightError, match="--match"):
        compare_pictures(captured, [small], tmp_path / "out")


@pytest.mark.parametrize("args, message", [
    (["--camera-position", "1,2,3"], "give --match PHOTO"),
    (["--match", "photo.hdr", "--resolution", "64x64"], "leave out --camera-projection"),
    (["--match", "photo.hdr,lux=5000"], "not a lens option"),
    (["--match", "photo.hdr", "--camera-position", "1,2"], "three numbers"),
])
def test_render_match_arguments_are_checked_first(tmp_path, args, message):
    """skylight render's matching options are refused before Blender loads: one line, exit 2."""
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), "render",
                          "--out", str(tmp_path / "out"), *args], capture_output=True,
                         text=True)
    assert run.returncode == 2 and message in run.stderr, run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and not (tmp_path / "out").exists()
