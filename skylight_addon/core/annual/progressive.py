"""Progressive annual metrics: the metrics of the passes done so far, their uncertainty from the
spread between independent passes, and when to stop.

Each pass of the ``render`` sky method (``plan``) is an unbiased, independent estimate of the
coefficients; the job's coefficients are the mean of the passes done. The uncertainty of a
metric m (sDA, DA per sensor, ...) of that mean is estimated by the delete-one-group jackknife
[1] over G groups of passes (each group's passes left out in turn):

    se(m) = sqrt((G - 1) / G * sum_g (m_(-g) - mean_g m_(-g))^2)

which for a mean of G independent groups is exactly the standard error of the mean, and for
thresholded metrics (DA, sDA) the usual first-order estimate. The direct suns are exact (one
ray per sensor: ``plan``), so ASE, which counts them alone, has no sampling uncertainty.

A target (``--target sda=1,da=2``) asks for standard errors no larger than the given points:
``sda``, ``ase``, ``mean_da`` and the other grid figures in percentage points of the grid;
``da``, ``cda`` and ``udi`` (useful) in points per sensor, the largest over the sensors.

References
----------
.. [1] B. Efron, C. Stein, "The jackknife estimate of variance", The Annals of Statistics 9(3),
   586-596, 1981.
"""

from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import SkylightError
from ..limits import require_positive
from . import metrics
from .illuminance import hourly_illuminance, sun_records

#: Grid figures a target may name (percentage points) and the grid_metrics key of each.
GRID_TARGETS = {"sda": "sda_percent", "ase": "ase_percent", "mean_da": "mean_da",
                "mean_cda": "mean_cda", "mean_udi": "mean_udi_useful",
                "en17037_target": "en17037_target_hours_fraction",
                "en17037_minimum": "en17037_minimum_hours_fraction"}
#: Per-sensor figures a target may name (points per sensor, the largest) and their keys.
SENSOR_TARGETS = {"da": "da", "cda": "cda", "udi": "udi_useful"}
#: Grid figures kept in fractions by grid_metrics, reported here in points (x 100).
_FRACTIONS = {"mean_da", "mean_cda", "mean_udi_useful", "en17037_target_hours_fraction",
              "en17037_minimum_hours_fraction"}
#: Most jackknife groups (each a recomputation of the year).
MAX_GROUPS = 8


def parse_target(text):
    """The precision targets of ``--target``, in points.

    Parameters
    ----------
    text : str or None
        ``NAME=POINTS`` pairs separated by commas, NAME a grid figure (``sda``, ...) or a
        per-sensor one (``da``, ``cda``, ``udi``); POINTS the standard error to reach, 0 to 100.

    Returns
    -------
    dict
        {name: points}; empty for empty text or None.

    Raises
    ------
    SkylightError
        For an unknown name, a name given twice, or points that are not a number in range.

    Examples
    --------
    >>> parse_target("sda=1, da=2")
    {'sda': 1.0, 'da': 2.0}
    """
    if not text:
        return {}
    target = {}
    for part in str(text).split(","):
        name, sep, value = part.strip().partition("=")
        name = name.strip().lower()
        if not sep or name not in {**GRID_TARGETS, **SENSOR_TARGETS}:
            raise SkylightError(f"--target {text!r}: give NAME=POINTS pairs separated by commas, "
                                f"NAME one of {', '.join([*GRID_TARGETS, *SENSOR_TARGETS])} "
                                "(e.g. sda=1,da=2)")
        if name in target:
            raise SkylightError(f"--target names {name} twice; give it once")
        try:
            number = float(value)
        except ValueError:
            raise SkylightError(f"--target {name}={value!r}: the points must be a number, "
                                "e.g. sda=1") from None
        target[name] = require_positive(number, f"--target {name}", high=100.0, unit="points")
    return target


@dataclass
class PassEstimate:
    """The metrics of the mean of ``passes`` passes and their standard errors [points].

    ``grid``: grid_metrics of the mean; ``per_sensor``: sensor_metrics of the mean;
    ``grid_se``: target name -> standard error of that grid figure [points];
    ``sensor_se``: target name -> standard error per sensor (sensors,) [points]."""

    passes: int
    grid: dict
    per_sensor: dict
    grid_se: dict = field(default_factory=dict)
    sensor_se: dict = field(default_factory=dict)

    def uncertainty(self, name):
        """The standard error [points] a target named ``name`` is held to (the largest over
        the sensors for a per-sensor figure); None with fewer than two passes."""
        if name in self.grid_se:
            return self.grid_se[name]
        if name in self.sensor_se:
            return float(np.max(self.sensor_se[name]))
        return None

    def meets(self, target):
        """Whether every figure of ``target`` (parse_target) is within its points."""
        values = [self.uncertainty(name) for name in target]
        return bool(target) and all(v is not None and v <= target[n]
                                    for n, v in zip(target, values))

    def summary(self):
        """A plain dict for metrics.json and the panel."""
        return {"passes": self.passes,
                "sda_percent": self.grid["sda_percent"], "ase_percent": self.grid["ase_percent"],
                "mean_da": self.grid["mean_da"],
                "se_points": {**{k: round(v, 4) for k, v in self.grid_se.items()},
                              **{f"{k}_max": round(float(np.max(v)), 4)
                                 for k, v in self.sensor_se.items()}}}

    def line(self):
        """One line for stderr: the grid figures and their standard errors."""
        se = lambda name: (f" +- {self.uncertainty(name):.2f}"  # noqa: E731
                           if self.uncertainty(name) is not None else "")
        return (f"pass {self.passes}: sDA {self.grid['sda_percent']:.1f}{se('sda')} %, "
                f"ASE {self.grid['ase_percent']:.1f} %, mean DA "
                f"{100 * self.grid['mean_da']:.1f}{se('mean_da')} %, DA per sensor "
                f"+- {self.uncertainty('da') or 0:.2f} at most, mean UDI "
                f"{100 * self.grid['mean_udi_useful']:.1f} %, EN 17037 "
                f"{'met' if self.grid['en17037_minimum_level_met'] else 'not met'}")


def _metrics(coefficients, sky, occupied, daylight):
    hourly = hourly_illuminance(coefficients, sky)
    per_sensor = metrics.sensor_metrics(hourly.total, hourly.direct_sun, occupied)
    return per_sensor, metrics.grid_metrics(per_sensor, hourly.total, daylight)


def _needed_records(sky, occupied, daylight):
    """``sky`` and the masks cut to the records the metrics read (the occupied and EN 17037's
    daylight hours: about half the year), and which of the year's suns they keep, so that each
    recomputation of the year does half the work with the same figures."""
    keep = np.asarray(occupied, dtype=bool) | np.asarray(daylight, dtype=bool)
    suns = keep[sun_records(sky)]
    cut = replace(sky, sky=sky.sky[keep], sun_direction=sky.sun_direction[keep],
                  sun_normal_lux=sky.sun_normal_lux[keep],
                  diffuse_horizontal_lux=sky.diffuse_horizontal_lux[keep],
                  sun_patches=sky.sun_patches[keep], sun_weights=sky.sun_weights[keep])
    return cut, np.asarray(occupied)[keep], np.asarray(daylight)[keep], suns


def _points(key, value):
    return 100.0 * value if key in _FRACTIONS or key in SENSOR_TARGETS.values() else value


def estimate(passes, coefficients_of, sky, occupied, daylight):
    """The ``PassEstimate`` of the mean of ``passes``.

    Parameters
    ----------
    passes : list of (sky_rows, indirect_rows)
        Each pass's coefficients: (patches, sensors) and (C, sensors) [lx per unit].
    coefficients_of : callable
        ``coefficients_of(sky_rows, indirect_rows)`` -> ``plan.Coefficients`` (the direct
        suns added).
    sky : SkyMatrix
        The year's sky vectors and suns.
    occupied, daylight : array of bool (records,)
        The occupied hours and EN 17037's daylight hours.

    Returns
    -------
    PassEstimate
        The metrics of the mean, with jackknife standard errors [points] over up to
        ``MAX_GROUPS`` groups of passes when there are two or more [1]_.

    Raises
    ------
    SkylightError
        When no pass has arrived.

    References
    ----------
    .. [1] B. Efron, C. Stein, "The jackknife estimate of variance", Annals of Statistics 9(3),
       586-596, 1981.
    """
    if not passes:
        raise SkylightError("no pass has arrived yet")
    sky, occupied, daylight, suns = _needed_records(sky, occupied, daylight)

    def cut_coefficients(sky_rows, indirect_rows):
        whole = coefficients_of(sky_rows, indirect_rows)
        return replace(whole, sun_direct=whole.sun_direct[suns])

    mean = [np.mean([p[i] for p in passes], axis=0) for i in (0, 1)]
    per_sensor, grid = _metrics(cut_coefficients(*mean), sky, occupied, daylight)
    result = PassEstimate(len(passes), grid, per_sensor)
    groups = min(len(passes), MAX_GROUPS)
    if groups < 2:
        return result
    members = np.array_split(np.arange(len(passes)), groups)
    leave_out = []
    for left in members:
        kept = [p for i, p in enumerate(passes) if i not in set(left.tolist())]
        kept_mean = [np.mean([p[i] for p in kept], axis=0) for i in (0, 1)]
        leave_out.append(_metrics(cut_coefficients(*kept_mean), sky, occupied, daylight))
    factor = (groups - 1) / groups
    for name, key in GRID_TARGETS.items():
        values = np.array([_points(key, g[key]) for _, g in leave_out])
        result.grid_se[name] = float(np.sqrt(factor * np.sum((values - values.mean()) ** 2)))
    for name, key in SENSOR_TARGETS.items():
        values = np.array([_points(key, s[key]) for s, _ in leave_out])
        result.sensor_se[name] = np.sqrt(factor * np.sum((values - values.mean(axis=0)) ** 2,
                                                         axis=0))
    return result
