"""Uncompressed scanline OpenEXR files with any number of channels, read with numpy.

OpenImageIO's EXR reader refuses a part of more than 4096 channels, and a render of thousands
of light groups (the annual job's hemisphere render at Reinhart MF 4: 2305 sky patches and
hundreds of suns, three channels each) writes more. Such a render is written without
compression (``exr_codec = "NONE"``), whose layout [1] is simple enough to read here:

* the magic number 20000630 and a version field (2, with flag 0x200 for tiles, 0x800 for deep
  data, 0x1000 for several parts);
* each part's header, attributes of (name, type, size, value) up to an empty name, with a
  further empty name after the last part's in a multi-part file; here ``channels`` (chlist),
  ``compression`` (0: none), ``dataWindow`` (box2i) and a multi-part file's ``name``;
* an offset table per part, then the chunks: in a multi-part file each starts with its part's
  number; a scanline chunk of an uncompressed part holds one line, its y, its byte count, then
  each channel's values for the line, in the channel list's order (HALF 2 bytes, FLOAT and UINT
  4 bytes, little-endian).

References
----------
.. [1] OpenEXR, "OpenEXR File Layout" (openexr.com/en/latest/OpenEXRFileLayout.html).
"""

import struct
from pathlib import Path

import numpy as np

from ..errors import SkylightError
from ..image_limits import check_image_size

_MAGIC = 20000630
_TILED, _DEEP, _MULTIPART = 0x200, 0x800, 0x1000
#: numpy types of the EXR pixel types UINT, HALF, FLOAT.
_PIXEL_TYPES = {0: np.dtype("<u4"), 1: np.dtype("<f2"), 2: np.dtype("<f4")}


def _damaged(path, what):
    return SkylightError(f"{path}: {what}; the file is damaged or not an uncompressed scanline "
                         "EXR: render it again")


def _name(data, at, path):
    end = data.find(b"\0", at)
    if end < 0:
        raise _damaged(path, "a header name has no end")
    return data[at:end].decode("latin-1"), end + 1


def _channel_list(value, path):
    channels, at = [], 0
    while at < len(value) and value[at] != 0:
        name, at = _name(value, at, path)
        pixel_type, _, x_sampling, y_sampling = struct.unpack_from("<iB3xii", value, at)
        at += 16
        if pixel_type not in _PIXEL_TYPES or (x_sampling, y_sampling) != (1, 1):
            raise _damaged(path, f"channel {name!r} has pixel type {pixel_type} or sampling "
                                 f"{x_sampling}x{y_sampling}")
        channels.append((name, _PIXEL_TYPES[pixel_type]))
    return channels


def _headers(data, at, parts_expected, path):
    """Each part's attributes (a dict of raw values by name), and the offset after them."""
    headers = []
    while True:
        header = {}
        while data[at:at + 1] != b"\0":
            name, at = _name(data, at, path)
            _, at = _name(data, at, path)
            (size,) = struct.unpack_from("<i", data, at)
            at += 4
            if size < 0 or at + size > len(data):
                raise _damaged(path, f"attribute {name!r} runs past the end")
            header[name] = data[at:at + size]
            at += size
        at += 1
        headers.append(header)
        if not parts_expected or data[at:at + 1] == b"\0":
            return headers, at + (1 if parts_expected else 0)


def read_scanline_exr(path):
    """Every channel of an uncompressed scanline EXR (one part or several) at ``path``.

    Parameters
    ----------
    path : str or pathlib.Path
        The EXR file, written without compression (the module docstring's layout [1]_).

    Returns
    -------
    dict of str -> ndarray float32 (H, W)
        By channel name, prefixed ``PART.`` in a multi-part file unless the name already
        starts with it (as ``core.imageio.exr.read_exr`` names them); row 0 is the top.

    Raises
    ------
    SkylightError
        Not an EXR, a tiled or deep one, a compressed part, or a file cut short or damaged.

    References
    ----------
    .. [1] OpenEXR, "OpenEXR File Layout" (openexr.com/en/latest/OpenEXRFileLayout.html).
    """
    data = Path(path).read_bytes()
    if len(data) < 8:
        raise _damaged(path, "it is too short")
    magic, version = struct.unpack_from("<ii", data, 0)
    if magic != _MAGIC or version & 0xFF != 2 or version & (_TILED | _DEEP):
        raise _damaged(path, "it is not a version 2 scanline EXR")
    multipart = bool(version & _MULTIPART)
    headers, at = _headers(data, 8, multipart, path)
    parts = []
    for index, header in enumerate(headers):
        try:
            channels = _channel_list(header["channels"], path)
            compression = header["compression"][0]
            x0, y0, x1, y1 = struct.unpack("<4i", header["dataWindow"])
        except (KeyError, IndexError, struct.error):
            raise _damaged(path, f"part {index} lacks its channels, compression or data "
                                 "window") from None
        if compression != 0:
            raise _damaged(path, f"part {index} is compressed (method {compression})")
        width, height = x1 - x0 + 1, y1 - y0 + 1
        check_image_size(width, height, path, len(channels))
        name = header["name"].decode("latin-1") if "name" in header else ""
        chunks = struct.unpack("<i", header["chunkCount"])[0] if "chunkCount" in header \
            else height
        parts.append((name, channels, width, height, y0, chunks))
    offsets = []
    for *_, chunks in parts:
        if chunks < 0 or at + 8 * chunks > len(data):
            raise _damaged(path, "its offset table runs past the end")
        offsets.append(np.frombuffer(data, "<u8", chunks, at))
        at += 8 * chunks
    result = {}
    for index, ((name, channels, width, height, y0, _), table) in enumerate(zip(parts, offsets)):
        line_bytes = sum(width * dtype.itemsize for _, dtype in channels)
        planes = {c: np.empty((height, width), np.float32) for c, _ in channels}
        for start in table:
            at = int(start) + (4 if multipart else 0)
            y, size = struct.unpack_from("<ii", data, at)
            row = y - y0
            if size != line_bytes or not 0 <= row < height or at + 8 + size > len(data):
                raise _damaged(path, f"part {index} has a line of {size} bytes at y {y}")
            at += 8
            for channel, dtype in channels:
                planes[channel][row] = np.frombuffer(data, dtype, width, at)
                at += width * dtype.itemsize
        for channel, values in planes.items():
            key = channel if not multipart or channel.startswith(name + ".") \
                else f"{name}.{channel}"
            result[key] = values
    return result
