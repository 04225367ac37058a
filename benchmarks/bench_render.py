"""Time to bring the office's workplane grid within 2 % RMS of a converged reference:
skylight (Cycles baking its sensors) against Radiance's rtrace -I, on the same CPUs.

Both programs light the sample office with the same gensky sky (clear with sun, March 21 15:00,
Seattle; scripts/validate_office.py builds both scenes). The reference is the mean of both
programs' converged grids (skylight at 65536 samples per sensor, rtrace at -ad 16384), so neither
is graded against itself; their difference is printed too. The skylight reference uses another
seed than the timed runs (a run with the same seed repeats the reference's first samples and would
look closer to it than it is); rtrace with -n > 1 hands rays to its processes in a varying order,
so its runs are independent of its reference already. Each program then runs at growing effort,
by factors of sqrt(2) (Cycles samples per sensor from 1024; rtrace -ad from 256, with -ab 7
-aa 0), until its grid's RMS relative difference from the reference is at most 2 %; that level is
run twice more and the best of the three times is compared. Cycles gets as many threads as rtrace
gets processes (``-n``): every CPU. Times exclude making the sky and the octree; they include
Cycles' scene sync and bake set-up and rtrace's octree loading. Skylight's fixed cost (a bake of
one sample) is printed as well. Because one program's first level under 2 % depends on its luck at
that level, the time to 2 % is also fitted over each whole ladder (``_fitted_seconds``) and that
ratio printed too.

    python -m benchmarks render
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
#: Seeds of skylight's reference and of its timed runs (different: see the module docstring).
REFERENCE_SEED = 1
RUN_SEED = 0
#: Runs timed at the level that reaches the target (the best one counts).
TIMING_REPEAT = 3


def _validate_module():
    spec = importlib.util.spec_from_file_location("validate_office", ROOT / "scripts" / "validate_office.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _rms(values, reference):
    return float(np.sqrt(np.mean(((values - reference) / reference) ** 2)))


def _timed(run, level):
    start = time.perf_counter()
    values = run(level)
    return values, time.perf_counter() - start


def _ladder(run, levels, reference):
    """(level, seconds, rms) of the first level reaching TARGET_RMS, and all tried.

    The time of that level is the best of ``TIMING_REPEAT`` runs (the first one included): the
    machine is shared, and the least disturbed run is the program's own time."""
    tried = []
    for level in levels:
        values, seconds = _timed(run, level)
        rms = _rms(values, reference)
        tried.append((level, seconds, rms))
        print(f"  {run.__name__:8s} {level:6d}: {seconds:7.2f} s, RMS {100 * rms:5.2f} %", flush=True)
        if rms <= TARGET_RMS:
            times = [seconds] + [_timed(run, level)[1] for _ in range(TIMING_REPEAT - 1)]
            print(f"  {run.__name__:8s} {level:6d}: runs " + ", ".join(f"{t:.2f}" for t in times)
                  + f" s, best {min(times):.2f} s", flush=True)
            return (level, min(times), rms), tried
    return None, tried


def _fitted_seconds(tried, bias):
    """Time to TARGET_RMS [s] from a whole ladder: RMS^2 = bias^2 + c / t (Monte Carlo noise falls as
    one over the effort), c the median over the levels that ran at least 0.3 s.

    ``bias`` is the program's own converged grid's RMS difference from the shared reference. The
    fit uses every level, so it is steadier than the first level that happens to cross the target.
    """
    c = [(rms ** 2 - bias ** 2) * seconds for _, seconds, rms in tried if seconds >= 0.3]
    c = [v for v in c if v > 0]
    if not c or TARGET_RMS <= bias:
        return None
    return float(np.median(c)) / (TARGET_RMS ** 2 - bias ** 2)


def main():
    import bpy

    vo = _validate_module()
    from skylight_addon.blender import sensors
    from skylight_addon.blender.console import blender_stdout_to
    from skylight_addon.blender.render_setup import configure_measurement_render
    from skylight_addon.blender.world import apply_world
    from skylight_addon.core.lighting import world_from_spec
    from skylight_addon.core.office_model import load_spec, workplane_points
    from skylight_addon.core.site import Site

    when = vo.TIMES["mar21_1500"]
    altitude, azimuth = vo.sun_angles(when)
    options = vo.SKIES["clear"]
    spec = load_spec(vo.SPEC)
    points, normals = workplane_points(spec)
    processes = os.cpu_count() or 1

    with blender_stdout_to("devnull"):
        bpy.ops.wm.open_mainfile(filepath=str(vo.BLEND))
    scene = bpy.context.scene
    lighting = world_from_spec(f"gensky:-ang {altitude:.4f} {azimuth:.4f} {options}",
                               Site(47.6, -122.3), when)
    apply_world(scene, lighting)
    configure_measurement_render(scene, 1, seed=RUN_SEED, threads=processes)
    for grid in sensors.sensor_grids(scene):
        grid.hide_render = True

    def cycles(samples):
        with blender_stdout_to("devnull"):  # Blender's bake notes would bury the figures
            return sensors.measure_illuminance(scene, points, normals, samples=samples)

    with tempfile.TemporaryDirectory() as folder:
        octree = vo.build_octree(folder, spec, options, altitude, azimuth)

        def rtrace(ad):
            return vo.rtrace_lux(octree, points, normals, ab=7, ad=ad, processes=processes)

        print(f"  {processes} CPUs: Cycles threads {processes}, rtrace -n {processes}", flush=True)
        print("  converging the references ...", flush=True)
        scene.cycles.seed = REFERENCE_SEED
        ref_cycles, ref_cycles_s = _timed(cycles, 65536)
        scene.cycles.seed = RUN_SEED
        ref_rtrace, ref_rtrace_s = _timed(rtrace, 16384)
        reference = 0.5 * (ref_cycles + ref_rtrace)
        print(f"  reference means: skylight {ref_cycles.mean():.1f} lx ({ref_cycles_s:.1f} s), "
              f"rtrace {ref_rtrace.mean():.1f} lx ({ref_rtrace_s:.1f} s); RMS difference between "
              f"them {100 * _rms(ref_cycles, ref_rtrace):.2f} %", flush=True)
        _, fixed_s = _timed(cycles, 1)
        print(f"  skylight fixed cost (bake of 1 sample): {fixed_s:.2f} s", flush=True)
        # Effort grows by sqrt(2) a step, so each program stops within a factor 1.4 of its need.
        ours, our_ladder = _ladder(cycles, [int(round(2 ** (k / 2))) for k in range(20, 33)],
                                   reference)
        theirs, their_ladder = _ladder(rtrace, [int(round(2 ** (k / 2))) for k in range(16, 29)],
                                       reference)
    if ours is None or theirs is None:
        print("  one of the programs did not reach 2 % RMS within its ladder", flush=True)
        return
    report(f"office workplane to {100 * TARGET_RMS:.0f} % RMS (samples {ours[0]} vs -ad {theirs[0]}, "
           f"{processes} CPUs)", ours[1], "rtrace", theirs[1])
    fitted_ours = _fitted_seconds(our_ladder, _rms(ref_cycles, reference))
    fitted_theirs = _fitted_seconds(their_ladder, _rms(ref_rtrace, reference))
    if fitted_ours and fitted_theirs:
        report(f"office workplane to {100 * TARGET_RMS:.0f} % RMS, fitted over each whole ladder "
               f"(RMS^2 = bias^2 + c / t)", fitted_ours, "rtrace", fitted_theirs)


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    main()
