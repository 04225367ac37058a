"""Merged window portals against none, in a room of 20 panes (tests/test_window_portals.py).

The black 4 x 4 x 3 m room lit through a 5 x 4 grid of clear panes between mullions, under the
traditional CIE overcast sky; 9 floor sensors; the reference is the exact sky component
(numerical integration over the panes). For ``SEEDS`` seeds, 16 batches of 256 samples per
sensor are baked with the bake's merged portals (one rectangle over the grid, two lamps) and
without portals; printed per set-up: the grid mean against the exact one (mean and spread over
the seeds), the median relative standard error of a sensor, the CPU time, and the CPU time to
2 % (t (err / 0.02)^2), with the ratio of the two.

    python -m benchmarks window_portals
"""

import importlib.util
import time
from pathlib import Path

import numpy as np

from benchmarks.common import report

ROOT = Path(__file__).resolve().parent.parent
SEEDS = (1, 2, 3, 4, 5)
SAMPLES = 16 * 256


def _room_module():
    spec = importlib.util.spec_from_file_location("window_room",
                                                  ROOT / "tests" / "test_window_portals.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main():
    import bpy

    from skylight_addon.blender.render_setup import configure_measurement_render
    from skylight_addon.blender.sensors import BakeSettings, measure_sensors
    from skylight_addon.core.sensor_batches import SamplingPlan

    room = _room_module()
    scene = room._room_scene(bpy)
    configure_measurement_render(scene, 16, seed=0)
    points = np.array([(x, y, 0.001) for x in (0.8, 2.0, 3.2) for y in (0.8, 2.0, 3.2)])
    normals = np.tile([0.0, 0.0, 1.0], (len(points), 1))
    exact = float(np.mean([room._sky_component(p, (0, 0, 1)) for p in points]))
    to_two = {}
    for name, settings in (("merged portals", BakeSettings()),
                           ("no portals", BakeSettings(window_portals=False))):
        means, errors, seconds = [], [], []
        for seed in SEEDS:
            started = time.process_time()
            steps = measure_sensors(scene, points, normals, SamplingPlan.fixed(SAMPLES),
                                    seed=seed, settings=settings)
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
        to_two[name] = cpu * (err / 0.02) ** 2
        print(f"{name}: grid mean {np.mean(means):.1f} +- {np.std(means, ddof=1):.1f} lx over "
              f"{len(SEEDS)} seeds (exact {exact:.1f}), median relative error "
              f"{100 * err:.2f} % (spread {100 * np.std(errors, ddof=1):.2f}), "
              f"{cpu:.2f} CPU s, {to_two[name]:.3f} CPU s to 2 %", flush=True)
    report("CPU time to 2 % per sensor, 20 panes (skylight: merged portals)",
           to_two["merged portals"], "no portals",
           to_two["no portals"])
