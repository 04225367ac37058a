"""A picture's EXIF exposure facts, read with OpenImageIO: one reader for the HDR merge and the
capture session.

OpenImageIO names the EXIF tags ``ExposureTime``, ``FNumber``, ``Exif:PhotographicSensitivity``
(ISO, older files ``Exif:ISOSpeedRatings``), ``Make``, ``Model``, ``Exif:LensModel`` and
``Exif:DateTimeOriginal``; rationals may come as (numerator, denominator) pairs.
"""

import math

#: The facts :func:`exif_facts` returns, all None where the picture does not say.
EXIF_KEYS = ("exposure_time_s", "f_number", "iso", "make", "model", "lens", "capture_time")


def _number(spec, *names):
    for name in names:
        value = spec.getattribute(name)
        if value is None:
            continue
        if isinstance(value, (tuple, list)):
            value = value[0] if len(value) == 1 else (value[0] / value[1] if value[1] else None)
        try:
            value = float(value)
        except (TypeError, ValueError):
            continue
        if value > 0 and math.isfinite(value):  # a broken rational (n/0) reads as inf
            return value
    return None


def _text(spec, *names):
    for name in names:
        value = spec.getattribute(name)
        if isinstance(value, str) and value.strip():
            return value.strip()
    return None


def _iso_time(text):
    """EXIF 'YYYY:MM:DD HH:MM:SS' as ISO 8601 'YYYY-MM-DDTHH:MM:SS' (other text unchanged)."""
    if text and len(text) >= 19 and text[4] == ":" and text[7] == ":":
        return text[:4] + "-" + text[5:7] + "-" + text[8:10] + "T" + text[11:19]
    return text


def exif_facts(spec):
    """The EXIF facts (``EXIF_KEYS``) of an OpenImageIO ``ImageSpec``.

    Parameters
    ----------
    spec : OpenImageIO.ImageSpec
        The picture's header.

    Returns
    -------
    dict
        ``exposure_time_s`` [s], ``f_number`` [-], ``iso`` [-], ``make``, ``model``, ``lens`` and
        ``capture_time`` (ISO 8601, local as recorded); None where the header has none.

    References
    ----------
    .. [1] CIPA DC-008, "Exchangeable image file format for digital still cameras: Exif".
    """
    return {
        "exposure_time_s": _number(spec, "ExposureTime", "Exif:ExposureTime"),
        "f_number": _number(spec, "FNumber", "Exif:FNumber"),
        "iso": _number(spec, "Exif:PhotographicSensitivity", "Exif:ISOSpeedRatings"),
        "make": _text(spec, "Make"),
        "model": _text(spec, "Model"),
        "lens": _text(spec, "Exif:LensModel", "LensModel"),
        "capture_time": _iso_time(_text(spec, "Exif:DateTimeOriginal", "DateTime")),
    }


def read_exif(path):
    """The EXIF facts of a picture file (`exif_facts`).

    Parameters
    ----------
    path : str or path-like
        The picture.

    Returns
    -------
    dict
        As `exif_facts`; all None for a file OpenImageIO cannot open (a camera's raw format it
        does not read, say).
    """
    import OpenImageIO as oiio  # optional: Blender ships it, a plain Python may lack it

    image = oiio.ImageInput.open(str(path))
    if image is None:
        oiio.geterror()  # clear the error OpenImageIO keeps for the next caller
        return dict.fromkeys(EXIF_KEYS)
    try:
        return exif_facts(image.spec())
    finally:
        image.close()
