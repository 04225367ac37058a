"""A display picture of an HDR picture: the logarithmic tone map of the previews.

Luminance is mapped logarithmically between its 0.1st and 99.9th percentiles (of the lit pixels)
to display values, each pixel keeping its chromaticity (its RGB over its luminance, clipped), and
encoded with a 1/2.2 gamma: every level from the shadows to a window reads, which a linear map of
a daylit scene does not allow.
"""

import math

import numpy as np

from ..photometry import relative_luminance


def log_tone_map(rgb):
    """8-bit display RGB of a scene-linear picture by the logarithmic tone map (module docstring).

    Parameters
    ----------
    rgb : array_like (H, W, 3)
        Scene-linear RGB, any positive scale.

    Returns
    -------
    ndarray of uint8 (H, W, 3)
        Display values, gamma 1/2.2; the 99.9th percentile of the lit pixels' luminance is white.
    """
    rgb = np.asarray(rgb, dtype=np.float64)
    y = relative_luminance(rgb)
    lit = y[y > 0]
    lo, hi = (np.percentile(lit, 0.1), np.percentile(lit, 99.9)) if lit.size else (1e-3, 1.0)
    t = np.clip((np.log(np.maximum(y, lo)) - math.log(lo)) / max(math.log(hi / lo), 1e-9), 0, 1)
    ratio = np.where(y[..., None] > 0, rgb / np.maximum(y[..., None], 1e-30), 1.0)
    display = np.clip(t[..., None] * np.clip(ratio, 0, 2), 0, 1) ** (1 / 2.2)
    return (display * 255).astype(np.uint8)
