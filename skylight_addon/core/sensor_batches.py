"""Sensor readings as means of independent Monte Carlo batches, their standard errors, and the
sampling that brings them to a target precision.

A path-traced sensor reading is a random variable. Here each reading is the mean of n
independent *batches* x_1 .. x_n [lx], each an unbiased estimate of the same illuminance made
with its own random numbers (for Cycles: its own patch and texel in a bake, or another seed).
Its standard error is estimated from the batches themselves,

    mean = (1/n) sum x_i,   s^2 = 1/(n - 1) sum (x_i - mean)^2,   stderr = s / sqrt(n)   [1, 2]

(the method of batch means): nothing about the light transport is assumed, so a sensor that only
rare paths reach shows its noise as it is. The estimate has n - 1 degrees of freedom: with the
default 16 batches it is itself uncertain by about 1 / sqrt(2 (n - 1)) = 18 % [1]. Its one
blind spot is light so rare that no batch has seen it yet; no estimate from the samples can show
that. The relative standard error is stderr / mean; a sensor whose every batch is 0 lx reads
0 +- 0 (relative error 0).

Sampling to a precision (``SamplingPlan.target``): every sensor gets ``batches`` batches first;
then, round by round, each sensor above the target gets the batches its own error asks for,
n ((r / target)^2 * 1.1 - 1) more (r its relative error, 1.1 a margin for the uncertain r), until
the target is met or the time limit would be passed. The target is met when at least the
fraction ``quantile`` of the sensors (rounded up) is at or below it: quantile 1 is every sensor,
0.5 the median. With a quantile under 1 the sensors to improve are the cheapest ones, as many as
the quantile needs. Stopping on the estimated error is a sequential rule, so a sensor that
stopped can be a little noisier than its estimate says (the estimate was low by chance), and
where a sensor's light comes by rare paths (skewed batch means, whose low ones have low spreads)
its mean can stop a little low; the margin keeps both small (on the roof opening of
tests/test_sensor_precision.py, 14 sensors sampled to 2 % deviate from the exact values by
-0.4 +- 0.6 % on average).

Independent batches: each bake has its own Cycles seed, :func:`bake_seed` of the run's seed,
a *stream* (a number for what is being lit, so that two skies of one run do not share random
numbers) and the bake's number, mixed by a hash (numpy's SeedSequence) so that neighbouring
seeds give unrelated ones. Inside a bake every batch is a texel of its own, a sensor's batches
scattered over the bake's image in a shuffled order (whatever the sampler does between
neighbouring texels then falls between different sensors), and the sampler must give every
texel its own random numbers. Cycles' tabulated Sobol pattern does not: its texels draw from a
finite set of tabulated patterns, and at 256 samples a texel sums a whole table in its own
order only, so batch values repeat exactly (16 % distinct over 4096 batches of 256 samples of
one sensor, 322 of 1024 values shared by two seeds; bpy 5.3.1) and their mean keeps that set's
bias whatever the seed (+1.7 +- 0.3 % at a wall sensor that sees a roof opening at 22 degrees,
+0.6 +- 0.2 % at a floor sensor). The bake therefore uses Cycles' blue-noise pattern
(Blender 4.2 and later; what its "Automatic" pattern resolves to in a bake of bpy 5.3.1): there
99.9 % of the same 4096 values are distinct, none is shared between seeds, neighbouring texels
are uncorrelated (r = 0.003), means of 16 batches spread as independent batches' do (0.99 of
sigma / 4), and the mean is the exact value within its error (+0.1 +- 0.2 %)
(docs/monte-carlo.md, tests/test_sensor_independence.py).

References
----------
.. [1] A. B. Owen, "Monte Carlo theory, methods and examples", 2013, ch. 2 (the sample mean, its
   variance estimate and confidence intervals).
.. [2] A. M. Law, "Simulation modeling and analysis", 5th ed., McGraw-Hill, 2015, sec. 9.5.3
   (batch means).
"""

import math
import time
import zlib
from dataclasses import dataclass

import numpy as np

from .errors import SkylightError
from .limits import require_between, require_positive, require_whole

#: Batches of every sensor before any decision on the error (also a fixed-sample run's split).
DEFAULT_BATCHES = 16
#: Samples per batch when sampling to a precision.
DEFAULT_BATCH_SAMPLES = 256
#: Margin on the batches a sensor is given for the next round (module docstring) [1].
ROUND_MARGIN = 1.1
#: Most patches in one bake (a round with more is split over several bakes).
MAX_PATCHES_PER_BAKE = 65536
#: Cycles seeds are 0 .. 2^31 - 1.
MAX_SEED = 2 ** 31 - 1


def bake_seed(seed, stream, bake):
    """The Cycles seed of one bake of one stream of a run (module docstring).

    A hash of the three (numpy's SeedSequence), so that the bakes of one run, and the streams of
    one seed, have unrelated seeds.

    Parameters
    ----------
    seed : int
        The run's seed.
    stream : int
        What the run lights its scene with (`stream_of`).
    bake : int
        The bake's number in the run, from 0.

    Returns
    -------
    int
        0 .. 2^31 - 1.
    """
    words = [int(seed) & 0xFFFFFFFF, int(stream) & 0xFFFFFFFF, int(bake) & 0xFFFFFFFF]
    return int(np.random.SeedSequence(words).generate_state(1)[0]) & MAX_SEED


def stream_of(text):
    """A stream number (`bake_seed`) for what a run lights its scene with.

    Parameters
    ----------
    text : str
        A sky spec, say.

    Returns
    -------
    int
        The CRC-32 of its UTF-8 text: the same text gives the same stream.

    Examples
    --------
    >>> stream_of("cie:12") == stream_of("cie:12") != stream_of("cie:13")
    True
    """
    return zlib.crc32(str(text).encode("utf-8"))


def parse_precision(text):
    """A relative standard error from text such as ``2%``, ``2 %`` or ``0.02``.

    Parameters
    ----------
    text : str or float
        The precision given.

    Returns
    -------
    float
        The relative standard error [-], between 0 and 1.

    Raises
    ------
    SkylightError
        For anything else.

    Examples
    --------
    >>> parse_precision("2 %"), parse_precision("0.05")
    (0.02, 0.05)
    """
    raw = str(text).strip()
    if raw.endswith("%"):
        return require_between(raw.rstrip("%").strip(), "precision (a relative standard error)",
                               0.0, 100.0, "%") / 100.0
    return require_between(raw, "precision (a relative standard error, as 0.02 or 2%)", 0.0, 1.0)


def check_quantile(quantile):
    """A precision quantile, checked within (0, 1].

    Parameters
    ----------
    quantile : float
        The share of the sensors that must meet the target (1: every sensor, 0.5: the median).

    Returns
    -------
    float
        The quantile.

    Raises
    ------
    SkylightError
        Outside (0, 1].
    """
    return require_positive(quantile, "the precision quantile (1: every sensor, 0.5: the median)",
                            1.0)


@dataclass(frozen=True)
class SamplingPlan:
    """How a set of sensors is sampled.

    Attributes
    ----------
    batch_samples : int
        Samples (paths) per batch.
    batches : int
        Batches of every sensor in the first round.
    target : float or None
        Relative standard error to reach [1]; None: the first round is all (fixed samples).
    quantile : float
        Fraction of the sensors that must reach ``target`` [1] (1: every sensor).
    time_limit_s : float or None
        No round starts that would end after this many seconds from the start [s].
    """

    batch_samples: int = DEFAULT_BATCH_SAMPLES
    batches: int = DEFAULT_BATCHES
    target: float = None
    quantile: float = 1.0
    time_limit_s: float = None

    @classmethod
    def fixed(cls, samples):
        """``samples`` per sensor in up to 16 batches (rounded up to a whole number of samples
        per batch: 4096 is 16 x 256, 100 is 16 x 7 = 112)."""
        samples = require_whole(samples, "sensor samples", 1, math.inf)
        batches = min(DEFAULT_BATCHES, samples)
        return cls(batch_samples=-(-samples // batches), batches=batches)

    @classmethod
    def to_precision(cls, target, quantile=1.0, time_limit_s=None,
                     batch_samples=DEFAULT_BATCH_SAMPLES, batches=DEFAULT_BATCHES):
        """Sampling until ``target`` (relative standard error [1]) at ``quantile``."""
        target = require_between(target, "the precision (a relative standard error)", 0.0, 1.0)
        if time_limit_s is not None:
            time_limit_s = require_positive(time_limit_s, "the time limit", unit="s")
        batches = require_whole(batches, "batches per sensor (to a precision)", 2, math.inf)
        return cls(int(batch_samples), int(batches), float(target), check_quantile(quantile),
                   None if time_limit_s is None else float(time_limit_s))

    def as_record(self):
        """The plan for an output's record (plain values)."""
        return {"batch_samples": self.batch_samples, "first_batches": self.batches,
                "target_relative_error": self.target, "quantile": self.quantile,
                "time_limit_s": self.time_limit_s}


class BatchMeans:
    """Batches of ``count`` sensors, added in any order, and their means and standard errors."""

    def __init__(self, count):
        self.count = int(count)
        self._sensors = np.zeros(0, dtype=np.int64)
        self._values = np.zeros(0, dtype=np.float64)

    def add(self, sensors, values):
        """Add one batch value [lx] for each entry of ``sensors`` (indices, repeats allowed)."""
        sensors = np.asarray(sensors, dtype=np.int64).reshape(-1)
        values = np.asarray(values, dtype=np.float64).reshape(-1)
        if sensors.shape != values.shape:
            raise ValueError("one value per sensor index")
        if sensors.size and (sensors.min() < 0 or sensors.max() >= self.count):
            raise ValueError("sensor index out of range")
        self._sensors = np.concatenate([self._sensors, sensors])
        self._values = np.concatenate([self._values, values])

    def values_of(self, sensor):
        """The batch values [lx] of one sensor, in the order they were added."""
        return self._values[self._sensors == int(sensor)].copy()

    @property
    def batches(self):
        """Batches of each sensor, shape (count,)."""
        return np.bincount(self._sensors, minlength=self.count)

    @property
    def total_batches(self):
        return int(self._sensors.size)

    @property
    def mean(self):
        """Each sensor's mean of its batches [lx]; NaN for a sensor without any."""
        n = self.batches
        total = np.bincount(self._sensors, self._values, minlength=self.count)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(n > 0, total / np.maximum(n, 1), np.nan)

    @property
    def stderr(self):
        """Each sensor's standard error of the mean [lx] (module docstring); NaN under 2
        batches."""
        n = self.batches
        mean = self.mean
        deviation = self._values - mean[self._sensors]
        squares = np.bincount(self._sensors, deviation * deviation, minlength=self.count)
        with np.errstate(invalid="ignore", divide="ignore"):
            variance = squares / (n - 1.0)
            return np.where(n >= 2, np.sqrt(variance / n), np.nan)

    @property
    def relative_error(self):
        """stderr / |mean| [1]; 0 for a sensor whose batches are all 0, NaN under 2 batches."""
        stderr, mean = self.stderr, self.mean
        with np.errstate(invalid="ignore", divide="ignore"):
            relative = np.where(stderr > 0.0, stderr / np.abs(mean), 0.0)
        return np.where(np.isnan(stderr), np.nan, relative)


def required_sensors(count, quantile):
    """How many of a set's sensors must be at or below the target for a quantile.

    Parameters
    ----------
    count : int
        Sensors in the set.
    quantile : float
        The share that must meet the target, in (0, 1].

    Returns
    -------
    int
        ceil(quantile x count), at least 1.

    Raises
    ------
    SkylightError
        For a quantile outside (0, 1].

    Examples
    --------
    >>> required_sensors(10, 0.5), required_sensors(10, 0.55), required_sensors(3, 1.0)
    (5, 6, 3)
    """
    return max(1, int(math.ceil(check_quantile(quantile) * count - 1e-9)))


def error_at_quantile(relative_error, quantile):
    """The relative error that a quantile of the sensors is at or below.

    Parameters
    ----------
    relative_error : array_like
        Each sensor's relative standard error [-].
    quantile : float
        The share of the sensors, in (0, 1].

    Returns
    -------
    float
        The `required_sensors`-th smallest error [-].

    Examples
    --------
    >>> error_at_quantile([0.01, 0.05, 0.02, 0.03], 0.5)
    0.02
    """
    ordered = np.sort(np.asarray(relative_error, dtype=np.float64).reshape(-1))
    return float(ordered[required_sensors(ordered.size, quantile) - 1])


def more_batches(estimate, target, quantile):
    """The batches each sensor gets in the next round (module docstring).

    A sensor above the target with n batches and relative error r asks for
    n ((r / target)^2 x 1.1 - 1); with a quantile under 1 only the cheapest of those above the
    target get theirs, as many as the quantile needs.

    Parameters
    ----------
    estimate : BatchMeans
        The batches so far.
    target : float
        The relative standard error to reach [-].
    quantile : float
        The share of the sensors that must reach it.

    Returns
    -------
    ndarray of int64 (count,)
        Batches per sensor; all 0 when the target is met.
    """
    n = estimate.batches.astype(np.float64)
    relative = np.nan_to_num(estimate.relative_error, nan=np.inf)
    above = relative > target
    wanted = np.zeros(estimate.count, dtype=np.int64)
    if not above.any():
        return wanted
    with np.errstate(invalid="ignore", over="ignore"):
        need = np.ceil(n * ((relative / target) ** 2 * ROUND_MARGIN - 1.0))
    need = np.where(np.isfinite(need), need, n)  # no estimate yet: as many again
    need = np.maximum(need, 1.0)
    to_improve = int(above.sum()) - (estimate.count - required_sensors(estimate.count, quantile))
    if to_improve <= 0:
        return wanted
    candidates = np.flatnonzero(above)
    cheapest = candidates[np.argsort(need[candidates], kind="stable")[:to_improve]]
    wanted[cheapest] = need[cheapest].astype(np.int64)
    return wanted


@dataclass
class SensorSampling:
    """What sampling a set of sensors gave: the batches, how it ended and what it cost."""

    estimate: BatchMeans
    plan: SamplingPlan
    bakes: int
    stopped_by: str
    seconds: float

    @property
    def lux(self):
        return self.estimate.mean

    @property
    def lux_stderr(self):
        return self.estimate.stderr

    def reached(self):
        """Whether the plan's target was met (None for fixed samples)."""
        if self.plan.target is None:
            return None
        return error_at_quantile(_finite(self.estimate.relative_error), self.plan.quantile) \
            <= self.plan.target

    def as_record(self):
        """How the sampling went, for summary.json and the printed line (plain values)."""
        batches = self.estimate.batches
        relative = self.estimate.relative_error
        record = {"plan": self.plan.as_record(), "stopped_by": self.stopped_by,
                  "reached": self.reached(), "bakes": self.bakes,
                  "seconds": round(self.seconds, 3),
                  "samples_per_sensor_min": int(batches.min()) * self.plan.batch_samples,
                  "samples_per_sensor_max": int(batches.max()) * self.plan.batch_samples,
                  "samples_total": int(batches.sum()) * self.plan.batch_samples}
        record.update(relative_error_figures(relative))
        if self.plan.target is not None:
            record["relative_error_at_quantile"] = error_at_quantile(_finite(relative),
                                                                     self.plan.quantile)
        return record


def _finite(relative_error):
    """Relative errors with the undefined ones (fewer than 2 batches) counted as infinite."""
    return np.nan_to_num(np.asarray(relative_error, dtype=np.float64), nan=np.inf)


def relative_error_figures(relative_error):
    """Median and maximum relative standard error of a set of sensors.

    Parameters
    ----------
    relative_error : array_like
        Each sensor's relative standard error [-]; NaN where unknown (under 2 batches).

    Returns
    -------
    dict
        ``median_relative_error`` and ``max_relative_error`` [-], None when any is unknown.

    Examples
    --------
    >>> relative_error_figures([0.01, 0.03, 0.02])
    {'median_relative_error': 0.02, 'max_relative_error': 0.03}
    """
    relative = np.asarray(relative_error, dtype=np.float64).reshape(-1)
    if relative.size == 0 or np.isnan(relative).any():
        return {"median_relative_error": None, "max_relative_error": None}
    return {"median_relative_error": float(np.median(relative)),
            "max_relative_error": float(relative.max())}


def sample_sensors(bake, count, plan, seed=0, clock=time.monotonic, stream=0):
    """Sample sensors by a plan, one bake at a time (module docstring).

    A generator: it yields the progress after each bake and returns a `SensorSampling` (the
    value of its StopIteration, or of ``yield from``).

    Parameters
    ----------
    bake : callable
        ``bake(sensors, samples, seed)`` -> values [lx], one batch of ``samples`` paths for each
        entry of ``sensors`` (indices into the set, repeats allowed, each entry with its own
        random numbers), all with the sampler seeded by ``seed``. Each bake gets its own seed.
    count : int
        Sensors in the set.
    plan : SamplingPlan
        Batches, samples per batch, and the target, quantile and time limit where sampling to
        a precision.
    seed : int
        The run's seed; bake k has ``bake_seed(seed, stream, k)``.
    clock : callable
        Seconds, for the time limit.
    stream : int
        The stream of random numbers (:func:`bake_seed`, :func:`stream_of`).

    Yields
    ------
    fraction : float
        The share of the sensors at the target (of the work, for fixed samples), 0..1.
    message : str
        One line of progress.

    Returns
    -------
    SensorSampling
        The batch means, the bakes, what stopped the sampling and the time it took [s].

    Raises
    ------
    SkylightError
        For no sensor.

    References
    ----------
    .. [1] A. M. Law, "Simulation modeling and analysis", 5th ed., McGraw-Hill, 2015, sec. 9.5.3
       (batch means).
    """
    if count < 1:
        raise SkylightError("no sensors to sample")
    started = clock()
    estimate = BatchMeans(count)
    bakes = 0
    wanted = np.full(count, plan.batches, dtype=np.int64)
    while True:
        order = np.repeat(np.arange(count), wanted)  # scattered over the bakes' texels
        order = np.random.default_rng(bake_seed(seed, stream, bakes)).permutation(order)
        for start in range(0, order.size, MAX_PATCHES_PER_BAKE):
            chunk = order[start:start + MAX_PATCHES_PER_BAKE]
            estimate.add(chunk, bake(chunk, plan.batch_samples,
                                     bake_seed(seed, stream, bakes)))
            bakes += 1
            yield _progress(estimate, plan, bakes)
        if plan.target is None:
            break
        wanted = more_batches(estimate, plan.target, plan.quantile)
        if not wanted.any():
            break
        if plan.time_limit_s is not None:
            elapsed = clock() - started
            seconds_per_batch = elapsed / max(estimate.total_batches, 1)
            affordable = int((plan.time_limit_s - elapsed) / max(seconds_per_batch, 1e-12))
            if affordable < int(wanted.sum()):
                wanted = np.floor(wanted * (max(affordable, 0) / wanted.sum())).astype(np.int64)
                if not wanted.any():
                    break
    result = SensorSampling(estimate, plan, bakes, "fixed samples", clock() - started)
    if plan.target is not None:  # no more batches wanted means the target is met
        result.stopped_by = "target" if result.reached() else "time limit"
    return result


def _progress(estimate, plan, bakes):
    """(fraction, message) after a bake: the share of sensors at the target, or of the bakes."""
    if plan.target is None:
        return 1.0, f"sensors: {estimate.total_batches} batches of {plan.batch_samples} samples"
    relative = _finite(estimate.relative_error)
    at_target = int(np.sum(relative <= plan.target))
    return (min(at_target / required_sensors(estimate.count, plan.quantile), 1.0),
            f"sensors: {at_target}/{estimate.count} at {100 * plan.target:g} % after bake "
            f"{bakes} (worst {100 * float(relative.max()):.2g} %)")
