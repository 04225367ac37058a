"""The sensors' Monte Carlo validated at the roof openings over 10 seeds (make test-long):
honest standard errors per opening size and per seed, and ``skylight render``'s default
sampling passing the small-opening case on every seed.

References: the exact sky component of each sensor (``roof_opening.sky_component``, a numerical
integral of the CIE overcast sky over the opening). The bounds are statistical: for honest
errors the deviations in standard errors z = (reading - exact) / stderr have an RMS of 1 (1.016
for 64 batches, a t-distribution with 63 degrees of freedom) whose spread over 160 sensors is
0.06, so 0.8 .. 1.25 holds each seed's figure at -3.6 and +3.9 of its spreads. Each test prints
its figures (pytest -s).
"""

import time

import numpy as np
import pytest

pytestmark = [pytest.mark.blender, pytest.mark.slow, pytest.mark.long]
bpy = pytest.importorskip("bpy")

from skylight_addon.blender import render_job, sensor_bake  # noqa: E402
from skylight_addon.blender.render_setup import configure_measurement_render  # noqa: E402
from skylight_addon.cli.render import DEFAULT_PRECISION, DEFAULT_TIME_LIMIT_S  # noqa: E402
from skylight_addon.core.sensor_batches import SamplingPlan, parse_precision  # noqa: E402

from tests.roof_opening import grazing_points, room_scene, sky_component  # noqa: E402

SEEDS = range(10)
OPENINGS_M = (1.0, 4.0)
#: The CIE 171-style points of the small-opening case: floor points facing up, wall points
#: facing into the room (tests/test_sensor_precision.py).
FLOOR = [(2.0, 2.0), (1.0, 1.0), (0.5, 2.0), (3.5, 3.5), (2.0, 0.5), (3.0, 2.0), (1.0, 3.2)]
WALLS = [((0.0, 2.0, 1.0), (1, 0, 0)), ((0.0, 2.0, 2.2), (1, 0, 0)), ((4.0, 1.0, 1.5), (-1, 0, 0)),
         ((2.0, 0.0, 0.5), (0, 1, 0)), ((2.0, 0.0, 2.0), (0, 1, 0)), ((3.0, 4.0, 1.2), (0, -1, 0)),
         ((0.0, 0.5, 2.5), (1, 0, 0))]


def _run(generator):
    while True:
        try:
            next(generator)
        except StopIteration as done:
            return done.value


def _honesty_points(opening_m):
    """160 sensors: 80 grazing ones (below 2.6 m on the walls) and 80 on the floor."""
    points, normals = grazing_points(opening_m, 400)
    keep = points[:, 2] < 2.6
    wall_points, wall_normals = points[keep][:80], normals[keep][:80]
    grid = np.linspace(0.2, 3.8, 9)
    floor = np.array([(x, y, 0.001) for x in grid for y in grid])[:80]
    return (np.vstack([wall_points, floor]),
            np.vstack([wall_normals, np.tile([0.0, 0.0, 1.0], (len(floor), 1))]))


@pytest.mark.parametrize("opening_m", OPENINGS_M)
def test_standard_errors_are_honest_per_opening_and_per_seed(opening_m):
    """160 sensors (80 of them seeing the opening at grazing angles), 64 batches of 64 samples,
    10 seeds: each seed's RMS of z within 0.8 .. 1.25 and its mean within 4 / sqrt(160) of 0
    (no bias), for the small and the large opening."""
    scene = room_scene(opening_m)
    configure_measurement_render(scene, 64, seed=0)
    points, normals = _honesty_points(opening_m)
    exact = np.array([sky_component(p, n, opening_m) for p, n in zip(points, normals)])
    assert len(points) == 160 and np.all(exact > 0)
    plan = SamplingPlan(batch_samples=64, batches=64)
    figures = []
    for seed in SEEDS:
        sampling = _run(sensor_bake.measure_sensors(scene, points, normals, plan, seed=seed))
        z = (sampling.lux - exact) / sampling.lux_stderr
        figures.append((seed, float(np.sqrt(np.mean(z ** 2))), float(z.mean()),
                        float(np.mean(sampling.lux / exact - 1.0))))
    print(f"\nopening {opening_m:g} m: seed, RMS z, mean z, mean relative deviation")
    for row in figures:
        print("  %d  %.3f  %+.3f  %+.4f" % row)
    rms = np.array([row[1] for row in figures])
    print(f"  RMS z {rms.mean():.3f} +- {rms.std(ddof=1):.3f} (min {rms.min():.3f}, "
          f"max {rms.max():.3f})")
    for seed, rms_z, mean_z, _ in figures:
        assert 0.8 < rms_z < 1.25, (seed, rms_z)
        assert abs(mean_z) < 4.0 / np.sqrt(len(points)), (seed, mean_z)


def _points_csv(folder):
    rows = [(x, y, 0.0, 0, 0, 1) for x, y in FLOOR] + [(*p, *n) for p, n in WALLS]
    path = folder / "points.csv"
    path.write_text("".join(",".join(f"{v:g}" for v in row) + "\n" for row in rows))
    return path


@pytest.mark.parametrize("opening_m", OPENINGS_M)
def test_default_sampling_passes_the_roof_opening_on_every_seed(tmp_path, opening_m):
    """``skylight render``'s default sampling (--precision and --time-limit at their defaults,
    every sensor) of the 14 sensors at each opening, 10 seeds: every reading within 5 %
    of the exact sky component on every seed, the target reached, the pooled RMS of z within
    0.8 .. 1.25 and the mean deviation within 4 of its standard errors of 0. Prints each
    seed's largest deviation and its time."""
    scene = room_scene(opening_m)
    csv = _points_csv(tmp_path)
    precision = parse_precision(DEFAULT_PRECISION)
    worst, z_all, deviations, seconds = [], [], [], []
    for seed in SEEDS:
        started = time.perf_counter()
        out = tmp_path / f"seed{seed}"
        result = render_job.render_scene(scene, out, images=False, sensor_objects=[],
                                         sensor_points_csv=str(csv), samples=1, seed=seed,
                                         precision=precision, time_limit_s=DEFAULT_TIME_LIMIT_S)
        seconds.append(time.perf_counter() - started)
        assert result["summary"]["illuminance"]["sampling"]["reached"] is True
        rows = np.loadtxt(out / "illuminance.csv", delimiter=",", skiprows=1)
        exact = np.array([sky_component(row[:3], row[3:6], opening_m) for row in rows])
        relative = rows[:, 6] / exact - 1.0
        worst.append(float(np.abs(relative).max()))
        deviations.append(relative)
        z_all.append((rows[:, 6] - exact) / rows[:, 7])
    z = np.concatenate(z_all)
    deviations = np.concatenate(deviations)
    print(f"\nopening {opening_m:g} m at --precision {DEFAULT_PRECISION}: seed, largest "
          "|deviation|, seconds")
    for seed, w, s in zip(SEEDS, worst, seconds):
        print(f"  {seed}  {100 * w:.2f} %  {s:.1f} s")
    print(f"  mean deviation {100 * deviations.mean():+.3f} % +- "
          f"{100 * deviations.std(ddof=1) / np.sqrt(deviations.size):.3f} %, RMS z "
          f"{np.sqrt(np.mean(z ** 2)):.3f}, time per run {np.mean(seconds):.1f} s "
          f"(min {min(seconds):.1f}, max {max(seconds):.1f})")
    assert max(worst) < 0.05, worst
    assert 0.8 < np.sqrt(np.mean(z ** 2)) < 1.25
    assert abs(z.mean()) < 4.0 / np.sqrt(z.size)
