"""The sensor table of a render, ``illuminance.csv``: one row per sensor, its position, normal,
illuminance and the reading's standard error."""

import io

import numpy as np

from ..atomic import write_text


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
