"""The RGBE pixels of Radiance pictures: run-length scanlines through OpenImageIO, decoded as
Radiance decodes them.

A pixel is four bytes, mantissas R, G, B and a shared exponent E. Radiance's ``setcolr`` encodes
a colour (float) as ``m = floor(c * 256 / 2^e)`` with ``e`` from ``frexp(max(r, g, b))``, so the
largest mantissa is at least 128; ``colr_color`` decodes ``c = (m + 0.5) * 2^(E - 136)``, the
centre of the truncation bin (a decoder without the half step is biased by about -0.3 %).

OpenImageIO encodes exactly as ``setcolr`` does (float pixels, truncated mantissas) and writes
Radiance's new-style run-length scanlines; it decodes ``m * 2^(E - 136)``, without the half
step. :func:`read_rle_pixels` therefore adds each pixel's half step 0.5 * 2^(E - 136), with E
read off its largest channel: that channel's mantissa is at least 128 in every picture an
encoder that normalises wrote (Radiance's, OpenImageIO's, skylight's), and its value then lies
in [2^(E - 129), 2^(E - 128)). Pixels come out as ``colr_color`` gives them, as float32 (the sum
of a half-integer times a power of two, exact).

Pictures whose first scanline is not new-style run-length encoded (flat scanlines, old-style
repeat runs, widths outside 8..32767), and any OpenImageIO cannot read (a damaged file), are
decoded here scanline by scanline, with an error naming what is wrong.

References
----------
1. G. Ward, "Real Pixels", Graphics Gems II, 1991 (RGBE).
2. Radiance source ``src/common/color.c`` (``setcolr``, ``colr_color``, ``fwritecolrs``,
   ``freadcolrs``).
"""


import numpy as np

from ..errors import SkylightError
from ..atomic import library_write_failure

#: Widths that new-style run-length scanlines can have.
RLE_WIDTHS = (8, 0x7FFF)
#: Scanlines read from OpenImageIO at a time (few enough to stay in the CPU cache while their
#: half steps are added).
CHUNK_ROWS = 32

#: 2^(E - 136) for each exponent byte E (0 for E = 0: black).
_STEP = np.concatenate(([0.0], np.ldexp(1.0, np.arange(1, 256) - 136)))


def _oiio():
    import OpenImageIO as oiio  # heavy: imported on use

    return oiio


def rgbe_to_float(rgbe, dtype=np.float64):
    """Decode RGBE bytes as (m + 0.5) 2^(E - 136), Radiance's ``colr_color``; E = 0 is black.

    Parameters
    ----------
    rgbe : array_like of uint8 (..., 4)
        Mantissas and the shared exponent.
    dtype : numpy dtype
        The result's floating type.

    Returns
    -------
    ndarray (..., 3)
        The components [the picture's unit, W/(sr m2) for a Radiance rendering].

    References
    ----------
    .. [1] G. Ward, "Real pixels", Graphics Gems II, 1991, 80-83: (m + 0.5) / 256 x 2^(E - 128).

    Examples
    --------
    >>> [float(v) for v in rgbe_to_float([128, 64, 0, 129])]
    [1.00390625, 0.50390625, 0.00390625]
    >>> [float(v) for v in rgbe_to_float([128, 64, 0, 0])]
    [0.0, 0.0, 0.0]
    """
    rgbe = np.asarray(rgbe, dtype=np.uint8)
    return ((rgbe[..., :3] + 0.5) * _STEP[rgbe[..., 3]][..., None]).astype(dtype, copy=False)


def add_half_steps(pixels):
    """Add each pixel's half step to OpenImageIO's m 2^(E - 136) pixels, in place.

    Parameters
    ----------
    pixels : ndarray of float32 (..., 3)
        Pixels as OpenImageIO decodes RGBE, without Radiance's half step.

    Returns
    -------
    ndarray
        ``pixels``, now (m + 0.5) 2^(E - 136) as `rgbe_to_float` gives.

    Examples
    --------
    >>> import numpy as np
    >>> add_half_steps(np.array([[1.0, 0.5, 0.0]], dtype=np.float32)).tolist()
    [[1.00390625, 0.50390625, 0.00390625]]
    """
    peak = np.maximum(pixels[..., 0], pixels[..., 1])
    np.maximum(peak, pixels[..., 2], out=peak)
    field = peak.view(np.uint32) >> 23  # the float32 exponent field: E - 2 for a normal peak
    half = ((field - 8) << 23).view(np.float32)  # 2^(field - 135) = 0.5 * 2^(E - 136)
    small = field <= 8  # black, or a half step below float32's normal range
    if small.any():
        tiny = small & (peak > 0)
        half[small] = 0.0
        if tiny.any():
            half[tiny] = np.ldexp(np.float32(1.0), np.frexp(peak[tiny])[1] - 9)
    np.add(pixels, half[..., None], out=pixels)
    return pixels


def is_rle_start(data, pos, width):
    """Whether the scanline at ``data[pos]`` is new-style run-length encoded.

    Parameters
    ----------
    data : bytes
        The file's bytes.
    pos : int
        The scanline's first byte.
    width : int
        Pixels per scanline (new-style runs need 8..32767).

    Returns
    -------
    bool
        True for the start bytes 2, 2, width >> 8, width & 255.

    Examples
    --------
    >>> is_rle_start(bytes([2, 2, 1, 0]), 0, 256), is_rle_start(bytes([2, 2, 1, 0]), 0, 255)
    (True, False)
    """
    return (RLE_WIDTHS[0] <= width <= RLE_WIDTHS[1] and len(data) >= pos + 4
            and tuple(data[pos:pos + 4]) == (2, 2, width >> 8, width & 0xFF))


def rle_scanline_min_bytes(width):
    """The fewest bytes a new-style run-length scanline of ``width`` pixels takes.

    Its 4-byte start and, for each of the 4 components, runs of at most 127 pixels of 2 bytes
    each.

    Parameters
    ----------
    width : int
        Pixels per scanline.

    Returns
    -------
    int
        The bytes.

    Examples
    --------
    >>> rle_scanline_min_bytes(127), rle_scanline_min_bytes(128)
    (12, 20)
    """
    return 4 + 4 * 2 * -(-int(width) // 127)


def read_rle_pixels(path, height, width):
    """The pixels of a run-length encoded picture in file order, decoded by OpenImageIO.

    The half steps are added (`add_half_steps`), so the values are Radiance's.

    Parameters
    ----------
    path : str or path-like
        The picture.
    height, width : int
        Its size, from its resolution line [pixels].

    Returns
    -------
    ndarray of float32 (H, W, 3) or None
        The pixels, scanline by scanline; None when OpenImageIO cannot read the file (then
        `decode_scanlines` says why).

    Raises
    ------
    SkylightError
        When the memory for the pixels cannot be had (`picture_array`).
    """
    oiio = _oiio()
    image = oiio.ImageInput.open(str(path))
    if image is None:
        oiio.geterror()
        return None
    try:
        spec = image.spec()
        if (spec.height, spec.width, spec.nchannels) != (height, width, 3):
            return None
        pixels = picture_array(height, width, path)
        for y0 in range(0, height, CHUNK_ROWS):
            y1 = min(y0 + CHUNK_ROWS, height)
            chunk = image.read_scanlines(0, 0, y0, y1, 0, 0, 3, "float")
            if chunk is None:
                image.geterror()
                return None
            pixels[y0:y1] = chunk.reshape(y1 - y0, width, 3)
            add_half_steps(pixels[y0:y1])
        return pixels
    finally:
        image.close()


def write_picture(path, head, rgb):
    """Write a Radiance picture: a header and the run-length scanlines of float pixels.

    Encoded by OpenImageIO as Radiance's ``setcolr`` does: negative components are 0, float64
    pixels are rounded to float32 first (Radiance's COLOR). OpenImageIO writes the file with its
    own short header, which ``head`` then replaces.

    Parameters
    ----------
    path : str or path-like
        The file to write (a temporary path: the caller renames it into place).
    head : bytes
        The header, its resolution line included.
    rgb : ndarray (H, W, 3)
        Pixels [W/(sr m2)].

    Raises
    ------
    SkylightError
        When OpenImageIO cannot write the file.
    """
    oiio = _oiio()
    height, width = rgb.shape[:2]
    pixels = np.ascontiguousarray(rgb, dtype=np.float32)
    if pixels.min() < 0:
        pixels = np.maximum(pixels, 0.0)
    out = oiio.ImageOutput.create(str(path))
    if out is None or not out.open(str(path), oiio.ImageSpec(width, height, 3, "float")):
        raise library_write_failure(path, oiio.geterror())
    try:
        if not out.write_image(pixels):
            raise library_write_failure(path, out.geterror())
    finally:
        out.close()
    with open(path, "r+b") as handle:
        data = handle.read()
        start = data.index(b"\n", data.index(b"\n\n") + 2) + 1  # past its resolution line
        handle.seek(0)
        handle.write(head)
        handle.write(memoryview(data)[start:])
        handle.truncate()


def picture_array(height, width, path, channels=3):
    """An empty float32 array for a picture's pixels.

    Parameters
    ----------
    height, width : int
        The picture's size [pixels].
    path : str or path-like
        The picture, for the message.
    channels : int
        Channels per pixel.

    Returns
    -------
    ndarray of float32 (H, W, channels)
        Uninitialised.

    Raises
    ------
    SkylightError
        When the memory cannot be had (the size limits of ``core.image_limits`` allow 3 GiB).
    """
    try:
        return np.empty((height, width, channels), dtype=np.float32)
    except MemoryError:
        need = height * width * channels * 4 / 2**30
        raise SkylightError(f"{path}: not enough memory for its {width} x {height} pixels "
                            f"({need:.1f} GiB as float32); free memory or reduce the "
                            "picture") from None


def decode_scanlines(data, pos, height, width, path):
    """The pixels of a picture's scanlines, decoded one scanline at a time.

    Flat, old-style or new-style run-length scanlines, as `rgbe_to_float` decodes them. Only one
    scanline's bytes are held besides the float32 pixels: a small file that declares many pixels
    (run-length) costs no more than the pixels themselves.

    Parameters
    ----------
    data : bytes
        The file's bytes.
    pos : int
        The first scanline's first byte.
    height, width : int
        The picture's size [pixels].
    path : str or path-like
        The picture, for messages.

    Returns
    -------
    ndarray of float32 (H, W, 3)
        The pixels.

    Raises
    ------
    SkylightError
        For a truncated or corrupt scanline, naming it.
    """
    pixels = picture_array(height, width, path)
    for row in range(height):
        scan, pos = _decode_scanline(data, pos, width, path, row)
        pixels[row] = rgbe_to_float(scan, np.float32)
    return pixels


def _decode_scanline(data, pos, width, path, row):
    """Decode one scanline starting at ``data[pos]``; return ((W, 4) uint8, new position)."""
    n = len(data)
    if pos + 4 > n:
        raise SkylightError(f"{path}: file ends at scanline {row} (truncated); copy the file "
                            "again or write it anew")
    b0, b1, b2, b3 = data[pos:pos + 4]
    if RLE_WIDTHS[0] <= width <= RLE_WIDTHS[1] and b0 == 2 and b1 == 2 and not (b2 & 0x80):
        if (b2 << 8) | b3 != width:
            raise SkylightError(f"{path}: scanline {row} length mismatch (corrupt file)")
        pos += 4
        out = np.empty((4, width), dtype=np.uint8)
        buf = np.frombuffer(data, dtype=np.uint8)
        for c in range(4):
            x = 0
            dst = out[c]
            while x < width:
                if pos >= n:
                    raise SkylightError(f"{path}: file ends inside scanline {row} (truncated)"
                                        "; copy the file again or write it anew")
                code = data[pos]
                if code > 128:
                    k = code - 128
                    if x + k > width or pos + 1 >= n:
                        raise SkylightError(f"{path}: bad run in scanline {row} (corrupt file)")
                    dst[x:x + k] = data[pos + 1]
                    pos += 2
                else:
                    k = code
                    if k == 0 or x + k > width or pos + 1 + k > n:
                        raise SkylightError(f"{path}: bad literal in scanline {row} "
                                            "(corrupt or truncated file); copy the file "
                                            "again or write it anew")
                    dst[x:x + k] = buf[pos + 1:pos + 1 + k]
                    pos += 1 + k
                x += k
        return out.T, pos
    # flat pixels, possibly with old-style repeat runs (1, 1, 1, count)
    out = np.empty((width, 4), dtype=np.uint8)
    x = 0
    shift = 0
    while x < width:
        if pos + 4 > n:
            raise SkylightError(f"{path}: file ends at scanline {row} (truncated); copy the "
                                "file again or write it anew")
        px = data[pos:pos + 4]
        pos += 4
        if px[0] == 1 and px[1] == 1 and px[2] == 1:
            if x == 0:
                raise SkylightError(f"{path}: repeat run at the start of scanline {row} (corrupt)")
            k = px[3] << shift
            if x + k > width:
                raise SkylightError(f"{path}: repeat run overflows scanline {row} (corrupt)")
            out[x:x + k] = out[x - 1]
            x += k
            shift += 8
        else:
            out[x] = np.frombuffer(px, dtype=np.uint8)
            x += 1
            shift = 0
    return out, pos
