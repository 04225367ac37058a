"""Pictures skylight writes, read by the tools its users read them with; factors from hdrgen.

Compared with: OpenCV 4.11 (``cv2.imread``, IMREAD_ANYDEPTH), OpenImageIO, Radiance's getinfo
and pvalue (pyradiance) and Blender (``bpy.data.images.load``) reading the very files skylight
wrote, against the pixels that were written (within RGBE's 1/256 step for .hdr); and, for the
calibration factor of an hdrgen-based pipeline, the scene luminance of synthetic frames exposed
by ISO 2720's meter equation.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from skylight_addon.cli import main as cli_main
from skylight_addon.core.calibration import HDRGEN_METER_K
from skylight_addon.core.constants import K_LM_PER_W, LUMINANCE_WEIGHTS, METER_CALIBRATION_K
from skylight_addon.core.imageio import read_hdr, write_hdr
from skylight_addon.core.imageio.exr import write_exr
from skylight_addon.core.imageio.png import write_png
from skylight_addon.core.imageio.radiance_hdr import MAX_HEADER_LINE_BYTES
from skylight_addon.core.provenance import Provenance

cv2 = pytest.importorskip("cv2")
oiio = pytest.importorskip("OpenImageIO")

H, W = 12, 20


def _pixels(seed=3):
    rng = np.random.default_rng(seed)
    return rng.lognormal(0.0, 2.0, (H, W, 3)).astype(np.float32)


def _radiance_tool(name):
    pyradiance = pytest.importorskip("pyradiance")
    return str(Path(pyradiance.__file__).parent / "bin" / name)


def _long_provenance(frames=18):
    """The record of an 18-frame merge: its command and inputs make lines of hundreds of bytes."""
    inputs = [f"/data/captures/2026-06-21/sky_bracket_{k:02d}_f5.6_1-{2 ** k}s.JPG"
              for k in range(frames)]
    return Provenance(command="skylight merge " + " ".join(inputs) + " --out sky.hdr",
                      inputs=inputs, settings={"frames": frames, "response": "rsp"})


def _assert_rgbe_close(pixels, rgb, name=""):
    """Within the RGBE step of each pixel: 1/128 of its largest channel (a decoder without
    Radiance's half step, as OpenCV's, is half a step low)."""
    step = rgb.max(axis=-1, keepdims=True) / 128.0
    assert np.all(np.abs(pixels - rgb) <= step), name


def _read_opencv(path):
    image = cv2.imread(str(path), cv2.IMREAD_ANYDEPTH | cv2.IMREAD_ANYCOLOR)
    assert image is not None, f"OpenCV cannot read {path}"
    return image[..., ::-1].astype(np.float64)  # BGR -> RGB


def _read_oiio(path):
    image = oiio.ImageInput.open(str(path))
    assert image is not None, oiio.geterror()
    try:
        return np.asarray(image.read_image("float"), dtype=np.float64)[..., :3]
    finally:
        image.close()


def _read_blender(path):
    bpy = pytest.importorskip("bpy")
    image = bpy.data.images.load(str(path), check_existing=False)
    try:
        w, h = image.size
        flat = np.empty(w * h * 4, dtype=np.float32)
        image.pixels.foreach_get(flat)
        return flat.reshape(h, w, 4)[::-1, :, :3].astype(np.float64)  # Blender: bottom row first
    finally:
        bpy.data.images.remove(image)


@pytest.mark.parametrize("line_bytes", [127, 254, 381])
def test_hdr_with_long_header_lines_is_read_by_every_tool(tmp_path, line_bytes):
    """Header lines of 127 n bytes (what made OpenCV 4.11 refuse an 18-frame merge: "missing
    FORMAT specifier") and an 18-frame merge's record: OpenCV, OpenImageIO, pvalue and Blender
    read the pixels written (within RGBE's step), getinfo prints the whole record, and
    skylight reads its folded lines back whole."""
    rgb = _pixels()
    path = tmp_path / "sky.hdr"
    extra = "SKYLIGHT_NOTE= " + "x" * (line_bytes - 15)
    write_hdr(path, rgb, header_lines=[extra], provenance=_long_provenance())
    head = path.read_bytes().split(b"\n\n")[0].split(b"\n")
    assert head[1] == b"FORMAT=32-bit_rle_rgbe"
    assert max(len(line) for line in head) <= MAX_HEADER_LINE_BYTES
    for name, pixels in (("OpenCV", _read_opencv(path)), ("OpenImageIO", _read_oiio(path)),
                         ("Blender", _read_blender(path))):
        _assert_rgbe_close(pixels, rgb, name)
    raw = subprocess.run([_radiance_tool("pvalue"), "-h", "-H", "-o", "-df", str(path)],
                         capture_output=True, check=True).stdout
    _assert_rgbe_close(np.frombuffer(raw, np.float32).reshape(H, W, 3), rgb, "pvalue")
    info = subprocess.run([_radiance_tool("getinfo"), str(path)], capture_output=True,
                          check=True, text=True).stdout
    assert "sky_bracket_17_f5.6" in info and "FORMAT=32-bit_rle_rgbe" in info
    back = read_hdr(path)
    assert extra in back.header
    command = next(line for line in back.header if line.startswith("SKYLIGHT_COMMAND="))
    assert command == "SKYLIGHT_COMMAND= " + _long_provenance().command


def test_exr_and_png_are_read_by_every_tool(tmp_path):
    """skylight's OpenEXR (float channels, a long record in its attributes) and PNG (8-bit, the
    record in text chunks): OpenCV, OpenImageIO and Blender read the values written."""
    rgb = _pixels()
    exr = tmp_path / "luminance.exr"
    write_exr(exr, {"R": rgb[..., 0], "G": rgb[..., 1], "B": rgb[..., 2]},
              provenance=_long_provenance())
    for name, pixels in (("OpenImageIO", _read_oiio(exr)), ("Blender", _read_blender(exr))):
        np.testing.assert_allclose(pixels, rgb, rtol=1e-6, err_msg=name)
    # OpenCV reads OpenEXR only when allowed before it is imported: in a process of its own
    script = ("import sys, cv2, numpy; numpy.save(sys.argv[2], cv2.imread(sys.argv[1], "
              "cv2.IMREAD_ANYDEPTH | cv2.IMREAD_ANYCOLOR))")
    subprocess.run([sys.executable, "-c", script, str(exr), str(tmp_path / "cv.npy")],
                   check=True, env={**os.environ, "OPENCV_IO_ENABLE_OPENEXR": "1"})
    np.testing.assert_allclose(np.load(tmp_path / "cv.npy")[..., ::-1], rgb, rtol=1e-6)
    from PIL import Image

    codes = np.clip(rgb / rgb.max() * 255, 0, 255).astype(np.uint8)
    png = tmp_path / "false_colour.png"
    write_png(png, Image.fromarray(codes), provenance=_long_provenance())
    np.testing.assert_array_equal(cv2.imread(str(png), cv2.IMREAD_UNCHANGED)[..., ::-1], codes)
    np.testing.assert_array_equal(np.round(_read_oiio(png) * 255).astype(np.uint8), codes)
    blender = _read_blender(png)  # sRGB bytes become scene-linear in Blender
    assert blender.shape == codes.shape and np.all(np.isfinite(blender))


def _frames(folder, luminance_cd_m2, count=18, size=32):
    """``count`` JPEG frames of a uniform scene of ``luminance_cd_m2`` exposed by ISO 2720: a
    metered exposure (N^2 / t = L S / K_m) puts it at mid-grey, code 127.5 of a gamma-2.2
    camera; the times step by a third of a stop around it."""
    f_number, iso = 5.6, 100
    metered_t = f_number ** 2 * METER_CALIBRATION_K / (luminance_cd_m2 * iso)
    mid = 0.5 ** 2.2
    paths = []
    for k in range(count):
        t = metered_t * 2.0 ** ((k - count // 2) / 3.0)
        level = min(1.0, mid * t / metered_t)
        code = int(np.round(255 * level ** (1 / 2.2)))
        path = folder / f"frame{k:02d}.jpg"
        spec = oiio.ImageSpec(size, size, 3, "uint8")
        spec.attribute("ExposureTime", float(t))
        spec.attribute("FNumber", f_number)
        spec.attribute("Exif:PhotographicSensitivity", iso)
        spec.attribute("Compression", "jpeg:100")
        out = oiio.ImageOutput.create(str(path))
        out.open(str(path), spec)
        out.write_image(np.full((size, size, 3), code, np.uint8))
        out.close()
        paths.append(path)
    rsp = folder / "gamma.rsp"
    z = np.arange(256) / 255.0
    rsp.write_text((" ".join(["6"] + [f"{c:.10g}" for c in np.polyfit(z, z ** 2.2, 6)]) + "\n")
                   * 3)
    return paths, rsp


def _merged_luminance(tmp_path, name, paths, rsp, *options):
    out = tmp_path / f"{name}.hdr"
    assert cli_main(["merge", *map(str, paths), "--profile", str(rsp), *options,
                     "--out", str(out)]) == 0
    rgb = read_hdr(out).rgb.astype(np.float64)
    return out, float(np.median(K_LM_PER_W * rgb @ np.asarray(LUMINANCE_WEIGHTS)))


def test_hdrgen_factor_is_converted_and_the_18_frame_merge_is_read_by_opencv(tmp_path):
    """An 18-frame merge of a 2000 cd/m2 scene (ISO 2720 exposures): OpenCV reads it; skylight's
    EXIF scale gives the scene's luminance (within 3 %, 8-bit codes); an hdrgen-based pipeline,
    whose picture of the same frames is HDRGEN_METER_K / K_m of that, finds the factor
    K_m / HDRGEN_METER_K for a meter reading the scene: ``--scale F --scale-from hdrgen``
    gives the scene's luminance again, where ``--scale F`` as it is is 11.6 % over."""
    scene = 2000.0
    paths, rsp = _frames(tmp_path, scene)
    out, plain = _merged_luminance(tmp_path, "plain", paths, rsp)
    assert _read_opencv(out).shape == (32, 32, 3)
    assert plain == pytest.approx(scene, rel=0.03)
    hdrgen_picture = plain * HDRGEN_METER_K / METER_CALIBRATION_K
    factor = scene / hdrgen_picture
    _, converted = _merged_luminance(tmp_path, "converted", paths, rsp, "--scale",
                                     f"{factor:.6f}", "--scale-from", "hdrgen")
    _, as_is = _merged_luminance(tmp_path, "as_is", paths, rsp, "--scale", f"{factor:.6f}")
    assert converted == pytest.approx(scene, rel=0.03)
    assert as_is / converted == pytest.approx(METER_CALIBRATION_K / HDRGEN_METER_K,
                                              rel=1 / 128)  # each within its RGBE step
    record = json.loads((tmp_path / "converted.merge.json").read_text())
    assert record["calibration"]["details"]["made_for"] == "hdrgen"


def test_scale_from_without_a_factor_is_refused(tmp_path, capsys):
    """--scale-from hdrgen alone: exit 2 with a one-line message, nothing written."""
    paths, rsp = _frames(tmp_path, 500.0, count=3)
    out = tmp_path / "x.hdr"
    assert cli_main(["merge", *map(str, paths), "--profile", str(rsp), "--scale-from",
                     "hdrgen", "--out", str(out)]) == 2
    assert "--scale" in capsys.readouterr().err and not out.exists()


@pytest.mark.parametrize("line_bytes", [100, 127, 254])
def test_a_view_line_stays_whole_for_radiance(tmp_path, line_bytes):
    """A VIEW= line (which Radiance's tools parse) is written whole, also at 127 n bytes (then
    one space longer), so OpenCV reads the picture and getinfo shows the view as written."""
    base = "-vta -vp 0 0 0 -vd 0 0 1 -vu 0 1 0 -vh 186 -vv 186 -vo 0 -va 0 -vl 0 -vs 0."
    view = base + "0" * (line_bytes - len("VIEW= ") - len(base))
    path = tmp_path / "view.hdr"
    write_hdr(path, _pixels(), view=view)
    head = path.read_bytes().split(b"\n\n")[0].split(b"\n")
    line = next(x for x in head if x.startswith(b"VIEW="))
    assert line.rstrip() == f"VIEW= {view}".encode() and len(line) % 127 != 0
    assert _read_opencv(path).shape == (H, W, 3)
    info = subprocess.run([_radiance_tool("getinfo"), str(path)], capture_output=True,
                          check=True, text=True).stdout
    assert f"VIEW= {view}" in info
    assert read_hdr(path).view.strip() == view
