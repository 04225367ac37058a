"""Batch means and sampling to a precision (core.sensor_batches), without Blender: the estimates
against numpy's and SciPy's, and the sampling loop on simulated sensors whose noise is known
exactly (Gaussian batches of a chosen standard deviation), so its true errors are analytic."""

import numpy as np
import pytest
from scipy import stats

from skylight_addon.core.errors import SkylightError
from skylight_addon.core.sensor_batches import (BatchMeans, SamplingPlan, error_at_quantile,
                                                parse_precision, sample_sensors)


def test_batch_means_match_numpy_and_scipy():
    """Batches added in shuffled order and in pieces: each sensor's mean is numpy's, its
    standard error SciPy's ``stats.sem`` (ddof 1), its relative error their ratio; a sensor
    of all-zero batches reads 0 +- 0, one with a single batch has no error (NaN)."""
    rng = np.random.default_rng(3)
    values = {0: rng.normal(100.0, 5.0, 16), 1: rng.normal(3.0, 1.0, 40), 2: np.zeros(8),
              3: np.array([7.0])}
    sensors = np.concatenate([np.full(len(v), k) for k, v in values.items()])
    batch = np.concatenate(list(values.values()))
    order = rng.permutation(len(batch))
    estimate = BatchMeans(4)
    for piece in np.array_split(order, 5):
        estimate.add(sensors[piece], batch[piece])
    np.testing.assert_array_equal(estimate.batches, [16, 40, 8, 1])
    for k in (0, 1):
        assert estimate.mean[k] == pytest.approx(values[k].mean(), rel=1e-12)
        assert estimate.stderr[k] == pytest.approx(stats.sem(values[k]), rel=1e-12)
        assert estimate.relative_error[k] == pytest.approx(stats.sem(values[k]) / values[k].mean())
    assert estimate.mean[2] == 0.0 and estimate.stderr[2] == 0.0
    assert estimate.relative_error[2] == 0.0
    assert estimate.mean[3] == 7.0 and np.isnan(estimate.stderr[3])
    assert np.isnan(estimate.relative_error[3])


def test_precision_text_and_quantile_choice():
    """``2%``, ``2 %`` and ``0.02`` are 0.02; zero, 100 % and words are one-line errors. The
    error at a quantile is the one that fraction of sensors (rounded up) is within: the largest
    for 1, the 50th smallest of 100 for 0.5, the 95th for 0.95."""
    assert parse_precision("2%") == parse_precision("2 %") == parse_precision("0.02") == 0.02
    for bad in ("0", "100%", "two", "-1%"):
        with pytest.raises(SkylightError, match="precision"):
            parse_precision(bad)
    errors = np.arange(1, 101) / 1000.0
    assert error_at_quantile(errors, 1.0) == 0.1
    assert error_at_quantile(errors, 0.5) == 0.05
    assert error_at_quantile(errors, 0.95) == 0.095


def _gaussian_bake(mean, sigma, seed):
    """A simulated bake: each batch of ``samples`` is N(mean, sigma / sqrt(samples)) for its
    sensor (sigma: one sample's standard deviation), the seed giving the random numbers."""
    calls = []

    def bake(indices, samples, bake_seed):
        rng = np.random.default_rng([seed, bake_seed])
        calls.append((len(indices), samples, bake_seed))
        scale = sigma[indices] / np.sqrt(samples)
        return rng.normal(mean[indices], scale)
    return bake, calls


def _run(generator):
    steps = []
    while True:
        try:
            steps.append(next(generator))
        except StopIteration as done:
            return done.value, steps


def test_sampling_to_a_precision_meets_it_where_the_noise_is_known():
    """Sensors of relative noise 0.1 to 40 per sample: sampling to 2 % for every sensor stops
    with every reported error within 2 %, every true relative error sigma / sqrt(samples) /
    mean (analytic) within 2 % times 1.4 (a sensor stops when its estimate, uncertain by about
    18 % with 16 batches, is within the target), the noisy sensors given more samples than the
    quiet ones, and the reported errors within 35 % of the true ones; each bake has its own
    Cycles seed (0 .. 2^31 - 1) and the progress ends at every sensor."""
    mean = np.linspace(100.0, 1000.0, 24)
    relative_sigma = np.geomspace(0.1, 40.0, 24)
    sigma = relative_sigma * mean
    bake, calls = _gaussian_bake(mean, sigma, 1)
    plan = SamplingPlan.to_precision(0.02)
    result, steps = _run(sample_sensors(bake, 24, plan, seed=10))
    samples = result.estimate.batches * plan.batch_samples
    true_relative = relative_sigma / np.sqrt(samples)
    assert result.reached() and result.stopped_by == "target"
    assert result.estimate.relative_error.max() <= 0.02
    assert true_relative.max() < 0.02 * 1.4
    assert stats.spearmanr(samples, relative_sigma).statistic > 0.9
    assert samples[0] == 16 * 256  # the quietest needed no more than the first round
    np.testing.assert_allclose(result.estimate.relative_error, true_relative, rtol=0.35)
    seeds = [seed for _, _, seed in calls]
    assert len(set(seeds)) == len(seeds) and all(0 <= seed < 2 ** 31 for seed in seeds)
    assert steps[-1][0] == 1.0 and "24/24" in steps[-1][1]


def test_a_quantile_leaves_the_costliest_sensors_and_saves_samples():
    """With the median (quantile 0.5) of 24 sensors to reach 2 %: at least 12 sensors' true
    errors are within 2.5 %, the noisiest ones are left as they were, and it costs fewer
    samples than every sensor (same sensors, same random numbers)."""
    mean = np.full(24, 500.0)
    relative_sigma = np.geomspace(0.5, 40.0, 24)
    every, _ = _run(sample_sensors(_gaussian_bake(mean, relative_sigma * mean, 2)[0], 24,
                                   SamplingPlan.to_precision(0.02), seed=0))
    median, _ = _run(sample_sensors(_gaussian_bake(mean, relative_sigma * mean, 2)[0], 24,
                                    SamplingPlan.to_precision(0.02, quantile=0.5), seed=0))
    samples = median.estimate.batches * 256
    true_relative = relative_sigma / np.sqrt(samples)
    assert median.reached() and np.sum(true_relative <= 0.025) >= 12
    assert samples[-1] == 16 * 256
    assert samples.sum() < 0.5 * (every.estimate.batches * 256).sum()


def test_time_limit_stops_sampling_and_says_so():
    """A clock that advances 1 s per batch and a 100 s limit: no round starts that would end
    past it (at most 100 batches in all beyond rounding), and the result says the time limit
    stopped it, short of the target; fixed samples make one round of 16 batches."""
    ticks = [0.0]

    def clock():
        return ticks[0]

    mean, sigma = np.full(4, 100.0), np.full(4, 3000.0)
    inner, _ = _gaussian_bake(mean, sigma, 3)

    def slow_bake(indices, samples, seed):
        ticks[0] += len(indices)
        return inner(indices, samples, seed)

    plan = SamplingPlan.to_precision(0.01, time_limit_s=100.0)
    result, _ = _run(sample_sensors(slow_bake, 4, plan, clock=clock))
    assert result.stopped_by == "time limit" and result.reached() is False
    assert 64 <= result.estimate.total_batches <= 100
    fixed, _ = _run(sample_sensors(inner, 4, SamplingPlan.fixed(4096)))
    assert fixed.stopped_by == "fixed samples" and fixed.reached() is None
    np.testing.assert_array_equal(fixed.estimate.batches, 16)
    assert SamplingPlan.fixed(100).batch_samples * 16 == 112 and SamplingPlan.fixed(3).batches == 3


def test_batches_of_a_round_are_scattered_and_kept_apart():
    """A bake that records the order it is asked for: the batches of one round come in a
    shuffled order (not sensor after sensor), each value still counts for its own sensor
    (the simulated bake returns the sensor's index as its value, so every sensor's mean is its
    index exactly), and two seeds or two streams shuffle differently."""
    orders = []

    def bake(indices, samples, seed):
        orders.append(np.array(indices))
        return np.asarray(indices, dtype=np.float64)

    result, _ = _run(sample_sensors(bake, 8, SamplingPlan.fixed(16 * 4), seed=1))
    np.testing.assert_array_equal(result.estimate.mean, np.arange(8.0))
    assert not np.array_equal(orders[0], np.sort(orders[0]))
    _run(sample_sensors(bake, 8, SamplingPlan.fixed(16 * 4), seed=2))
    _run(sample_sensors(bake, 8, SamplingPlan.fixed(16 * 4), seed=1, stream=5))
    assert not np.array_equal(orders[0], orders[1]) and not np.array_equal(orders[0], orders[2])
