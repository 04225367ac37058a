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
    """The text chunks of ``provenance`` (an empty record when None) as a Pillow ``PngInfo``."""
    from PIL.PngImagePlugin import PngInfo  # optional wheel (core.optional)

    info = PngInfo()
    for keyword, text in (provenance or Provenance()).png_text_chunks().items():
        info.add_text(keyword, text)
    return info


def write_png(path, picture, provenance=None, overwrite=False):
    """Save ``picture`` (a PIL image) as a PNG at ``path`` atomically, recording ``provenance``.

    A plain dict in place of the record, the earlier release's spelling, is accepted for one
    release as the record's settings (with a DeprecationWarning).
    """
    provenance = as_provenance(provenance, "write_png")
    with atomic_path(path, overwrite) as tmp:
        picture.save(tmp, format="PNG", pnginfo=png_metadata(provenance))
    return path
