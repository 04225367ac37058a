"""Time to bring the office's workplane grid within 2 % RMS of a converged reference:
skylight (Cycles baking its sensors) against Radiance's rtrace -I, on the same CPUs.

Both programs light the sample office with the same gensky sky (clear with sun, March 21 15:00,
Seattle; scripts/validate_office.py builds both scenes). The reference is the mean of both
programs' converged grids (skylight at 65536 samples per sensor, rtrace at -ad 16384), so neither
is graded against itself; their difference is printed too. Each program then runs at doubling
effort, by factors of sqrt(2) (Cycles samples per sensor from 1024; rtrace -ad from 256, with -ab 7
-aa 0) until its grid's RMS relative
difference from the reference is at most 2 %; the time of that run is compared. Cycles uses all
cores; rtrace gets as many processes (``-n``). Times exclude making the sky and the octree; they
include Cycles' scene sync and rtrace's octree loading.
"""

import importlib.util
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.common import report

ROOT = Path(__file__).resolve().parent.parent
TARGET_RMS = 0.02


def _validate_module():
    spec = importlib.util.spec_from_file_location("validate_office", ROOT / "scripts" / "validate_office.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _rms(values, reference):
    return float(np.sqrt(np.mean(((values - reference) / reference) ** 2)))


def _ladder(run, levels, reference):
    """(level, seconds, rms) of the first level reaching TARGET_RMS, and all tried."""
    tried = []
    for level in levels:
        start = time.perf_counter()
        values = run(level)
        seconds = time.perf_counter() - start
        rms = _rms(values, reference)
        tried.append((level, seconds, rms))
        print(f"  {run.__name__:8s} {level:6d}: {seconds:7.2f} s, RMS {100 * rms:5.2f} %", flush=True)
        if rms <= TARGET_RMS:
            return tried[-1], tried
    return None, tried


def main():
    import bpy

    vo = _validate_module()
    from skylight_addon.blender import sensors
    from skylight_addon.blender.render_setup import configure_measurement_render
    from skylight_addon.blender.render_job import _lighting
    from skylight_addon.blender.world import apply_world
    from skylight_addon.core.office_model import load_spec, workplane_points
    from skylight_addon.core.site import Site

    when = vo.TIMES["mar21_1500"]
    altitude, azimuth = vo.sun_angles(when)
    options = vo.SKIES["clear"]
    spec = load_spec(vo.SPEC)
    points, normals = workplane_points(spec)
    processes = os.cpu_count() or 1

    bpy.ops.wm.open_mainfile(filepath=str(vo.BLEND))
    scene = bpy.context.scene
    lighting = _lighting(f"gensky:-ang {altitude:.4f} {azimuth:.4f} {options}", Site(47.6, -122.3), when)
    apply_world(scene, lighting)
    configure_measurement_render(scene, 1, seed=0)
    for grid in sensors.sensor_grids(scene):
        grid.hide_render = True

    def cycles(samples):
        return sensors.measure_illuminance(scene, points, normals, samples=samples)

    with tempfile.TemporaryDirectory() as folder:
        octree = vo.build_octree(folder, spec, options, altitude, azimuth)

        def rtrace(ad):
            return vo.rtrace_lux(octree, points, normals, ab=7, ad=ad, processes=processes)

        print("  converging the references ...", flush=True)
        ref_cycles = cycles(65536)
        ref_rtrace = rtrace(16384)
        reference = 0.5 * (ref_cycles + ref_rtrace)
        print(f"  reference means: skylight {ref_cycles.mean():.1f} lx, rtrace {ref_rtrace.mean():.1f}"
              f" lx; RMS difference between them {100 * _rms(ref_cycles, ref_rtrace):.2f} %")
        # Effort grows by sqrt(2) a step, so each program stops within a factor 1.4 of its need.
        ours, _ = _ladder(cycles, [int(round(2 ** (k / 2))) for k in range(20, 33)], reference)
        theirs, _ = _ladder(rtrace, [int(round(2 ** (k / 2))) for k in range(16, 29)], reference)
    if ours is None or theirs is None:
        print("  one of the programs did not reach 2 % RMS within its ladder", flush=True)
        return
    report(f"office workplane to {100 * TARGET_RMS:.0f} % RMS (samples {ours[0]} vs -ad {theirs[0]}, "
           f"{processes} CPUs)", ours[1], "rtrace", theirs[1])


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    main()
