"""The files of ``skylight annual``, written from arrays into a folder (a staging folder the job
moves into place when all of them exist), each recording the job's ``core.provenance`` record:

- ``annual.npz`` (uncompressed): ``illuminance_lux`` and ``direct_sun_lux`` (records, sensors) [lx], the
  sensors' ``points_m`` and ``normals``, each record's ``month``, ``day`` and interval start
  ``start_hour`` (local standard time), ``occupied`` and ``daylight_hours`` (EN 17037), every
  per-sensor metric, the coefficients (``dc_sky``, ``dc_sun_direct``, ``dc_centre_indirect``,
  ``centre_patches``) and the sky matrix (``sky``, ``sun_normal_lux``, ``sun_direction``), and
  ``provenance`` (the record as JSON text);
- ``annual.csv``: one row per record (month, day, start hour, then each sensor's lux);
- ``metrics.csv``: one row per sensor (position, normal and every per-sensor metric);
- ``metrics.json``: the record, the grid's metrics (sDA, ASE, EN 17037, means) and timings;
- a plan-view heat map per metric (``da.png``, ``cda.png``, ``udi_useful.png``,
  ``udi_exceeded.png``, ``direct_sun_hours.png``), like ``illuminance.png``.
"""

import io

import numpy as np

from ..atomic import atomic_path, write_json, write_text
from ..finite import cell, json_text
from ..pictures.heatmap import write_heatmap

#: The files of an annual job, in the order they are written.
ANNUAL_FILES = ("annual.npz", "annual.csv", "metrics.csv", "metrics.json", "da.png", "cda.png",
                "udi_useful.png", "udi_exceeded.png", "direct_sun_hours.png")
#: Heat maps: file -> (metric, quantity, unit, scale factor, value range).
HEATMAPS = {
    "da.png": ("da", "Daylight autonomy DA 300 lx", "%", 100.0, (0.0, 100.0)),
    "cda.png": ("cda", "Continuous DA 300 lx", "%", 100.0, (0.0, 100.0)),
    "udi_useful.png": ("udi_useful", "UDI 100-3000 lx", "%", 100.0, (0.0, 100.0)),
    "udi_exceeded.png": ("udi_exceeded", "UDI above 3000 lx", "%", 100.0, (0.0, 100.0)),
    "direct_sun_hours.png": ("direct_sun_hours", "Direct sun >= 1000 lx", "h", 1.0, None),
}


def _npz(path, arrays):
    """``arrays`` as an uncompressed .npz: deflating a year at 4,096 sensors took minutes on
    two CPUs (175 s against 2.4 s uncompressed, 180 against 404 MB)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as handle:
            np.savez(handle, **arrays)


def _lux_cells(row):
    """One record's illuminances [lx] as cells of 4 significant digits (``core.finite.cell``),
    formatted in one operation where all are finite (a year at 4,096 sensors: 6 s against 62 s
    cell by cell)."""
    if np.isfinite(row).all():
        return ",".join(["%.4g"] * len(row)) % tuple(row.tolist())
    return ",".join(cell(v, ".4g") for v in row)


def write_annual_outputs(folder, provenance, records, sensors, hourly, per_sensor, grid,
                         coefficients, sky, summary):
    """Write ``ANNUAL_FILES`` into a folder (module docstring).

    Parameters
    ----------
    folder : pathlib.Path
        The job's output (staging) folder.
    provenance : core.provenance.Provenance
        How the job was made, recorded in every file.
    records : dict
        ``month``, ``day``, ``start_hour``, ``occupied`` and ``daylight_hours`` arrays (records,).
    sensors : tuple of ndarray
        (points (N, 3) [m], normals (N, 3)).
    hourly : HourlyIlluminance
        The total and direct-sun illuminance [lx] (records, sensors).
    per_sensor : dict
        `core.annual.metrics.sensor_metrics`'s result.
    grid : dict
        `core.annual.metrics.grid_metrics`'s result.
    coefficients : Coefficients
        The daylight coefficients [lx per unit].
    sky : SkyMatrix
        The year's sky.
    summary : dict
        More for metrics.json (timings, counts).

    Returns
    -------
    dict
        metrics.json's document.

    Raises
    ------
    SkylightError
        For a value that is not finite in a table, or a file that cannot be written
        (``core.atomic``, ``core.finite``).
    """
    points, normals = sensors
    record = provenance.as_record()
    _npz(folder / "annual.npz", {
        "illuminance_lux": hourly.total.astype(np.float32),
        "direct_sun_lux": hourly.direct_sun.astype(np.float32),
        "points_m": points, "normals": normals, **records,
        **{name: values for name, values in per_sensor.items()},
        "dc_sky": coefficients.sky, "dc_sun_direct": coefficients.sun_direct,
        "dc_centre_indirect": coefficients.centre_indirect,
        "centre_patches": coefficients.centre_patches, "sky": sky.sky,
        "sun_normal_lux": sky.sun_normal_lux, "sun_direction": sky.sun_direction,
        "provenance": np.array(json_text(record, "annual.npz"))})
    out = io.StringIO()
    out.write("month,day,start_hour," + ",".join(f"sensor_{i}" for i in range(len(points)))
              + "\n")
    for month, day, hour, row in zip(records["month"], records["day"], records["start_hour"],
                                     hourly.total):
        out.write(f"{month},{day},{hour:g}," + _lux_cells(row) + "\n")
    write_text(folder / "annual.csv", out.getvalue())
    names = list(per_sensor)
    out = io.StringIO()
    out.write("x,y,z,nx,ny,nz," + ",".join(names) + "\n")
    for i, (p, n) in enumerate(zip(points, normals)):
        out.write(",".join(cell(v) for v in (*p, *n, *(per_sensor[k][i] for k in names)))
                  + "\n")
    write_text(folder / "metrics.csv", out.getvalue())
    for name, (metric, quantity, unit, factor, value_range) in HEATMAPS.items():
        values = factor * per_sensor[metric]
        write_heatmap(folder / name, points, values, title=f"{quantity}: {provenance.sky}",
                      log=False, value_range=value_range or (0.0, max(float(values.max()), 1.0)),
                      provenance=provenance, unit=unit, quantity=quantity)
    document = {"grid": grid, **summary}
    write_json(folder / "metrics.json", document, provenance=provenance)
    return document
