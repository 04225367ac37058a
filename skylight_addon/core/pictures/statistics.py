"""Descriptive statistics of luminance images and illuminance grids.

The luminance statistics are those the seed paper reports for its renderings (minimum, maximum,
mean, median and standard deviation in cd/m2); the illuminance ones are the usual daylighting
figures (minimum, maximum, mean and the uniformity min / mean).
"""

import numpy as np


def luminance_statistics(luminance_cd_m2, mask=None):
    """Statistics of a luminance image [cd/m2] over its finite pixels (and ``mask`` if given).

    Returns a dict with ``min``, ``max``, ``mean``, ``median``, ``std`` [cd/m2] and ``pixels``.
    """
    lum = np.asarray(luminance_cd_m2, dtype=np.float64)
    keep = np.isfinite(lum)
    if mask is not None:
        keep &= np.asarray(mask, dtype=bool)
    values = lum[keep]
    if values.size == 0:
        raise ValueError("no finite luminance values to summarise")
    return {
        "min_cd_m2": float(values.min()),
        "max_cd_m2": float(values.max()),
        "mean_cd_m2": float(values.mean()),
        "median_cd_m2": float(np.median(values)),
        "std_cd_m2": float(values.std()),
        "pixels": int(values.size),
    }


def illuminance_statistics(illuminance_lux):
    """Min, max, mean [lx] and uniformity min/mean [1] of sensor values."""
    lux = np.asarray(illuminance_lux, dtype=np.float64).reshape(-1)
    if lux.size == 0:
        raise ValueError("no sensor values to summarise")
    mean = float(lux.mean())
    return {
        "min_lux": float(lux.min()),
        "max_lux": float(lux.max()),
        "mean_lux": mean,
        "uniformity_min_mean": float(lux.min() / mean) if mean > 0 else float("nan"),
        "sensors": int(lux.size),
    }
