"""The sensor table of a render, ``illuminance.csv``: one row per sensor, its position, normal,
illuminance and the reading's standard error."""

import io

import numpy as np

from ..atomic import write_text


def write_illuminance_csv(path, points_m, normals, illuminance_lux, overwrite=False,
                          stderr_lux=None):
    """Write a render's sensor table: a ``x,y,z,nx,ny,nz,lux,lux_stderr`` row per sensor.

    Parameters
    ----------
    path : str or path-like
        The CSV file (written atomically, ``core.atomic.write_text``).
    points_m : array_like, shape (N, 3)
        The sensors' positions [m].
    normals : array_like, shape (N, 3)
        Their unit normals [-].
    illuminance_lux : array_like, shape (N,)
        Their illuminance [lx].
    overwrite : bool
        Replace a file that is there already.
    stderr_lux : array_like, shape (N,), optional
        The readings' standard errors [lx]; an empty cell where unknown (never ``nan``).

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ValueError
        For arrays of unequal lengths (a caller's mistake, not a user's).
    SkylightError
        For a file that exists (without ``overwrite``) or cannot be written.
    """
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
