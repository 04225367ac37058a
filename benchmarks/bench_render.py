"""Time to bring the office's workplane grid within 2 % RMS of a converged reference:
skylight (Cycles baking its sensors) against Radiance's rtrace -I, on the same CPUs, and what
each of the sensor bake's choices adds to the ratio.

Both programs light the sample office with the same gensky sky (clear with sun, then overcast;
March 21 15:00, Seattle; scripts/validate_office.py builds both scenes). The reference is the
mean of both programs' converged grids (skylight at 65536 samples per sensor, rtrace at -ad
16384), so neither is graded against itself; their difference is printed too. The skylight
reference uses another seed than the timed runs (a run with the same seed repeats the
reference's first samples and would look closer to it than it is); rtrace with -n > 1 hands rays
to its processes in a varying order, so its runs are independent of its reference already.

The ratio: each program runs at growing effort, by factors of sqrt(2) (Cycles samples per sensor
from 1024, in 16 batches; rtrace -ad from 256, with -ab 7 -aa 0), until its grid's RMS relative
difference from the reference is at most 2 %; that level is run twice more and the best of the
three wall times is compared. Cycles gets as many threads as rtrace gets processes (``-n``):
every CPU. Times exclude making the sky and the octree; they include Cycles' scene sync and bake
set-up and rtrace's octree loading. Because one program's first level under 2 % depends on its
luck at that level, and a shared machine disturbs wall times, the time to 2 % is also fitted
over each whole ladder in CPU seconds (``_fitted_seconds``: Cycles' threads are the process's,
rtrace's processes its children) and that ratio printed too.

Each choice's share: skylight's sensor bake is measured in successive set-ups (``_set_ups``),
each adding one choice to the one before: the bake of the earlier release (one texel per sensor,
the scene's blue-noise sampling pattern), the tabulated Sobol pattern, light portals over the
glazing, and 16 independent batches per sensor (the standard errors; without the portals they
cost more, QMC's gain of one long sequence over 16 short ones), and the batches made
independent (the blue-noise pattern in place of the tabulated one, whose 256-sample batches
repeat and are biased at small openings: docs/monte-carlo.md). For each, ``SEEDS`` runs of
4096 samples per sensor with different seeds give its noise (each sensor's relative variance
across the runs, so no reference enters) and its CPU time, hence its CPU time to 2 % RMS,
t var / 0.02^2; rtrace's is measured the same way at -ad 2048 (its runs differ without a seed).
The ratio of the two and the factor over the set-up before are printed, and the runs' mean
against the reference (an unbiased choice stays within the noise).
Choices tried and not kept (clear sky only) are measured on top of the portals the
same way: Cycles' light tree off, path guiding, 4 diffuse bounces instead of 8 (faster, but
biased low: see its mean), and no Russian roulette for the first 8 bounces (less noise per
sample, more time per sample). Last, sampling each sensor to its own precision (every sensor to
2 %) is compared with the uniform samples that bring the worst sensor there (from the same
runs' noise), in CPU seconds. Under the clear sky the noise is then split by its sources
(``_noise_sources``: the sun alone, the sun's light after a bounce, the sky alone), which says
how much any change to one of them can give.

    python -m benchmarks render
"""

import importlib.util
import os
import resource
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
#: The skies measured (validate_office.SKIES keys); the choices not kept on the first only.
SKIES = ("clear", "overcast")
#: Runs (seeds) and samples per sensor of each set-up's noise and time.
SEEDS = 6
SHARE_SAMPLES = 4096
#: rtrace's -ad for its noise and time measured the same way.
SHARE_AD = 2048
#: Ladders: Cycles samples per sensor and rtrace -ad.
SAMPLE_LADDER = [int(round(2 ** (k / 2))) for k in range(20, 33)]
AD_LADDER = [int(round(2 ** (k / 2))) for k in range(16, 29)]


def _validate_module():
    spec = importlib.util.spec_from_file_location("validate_office",
                                                  ROOT / "scripts" / "validate_office.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _rms(values, reference):
    return float(np.sqrt(np.mean(((values - reference) / reference) ** 2)))


def _cpu_seconds():
    """CPU seconds of this process (all its threads: Cycles') and of its finished children
    (rtrace's processes)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _timed(run, level):
    """(values, wall seconds, CPU seconds) of ``run(level)``."""
    wall, cpu = time.perf_counter(), _cpu_seconds()
    values = run(level)
    return values, time.perf_counter() - wall, _cpu_seconds() - cpu


def _ladder(name, run, levels, reference):
    """(level, best wall seconds, rms) of the first level reaching TARGET_RMS, and every level
    tried as (level, CPU seconds, rms).

    The time of that level is the best of ``TIMING_REPEAT`` runs (the first one included): the
    machine is shared, and the least disturbed run is the program's own time."""
    tried = []
    for level in levels:
        values, seconds, cpu = _timed(run, level)
        rms = _rms(values, reference)
        tried.append((level, cpu, rms))
        print(f"  {name:10s} {level:6d}: {seconds:7.2f} s ({cpu:6.2f} s CPU), RMS "
              f"{100 * rms:5.2f} %", flush=True)
        if rms <= TARGET_RMS:
            times = [seconds] + [_timed(run, level)[1] for _ in range(TIMING_REPEAT - 1)]
            print(f"  {name:10s} {level:6d}: runs " + ", ".join(f"{t:.2f}" for t in times)
                  + f" s, best {min(times):.2f} s", flush=True)
            return (level, min(times), rms), tried
    return None, tried


def _fitted_seconds(tried, bias):
    """Time to TARGET_RMS [s] from a whole ladder: RMS^2 = bias^2 + c / t (Monte Carlo noise falls as
    one over the effort), c the median over the levels that ran at least 0.6 CPU seconds.

    ``bias`` is the program's own converged grid's RMS difference from the shared reference. The
    fit uses every level, so it is steadier than the first level that happens to cross the target.
    """
    c = [(rms ** 2 - bias ** 2) * seconds for _, seconds, rms in tried if seconds >= 0.6]
    c = [v for v in c if v > 0]
    if not c or TARGET_RMS <= bias:
        return None
    return float(np.median(c)) / (TARGET_RMS ** 2 - bias ** 2)


def _runner(scene, points, normals, settings, batched=True, precision=None):
    """run(samples, seed) -> lux of one of skylight's set-ups."""
    from skylight_addon.blender import sensor_bake
    from skylight_addon.blender.console import blender_stdout_to
    from skylight_addon.core.sensor_batches import SamplingPlan

    def run(samples, seed=RUN_SEED):
        with blender_stdout_to("devnull"):  # Blender's bake notes would bury the figures
            if not batched:
                scene.cycles.seed = seed
                return sensor_bake.measure_illuminance(scene, points, normals, samples=samples,
                                                   settings=settings)
            plan = (SamplingPlan.fixed(samples) if precision is None
                    else SamplingPlan.to_precision(precision))
            steps = sensor_bake.measure_sensors(scene, points, normals, plan, seed=seed,
                                            settings=settings)
            while True:
                try:
                    next(steps)
                except StopIteration as done:
                    run.sampling = done.value
                    return done.value.lux
    return run


def _set_ups(scene, points, normals):
    """The set-ups measured, each adding one choice to the one before, and those tried on top
    of the last and not kept: (label, run, Cycles settings to set for it)."""
    from skylight_addon.blender.bake_sampling import BakeSettings, FALLBACK_PATTERN

    earlier = BakeSettings(sampling_pattern=None, window_portals=False)
    sobol = BakeSettings(sampling_pattern=FALLBACK_PATTERN, window_portals=False)
    portals = BakeSettings(sampling_pattern=FALLBACK_PATTERN)
    independent = BakeSettings()
    changes = [("earlier release", _runner(scene, points, normals, earlier, batched=False), {}),
               ("+ tabulated Sobol", _runner(scene, points, normals, sobol, batched=False), {}),
               ("+ window portals", _runner(scene, points, normals, portals, batched=False), {}),
               ("+ 16 batches", _runner(scene, points, normals, portals), {}),
               ("+ independent batches (blue-noise pattern, hashed seeds)",
                _runner(scene, points, normals, independent), {})]
    final = changes[-1][1]
    tried = [("light tree off", final, {"use_light_tree": False}),
             ("path guiding", final, {"use_guiding": True}),
             ("4 diffuse bounces", final, {"diffuse_bounces": 4, "max_bounces": 4 + 12}),
             ("no Russian roulette", final, {"min_light_bounces": 8})]
    return changes, tried


def _with_cycles(scene, values):
    """Set Cycles settings; returns the old ones."""
    old = {key: getattr(scene.cycles, key) for key in values}
    for key, value in values.items():
        setattr(scene.cycles, key, value)
    return old


def _noise_and_time(run, level, reference):
    """Relative variance per sensor across SEEDS runs of ``run(level, seed)`` (rtrace's runs
    are independent without a seed), their median CPU seconds, and the runs' mean relative to
    the reference's."""
    runs, cpu = [], []
    for k in range(SEEDS):
        values, _, seconds = _timed(lambda effort: run(effort, seed=100 + 16 * k), level)
        runs.append(values)
        cpu.append(seconds)
    runs = np.array(runs)
    variance = runs.var(axis=0, ddof=1) / runs.mean(axis=0) ** 2
    return variance, float(np.median(cpu)), float(runs.mean() / reference.mean() - 1)


def _shares(name, set_ups, scene, reference, rtrace_cpu, base=None):
    """Each set-up's CPU time to 2 % RMS from its noise, its ratio to rtrace's and its factor
    over the set-up it builds on (the line before, or the ratio ``base``); returns the last
    set-up's per-sensor variance, CPU time and ratio."""
    previous = last = None
    for label, run, settings in set_ups:
        old = _with_cycles(scene, settings)
        try:
            variance, cpu, shift = _noise_and_time(run, SHARE_SAMPLES, reference)
        finally:
            _with_cycles(scene, old)
        to_target = cpu * float(variance.mean()) / TARGET_RMS ** 2
        ratio = rtrace_cpu / to_target
        builds_on = base if base is not None else previous
        share = f", x{ratio / builds_on:.2f} on the set-up it builds on" if builds_on else ""
        print(f"office {name} workplane, {label}: {SHARE_SAMPLES} samples {cpu:.2f} s CPU, "
              f"noise {100 * np.sqrt(variance.mean()):.2f} % RMS, mean {100 * shift:+.2f} % "
              f"from the reference; to 2 % RMS {to_target:.2f} s CPU, ratio rtrace/skylight "
              f"= {ratio:.2f}{share}", flush=True)
        previous, last = ratio, (variance, cpu, ratio)
    return last


def _precision(name, run, variance, cpu):
    """Every sensor to 2 %: sampled to that precision, against the uniform samples that bring
    the worst sensor there (its noise at SHARE_SAMPLES from ``_shares``), in CPU seconds."""
    _, _, adaptive = _timed(lambda samples: run(samples, seed=RUN_SEED), 0)
    sampling = run.sampling
    uniform = SHARE_SAMPLES * float(np.max(variance)) / TARGET_RMS ** 2
    uniform_cpu = cpu * uniform / SHARE_SAMPLES
    record = sampling.as_record()
    print(f"office {name} workplane, every sensor to 2 %: each to its own precision "
          f"{adaptive:.2f} s CPU ({record['samples_per_sensor_min']} to "
          f"{record['samples_per_sensor_max']} samples, {record['bakes']} bakes, largest "
          f"error {100 * record['max_relative_error']:.2f} %); uniform {uniform:.0f} samples "
          f"{uniform_cpu:.2f} s CPU; x{uniform_cpu / adaptive:.2f}", flush=True)


def _noise_sources(name, scene, points, normals):
    """Where the noise comes from: the workplane's noise variance [lx^2] (per sensor across
    SEEDS runs of SHARE_SAMPLES, the mean over the sensors) under the whole lighting, the sun
    lamps alone (world black), the sun's light after a bounce alone (the bake's indirect pass,
    world black) and the sky alone (suns hidden), each as a share of the whole's. What no
    change to the sky's sampling can remove is the sun's share."""
    from skylight_addon.blender import bake_sampling, sensor_bake
    from skylight_addon.blender.console import blender_stdout_to
    from skylight_addon.core.constants import LUMINANCE_WEIGHTS

    whole = _runner(scene, points, normals, bake_sampling.BakeSettings())

    def interreflected(samples, seed):
        with blender_stdout_to("devnull"):
            scene.cycles.seed = seed
            lux = sensor_bake.measure_channel_illuminance(scene, points, normals, samples=samples,
                                                      indirect_only=True)
        return lux @ np.asarray(LUMINANCE_WEIGHTS)

    def variance(run):
        runs = np.array([run(SHARE_SAMPLES, seed=100 + 16 * k) for k in range(SEEDS)])
        return float(runs.var(axis=0, ddof=1).mean()), float(runs.mean())

    backgrounds = [n.inputs["Strength"] for n in scene.world.node_tree.nodes
                   if n.bl_idname == "ShaderNodeBackground"]
    suns = [o for o in scene.objects if o.type == "LIGHT" and o.data.type == "SUN"
            and not o.hide_render]
    strengths = [socket.default_value for socket in backgrounds]
    figures = [("sun and sky", *variance(whole))]
    try:
        for socket in backgrounds:
            socket.default_value = 0.0
        figures.append(("the sun alone", *variance(whole)))
        figures.append(("the sun after a bounce", *variance(interreflected)))
    finally:
        for socket, value in zip(backgrounds, strengths):
            socket.default_value = value
    try:
        for obj in suns:
            obj.hide_render = True
        figures.append(("the sky alone", *variance(whole)))
    finally:
        for obj in suns:
            obj.hide_render = False
    total = figures[0][1]
    for label, var, mean in figures:
        print(f"office {name} workplane noise at {SHARE_SAMPLES} samples, {label}: mean "
              f"{mean:.0f} lx, variance {var:.1f} lx^2, {var / total:.2f} of the whole's",
              flush=True)


def _sky(vo, name, processes):
    """One sky: references, both ladders and the ratio, each choice's share, the precision."""
    import bpy

    from skylight_addon.blender import bake_sampling, sensor_grids
    from skylight_addon.blender.console import blender_stdout_to
    from skylight_addon.blender.render_setup import configure_measurement_render
    from skylight_addon.blender.world import apply_world
    from skylight_addon.core.lighting import world_from_spec
    from skylight_addon.core.office_model import load_spec, workplane_points
    from skylight_addon.core.site import Site

    when = vo.TIMES["mar21_1500"]
    altitude, azimuth = vo.sun_angles(when)
    options = vo.SKIES[name]
    spec = load_spec(vo.SPEC)
    points, normals = workplane_points(spec)
    with blender_stdout_to("devnull"):
        bpy.ops.wm.open_mainfile(filepath=str(vo.BLEND))
    scene = bpy.context.scene
    lighting = world_from_spec(f"gensky:-ang {altitude:.4f} {azimuth:.4f} {options}",
                               Site(47.6, -122.3), when)
    apply_world(scene, lighting)
    configure_measurement_render(scene, 1, seed=RUN_SEED, threads=processes)
    for grid in sensor_grids.sensor_grids(scene):
        grid.hide_render = True
    changes, tried = _set_ups(scene, points, normals)
    final = changes[-1][1]
    print(f"== {name} sky (gensky {options}): {processes} CPUs, Cycles threads {processes}, "
          f"rtrace -n {processes}", flush=True)
    with tempfile.TemporaryDirectory() as folder:
        octree = vo.build_octree(folder, spec, options, altitude, azimuth)

        def rtrace(ad, seed=None):
            return vo.rtrace_lux(octree, points, normals, ab=7, ad=ad, processes=processes)

        print("  converging the references ...", flush=True)
        ref_cycles, ref_cycles_s, _ = _timed(lambda s: final(s, seed=REFERENCE_SEED), 65536)
        ref_rtrace, ref_rtrace_s, _ = _timed(rtrace, 16384)
        reference = 0.5 * (ref_cycles + ref_rtrace)
        print(f"  reference means: skylight {ref_cycles.mean():.1f} lx ({ref_cycles_s:.1f} s), "
              f"rtrace {ref_rtrace.mean():.1f} lx ({ref_rtrace_s:.1f} s); RMS difference between "
              f"them {100 * _rms(ref_cycles, ref_rtrace):.2f} %", flush=True)
        theirs, their_ladder = _ladder("rtrace", rtrace, AD_LADDER, reference)
        their_variance, their_cpu, _ = _noise_and_time(rtrace, SHARE_AD, reference)
    rtrace_to_target = their_cpu * float(their_variance.mean()) / TARGET_RMS ** 2
    print(f"office {name} workplane, rtrace -ad {SHARE_AD}: {their_cpu:.2f} s CPU, noise "
          f"{100 * np.sqrt(their_variance.mean()):.2f} % RMS; to 2 % RMS {rtrace_to_target:.2f} s "
          "CPU", flush=True)
    ours, our_ladder = _ladder("skylight", final, SAMPLE_LADDER, reference)
    fitted_theirs = _fitted_seconds(their_ladder, _rms(ref_rtrace, reference))
    fitted_ours = _fitted_seconds(our_ladder, _rms(ref_cycles, reference))
    if ours is None or theirs is None:
        print("  one of the programs did not reach 2 % RMS within its ladder", flush=True)
        return
    report(f"office {name} workplane to {100 * TARGET_RMS:.0f} % RMS (samples {ours[0]} vs -ad "
           f"{theirs[0]}, {processes} CPUs)", ours[1], "rtrace", theirs[1])
    if fitted_ours and fitted_theirs:
        report(f"office {name} workplane to {100 * TARGET_RMS:.0f} % RMS, CPU seconds fitted "
               f"over each whole ladder (RMS^2 = bias^2 + c / t)", fitted_ours, "rtrace",
               fitted_theirs)
    variance, cpu, ratio = _shares(name, changes, scene, reference, rtrace_to_target)
    if name == SKIES[0]:
        _shares(name, [(f"tried: {label}", run, settings) for label, run, settings in tried],
                scene, reference, rtrace_to_target, base=ratio)
        _noise_sources(name, scene, points, normals)
    _precision(name, _runner(scene, points, normals, bake_sampling.BakeSettings(),
                             precision=TARGET_RMS), variance, cpu)


def main():
    vo = _validate_module()
    processes = os.cpu_count() or 1
    for name in SKIES:
        _sky(vo, name, processes)


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    main()
