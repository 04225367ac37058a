"""Sensor point tables: reading ``x,y,z,nx,ny,nz`` CSV files and laying out regular grids.

Positions are in metres in world axes (+x east, +y north, +z up); normals are unit vectors in
the direction the sensor faces (the hemisphere it collects light from).
"""

import csv
from pathlib import Path

import numpy as np

from .errors import SkylightError

#: Columns of a sensor-point CSV file, in order.
COLUMNS = ("x", "y", "z", "nx", "ny", "nz")


def read_sensor_points(path):
    """Read a CSV of ``x,y,z,nx,ny,nz`` rows [m, unit normal]; a header row is optional.

    Parameters
    ----------
    path : str or path-like
        The table; ``#`` rows are comments, the first row may be the column names.

    Returns
    -------
    points_m : ndarray, shape (N, 3)
        Positions [m].
    normals : ndarray, shape (N, 3), normalised
        The directions the sensors face.

    Raises
    ------
    SkylightError
        For a missing file, a row that is not six finite numbers, no row, or a zero normal:
        one line naming the file and row.
    """
    path = Path(path)
    if not path.is_file():
        raise SkylightError(f"sensor point file {path} not found; check the path")
    rows = []
    with open(path, newline="", encoding="utf-8") as handle:
        for number, row in enumerate(csv.reader(handle), start=1):
            cells = [c.strip() for c in row if c.strip() != ""]
            if not cells or cells[0].startswith("#"):
                continue
            try:
                values = [float(c) for c in cells[:6]]
            except ValueError:
                if number == 1 and [c.lower() for c in cells[:6]] == list(COLUMNS):
                    continue
                raise SkylightError(f"{path}:{number}: expected numbers x,y,z,nx,ny,nz, got {row}")
            if len(values) != 6:
                raise SkylightError(f"{path}:{number}: expected 6 values x,y,z,nx,ny,nz, got {len(values)}")
            if not all(np.isfinite(values)):
                raise SkylightError(f"{path}:{number}: x,y,z,nx,ny,nz must be finite numbers, "
                                    f"got {row}")
            rows.append(values)
    if not rows:
        raise SkylightError(f"{path} holds no sensor points; write one row x,y,z,nx,ny,nz per "
                            "sensor (metres, then the facing direction)")
    table = np.asarray(rows, dtype=np.float64)
    normals = table[:, 3:]
    length = np.linalg.norm(normals, axis=1)
    if np.any(length < 1e-9):
        bad = int(np.argmin(length)) + 1
        raise SkylightError(f"{path}: sensor {bad} has a zero normal; give the direction it faces")
    return table[:, :3], normals / length[:, None]


def grid_in_polygon(polygon_m, normal, spacing_m, height_m):
    """Regular sensor points over a planar polygon, lifted along its normal.

    Points lie on a square lattice of pitch ``spacing_m`` in the polygon's plane, the first half a
    pitch in from the polygon's bounding box (as workplane grids are laid out), keeping those inside
    the polygon, then moved ``height_m`` along ``normal``.

    Parameters
    ----------
    polygon_m : array_like, shape (M, 3)
        The polygon's corners [m], in order.
    normal : array_like, shape (3,)
        The face's normal (the sensors face this way).
    spacing_m, height_m : float
        Grid pitch and height above the face [m].

    Returns
    -------
    ndarray, shape (N, 3)
        The points [m]; none when the polygon is narrower than one pitch.

    Raises
    ------
    SkylightError
        For a spacing that is not positive.

    Examples
    --------
    A 2 m x 1 m floor at a 0.5 m pitch: 4 x 2 points, the first a quarter metre in, 0.8 m up.

    >>> floor = [[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0]]
    >>> points = grid_in_polygon(floor, [0, 0, 1], 0.5, 0.8)
    >>> len(points), sorted({round(float(x), 3) for x in points[:, 0]}), float(points[0, 2])
    (8, [0.25, 0.75, 1.25, 1.75], 0.8)
    """
    if spacing_m <= 0:
        raise SkylightError(f"sensor spacing must be > 0 m, got {spacing_m}")
    poly = np.asarray(polygon_m, dtype=np.float64)
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n)
    # In-plane axes: for a horizontal face keep the world's x and y so grids line up with walls.
    helper = np.array([0.0, 1.0, 0.0]) if abs(n[2]) > 0.9 else np.array([0.0, 0.0, 1.0])
    u = np.cross(helper, n)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    origin = poly[0]
    uv = np.stack([(poly - origin) @ u, (poly - origin) @ v], axis=1)
    lo, hi = uv.min(axis=0), uv.max(axis=0)
    counts = np.floor((hi - lo) / spacing_m + 1e-9).astype(int)
    if np.any(counts < 1):
        return np.zeros((0, 3))
    offset = lo + 0.5 * ((hi - lo) - (counts - 1) * spacing_m)
    gu = offset[0] + spacing_m * np.arange(counts[0])
    gv = offset[1] + spacing_m * np.arange(counts[1])
    mu, mv = np.meshgrid(gu, gv, indexing="xy")
    cand = np.stack([mu.ravel(), mv.ravel()], axis=1)
    inside = _points_in_polygon(cand, uv)
    cand = cand[inside]
    return origin + cand[:, :1] * u + cand[:, 1:] * v + height_m * n


def _points_in_polygon(points, polygon):
    """Even-odd rule for 2-D ``points`` (N, 2) against ``polygon`` (M, 2)."""
    x, y = points[:, 0], points[:, 1]
    inside = np.zeros(len(points), dtype=bool)
    px, py = polygon[:, 0], polygon[:, 1]
    for i in range(len(polygon)):
        j = i - 1
        crosses = (py[i] > y) != (py[j] > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = px[j] + (y - py[j]) * (px[i] - px[j]) / (py[i] - py[j])
        inside ^= crosses & (x < x_cross)
    return inside
