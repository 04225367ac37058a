"""OpenEXR through OpenImageIO: every part of a multi-part file, float channels, string metadata.

Blender 5.0 writes multilayer EXRs as multi-part files (one part per layer/pass), so the reader
visits every subimage. Channel keys: in a single-part file the channel's own name; in a
multi-part file ``"PART.CHANNEL"`` unless the channel name already starts with the part name.
"""

import os
from pathlib import Path

import numpy as np

from ..atomic import atomic_path, library_write_failure
from ..errors import SkylightError
from ..finite import check_finite
from ..image_limits import check_image_size
from .library_output import held_library_output


def _oiio():
    import OpenImageIO as oiio  # heavy: imported on use
    return oiio


def write_exr(path, channels, metadata=None, overwrite=False, provenance=None):
    """Write float32 channels to a single-part EXR atomically.

    None may hold a NaN or an infinity (``core.finite``).

    Parameters
    ----------
    path : str or Path
        Output file (.exr).
    channels : dict of str -> array (H, W)
        Channel name -> values (written as 32-bit float, in the dict's order). Use ``R``, ``G``,
        ``B`` for colour [W/(sr m2)] and e.g. ``Y_cd_m2`` or ``saturated`` for extras.
    metadata : dict
        Header attributes; values are written as strings (numbers with ``repr``).
    overwrite : bool
        Allow replacing an existing file.
    provenance : core.provenance.Provenance, optional
        How the picture was made, written as ``skylight:*`` attributes before ``metadata``.

    Returns
    -------
    str or Path
        ``path``.

    Raises
    ------
    SkylightError
        For no channel, channels of different shapes or not 2-D, a value that is not finite, a
        file that exists (without ``overwrite``) or a write that fails.

    References
    ----------
    .. [1] OpenImageIO documentation, "ImageOutput"; the OpenEXR file layout (openexr.com).
    """
    oiio = _oiio()
    if not channels:
        raise SkylightError("write_exr needs at least one channel")
    names = list(channels)
    planes = [np.asarray(channels[n], dtype=np.float32) for n in names]
    shape = planes[0].shape
    if len(shape) != 2 or any(p.shape != shape for p in planes):
        raise SkylightError(f"EXR channels must all be 2-D arrays of one shape, got "
                            f"{[p.shape for p in planes]}")
    for name, plane in zip(names, planes):
        check_finite(plane, f"{path} channel {name}")
    height, width = shape
    spec = oiio.ImageSpec(width, height, len(names), "float")
    spec.channelnames = tuple(names)
    spec.attribute("compression", "zip")
    attributes = {**(provenance.exr_attributes() if provenance is not None else {}),
                  **(metadata or {})}
    for key, value in attributes.items():
        spec.attribute(str(key), value if isinstance(value, str) else repr(value))
    pixels = np.ascontiguousarray(np.stack(planes, axis=-1))
    with atomic_path(path, overwrite) as tmp:
        out = oiio.ImageOutput.create(str(tmp))
        if out is None or not out.open(str(tmp), spec):
            raise library_write_failure(path, oiio.geterror())
        ok = out.write_image(pixels)
        closed = out.close()  # OpenEXR writes the file as it closes it
        if not (ok and closed) or os.path.getsize(tmp) == 0:
            raise library_write_failure(tmp, out.geterror() or oiio.geterror()
                                        or "the file was left empty")
    return path


#: Prefixes of the header attributes skylight reads back (its own record, a Radiance view).
READ_ATTRIBUTE_PREFIXES = ("skylight:", "radiance:")


def _attributes(spec):
    """The string attributes skylight reads back (``READ_ATTRIBUTE_PREFIXES``), each by name.

    Only names are taken from ``extra_attribs``: OpenImageIO 3.0 crashes the process when
    Python reads the value of some attributes it decoded itself (an ICC profile's
    ``ICCProfile:platform_signature`` of an unknown platform), so other attributes' values are
    never touched.
    """
    oiio = _oiio()
    meta = {}
    for param in spec.extra_attribs:
        name = param.name
        if name.startswith(READ_ATTRIBUTE_PREFIXES) and param.type == oiio.TypeString:
            meta[name] = spec.get_string_attribute(name)
    return meta


#: The OpenImageIO format a file of each suffix must be (OpenImageIO opens a file by its
#: content when its name is wrong: a JPEG named .exr is refused instead).
FORMAT_OF_SUFFIX = {".exr": "openexr", ".tif": "tiff", ".tiff": "tiff", ".jpg": "jpeg",
                    ".jpeg": "jpeg", ".png": "png"}


def check_format(image, path):
    """Refuse an open picture that is not the format its name's suffix names.

    Parameters
    ----------
    image : OpenImageIO.ImageInput
        The open picture.
    path : str or Path
        Its path; the suffix is looked up in ``FORMAT_OF_SUFFIX``.

    Raises
    ------
    SkylightError
        When the format differs (a JPEG named .exr, say); other suffixes pass.
    """
    suffix = Path(path).suffix.lower()
    expected, found = FORMAT_OF_SUFFIX.get(suffix), image.format_name()
    if expected is not None and found != expected:
        raise SkylightError(f"{path}: is a {found} file, not {expected} as its name says; "
                            "give the file its right name, or convert it")


def open_image(path, message, unknown):
    """Open a picture with OpenImageIO and check its format against its name (`check_format`).

    Parameters
    ----------
    path : str or Path
        The picture.
    message : str
        The refusal when OpenImageIO cannot open it, with ``{path}`` and ``{reason}`` fields.
    unknown : str
        The ``reason`` when OpenImageIO gives none.

    Returns
    -------
    OpenImageIO.ImageInput
        The open picture; the caller closes it.

    Raises
    ------
    SkylightError
        ``message`` for a file OpenImageIO cannot open, or `check_format`'s refusal (the picture
        is then closed).
    """
    oiio = _oiio()
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        reason = " ".join(oiio.geterror().split()) or unknown
        raise SkylightError(message.format(path=path, reason=reason))
    try:
        check_format(inp, path)
    except BaseException:
        inp.close()
        raise
    return inp


def read_exr(path):
    """Read every part of an EXR (or any multi-subimage file OpenImageIO reads).

    Parameters
    ----------
    path : str or Path
        The picture.

    Returns
    -------
    channels : dict of str -> ndarray float32 (H, W)
        By channel key (module docstring).
    metadata : dict
        The first part's attributes, plus ``"parts"``: a list of each part's name and channels.

    Raises
    ------
    SkylightError
        For a file that cannot be opened, is not the format its suffix names, is too large
        (``core.image_limits``), or has a part that is truncated or corrupt.
    """
    with held_library_output():
        read, meta = _read_parts(path)
    channels, parts = {}, []
    for part, names, pixels in read:
        parts.append({"name": part, "channels": names, "shape": list(pixels.shape[:2])})
        for c, name in enumerate(names):
            key = name
            if len(read) > 1:
                key = name if name.startswith(part + ".") else f"{part}.{name}"
            channels[key] = np.ascontiguousarray(pixels[..., c])
    meta["parts"] = parts
    return channels, meta


def _read_parts(path):
    """(part name, channel names, pixels (H, W, C) float32) of every part, and the first part's
    attributes."""
    inp = open_image(path, "cannot read {path}: {reason}; check the path and that the file is "
                     "an image", unknown="not an image file")
    try:
        read, meta = [], None
        index = 0
        while inp.seek_subimage(index, 0):
            spec = inp.spec()
            part = spec.get_string_attribute("name") or f"part{index}"
            check_image_size(spec.width, spec.height, path, spec.nchannels)
            pixels = inp.read_image(index, 0, 0, spec.nchannels, "float")
            error = " ".join(inp.geterror().split())
            if pixels is None or error:  # a truncated TIFF gives zeros and an error
                raise SkylightError(f"{path}: part {part!r} is unreadable (truncated or corrupt): "
                                    f"{error or 'no pixels'}; copy the file again or write it "
                                    "anew")
            pixels = np.asarray(pixels, dtype=np.float32).reshape(
                spec.height, spec.width, spec.nchannels)
            if meta is None:
                meta = _attributes(spec)
            read.append((part, list(spec.channelnames), pixels))
            index += 1
    finally:
        inp.close()
    if not read:
        raise SkylightError(f"{path}: no image part could be read; copy the file again or "
                            "write it anew")
    return read, meta
