"""8-bit PNG outputs (false colour, heat maps, previews, masks) that record how they were made.

Each PNG carries text chunks (``tEXt``, readable by Pillow, ``pngcheck -t``, exiftool): the
standard ``Software`` keyword (skylight and its version) and a ``skylight`` keyword holding the
caller's metadata as one JSON object (sky, site, time, samples ...), always with K and the
skylight version in it, as every skylight output records them (DESIGN.md).

References
----------
1. W3C, "Portable Network Graphics (PNG) Specification (Third Edition)", section 11.3.3
   (textual information, predefined keyword "Software").
"""

import json

from ..atomic import atomic_path
from ..constants import K_LM_PER_W, SKYLIGHT_VERSION

#: Text-chunk keyword under which the JSON metadata is stored.
METADATA_KEY = "skylight"


def png_text_chunks(metadata=None):
    """The text chunks {keyword: text} recording ``metadata`` (a JSON-friendly dict)."""
    record = {"skylight_version": SKYLIGHT_VERSION, "K_lm_per_W": K_LM_PER_W}
    record.update(metadata or {})
    # ensure_ascii: tEXt chunks are Latin-1; default=str keeps datetimes and paths readable.
    return {"Software": f"skylight {SKYLIGHT_VERSION}",
            METADATA_KEY: json.dumps(record, ensure_ascii=True, default=str, sort_keys=True)}


def png_metadata(metadata=None):
    """:func:`png_text_chunks` of ``metadata`` as a Pillow ``PngInfo``."""
    from PIL.PngImagePlugin import PngInfo

    info = PngInfo()
    for keyword, text in png_text_chunks(metadata).items():
        info.add_text(keyword, text)
    return info


def write_png(path, picture, metadata=None, overwrite=False):
    """Save ``picture`` (a PIL image) as a PNG at ``path`` atomically, with metadata chunks."""
    with atomic_path(path, overwrite) as tmp:
        picture.save(tmp, format="PNG", pnginfo=png_metadata(metadata))
    return path

