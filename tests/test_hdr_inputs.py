"""Bracket input: EXIF, exposure lists, response files, and bad input through ``skylight merge``.

EXIF values are compared with those published for the real frames (shared/data/SOURCES.md);
relative exposures with t * ISO / N^2 * T; .rsp tables with the polynomial evaluated directly;
bad input with the file and problem it must name, with no output left and inputs unchanged.
"""

import glob
import hashlib

import numpy as np
import pytest

from skylight_addon.cli import main as cli_main
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.hdr import response as resp
from skylight_addon.core.hdr.frames import load_bracket, read_exposure_list
from skylight_addon.core.hdr.merge import merge_bracket


def _write(path, codes, exposure=None, f_number=None, iso=None):
    import OpenImageIO as oiio

    codes = np.ascontiguousarray(codes)
    spec = oiio.ImageSpec(codes.shape[1], codes.shape[0], 3,
                          "uint8" if codes.dtype == np.uint8 else "uint16")
    if exposure is not None:
        spec.attribute("ExposureTime", float(exposure))
    if f_number is not None:
        spec.attribute("FNumber", float(f_number))
    if iso is not None:
        spec.attribute("Exif:PhotographicSensitivity", int(iso))
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), spec)
    assert out.write_image(codes)
    out.close()
    return path


def _ramp_frames(folder, times, size=(24, 32), suffix=".tif", bits=8, exif=True, prefix="f"):
    """Frames of a horizontal radiance ramp at exposure ``times`` [s] through a gamma response."""
    full = (1 << bits) - 1
    x = np.logspace(-2, 1, size[1])[None, :, None] * np.ones((size[0], 1, 3))
    paths = []
    for j, t in enumerate(times):
        codes = np.round(full * np.clip(x * t, 0, 1) ** (1 / 2.2))
        codes = codes.astype(np.uint8 if bits == 8 else np.uint16)
        if exif:
            paths.append(_write(folder / f"{prefix}{j}{suffix}", codes, t, 4.0, 100))
        else:
            paths.append(_write(folder / f"{prefix}{j}{suffix}", codes))
    return paths


def _frobisher(shared_data):
    return sorted(glob.glob(str(shared_data / "brackets/frobisher_001/*.jpg")))


def test_exif_of_real_frames_and_relative_exposure(shared_data):
    """frobisher_001 EXIF as published (1/8, 1, 8 s; f/8; ISO 100; EOS 5D Mark II) and
    H = t * ISO / 100 / N^2."""
    bracket = load_bracket(_frobisher(shared_data))
    assert [f.exposure_time_s for f in bracket.frames] == pytest.approx([0.125, 1.0, 8.0])
    assert {f.f_number for f in bracket.frames} == {8.0}
    assert {f.iso for f in bracket.frames} == {100.0}
    assert bracket.frames[0].camera == "Canon EOS 5D Mark II"
    assert bracket.frames[1].relative_exposure == pytest.approx(1.0 * 100 / 100 / 64)


def test_nd_filter_scales_relative_exposure_of_its_aperture_only(tmp_path):
    """T_nd applies to the frames at the filter's f-number: H = t * S / 100 / N^2 * T."""
    a = _write(tmp_path / "a.tif", np.full((8, 8, 3), 90, np.uint8), 1 / 30, 4.0, 100)
    b = _write(tmp_path / "b.tif", np.full((8, 8, 3), 90, np.uint8), 1 / 30, 16.0, 100)
    bracket = load_bracket([a, b], nd_transmittance=1e-3, nd_f_number=16.0)
    h = {f.f_number: f.relative_exposure for f in bracket.frames}
    assert h[4.0] == pytest.approx(1 / 30 / 16)
    assert h[16.0] == pytest.approx(1 / 30 / 256 * 1e-3)


def test_exif_wins_over_list_and_mismatch_is_reported(shared_data, tmp_path):
    """A list that gives IMG_2601 2 s where EXIF says 1 s: EXIF is used and the mismatch noted."""
    listing = tmp_path / "list.txt"
    listing.write_text("IMG_2600.jpg 1/8\nIMG_2601.jpg 2\nIMG_2602.jpg 8 8 100\n")
    bracket = load_bracket(_frobisher(shared_data), listing)
    assert [f.exposure_time_s for f in bracket.frames] == pytest.approx([0.125, 1.0, 8.0])
    assert len(bracket.notes) == 1 and "IMG_2601.jpg" in bracket.notes[0] and "EXIF" in bracket.notes[0]


def test_list_supplies_missing_exposures(shared_data):
    """Memorial PNGs have no EXIF: exposure_time.txt (one time per line, file-name order) gives
    memorial00 = 1/1024 s ... memorial15 = 32 s."""
    base = shared_data / "brackets/debevec_memorial"
    parsed = read_exposure_list(base / "exposure_time.txt")
    assert parsed["in_order"][0] == pytest.approx(1 / 1024) and parsed["in_order"][-1] == 32.0
    bracket = load_bracket(sorted(glob.glob(str(base / "*.png"))), base / "exposure_time.txt")
    assert [f.path.name for f in bracket.frames][-1] == "memorial15.png"


def test_rsp_file_is_the_polynomial(tmp_path):
    """An hdrgen .rsp (order, coefficients from the highest power, f(1) = 1): the table is
    ln f(z / 255) of each line's polynomial (rounded coefficients renormalised to f(1) = 1)."""
    lines = ["4 2.4836 -2.5791 1.0083 0.0852 0.0019", "3 0.6 0.3 0.09 0.01", "2 0.7 0.28 0.02"]
    path = tmp_path / "cam.rsp"
    path.write_text("\n".join(lines) + "\n")
    r = resp.read_rsp(path)
    x = np.arange(256) / 255.0
    for c, line in enumerate(lines):
        coeffs = [float(v) for v in line.split()[1:]]
        f = np.polyval(coeffs, x)
        ok = f > 0
        np.testing.assert_allclose(r.log_response[ok, c], np.log(f[ok] / np.polyval(coeffs, 1.0)),
                                   atol=1e-12)
    assert r.log_response[-1] == pytest.approx([0.0, 0.0, 0.0], abs=1e-9)


@pytest.mark.slow
def test_profile_saved_and_reused_gives_the_same_merge(shared_data, tmp_path):
    """A recovered response saved as a camera profile (camera, lens, method, time, per-channel
    table) and reused for the same bracket merges to the same picture as the recovered one."""
    bracket = load_bracket(_frobisher(shared_data))
    recovered = resp.recover_response(bracket, "debevec")
    path = recovered.save(tmp_path / "5d.json")
    data = path.read_text()
    for key in ('"camera": "Canon EOS 5D Mark II"', '"method": "debevec1997"', '"created"',
                '"lens"', '"red"', '"green"', '"blue"'):
        assert key in data
    loaded = resp.load_response(path)
    a = merge_bracket(bracket, recovered).rgb
    b = merge_bracket(bracket, loaded).rgb
    np.testing.assert_allclose(a, b, rtol=1e-5)


def _cli(args):
    return cli_main(["merge", *map(str, args)])


def _digest(paths):
    return {str(p): hashlib.sha256(open(p, "rb").read()).hexdigest() for p in paths}


@pytest.mark.parametrize("case", ["single", "mixed_size", "duplicate", "unordered", "no_exposure",
                                  "saturated", "black", "truncated", "not_an_image",
                                  "missing_vignetting", "negative_reading"])
def test_bad_input_names_the_file_and_leaves_nothing(tmp_path, capsys, case):
    """Each bad bracket: exit status 2, a one-line message naming the file and the problem, no
    output file, the inputs byte for byte unchanged."""
    d = tmp_path / "in"
    d.mkdir()
    paths = _ramp_frames(d, [1 / 100, 1 / 25, 1 / 6])
    extra = []
    expect = None
    if case == "single":
        paths, expect = paths[:1], "at least two exposures"
    elif case == "mixed_size":
        paths[1] = _write(d / "f1.tif", np.full((20, 32, 3), 100, np.uint8), 1 / 25, 4.0, 100)
        expect = "f1.tif"
    elif case == "duplicate":
        paths.append(_write(d / "f3.tif", np.full((24, 32, 3), 100, np.uint8), 1 / 25, 4.0, 100))
        expect = "same exposure"
    elif case == "unordered":
        paths = _ramp_frames(d, [1 / 100, 1 / 25, 1 / 6], exif=False, prefix="g")
        listing = d / "list.txt"
        listing.write_text("g0.tif 1/6\ng1.tif 1/25\ng2.tif 1/100\n")
        extra, expect = ["--exposures", listing], "out of order"
    elif case == "no_exposure":
        paths = [_write(d / f"n{j}.png", np.full((24, 32, 3), 60 * j + 10, np.uint8)) for j in range(3)]
        expect = "no exposure time"
    elif case == "saturated":
        paths = [_write(d / f"s{j}.tif", np.full((24, 32, 3), 255, np.uint8), t, 4.0, 100)
                 for j, t in enumerate([1 / 100, 1 / 25])]
        expect = "saturated"
    elif case == "black":
        paths = [_write(d / f"b{j}.tif", np.zeros((24, 32, 3), np.uint8), t, 4.0, 100)
                 for j, t in enumerate([1 / 100, 1 / 25])]
        expect = "saturated or black"
    elif case == "truncated":
        big = _write(d / "big.jpg", (np.random.default_rng(0).random((64, 64, 3)) * 255).astype(np.uint8),
                     1 / 25, 4.0, 100)
        data = big.read_bytes()
        big.write_bytes(data[: len(data) // 2])
        paths = [paths[0], big]
        expect = "big.jpg"
    elif case == "not_an_image":
        bad = d / "notes.jpg"
        bad.write_text("not a picture")
        paths = [paths[0], bad]
        expect = "notes.jpg"
    elif case == "missing_vignetting":
        extra, expect = ["--vignetting", d / "lens.json"], "lens.json not found"
    elif case == "negative_reading":
        extra, expect = ["--calibrate-lux", "-5"], "meter reading (in lx) -5.0: give a positive"
    before = _digest(list(d.iterdir()))
    out = tmp_path / "out" / "sky.hdr"
    out.parent.mkdir()
    status = _cli([*paths, *extra, "--recover", "--out", out])
    err = capsys.readouterr().err
    assert status == 2
    assert err.count("\n") == 1 and expect in err, err
    assert list(out.parent.iterdir()) == []
    assert _digest(list(d.iterdir())) == before


def test_sixteen_bit_tiff_bracket_merges_to_the_ramp(tmp_path):
    """16-bit TIFF frames of a known ramp through a gamma-2.2 response, merged with that response
    (a camera profile table): within 1 % of the ramp where it is covered."""
    times = [1 / 100, 1 / 25, 1 / 6, 2 / 3]
    paths = _ramp_frames(tmp_path, times, bits=16)
    bracket = load_bracket(paths)
    assert bracket.bit_depth == 16
    z = np.arange(256) / 255.0
    g = np.log(np.maximum(z, 1e-4) ** 2.2)
    merged = merge_bracket(bracket, resp.ResponseCurve(np.stack([g, g, g], 1), "gamma"))
    radiance = np.logspace(-2, 1, 32)
    truth = radiance * 4.0 ** 2  # x / H with H = t * 100 / 100 / N^2, N = 4
    row = merged.rgb[0, :, 1]
    covered = (radiance * max(times) > 0.02) & (radiance * min(times) < 0.9)
    np.testing.assert_allclose(row[covered], truth[covered], rtol=0.01)


def test_sixteen_bit_lookup_is_exact_for_linear_and_power_law_responses():
    """16-bit codes between the 256 table codes: the RAW identity response gives I = z / 65535 and
    a gamma-2.2 table gives (z / 65535)^2.2 (analytic), to 1e-5 from 1 % of full scale, where
    merge weights start (a table interpolated linearly in z was 2 % low there)."""
    z = np.arange(65536) / 65535.0
    ok = z >= 0.01
    linear = resp.linear_response().linear_lut(16).astype(np.float64)
    np.testing.assert_allclose(linear[ok], np.repeat(z[ok, None], 3, 1), rtol=1e-5)
    x = np.arange(256) / 255.0
    g = np.log(np.maximum(x, 1e-4) ** 2.2)
    gamma = resp.ResponseCurve(np.stack([g, g, g], 1), "gamma").linear_lut(16).astype(np.float64)
    np.testing.assert_allclose(gamma[ok], np.repeat(z[ok, None] ** 2.2, 3, 1), rtol=1e-5)


def test_raw_frames_are_read_linearly(monkeypatch, tmp_path):
    """RAW frames go through rawpy with gamma (1, 1), no auto-brightening, 16 bits and the asked
    white balance (libraw subtracts the black level), and merge with an identity response."""
    import rawpy

    calls = []
    h, w = 6, 8
    linear = np.linspace(0, 1, w)[None, :, None] * np.ones((h, 1, 3))

    class FakeRaw:
        def __init__(self, path):
            self.t = {"a.dng": 1 / 100, "b.dng": 1 / 25}[path.split("/")[-1]]
            self.other = rawpy.Other(100.0, self.t, 8.0, 24.0, 0, 0, "")
            self.sizes = type("S", (), {"width": w, "height": h, "flip": 0})()
            self.lens = type("L", (), {"model": "test lens"})()

        def postprocess(self, **kw):
            calls.append(kw)
            return np.round(65535 * np.clip(linear * self.t * 20, 0, 1)).astype(np.uint16)

        def __enter__(self):
            return self

        def __exit__(self, *a):
            return False

    monkeypatch.setattr(rawpy, "imread", lambda p: FakeRaw(p))
    for name in ("a.dng", "b.dng"):
        (tmp_path / name).write_bytes(b"raw")
    bracket = load_bracket([tmp_path / "a.dng", tmp_path / "b.dng"], white_balance="daylight")
    merged = merge_bracket(bracket)
    assert calls and all(c["gamma"] == (1.0, 1.0) and c["no_auto_bright"] and c["output_bps"] == 16
                         and "use_camera_wb" not in c for c in calls)
    truth = linear[0, :, 0] * 20 * 64  # x / H with H = t * 100 / 100 / 8^2
    ok = (linear[0, :, 0] * 20 / 25 > 0.02)
    np.testing.assert_allclose(merged.rgb[0, ok, 0], truth[ok], rtol=0.02)
    with pytest.raises(SkylightError, match="white balance"):
        load_bracket([tmp_path / "a.dng", tmp_path / "b.dng"], white_balance="tungsten")


@pytest.mark.slow
def test_cli_merge_real_bracket_writes_picture_mask_and_record(shared_data, tmp_path, capsys):
    """skylight merge on frobisher_001 with --recover: .hdr with EXPOSURE, PRIMARIES, CAPDATE from
    EXIF (2015:09:19 03:39:20), the mask PNG and the JSON record; a second run refuses to
    overwrite."""
    out = tmp_path / "room.hdr"
    assert _cli([*_frobisher(shared_data), "--recover", "--out", out]) == 0
    head = out.read_bytes()[:2000].split(b"\n\n")[0].decode()
    for key in ("EXPOSURE=", "PRIMARIES=", "CAPDATE= 2015:09:19 03:39:20", "SOFTWARE= skylight"):
        assert key in head
    assert (tmp_path / "room.saturated.png").is_file()
    assert (tmp_path / "room.merge.json").is_file()
    capsys.readouterr()
    assert _cli([*_frobisher(shared_data), "--recover", "--out", out]) == 2
    assert "already exists" in capsys.readouterr().err


def test_saturation_mask_png_carries_the_merge_record(tmp_path):
    """The mask sidecar read back with Pillow: 255 exactly where the given mask is set, and text
    chunks with Software and the merge record (frames, command, K, version)."""
    import json

    from PIL import Image

    from skylight_addon.core.constants import K_LM_PER_W, SKYLIGHT_VERSION
    from skylight_addon.core.hdr.output import write_merged

    rgb = np.full((6, 8, 3), 0.5, np.float32)
    saturated = np.zeros((6, 8), bool)
    saturated[1:3, 4:7] = True
    record = {"frames": [{"file": "a.jpg", "capture_time": "2026-03-21T15:00:00"}]}
    write_merged(tmp_path / "sky.hdr", rgb, saturated, record, command="skylight merge a.jpg")
    image = Image.open(tmp_path / "sky.saturated.png")
    np.testing.assert_array_equal(np.asarray(image), np.where(saturated, 255, 0))
    assert image.text["Software"] == f"skylight {SKYLIGHT_VERSION}"
    chunk = json.loads(image.text["skylight"])
    assert chunk["frames"] == record["frames"] and chunk["command"] == "skylight merge a.jpg"
    assert chunk["K_lm_per_W"] == K_LM_PER_W and chunk["saturation_mask"] == "sky.saturated.png"
