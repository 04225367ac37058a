"""Time to annual sDA and ASE on the sample office (Chicago TMY3): ``skylight annual`` against
Radiance's 5-phase-style run, in the same run, on the same CPUs, as the sensors grow.

The office's 4 x 4 m workplane is split into n x n sensors (n = 8, 32 and 64: 64, 1,024 and
4,096 sensors), at Reinhart MF 1 and 4. For each size and MF, back to back:

* skylight: the whole job (sky matrix, coefficients on the default local Dask cluster, hourly
  illuminance, metrics, files) with the render method (every sky patch and indirect sun in each
  pass of one render; 4 passes of ``SAMPLES`` camera samples per sensor) and, at the
  smallest size, the bake method of the earlier release (``SAMPLES`` per bake), for each
  change's share;
* Radiance (scripts/validation/annual.py): gendaymtx, rfluxmtx -ab 7 -ad ``AD`` to Reinhart and
  -ab 1 in a black room, dctimestep, rcontrib -ab 0 on gendaymtx -D's suns, -n as many
  processes as CPUs.

Printed for each: wall time, peak memory (the resident memory of the process and all its
children, sampled every 0.1 s: Dask's workers, Radiance's processes), the agreement between
them (sDA and ASE in points, the largest DA difference per sensor), the ratio, the load
average before and after, and the same as a row of the manual's table (docs/annual.md).

    python -m benchmarks annual
    SKYLIGHT_BENCH_ANNUAL="8:1,32:1" python -m benchmarks annual   # n:MF pairs, a subset
    SKYLIGHT_BENCH_SAMPLES=256 python -m benchmarks annual          # fewer samples
    SKYLIGHT_BENCH_BAKES=0 python -m benchmarks annual              # no bake method run
"""

import os
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import psutil  # a dependency of Dask's distributed

from benchmarks.common import report

ROOT = Path(__file__).resolve().parent.parent
#: Cycles samples per bake sample (``skylight annual --samples``), or SKYLIGHT_BENCH_SAMPLES.
SAMPLES = int(os.environ.get("SKYLIGHT_BENCH_SAMPLES", 1024))
AD = 4096
#: The (sensors per side, MF) pairs of a full run.
CASES = ((8, 1), (32, 1), (64, 1), (8, 4), (32, 4), (64, 4))
#: Side of the workplane split [m] (the office's 4 x 4 m workplane).
SIDE_M = 4.0
#: Whether the smallest size also runs the bake method (SKYLIGHT_BENCH_BAKES=0: not).
BAKES = os.environ.get("SKYLIGHT_BENCH_BAKES", "1") != "0"


class PeakMemory:
    """The largest resident memory of this process and its children [B] while in the block."""

    def __init__(self, interval_s=0.1):
        self.interval_s = interval_s
        self.peak = 0
        self._stop = threading.Event()

    def _sample(self):
        me = psutil.Process()
        while not self._stop.is_set():
            total = 0
            for process in [me, *me.children(recursive=True)]:
                try:
                    total += process.memory_info().rss
                except psutil.Error:
                    pass
            self.peak = max(self.peak, total)
            self._stop.wait(self.interval_s)

    def __enter__(self):
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()


def office_grid(folder, side):
    """The sample office with its workplane split into ``side`` x ``side`` sensors (cell
    centres over the workplane grid's extent, at its height and normal), saved; its path."""
    import bpy

    from scripts.validation.office import BLEND
    from skylight_addon.blender.blendfile import open_blend
    from skylight_addon.blender.sensor_grids import create_sensor_grid, find_sensor_grid, sensor_points

    open_blend(BLEND)
    scene = bpy.context.scene
    grid = find_sensor_grid(scene, "workplane")
    points, normals = sensor_points(grid)
    centre = points.mean(axis=0)
    cell = SIDE_M / side
    offsets = (np.arange(side) + 0.5) * cell - SIDE_M / 2.0
    xs, ys = np.meshgrid(centre[0] + offsets, centre[1] + offsets, indexing="ij")
    grid_points = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, centre[2])], axis=1)
    grid_normals = np.tile(normals[0], (len(grid_points), 1))
    bpy.data.objects.remove(grid)
    create_sensor_grid(scene, "workplane", grid_points, grid_normals, cell_size_m=cell)
    path = Path(folder) / f"office_{side}x{side}.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True)
    return path


def _skylight(blend, epw, out, mf, method):
    from skylight_addon.blender.annual_job import run_annual
    from skylight_addon.cli.annual import bake_task
    from skylight_addon.core.annual.settings import AnnualSettings

    with PeakMemory() as memory:
        t0 = time.perf_counter()
        result = run_annual(blend, epw, out, bake_task,
                            AnnualSettings(mf=mf, samples=SAMPLES, method=method,
                                           sensor_objects=["workplane"]))
        seconds = time.perf_counter() - t0
    return seconds, memory.peak, result


def _radiance(npz, epw, folder, mf, cpus):
    from scripts.validate_annual import _spec
    from scripts.validation.annual import five_phase, weather_tape

    with PeakMemory() as memory:
        t0 = time.perf_counter()
        total, direct, _ = five_phase(_spec(), npz["points_m"], npz["normals"],
                                      weather_tape(epw, folder), np.arange(8760), folder, mf=mf,
                                      ab=7, ad=AD, processes=cpus)
        seconds = time.perf_counter() - t0
    return seconds, memory.peak, total, direct


def _agreement(npz, total, direct):
    from scripts.validate_annual import _grid

    ours, grid = _grid(npz["illuminance_lux"].astype(float), npz["direct_sun_lux"].astype(float),
                       npz["occupied"])
    theirs, their_grid = _grid(total, direct, npz["occupied"])
    return (f"sDA {grid['sda_percent']:.1f} vs {their_grid['sda_percent']:.1f} %, ASE "
            f"{grid['ase_percent']:.1f} vs {their_grid['ase_percent']:.1f} %, DA per sensor "
            f"within {100 * np.max(np.abs(ours['da'] - theirs['da'])):.1f} points")


def _load():
    """The 1-minute load average, or "?" where the system has none."""
    return f"{os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else "?"


def _cases():
    text = os.environ.get("SKYLIGHT_BENCH_ANNUAL")
    if not text:
        return CASES
    return tuple(tuple(int(v) for v in pair.split(":")) for pair in text.split(","))


def main():
    sys.path.insert(0, str(ROOT))
    from scripts.validate_annual import EPW

    cpus = os.cpu_count() or 1
    smallest = min(side for side, _ in _cases())
    for side, mf in _cases():
        with tempfile.TemporaryDirectory() as folder:
            folder = Path(folder)
            blend = office_grid(folder, side)
            load_before = _load()
            methods = ("render", "bake") if side == smallest and BAKES else ("render",)
            runs = {m: _skylight(blend, EPW, folder / m, mf, m) for m in methods}
            npz = np.load(folder / "render" / "annual.npz")
            radiance_s, radiance_peak, total, direct = _radiance(npz, EPW, folder, mf, cpus)
            load = f"{load_before}-{_load()}"
            label = (f"annual sDA/ASE, office {side * side} sensors, MF {mf}, {SAMPLES} samples "
                     f"({cpus} CPUs, load {load})")
            for method, (seconds, peak, result) in runs.items():
                method_npz = np.load(folder / method / "annual.npz")
                tasks = result["summary"]["seconds"]
                agreement = _agreement(method_npz, total, direct)
                print(f"  skylight {method}: {seconds:.1f} s, peak {peak / 2**20:.0f} MiB, "
                      f"tasks {', '.join(f'{k} {v:.1f} s' for k, v in tasks.items())}; "
                      f"{agreement}", flush=True)
                print(f"  | load {load} | {method} | {side * side:,} | {mf} | {seconds:.1f} s, "
                      f"{peak / 2**20:.0f} MiB | {radiance_s:.1f} s, "
                      f"{radiance_peak / 2**20:.0f} MiB | {radiance_s / seconds:.2f} | "
                      f"{agreement} |", flush=True)
            print(f"  Radiance: {radiance_s:.1f} s, peak {radiance_peak / 2**20:.0f} MiB",
                  flush=True)
            report(label, runs["render"][0], "Radiance 5-phase", radiance_s)
            if "bake" in runs:
                print(f"  render method {runs['bake'][0] / runs['render'][0]:.2f} times as fast "
                      "as the bakes", flush=True)


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    main()
