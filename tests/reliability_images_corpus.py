"""Crafted picture files for the reliability tests (test helper): valid pictures of every format
skylight reads, and the hostile ones made from them (truncated, mislabelled, declaring sizes
they do not hold, header numbers out of range), written by the tests themselves, never
committed.

Valid pictures: a 64 px fisheye sky (Radiance .hdr with VIEW=, OpenEXR with skylight:view, a
float TIFF) written by ``skylight sky --format fisheye`` and converted by OpenImageIO, and a
three-frame exposure bracket (JPEG, PNG, 16-bit TIFF) of a known radiance ramp.
"""

import io
import struct
from pathlib import Path

import numpy as np

from hdr_synthetic import camera_response

#: The fisheye sky pictures' side [px].
FISHEYE_PX = 64
#: Exposure times of the bracket [s].
BRACKET_TIMES_S = (1 / 400, 1 / 100, 1 / 25)
#: Formats of the fisheye pictures (suffix) and of the bracket's frames (suffix).
FISHEYE_SUFFIXES = (".hdr", ".exr", ".tif")
FRAME_SUFFIXES = (".jpg", ".png", ".tif")


def _oiio():
    import OpenImageIO as oiio
    return oiio


def fisheye_sky(folder, suffix):
    """A valid 64 px fisheye picture of a CIE overcast sky in ``folder`` (``suffix`` one of
    FISHEYE_SUFFIXES); the TIFF has no header, its lens given by options (FISHEYE_OPTIONS)."""
    from skylight_addon.cli import main

    folder = Path(folder)
    path = folder / f"sky{suffix}"
    if path.exists():
        return path
    source = path if suffix != ".tif" else folder / "sky_for_tiff.exr"
    status = main(["sky", "--sky", "cie:overcast", "--dv", "10000", "--format", "fisheye",
                   "--width", str(FISHEYE_PX), "--out", str(source)])
    assert status == 0
    if suffix == ".tif":
        oiio = _oiio()
        buf = oiio.ImageBuf(str(source))
        assert buf.write(str(path), "float"), oiio.geterror()
        source.unlink()
    return path


#: Lens options for a picture without a lens header (the float TIFF).
FISHEYE_OPTIONS = {".tif": ["--projection", "equidistant", "--fov", "180"]}


def bracket(folder, suffix, size=(48, 64)):
    """A valid three-frame bracket of ``suffix`` (FRAME_SUFFIXES) in ``folder`` and its
    exposure list: a radiance ramp over four decades through a known display response."""
    from PIL import Image

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    height, width = size
    ramp = np.exp(np.linspace(np.log(1e-3), np.log(10.0), width))[None, :, None]
    radiance = ramp * np.array([1.0, 0.9, 0.8]) * (1 + 0.2 * np.linspace(0, 1, height))[:, None, None]
    frames, lines = [], []
    for number, time_s in enumerate(BRACKET_TIMES_S):
        exposed = np.stack([camera_response(radiance[..., c] * time_s * 40.0, c)
                            for c in range(3)], axis=-1)
        path = folder / f"frame{number}{suffix}"
        if suffix == ".tif":
            pixels = np.round(exposed * 65535).astype(np.uint16)
            oiio = _oiio()
            out = oiio.ImageOutput.create(str(path))
            assert out.open(str(path), oiio.ImageSpec(width, height, 3, "uint16"))
            assert out.write_image(pixels)
            out.close()
        else:
            Image.fromarray(np.round(exposed * 255).astype(np.uint8)).save(path, quality=95)
        frames.append(path)
        lines.append(f"{path.name} {time_s!r}")
    exposures = folder / "exposures.txt"
    exposures.write_text("\n".join(lines) + "\n")
    return frames, exposures


# ----------------------------------------------------------------------------- hostile files

def truncated(data, fraction):
    """The first ``fraction`` (0..1) of ``data``, at least one byte short of it."""
    return data[:min(len(data) - 1, max(0, int(len(data) * fraction)))]


def icc_jpeg(platform=b"\0\0\0\0", size=(32, 48)):
    """A JPEG whose ICC profile names an unknown platform (OpenImageIO 3.0 decodes it into an
    attribute whose value crashes Python when read)."""
    from PIL import Image, ImageCms

    icc = bytearray(ImageCms.ImageCmsProfile(ImageCms.createProfile("sRGB")).tobytes())
    icc[40:44] = platform  # the profile header's platform signature
    pixels = (np.random.default_rng(0).random((*size, 3)) * 255).astype(np.uint8)
    buffer = io.BytesIO()
    Image.fromarray(pixels).save(buffer, "JPEG", icc_profile=bytes(icc), quality=90)
    return buffer.getvalue()


def icc_float_tiff(folder):
    """A float TIFF carrying that ICC profile, as ``oiiotool in.jpg -d float -o x.tif``
    writes it."""
    oiio = _oiio()
    folder = Path(folder)
    jpeg = folder / "icc_source.jpg"
    jpeg.write_bytes(icc_jpeg())
    path = folder / "icc_float.tif"
    buf = oiio.ImageBuf(str(jpeg))
    assert buf.write(str(path), "float"), oiio.geterror()
    jpeg.unlink()
    return path


def jpeg_declaring(width, height):
    """A small JPEG (under 1 KB) whose frame header declares ``width`` x ``height`` px."""
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(np.full((8, 8, 3), 100, np.uint8)).save(buffer, "JPEG", quality=50)
    data = bytearray(buffer.getvalue())
    sof = data.find(b"\xff\xc0")
    data[sof + 5:sof + 9] = struct.pack(">HH", height, width)
    return bytes(data)


def rgbe_declaring(width, height, body_bytes=380_000):
    """A Radiance picture of ``body_bytes`` run-length bytes whose resolution line declares
    ``width`` x ``height`` px."""
    head = f"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {height} +X {width}\n".encode()
    start = bytes([2, 2, (width >> 8) & 0x7F, width & 0xFF])
    return head + start + b"\x80\x01" * (body_bytes // 2)


def with_header_line(hdr_bytes, line):
    """A Radiance picture with ``line`` added as its header's last line (after the lines
    skylight wrote, so it is the one a reader takes)."""
    at = hdr_bytes.find(b"\n\n") + 1
    return hdr_bytes[:at] + line.encode() + b"\n" + hdr_bytes[at:]


def exr_of_value(path, value, like):
    """An EXR at ``path`` with the lit pixels of the picture ``like`` set to ``value`` [W/(sr
    m2)], its lens header kept."""
    from skylight_addon.core.imageio import read_image, write_exr

    picture = read_image(like)
    rgb = picture.rgb.copy()
    rgb[rgb > 0] = value
    write_exr(path, {"R": rgb[..., 0], "G": rgb[..., 1], "B": rgb[..., 2]},
              metadata={"skylight:view": picture.view})
    return path


def oversized(data, suffix, width=40000, height=40000):
    """``data`` (a picture of ``suffix``) with its header's size replaced by ``width`` x
    ``height``, where the format puts it at a known place; None where it does not."""
    if suffix == ".jpg":
        out = bytearray(data)
        sof = max(out.find(b"\xff\xc0"), out.find(b"\xff\xc2"))
        if sof < 0:
            return None
        out[sof + 5:sof + 9] = struct.pack(">HH", height, width)
        return bytes(out)
    if suffix == ".png":
        out = bytearray(data)
        out[16:24] = struct.pack(">II", width, height)  # IHDR (its CRC left stale)
        return bytes(out)
    if suffix == ".hdr":
        end = data.find(b"\n\n")
        line_end = data.find(b"\n", end + 2)
        return data[:end + 2] + f"-Y {height} +X {width}".encode() + data[line_end:]
    if suffix == ".exr":
        out = bytearray(data)
        for name in (b"dataWindow\0box2i\0", b"displayWindow\0box2i\0"):
            at = out.find(name)
            if at < 0:
                return None
            at += len(name) + 4  # past the attribute's size
            out[at + 8:at + 16] = struct.pack("<ii", width - 1, height - 1)  # xMax, yMax
        return bytes(out)
    if suffix == ".tif" and data[:4] == b"II*\0":
        out = bytearray(data)
        ifd = struct.unpack_from("<I", out, 4)[0]
        for entry in range(struct.unpack_from("<H", out, ifd)[0]):
            at = ifd + 2 + 12 * entry
            tag, kind = struct.unpack_from("<HH", out, at)
            if tag in (256, 257):  # ImageWidth, ImageLength: SHORT or LONG
                value = width if tag == 256 else height
                struct.pack_into("<H" if kind == 3 else "<I", out, at + 8, value)
        return bytes(out)
    return None
