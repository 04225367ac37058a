"""The fit's pictures: the photograph's patch luminances beside the fitted sky's, and the map of
their log ratio (the residual), each a sky dome seen from below (zenith in the middle, north at
the top, east on the left, altitude linear in the radius), patches masked out in grey.

Luminance is coloured on one log scale for both domes (a perceptual ramp from dark blue to
yellow); the residual ln(L_photo / L_model) on a diverging ramp, blue for a photograph darker
than the model, red for brighter, full colour at +-``RESIDUAL_RANGE`` (about +-40 %).
"""

import math

import numpy as np

from ..annual.reinhart import patch_of_direction
from ..optional import require

#: The residual's full-colour end [-] (ln 1.4 = 0.34).
RESIDUAL_RANGE = math.log(1.4)
_MASKED = np.array([90, 90, 90], dtype=np.float64)
_BACK = np.array([255, 255, 255], dtype=np.float64)
_RAMP = np.array([[13, 8, 135], [84, 2, 163], [139, 10, 165], [185, 50, 137], [219, 92, 104],
                  [244, 136, 73], [254, 188, 43], [240, 249, 33]], dtype=np.float64)


def dome_patches(size):
    """The Tregenza patch of every pixel of a square sky dome seen from below.

    Parameters
    ----------
    size : int
        The dome's width and height [pixels]: zenith in the middle, north at the top, east on the
        left, altitude linear in the radius.

    Returns
    -------
    ndarray
        int (size, size): patch index 0..144 (`core.annual.reinhart`, MF 1), -1 outside the dome.

    References
    ----------
    .. [1] P. R. Tregenza, "Subdivision of the sky hemisphere for luminance measurements",
       Lighting Research and Technology 19(1), 13-14, 1987.

    Examples
    --------
    Every one of Tregenza's 145 patches shows, the zenith patch (the last) in the middle:

    >>> import numpy as np
    >>> patch = dome_patches(64)
    >>> len(np.unique(patch[patch >= 0])), int(patch[32, 32]), int(patch[0, 0])
    (145, 144, -1)
    """
    c = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    x, y = np.meshgrid(-c, -c)          # east on the left, north at the top
    r = np.hypot(x, y)
    altitude = np.radians(90.0 * (1.0 - np.minimum(r, 1.0)))
    az = np.arctan2(x, y)
    d = np.stack((np.cos(altitude) * np.sin(az), np.cos(altitude) * np.cos(az),
                  np.sin(altitude)), axis=-1)
    patch = patch_of_direction(d, 1) - 1
    return np.where(r <= 1.0, patch, -1)


def _ramp(t, ramp):
    t = np.clip(t, 0.0, 1.0) * (len(ramp) - 1)
    i = np.minimum(t.astype(int), len(ramp) - 2)
    f = (t - i)[..., None]
    return ramp[i] * (1 - f) + ramp[i + 1] * f


def _dome(values, patch, colour):
    """RGB (size, size, 3) of per-patch ``values`` (NaN: masked) coloured by ``colour``."""
    out = np.broadcast_to(_BACK, patch.shape + (3,)).copy()
    inside = patch >= 0
    v = np.asarray(values, dtype=np.float64)[np.maximum(patch, 0)]
    ok = inside & np.isfinite(v)
    out[inside & ~ok] = _MASKED
    out[ok] = colour(v[ok])
    return out


def luminance_domes(photo, model, size=256):
    """The two domes (photograph, model) on a shared log luminance scale, and the scale's ends.

    Parameters
    ----------
    photo, model : ndarray
        Per-patch luminances (145,) [cd/m2]; NaN for a masked patch.
    size : int
        Each dome's width [pixels].

    Returns
    -------
    photo_rgb, model_rgb : ndarray
        float RGB (size, size, 3), 0..255.
    scale : tuple of float
        The log scale's ends (low, high) [cd/m2].
    """
    patch = dome_patches(size)
    both = np.concatenate([photo[np.isfinite(photo)], model[np.isfinite(model)]])
    both = both[both > 0]
    lo, hi = (float(both.min()), float(both.max())) if both.size else (1.0, 10.0)
    hi = max(hi, lo * 1.01)

    def colour(v):
        return _ramp((np.log(np.maximum(v, lo)) - math.log(lo)) / (math.log(hi) - math.log(lo)),
                     _RAMP)
    return _dome(photo, patch, colour), _dome(model, patch, colour), (lo, hi)


def residual_dome(photo, model, size=256):
    """The dome of ln(photo / model) per patch on the diverging ramp (module docstring).

    Parameters
    ----------
    photo, model : ndarray
        Per-patch luminances (145,) [cd/m2]; NaN for a masked patch.
    size : int
        The dome's width [pixels].

    Returns
    -------
    ndarray
        float RGB (size, size, 3), 0..255; white for a ratio of 1, full blue or red at
        -+``RESIDUAL_RANGE``.
    """
    patch = dome_patches(size)
    with np.errstate(invalid="ignore", divide="ignore"):
        res = np.log(photo / model)
    blue, white, red = (np.array(c, dtype=np.float64) for c in
                        ((33, 102, 172), (247, 247, 247), (178, 24, 43)))

    def colour(v):
        t = np.clip(v / RESIDUAL_RANGE, -1.0, 1.0)[..., None]
        return np.where(t < 0, white + (blue - white) * (-t), white + (red - white) * t)
    return _dome(res, patch, colour)


def fit_figure(photo, model, label, size=256):
    """The figure: photograph | fitted sky | residual, with titles, as a PIL image.

    Parameters
    ----------
    photo, model : ndarray
        Per-patch luminances (145,) [cd/m2]; NaN for a masked patch.
    label : str
        The fitted sky's label, in the title.
    size : int
        Each dome's width [pixels].

    Returns
    -------
    PIL.Image.Image
        RGB, three domes side by side with the luminance scale written below.

    Raises
    ------
    SkylightError
        Without Pillow (``core.optional.require``).
    """
    require("PIL", "The fit figure")
    from PIL import Image, ImageDraw  # optional wheel (core.optional)

    a, b, (lo, hi) = luminance_domes(photo, model, size)
    c = residual_dome(photo, model, size)
    pad, title = 8, 30
    canvas = np.full((size + title + 2 * pad + 20, 3 * size + 4 * pad, 3), 255, dtype=np.uint8)
    for i, dome in enumerate((a, b, c)):
        x = pad + i * (size + pad)
        canvas[title:title + size, x:x + size] = np.clip(dome, 0, 255).astype(np.uint8)
    im = Image.fromarray(canvas)
    draw = ImageDraw.Draw(im)
    for i, text in enumerate(("photograph, patch means", f"fitted {label}",
                              "ln(photo / model), +-0.34")):
        draw.text((pad + i * (size + pad), 8), text, fill=(0, 0, 0))
    draw.text((pad, title + size + 6), f"luminance {lo:.3g} .. {hi:.3g} cd/m2 (log scale); "
              "grey: masked; N up, E left", fill=(0, 0, 0))
    return im


def residual_figure(photo, model, size=256):
    """The residual map alone, as a PIL image.

    Parameters
    ----------
    photo, model : ndarray
        Per-patch luminances (145,) [cd/m2]; NaN for a masked patch.
    size : int
        The dome's width [pixels].

    Returns
    -------
    PIL.Image.Image
        RGB (size, size).

    Raises
    ------
    SkylightError
        Without Pillow (``core.optional.require``).
    """
    require("PIL", "The residual map")
    from PIL import Image  # optional wheel (core.optional)

    return Image.fromarray(np.clip(residual_dome(photo, model, size), 0, 255).astype(np.uint8))
