"""Window portals in a room lit through a grid of panes: a portal per pane, one merged portal,
none (tests/test_window_portals.py's room).

The black 4 x 4 x 3 m room lit through a grid of clear panes between mullions in its south wall
(5 x 4 panes, 8 cm mullions; 8 x 8 panes, 4 cm), under the traditional CIE overcast sky; 9
floor sensors; the reference is the exact sky component (numerical integration over the
panes). For ``SEEDS`` seeds, 16 batches of 256 samples per sensor are baked with the bake's own
plan (a portal per pane up to 64 panes), with the panes merged into one portal over the grid,
and without portals; printed per set-up: the grid mean against the exact one (mean and spread
over the seeds), the median relative standard error of a sensor, the CPU time, and the CPU time
to 2 % (t (err / 0.02)^2), with the ratios.

    python -m benchmarks window_portals
"""

import functools
import importlib.util
import time
from pathlib import Path

import numpy as np

from benchmarks.common import report

ROOT = Path(__file__).resolve().parent.parent
SEEDS = (1, 2, 3, 4, 5)
SAMPLES = 16 * 256
#: (columns, rows, mullion width [m]) of the grids of panes.
GRIDS = ((5, 4, 0.08), (8, 8, 0.04))


def _room_module():
    spec = importlib.util.spec_from_file_location("window_room",
                                                  ROOT / "tests" / "test_window_portals.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _time_to_two_percent(scene, points, settings, label, exact):
    from skylight_addon.blender.sensor_bake import measure_sensors
    from skylight_addon.core.sensor_batches import SamplingPlan

    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    means, errors, seconds = [], [], []
    for seed in SEEDS:
        started = time.process_time()
        steps = measure_sensors(scene, points, normals, SamplingPlan.fixed(SAMPLES), seed=seed,
                                settings=settings)
        try:
            while True:
                next(steps)
        except StopIteration as done:
            sampling = done.value
        seconds.append(time.process_time() - started)
        lux, err = np.asarray(sampling.lux), np.asarray(sampling.lux_stderr)
        means.append(lux.mean())
        errors.append(np.median(err / lux))
    cpu, err = float(np.mean(seconds)), float(np.mean(errors))
    to_two = cpu * (err / 0.02) ** 2
    print(f"  {label}: grid mean {np.mean(means):.1f} +- {np.std(means, ddof=1):.1f} lx over "
          f"{len(SEEDS)} seeds (exact {exact:.1f}), median relative error {100 * err:.2f} % "
          f"(spread {100 * np.std(errors, ddof=1):.2f}), {cpu:.3f} CPU s, {to_two:.4f} CPU s "
          "to 2 %", flush=True)
    return to_two


def main():
    import bpy

    from skylight_addon.blender import bake_portals
    from skylight_addon.blender.render_setup import configure_measurement_render
    from skylight_addon.blender.bake_portals import window_portal_plan
    from skylight_addon.blender.bake_sampling import BakeSettings
    from skylight_addon.core.window_portals import plan_portals

    room = _room_module()
    points = np.array([(x, y, 0.001) for x in (0.8, 2.0, 3.2) for y in (0.8, 2.0, 3.2)])
    for columns, rows, mullion in GRIDS:
        room.COLUMNS, room.ROWS, room.MULLION = columns, rows, mullion
        scene = room._room_scene(bpy)
        configure_measurement_render(scene, 16, seed=0)
        exact = float(np.mean([room._sky_component(p, (0, 0, 1)) for p in points]))
        print(f"{columns * rows} panes: {window_portal_plan(scene)[1]['text']}", flush=True)
        times = {}
        try:
            for label, settings, planner in (
                    ("the bake's plan", BakeSettings(), plan_portals),
                    ("merged into one", BakeSettings(),
                     functools.partial(plan_portals, max_portals=1)),
                    ("no portals", BakeSettings(window_portals=False), plan_portals)):
                bake_portals.plan_portals = planner
                times[label] = _time_to_two_percent(scene, points, settings, label, exact)
        finally:
            bake_portals.plan_portals = plan_portals
        for peer in ("merged into one", "no portals"):
            report(f"CPU time to 2 % per sensor, {columns * rows} panes (skylight: the bake's "
                   "plan)", times["the bake's plan"], peer, times[peer])
