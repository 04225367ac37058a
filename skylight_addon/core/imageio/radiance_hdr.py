"""Radiance RGBE pictures (.hdr, .pic): reading and writing.

The pixels are RGBE bytes in run-length scanlines, encoded and decoded as Radiance does by
:mod:`core.imageio.rgbe` (decoding ``(m + 0.5) * 2^(E - 136)``, the centre of the truncation
bin); this module reads and writes the header around them.

Header conventions (Radiance reference manual, "Picture file format"):

- ``EXPOSURE=`` lines multiply: the stored value is the original times every exposure, so the
  reader divides their product out; ``COLORCORR=`` likewise per channel.
- ``PRIMARIES=rx ry gx gy bx by wx wy`` gives the chromaticities of the stored RGB; the reader
  converts to Rec.709 (Blender's working space) keeping each pixel's luminance exactly.
- ``VIEW=`` options are kept as one string for the fisheye model (``core.fisheye``).
- Written headers put ``FORMAT=`` first after the magic line and keep every line within
  ``MAX_HEADER_LINE_BYTES``: a longer line (a long provenance value, a ``FISHEYE=`` line) is
  folded at spaces onto continuation lines that begin with a tab, which the reader joins back.
  A ``VIEW=`` line, which Radiance's tools parse, is kept whole (a space longer where its length
  is a multiple of 127).
  Readers that read the header through a fixed buffer need this: OpenCV (4.11) reads it in
  pieces of 127 bytes and takes a piece that is only the newline of a line of 127 n bytes for
  the blank line that ends the header ("missing FORMAT specifier"), as an 18-frame merge's
  provenance line happened to be; Radiance's own ``getheader`` reads lines of up to 2048
  bytes the same way.

Returned pixels are Blender scene-linear Rec.709 radiance [W/(sr m2)]: luminance = K * Y.

References
----------
1. G. Ward, "Real Pixels", Graphics Gems II, 1991 (RGBE).
2. Radiance source ``src/common/color.c`` and ``colrops.c`` (encoding, run-length scheme).
"""

import os
import re
from dataclasses import dataclass, field

import numpy as np

from ..atomic import atomic_path
from ..errors import SkylightError
from ..image_limits import check_image_size
from ..limits import require_number
from . import colorspace
from .rgbe import (decode_scanlines, is_rle_start, read_rle_pixels,
                   rle_scanline_min_bytes, write_picture)

#: The EXPOSURE= products a picture may declare (Radiance's are within 1e-8 to 1e8 in
#: practice); outside, its pixels would leave float32's range.
EXPOSURE_RANGE = (1e-20, 1e20)
#: Rec.709 primaries and D65 white: (rx, ry, gx, gy, bx, by, wx, wy).
REC709_PRIMARIES = colorspace.REC709_PRIMARIES
#: Radiance's standard primaries (``STDPRIMS``, equal-energy white).
RADIANCE_STD_PRIMARIES = colorspace.RADIANCE_STD_PRIMARIES

_MAGIC = (b"#?RADIANCE", b"#?RGBE")
#: Longest header line written [bytes, newline excluded] (module doc): under OpenCV's 127.
MAX_HEADER_LINE_BYTES = 120
#: The pieces OpenCV reads a header line in [bytes] (module doc).
_OPENCV_PIECE_BYTES = 127
_FORMAT_LINE = b"FORMAT=32-bit_rle_rgbe"
_MIN_RUN = 4
_RES_RE = re.compile(rb"^([-+])([XY])\s+(\d+)\s+([-+])([XY])\s+(\d+)$")


@dataclass
class RadianceImage:
    """A decoded Radiance picture.

    Attributes
    ----------
    rgb : ndarray, float32, shape (H, W, 3)
        Scene-linear Rec.709 radiance [W/(sr m2)], exposure divided out; row 0 is the top.
    header : tuple of str
        The header's lines as written (without the magic line and the blank end line).
    view : str or None
        The options of the last ``VIEW=`` line.
    views : tuple of str
        The options of every ``VIEW=`` line in order (Radiance applies them one after the
        other; ``read_image`` joins them).
    exposure : float
        Product of all ``EXPOSURE=`` values (1 when absent) that was divided out.
    primaries : tuple of float
        The file's primaries (Rec.709 when the header names none).
    """

    rgb: np.ndarray
    header: tuple = ()
    view: str = None
    exposure: float = 1.0
    primaries: tuple = REC709_PRIMARIES
    views: tuple = field(default=())

    @property
    def metadata(self):
        """Header facts as a dict (for ``read_image`` callers)."""
        return {"header": list(self.header), "view": self.view, "exposure": self.exposure,
                "primaries": list(self.primaries)}


def _format_primaries(p):
    return " ".join(f"{v:.4f}" for v in p)


def write_hdr(path, rgb, header_lines=(), view=None, exposure=None,
              primaries=REC709_PRIMARIES, overwrite=False, provenance=None):
    """Write a Radiance RGBE picture atomically.

    Parameters
    ----------
    path : str or Path
        Output file (.hdr or .pic); an existing file is replaced only with ``overwrite``.
    rgb : array_like, shape (H, W, 3)
        Radiance values [W/(sr m2)] in ``primaries``; row 0 is the top of the picture.
    header_lines : iterable of str
        Extra header lines (a geometry line such as ``FISHEYE=``, ``CAPDATE=``).
    view : str or None
        Radiance view options written as ``VIEW= ...`` (e.g. ``-vta -vd 0 0 1 -vu 0 1 0 -vh 180
        -vv 180``).
    exposure : float or None
        When given, pixels are multiplied by it and ``EXPOSURE=`` records it (readers divide
        it out).
    primaries : sequence of 8 float
        Chromaticities written as ``PRIMARIES=`` (Rec.709/D65 by default).
    overwrite : bool
        Allow replacing an existing file.
    provenance : core.provenance.Provenance, optional
        How the picture was made, written as its header lines before ``header_lines``.

    Returns
    -------
    str or Path
        ``path``.

    Raises
    ------
    SkylightError
        For an array that is not (H, W, 3), a value that is not finite, an exposure that is not
        positive, or a file that exists (without ``overwrite``) or cannot be written.

    References
    ----------
    .. [1] G. Ward, "Real pixels", Graphics Gems II, 1991, 80-83 (RGBE); Radiance's
       ``src/common/color.c`` and ``header.c`` (the file layout and header lines).
    """
    rgb = np.asarray(rgb)
    if rgb.dtype != np.float32:
        rgb = rgb.astype(np.float64)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise SkylightError(f"write_hdr needs an (H, W, 3) array, got shape {rgb.shape}")
    if not np.all(np.isfinite(rgb)):
        raise SkylightError("image has NaN or infinite pixels; fix them before writing a .hdr")
    height, width = rgb.shape[:2]
    lines = [b"#?RADIANCE", _FORMAT_LINE]
    provenance_lines = provenance.radiance_lines() if provenance is not None else []
    for line in [*provenance_lines, *header_lines]:
        lines.extend(fold_header_line(str(line).replace("\n", " ")))
    if exposure is not None:
        exposure = float(exposure)
        if not exposure > 0:
            raise SkylightError(f"exposure must be positive, got {exposure}")
        if exposure != 1.0:
            rgb = rgb.astype(np.float64) * exposure
        lines.append(f"EXPOSURE={exposure:.6e}".encode())
    if primaries is not None:
        lines.append(f"PRIMARIES={_format_primaries(primaries)}".encode())
    if view:
        lines.append(_whole_line(f"VIEW= {view.strip()}"))
    head = b"\n".join(lines) + b"\n\n" + f"-Y {height} +X {width}\n".encode()
    with atomic_path(path, overwrite) as tmp:
        write_picture(tmp, head, rgb)
    return path


def fold_header_line(text, limit=MAX_HEADER_LINE_BYTES):
    r"""One header line as UTF-8 lines of at most ``limit`` bytes (module docstring).

    Cut after the last space that fits (within a word where none does), each continuation
    beginning with a tab; the reader joins them back to ``text`` exactly (tabs in it become
    spaces).

    Parameters
    ----------
    text : str
        The line, without its newline.
    limit : int
        Most bytes a line may hold.

    Returns
    -------
    list of bytes
        The folded lines.

    Examples
    --------
    >>> fold_header_line("SOFTWARE= skylight 0.2.0", limit=16)
    [b'SOFTWARE= ', b'\tskylight 0.2.0']
    """
    rest, out = text.replace("\t", " "), []
    while len(rest.encode("utf-8")) > limit:
        cut = limit
        while len(rest[:cut].encode("utf-8")) > limit:
            cut -= 1
        space = rest.rfind(" ", 1 if out else 0, cut)
        if space > 1:
            cut = space + 1
        out.append(rest[:cut])
        rest = "\t" + rest[cut:]
    out.append(rest)
    return [line.encode("utf-8") for line in out]


def _whole_line(text):
    """A line Radiance's tools parse (``VIEW=``), never folded: one space longer where its
    length is a multiple of OpenCV's 127-byte pieces (module doc)."""
    line = text.replace("\t", " ").encode("utf-8")
    return line + b" " if len(line) % _OPENCV_PIECE_BYTES == 0 else line


def _unfold(lines):
    """Header lines with their tab-led continuations joined back (module doc)."""
    joined = []
    for line in lines:
        if line.startswith("\t") and joined:
            joined[-1] += line[1:]
        else:
            joined.append(line)
    return joined


# ----------------------------------------------------------------------------- decoding

def _read_header(data, path):
    if not any(data.startswith(m) for m in _MAGIC):
        raise SkylightError(f"{path} is not a Radiance picture (no #?RADIANCE line); give a "
                            ".hdr/.pic picture, or name an OpenEXR .exr and a TIFF .tif")
    end = data.find(b"\n\n")
    if end < 0:
        raise SkylightError(f"{path}: Radiance header is not terminated (truncated file?)"
                            "; copy the file again or write it anew")
    lines = data[:end].split(b"\n")[1:]
    res_end = data.find(b"\n", end + 2)
    if res_end < 0:
        raise SkylightError(f"{path}: no resolution line after the header (truncated file?)"
                            "; copy the file again or write it anew")
    res = data[end + 2:res_end].strip()
    match = _RES_RE.match(res)
    if not match:
        raise SkylightError(f"{path}: unreadable resolution line {res[:40]!r}")
    return _unfold([ln.decode("utf-8", "replace") for ln in lines]), match, res_end + 1


def _head_and_first_scanline(handle, block=1 << 16):
    """The file's first bytes, up to 4 bytes past the resolution line (or all of a shorter
    file)."""
    data = handle.read(block)
    while True:
        end = data.find(b"\n\n")
        res_end = data.find(b"\n", end + 2) if end >= 0 else -1
        if res_end >= 0 and len(data) >= res_end + 5:
            return data
        more = handle.read(block)
        if not more:
            return data
        data += more


def _pixels(path, handle, data, pos, lines, res):
    """The picture's pixels (n1, n2, 3) float32 in file order: OpenImageIO's run-length
    decoding with the half steps added, or the scanline decoding of ``core.imageio.rgbe`` for
    other files (and to name what is wrong with a damaged one)."""
    for fmt in _header_value(lines, "FORMAT="):
        if fmt != "32-bit_rle_rgbe":
            raise SkylightError(f"{path}: pixel format {fmt} is not supported (convert it to RGBE "
                                f"with Radiance's ra_xyze -r)")
    n1, n2 = int(res.group(3)), int(res.group(6))
    if res.group(2) == b"Y":
        check_image_size(n2, n1, path)
    else:
        check_image_size(n1, n2, path)
    if is_rle_start(data, pos, n2):
        least = pos + n1 * rle_scanline_min_bytes(n2)
        size = os.fstat(handle.fileno()).st_size
        if size < least:
            raise SkylightError(f"{path}: {size} bytes cannot hold the {n1} x {n2} pixels its "
                                f"header declares (at least {least} bytes); the file is "
                                "truncated or damaged: copy it again or write it anew")
        pixels = read_rle_pixels(path, n1, n2)
        if pixels is not None:
            return pixels
    data += handle.read()
    return decode_scanlines(data, pos, n1, n2, path)


def _header_value(lines, key):
    return [ln[len(key):].strip() for ln in lines if ln.startswith(key)]


def read_hdr(path):
    """Read a Radiance RGBE picture (flat or run-length encoded).

    Parameters
    ----------
    path : str or Path
        The picture (.hdr, .pic).

    Returns
    -------
    RadianceImage
        ``.rgb`` float32 (H, W, 3) scene-linear Rec.709 radiance [W/(sr m2)] (EXPOSURE and
        COLORCORR divided out, PRIMARIES converted), ``.header``, ``.view``, ``.exposure``.

    Raises
    ------
    SkylightError
        For a file that is not a Radiance picture, is truncated or corrupt, or uses XYZE.
    """
    try:
        with open(path, "rb") as handle:
            data = _head_and_first_scanline(handle)
            lines, res, pos = _read_header(data, path)
            pixels = _pixels(path, handle, data, pos, lines, res)
    except OSError as err:
        raise SkylightError(f"cannot read {path}: {err.strerror}; check the path") from err
    s1, a1, _, s2, a2, _ = res.groups()
    exposure = 1.0
    for text in _header_value(lines, "EXPOSURE="):
        try:
            exposure *= float(text.split()[0])
        except (ValueError, IndexError) as err:
            raise SkylightError(f"{path}: unreadable EXPOSURE= line {text!r}") from err
    if not exposure > 0:
        raise SkylightError(f"{path}: EXPOSURE= product {exposure} is not positive")
    require_number(exposure, f"{path}: the EXPOSURE= product", *EXPOSURE_RANGE)
    corrections = [_colour_correction(path, text) for text in _header_value(lines, "COLORCORR=")]
    primaries = _primaries(path, lines)
    convert = not np.allclose(primaries, REC709_PRIMARIES, atol=5e-4)
    rgb = _to_standard_orientation(pixels, s1, a1, s2, a2)
    if exposure != 1.0 or corrections or convert:
        # one matrix for EXPOSURE, COLORCORR and PRIMARIES, made in float64 and applied to the
        # float32 pixels a block of rows at a time (no float64 copy of a large picture)
        matrix = np.diag(1.0 / (exposure * np.prod(corrections, axis=0)
                                if corrections else np.full(3, exposure)))
        if convert:
            matrix = colorspace.conversion_matrix(primaries, REC709_PRIMARIES) @ matrix
        rgb = _corrected(np.ascontiguousarray(rgb), matrix, path)
    views = tuple(_header_value(lines, "VIEW="))
    return RadianceImage(rgb=rgb.astype(np.float32, copy=False), header=tuple(lines),
                         view=views[-1] if views else None, exposure=exposure,
                         primaries=primaries, views=views)


def _corrected(rgb, matrix, path, rows=256):
    """``rgb`` (H, W, 3) float32 times ``matrix`` (3, 3), in place, a block of ``rows`` rows
    at a time; SkylightError when a pixel leaves float32's range."""
    transposed = matrix.T.astype(np.float32)
    with np.errstate(over="ignore", invalid="ignore"):
        for row in range(0, rgb.shape[0], rows):
            block = rgb[row:row + rows]
            block[...] = block @ transposed
            if not np.isfinite(block).all():
                raise SkylightError(f"{path}: its EXPOSURE=, COLORCORR= or PRIMARIES= lines "
                                    "make pixels too large for a float (above 3.4e38); check "
                                    "the header")
    return rgb


def _colour_correction(path, text):
    """The three factors of a ``COLORCORR=`` line."""
    try:
        corr = np.array([float(v) for v in text.split()[:3]])
    except ValueError as err:
        raise SkylightError(f"{path}: unreadable COLORCORR= line {text!r}") from err
    if corr.size != 3 or not np.all(corr > 0):
        raise SkylightError(f"{path}: COLORCORR= needs three positive values")
    return corr


def _primaries(path, lines):
    """The picture's primaries: the last ``PRIMARIES=`` line's, else Rec.709."""
    prim_lines = _header_value(lines, "PRIMARIES=")
    if not prim_lines:
        return REC709_PRIMARIES
    try:
        primaries = tuple(float(v) for v in prim_lines[-1].split())
    except ValueError as err:
        raise SkylightError(f"{path}: unreadable PRIMARIES= line") from err
    if len(primaries) != 8:
        raise SkylightError(f"{path}: PRIMARIES= needs 8 chromaticities")
    reason = colorspace.invalid_primaries(primaries)
    if reason:
        raise SkylightError(f"{path}: PRIMARIES= {prim_lines[-1]!r} {reason}; repair the header "
                            "(or remove the line for Rec.709)")
    return primaries


def _to_standard_orientation(img, s1, a1, s2, a2):
    """Reorder decoded scanlines to (row from top, column from left), Radiance's -Y +X."""
    # img axis 0 follows the first resolution field, axis 1 the second
    if a1 == b"X":  # scanlines are columns: transpose to rows
        img = np.transpose(img, (1, 0, 2))
        s_y, s_x = s2, s1
    else:
        s_y, s_x = s1, s2
    if s_y == b"+":   # +Y: first scanline is the bottom
        img = img[::-1]
    if s_x == b"-":
        img = img[:, ::-1]
    return np.ascontiguousarray(img)
