"""8-bit PNG outputs (false colour, heat maps, previews, masks) that record how they were made.

Each PNG carries text chunks (``tEXt``, readable by Pillow, ``pngcheck -t``, exiftool): the
standard ``Software`` keyword (skylight and its version) and a ``skylight`` keyword holding the
output's :class:`core.provenance.Provenance` as one JSON object (sky, site, time, samples, K,
version ...), as every skylight output records them (DESIGN.md).

References
----------
1. W3C, "Portable Network Graphics (PNG) Specification (Third Edition)", section 11.3.3
   (textual information, predefined keyword "Software").
"""

from ..atomic import atomic_path
from ..provenance import Provenance, as_provenance


def png_metadata(provenance=None):
    """The text chunks of a provenance record as a Pillow ``PngInfo``.

    Parameters
    ----------
    provenance : core.provenance.Provenance or None
        The record; None writes an empty one.

    Returns
    -------
    PIL.PngImagePlugin.PngInfo
        ``Software`` and ``skylight`` ``tEXt`` chunks [1]_.

    References
    ----------
    .. [1] W3C, "Portable Network Graphics (PNG) Specification (Third Edition)", section 11.3.3.
    """
    from PIL.PngImagePlugin import PngInfo  # optional wheel (core.optional)

    info = PngInfo()
    for keyword, text in (provenance or Provenance()).png_text_chunks().items():
        info.add_text(keyword, text)
    return info


def write_png(path, picture, provenance=None, overwrite=False):
    """Save a PIL image as a PNG atomically, recording how it was made.

    A plain dict in place of the record, the earlier release's spelling, is accepted for one
    release as the record's settings (with a DeprecationWarning).

    Parameters
    ----------
    path : str or path-like
        The PNG to write.
    picture : PIL.Image.Image
        The picture.
    provenance : core.provenance.Provenance or dict or None
        How it was made.
    overwrite : bool
        Allow replacing an existing file.

    Returns
    -------
    str or path-like
        ``path``.

    Raises
    ------
    SkylightError
        When the file exists (without ``overwrite``) or its folder cannot be written
        (``core.atomic``).
    """
    provenance = as_provenance(provenance, "write_png")
    with atomic_path(path, overwrite) as tmp:
        picture.save(tmp, format="PNG", pnginfo=png_metadata(provenance))
    return path
