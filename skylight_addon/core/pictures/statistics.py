"""Descriptive statistics of luminance images and illuminance grids.

The luminance statistics are those the seed paper reports for its renderings (minimum, maximum,
mean, median and standard deviation in cd/m2); the illuminance ones are the usual daylighting
figures (minimum, maximum, mean and the uniformity min / mean).
"""

import numpy as np


def luminance_statistics(luminance_cd_m2, mask=None):
    """Statistics of a luminance image over its finite pixels (and a mask's, if given).

    The figures the seed paper's table gives of its renderings.

    Parameters
    ----------
    luminance_cd_m2 : array_like (H, W)
        Luminance [cd/m2].
    mask : array_like of bool (H, W) or None
        The pixels to count (an image circle, a region).

    Returns
    -------
    dict
        ``min_cd_m2``, ``max_cd_m2``, ``mean_cd_m2``, ``median_cd_m2``, ``std_cd_m2`` (the
        population's) [cd/m2] and ``pixels``.

    Raises
    ------
    ValueError
        When no finite pixel is left.

    Examples
    --------
    >>> stats = luminance_statistics([[100.0, 300.0], [float("nan"), 200.0]])
    >>> stats["mean_cd_m2"], stats["median_cd_m2"], stats["pixels"]
    (200.0, 200.0, 3)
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
    """Min, max, mean and the uniformity min / mean of sensor values.

    Parameters
    ----------
    illuminance_lux : array_like
        The sensors' illuminance [lx].

    Returns
    -------
    dict
        ``min_lux``, ``max_lux``, ``mean_lux`` [lx], ``uniformity_min_mean`` [-] (NaN for a mean
        of 0) and ``sensors``.

    Raises
    ------
    ValueError
        For no value.

    Examples
    --------
    >>> illuminance_statistics([200.0, 400.0, 600.0])["uniformity_min_mean"]
    0.5
    """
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
