"""Radiance sensor files (``.pts``): one sensor a line, ``x y z dx dy dz``.

The position [scene units] and the direction the sensor faces, separated by white space (or
commas); ``#`` starts a comment. This is what ``rtrace -I`` reads on its standard input.
"""

from pathlib import Path

import numpy as np

from ..errors import SkylightError

#: Most sensors one file may hold, and its largest size [bytes].
MAX_POINTS = 1_000_000
MAX_BYTES = 128 * 2 ** 20


def read_points(path, max_points=MAX_POINTS):
    """Sensor positions and unit directions from a ``.pts`` file (what ``rtrace -I`` reads).

    Parameters
    ----------
    path : str or path-like
        The sensor file: ``x y z dx dy dz`` a line, white space or commas between, ``#`` comments.
    max_points : int
        Most sensors the file may hold.

    Returns
    -------
    positions : ndarray
        (N, 3) [scene units].
    directions : ndarray
        (N, 3) unit vectors the sensors face.

    Raises
    ------
    SkylightError
        A missing or oversized file, a line that is not six finite numbers, a zero direction,
        no sensor, more than ``max_points``: one line naming the file and line.

    References
    ----------
    .. [1] Radiance's rtrace(1) manual page (``-I``: origin and direction of each sensor).
    """
    path = Path(path)
    if not path.is_file():
        raise SkylightError(f"sensor file {path} not found; check the path")
    if path.stat().st_size > MAX_BYTES:
        raise SkylightError(f"{path}: larger than {MAX_BYTES // 2 ** 20} MiB; split it")
    rows = []
    with open(path, encoding="utf-8", errors="replace") as handle:
        for number, line in enumerate(handle, start=1):
            text = line.split("#", 1)[0].replace(",", " ").split()
            if not text:
                continue
            try:
                values = [float(v) for v in text]
            except ValueError:
                values = []
            if len(values) != 6 or not np.all(np.isfinite(values)):
                raise SkylightError(f"{path.name}:{number}: expected six numbers x y z dx dy dz, "
                                    f"got {line.strip()[:60]!r}; fix the line")
            if not any(values[3:]):
                raise SkylightError(f"{path.name}:{number}: the direction is zero; give the "
                                    "direction the sensor faces")
            rows.append(values)
            if len(rows) > max_points:
                raise SkylightError(f"{path.name}: more than {max_points:,} sensors; split it")
    if not rows:
        raise SkylightError(f"{path.name} holds no sensor; write one line x y z dx dy dz per "
                            "sensor")
    table = np.asarray(rows, dtype=np.float64)
    return table[:, :3], table[:, 3:] / np.linalg.norm(table[:, 3:], axis=1)[:, None]
