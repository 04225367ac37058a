"""Shared drawing helpers for the PNG outputs: the colour scale, fonts and legend ticks."""

import math

import numpy as np
from PIL import ImageFont

from ..errors import SkylightError

#: Control points of the false-colour scale (position in [0, 1] -> linear-ish sRGB 0..255):
#: dark blue (low) through cyan, green, yellow and orange to red and white-pink (high). Chosen so
#: that neighbouring legend steps differ in hue and the order reads without a key.
_SCALE_POINTS = np.array([0.0, 0.15, 0.32, 0.5, 0.66, 0.82, 1.0])
_SCALE_COLOURS = np.array(
    [
        [20, 20, 110],
        [30, 90, 220],
        [20, 190, 210],
        [60, 200, 60],
        [240, 225, 40],
        [240, 110, 20],
        [200, 20, 40],
    ],
    dtype=np.float64,
)


def scale_colours(t):
    """sRGB colours of false-colour scale positions.

    Parameters
    ----------
    t : array_like
        Positions in [0, 1] (clipped; NaN is 0).

    Returns
    -------
    ndarray of uint8 (t.shape + (3,))
        Interpolated between the scale's control points, dark blue at 0 to red at 1.
    """
    t = np.clip(np.nan_to_num(np.asarray(t, dtype=np.float64), nan=0.0), 0.0, 1.0)
    out = np.empty(t.shape + (3,), dtype=np.float64)
    for channel in range(3):
        out[..., channel] = np.interp(t, _SCALE_POINTS, _SCALE_COLOURS[:, channel])
    return np.round(out).astype(np.uint8)


def font(size_px):
    """Pillow's built-in scalable font at a size.

    Parameters
    ----------
    size_px : int or float
        The size [px]; at least 8.

    Returns
    -------
    PIL.ImageFont.FreeTypeFont
        The font.
    """
    return ImageFont.load_default(size=max(8, int(size_px)))


def format_value(value):
    """A short label for a photometric value: 3 significant figures, no exponent below 1e6.

    Parameters
    ----------
    value : float
        The value, in its unit.

    Returns
    -------
    str
        The label; ``n/a`` when it is not finite.

    Examples
    --------
    >>> format_value(12345.0), format_value(3.14159), format_value(0.01234), format_value(2.5e7)
    ('12345', '3.14', '0.012', '2.5e+07')
    """
    if not np.isfinite(value):
        return "n/a"
    magnitude = abs(value)
    if magnitude >= 1e6:
        return f"{value:.2g}"
    if magnitude >= 100:
        return f"{value:.0f}"
    if magnitude >= 10:
        return f"{value:.1f}"
    if magnitude >= 1:
        return f"{value:.2f}"
    if magnitude == 0:
        return "0"
    return f"{value:.2g}"


def check_range(low, high, log=True):
    """Refuse a range that cannot be a colour scale.

    Parameters
    ----------
    low, high : float
        The ends [the values' unit].
    log : bool
        A log scale, which needs low > 0.

    Raises
    ------
    SkylightError
        For ends that are not finite, high <= low, or (log) low <= 0.
    """
    if not (np.isfinite(low) and np.isfinite(high)) or high <= low:
        raise SkylightError(f"colour scale range {low:g} .. {high:g} is empty or not finite; "
                            "give MIN,MAX with MIN < MAX (e.g. 10,10000), or leave the range "
                            "out to choose it from the image")
    if log and low <= 0:
        raise SkylightError(f"a log colour scale needs a positive lower end, got {low:g}; give "
                            "MIN > 0 (e.g. 1,10000) or use a linear scale for a range from 0")


class Scale:
    """A value-to-position mapping on [low, high] (units of the values), log or linear.

    Parameters
    ----------
    low, high : float
        The ends of the scale [same unit as the values]; for a log scale both must be > 0.
    log : bool
        Logarithmic (default) or linear spacing.
    """

    def __init__(self, low, high, log=True):
        check_range(low, high, log)
        self.low, self.high, self.log = float(low), float(high), bool(log)

    def position(self, values):
        """Scale positions in [0, 1] (clipped) of ``values``."""
        values = np.asarray(values, dtype=np.float64)
        if self.log:
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (np.log10(np.maximum(values, 1e-30)) - math.log10(self.low)) / (
                    math.log10(self.high) - math.log10(self.low)
                )
        else:
            t = (values - self.low) / (self.high - self.low)
        return np.clip(t, 0.0, 1.0)

    def value(self, t):
        """The value at scale position ``t`` (inverse of :meth:`position`)."""
        t = np.asarray(t, dtype=np.float64)
        if self.log:
            return 10.0 ** (math.log10(self.low) + t * (math.log10(self.high) - math.log10(self.low)))
        return self.low + t * (self.high - self.low)


def auto_range(values, log=True):
    """A legend range covering the finite values: robust percentiles, rounded outward.

    For a log scale: from the 1st to the 99.9th percentile of the positive values, widened to
    whole 1-2-5 steps. For a linear scale: 0 to the 99.9th percentile rounded up by
    `nice_ceiling`.

    Parameters
    ----------
    values : array_like
        The values, in their unit.
    log : bool
        For a log scale.

    Returns
    -------
    low, high : float
        The range [the values' unit]; (0.1, 1) or (0, 1) without values.

    Examples
    --------
    >>> auto_range([3.0, 40.0, 900.0], log=False)
    (0.0, 1000.0)
    """
    values = np.asarray(values, dtype=np.float64)
    values = values[np.isfinite(values)]
    if log:
        positive = values[values > 0]
        if positive.size == 0:
            return 0.1, 1.0
        low = float(np.percentile(positive, 1.0))
        high = float(np.percentile(positive, 99.9))
        low, high = _step_down(low), _step_up(high)
        if high <= low:
            high = _step_up(low * 1.0001)
        return low, high
    if values.size == 0:
        return 0.0, 1.0
    return 0.0, nice_ceiling(max(float(np.percentile(values, 99.9)), 1e-12))


def _steps_around(value, mantissas=(1.0, 2.0, 5.0)):
    decade = 10.0 ** math.floor(math.log10(value))
    return [decade * f * m for f in (0.1, 1.0, 10.0) for m in mantissas] + [decade * 100.0]


def nice_ceiling(value):
    """A value rounded up to 1, 1.5, 2, 2.5, 3, 4, 5, 6 or 8 times a power of ten.

    Parameters
    ----------
    value : float
        The value; 0 or less gives 1.

    Returns
    -------
    float
        The rounded value.

    Examples
    --------
    >>> nice_ceiling(730.0), nice_ceiling(1.2)
    (800.0, 1.5)
    """
    if value <= 0:
        return 1.0
    return min(s for s in _steps_around(value, (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0))
               if s >= value * (1 - 1e-9))


def _step_up(value):
    return min(s for s in _steps_around(value) if s >= value * (1 - 1e-9))


def _step_down(value):
    return max(s for s in _steps_around(value) if s <= value * (1 + 1e-9))
