"""Independent batches, no bias and honest standard errors of the sensors' bake, at the small
roof opening where the opening is seen at grazing angles (tests/roof_opening.py).

The reference is the exact sky component of each sensor, a numerical integral of the CIE
overcast sky over the opening (``roof_opening.sky_component``, itself checked against a view
factor in tests/test_sensor_precision.py). Statistics, not the code, set every bound: a batch
mean of n batches is uncertain by its standard error, so over many seeds and points the
deviations in standard errors (z) have a mean near 0 and an RMS near 1 (1.07 for 16 batches:
a t-distribution with 15 degrees of freedom) when the batches are independent and unbiased.
"""

import numpy as np
import pytest

pytestmark = [pytest.mark.blender, pytest.mark.slow]
bpy = pytest.importorskip("bpy")

from skylight_addon.blender import bake_sampling, sensor_bake  # noqa: E402
from skylight_addon.blender.render_setup import configure_measurement_render  # noqa: E402
from skylight_addon.core.sensor_batches import SamplingPlan, bake_seed, stream_of  # noqa: E402

from tests.roof_opening import grazing_points, room_scene, sky_component  # noqa: E402

#: A wall sensor that sees the small opening at 22 degrees above the roof's plane.
GRAZING = ((0.001, 2.0, 2.2), (1.0, 0.0, 0.0))


def _run(generator):
    while True:
        try:
            next(generator)
        except StopIteration as done:
            return done.value


def _scene(opening_m=1.0):
    scene = room_scene(opening_m)
    configure_measurement_render(scene, 256, seed=0)
    return scene


def _batches(scene, seed, batches, settings=bake_sampling.BakeSettings()):
    """``batches`` batch values [lx] of 256 samples of the grazing sensor, from one bake."""
    point, normal = GRAZING
    sampling = _run(sensor_bake.measure_sensors(scene, [point], [normal],
                                            SamplingPlan(batch_samples=256, batches=batches),
                                            seed=seed, settings=settings))
    assert sampling.bakes == 1
    return sampling.estimate.values_of(0)


def test_batches_are_independent_and_never_repeat():
    """1024 batches of 256 samples of one grazing sensor, from two bakes (two seeds): 99 % of
    the values distinct and at most 2 shared between the bakes (a batch is the sum of the few
    rays that find the opening, so a rare tie is chance), no correlation between neighbouring
    texels or between the two bakes texel by texel (|r| under 4 / sqrt(n), the bound of
    independent values), and the spread of means of 16 batches what 16 independent batches
    give (its ratio to sigma / 4 within the chi-square bounds of 64 means). Their mean is the
    exact sky component within 4 of its standard errors. Cycles' tabulated Sobol pattern, in
    its place, repeats values (bpy 5.x), which is what this test catches."""
    scene = _scene()
    first, second = _batches(scene, 11, 512), _batches(scene, 12, 512)
    values = np.concatenate([first, second])
    assert np.unique(values).size >= 0.99 * values.size  # a rare tie of a few rays' sums
    assert np.intersect1d(first, second).size <= 2
    bound = 4.0 / np.sqrt(first.size)
    pairs = [(a[:-1], a[1:]) for a in (first, second)] + [(first, second)]
    for a, b in pairs:
        assert abs(np.corrcoef(a, b)[0, 1]) < bound
    sigma = values.std(ddof=1)
    groups = values.reshape(-1, 16).mean(axis=1)
    ratio = groups.std(ddof=1) / (sigma / 4.0)
    assert 0.7 < ratio < 1.3, ratio  # chi-square, 63 degrees of freedom: 0.78 .. 1.22 at 99.8 %
    exact = sky_component(*GRAZING)
    assert abs(values.mean() - exact) < 4.0 * sigma / np.sqrt(values.size), (values.mean(), exact)
    if bpy.app.version >= (5, 0, 0):
        tabulated = _batches(scene, 11, 512, bake_sampling.BakeSettings(
            sampling_pattern=bake_sampling.FALLBACK_PATTERN))
        assert np.unique(tabulated).size < 0.9 * tabulated.size


def test_bake_seeds_differ_by_seed_stream_and_bake():
    """The seeds of 10 runs x 3 skies x 50 bakes are 1500 distinct Cycles seeds (0 .. 2^31 - 1),
    and the same three numbers give the same seed."""
    seeds = {bake_seed(run, stream, bake) for run in range(10) for stream in (0, 1, 77)
             for bake in range(50)}
    assert len(seeds) == 1500 and max(seeds) < 2 ** 31 and min(seeds) >= 0
    assert bake_seed(3, 1, 4) == bake_seed(3, 1, 4)


def test_no_bias_and_honest_errors_at_grazing_points_over_ten_seeds():
    """32 sensors that see the small opening at grazing angles, 10 seeds of 16 batches of 256
    samples each: the deviations from the exact sky component in reported standard errors have
    a mean within 4 / sqrt(320) of 0 (no bias: the earlier tabulated batches read 1 to 4 % high
    at such points whatever the seed) and an RMS of 0.8 to 1.25 (honest errors), and every
    point's mean over the seeds is within 4 of its standard errors of the exact value."""
    scene = _scene()
    points, normals = grazing_points(1.0, 32)
    exact = np.array([sky_component(p, n) for p, n in zip(points, normals)])
    plan = SamplingPlan(batch_samples=256, batches=16)
    means, errors = [], []
    for seed in range(10):
        sampling = _run(sensor_bake.measure_sensors(scene, points, normals, plan, seed=seed))
        means.append(sampling.lux)
        errors.append(sampling.lux_stderr)
    means, errors = np.array(means), np.array(errors)
    z = (means - exact) / errors
    assert abs(z.mean()) < 4.0 / np.sqrt(z.size), z.mean()
    rms = np.sqrt(np.mean(z ** 2))
    assert 0.8 < rms < 1.25, rms
    pooled_error = np.sqrt(np.sum(errors ** 2, axis=0)) / len(means)
    assert np.all(np.abs(means.mean(axis=0) - exact) < 4.0 * pooled_error)


def test_two_skies_of_one_seed_do_not_share_random_numbers():
    """The same scene and seed measured as two skies' streams (``stream_of`` of two sky specs,
    as a render job does): the two runs' deviations from the exact sky component are
    uncorrelated over 64 grazing sensors (|r| under 4 / sqrt(64)), where one stream twice gives
    the same readings (r = 1: the coupling the streams remove)."""
    scene = _scene()
    points, normals = grazing_points(1.0, 64)
    exact = np.array([sky_component(p, n) for p, n in zip(points, normals)])
    plan = SamplingPlan(batch_samples=256, batches=16)

    def deviations(stream):
        sampling = _run(sensor_bake.measure_sensors(scene, points, normals, plan, seed=3,
                                                stream=stream))
        return (sampling.lux - exact) / sampling.lux_stderr

    overcast, clear = deviations(stream_of("cie:overcast")), deviations(stream_of("cie:12"))
    assert abs(np.corrcoef(overcast, clear)[0, 1]) < 4.0 / np.sqrt(len(points))
    np.testing.assert_array_equal(deviations(stream_of("cie:overcast")), overcast)
