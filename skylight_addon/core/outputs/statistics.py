"""Descriptive statistics of luminance images and illuminance grids, and the sensor table.

The luminance statistics are those the seed paper reports for its renderings (minimum, maximum,
mean, median and standard deviation in cd/m2); the illuminance ones are the usual daylighting
figures (minimum, maximum, mean and the uniformity min / mean).
"""

import io

import numpy as np

from ..atomic import write_text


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


def write_illuminance_csv(path, points_m, normals, illuminance_lux, overwrite=False,
                          stderr_lux=None):
    """Write ``x,y,z,nx,ny,nz,lux,lux_stderr`` rows (positions [m], unit normals, illuminance
    [lx] and its standard error [lx], an empty cell where it is unknown)."""
    pts = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    nrm = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    lux = np.asarray(illuminance_lux, dtype=np.float64).reshape(-1)
    err = (np.full(lux.shape, np.nan) if stderr_lux is None
           else np.asarray(stderr_lux, dtype=np.float64).reshape(-1))
    if not (len(pts) == len(nrm) == len(lux) == len(err)):
        raise ValueError("points, normals and values must have equal lengths")
    out = io.StringIO()
    out.write("x,y,z,nx,ny,nz,lux,lux_stderr\n")
    for p, n, e, s in zip(pts, nrm, lux, err):
        error = f"{s:.4g}" if np.isfinite(s) else ""  # unknown: an empty cell, never nan
        out.write(f"{p[0]:.6g},{p[1]:.6g},{p[2]:.6g},{n[0]:.6g},{n[1]:.6g},{n[2]:.6g},{e:.6g},"
                  f"{error}\n")
    return write_text(path, out.getvalue(), overwrite)
