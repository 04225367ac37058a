"""Solar position throughput: skylight's vectorised SPA next to pvlib's SPA and Radiance's gensky.

Goal (issue 2): over 10^6 instants per second vectorised. Two workloads of 10^6 instants in
Seattle: a year (one instant every 31.5 s, as an annual simulation asks; ``sun_position``
interpolates the time-only SPA quantities between nodes) and random instants over 1900..2100
(too sparse for nodes: SPA per instant). Each is timed in this process (numpy's default
threads) and in a child process held to one CPU core with one BLAS/OpenMP thread. The peers run
on the same instants: pvlib's ``spa_python`` (NREL SPA, numpy mode) on the year, and Radiance's
``gensky`` (from the pyradiance wheel), which computes one sun position per run, per call.
"""

import datetime as dt
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks.common import best_time_s, report
from skylight_addon.core.solar import sun_position

N_INSTANTS = 10**6
SEATTLE = (47.6, -122.3, 56.0)  # latitude [deg N], longitude [deg E], elevation [m]
ONE_THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _year_instants(n):
    """``n`` UTC instants evenly over 2026, as datetime64[us]."""
    step_us = 365 * 86_400_000_000 // n
    return np.datetime64("2026-01-01T00:00:00", "us") + (np.arange(n) * step_us).astype(
        "timedelta64[us]")


def _random_instants(n, seed=2026):
    """``n`` random UTC instants over 1900..2100, as datetime64[s]."""
    rng = np.random.default_rng(seed)
    seconds = rng.integers(0, 200 * 365.25 * 86400, n)
    return np.datetime64("1900-01-01T00:00:00") + seconds.astype("timedelta64[s]")


WORKLOADS = {"a year": _year_instants, "random 1900..2100": _random_instants}


def _rates(repeat=3):
    """Best wall-clock and CPU-time rates [instants/s] of each workload, Delta T from the date."""
    lat, lon, elev = SEATTLE
    rates = {}
    for name, make in WORKLOADS.items():
        when = make(N_INSTANTS)
        wall_s = cpu_s = float("inf")
        for _ in range(repeat):
            wall_start, cpu_start = time.perf_counter(), time.process_time()
            sun_position(when, lat, lon, elev)
            wall_s = min(wall_s, time.perf_counter() - wall_start)
            cpu_s = min(cpu_s, time.process_time() - cpu_start)
        rates[name] = (N_INSTANTS / wall_s, N_INSTANTS / cpu_s)
    return rates


def _one_core_rates():
    """`_rates` measured in a child process pinned to one core with one BLAS/OpenMP thread."""
    root = Path(__file__).resolve().parents[1]
    result = subprocess.run([sys.executable, "-m", "benchmarks.bench_solar", "--one-core"],
                            cwd=root, env={**os.environ, **ONE_THREAD_ENV}, check=True,
                            capture_output=True, text=True)
    return json.loads(result.stdout)


def main():
    import pandas as pd
    import pvlib
    import pyradiance

    lat, lon, elev = SEATTLE
    one_core = _one_core_rates()
    for name, (wall, cpu) in _rates().items():
        core_wall, core_cpu = one_core[name]
        print(f"skylight sun_position, {N_INSTANTS} instants over {name}: default threads "
              f"{wall:.3g} instants/s wall, {cpu:.3g} instants/s CPU time; one core "
              f"{core_wall:.3g} instants/s wall, {core_cpu:.3g} instants/s CPU time "
              "(goal > 1e6)", flush=True)

    when = _year_instants(N_INSTANTS)
    sky_s = best_time_s(lambda: sun_position(when, lat, lon, elev, delta_t=67.0), repeat=3)
    times = pd.DatetimeIndex(when).tz_localize("UTC")
    pv_s = best_time_s(lambda: pvlib.solarposition.spa_python(
        times, lat, lon, altitude=elev, delta_t=67.0, how="numpy"), repeat=1)
    report(f"sun position, {N_INSTANTS} instants over a year", sky_s, "pvlib spa_python (numpy)",
           pv_s)

    # gensky runs one instant per process; compare one call with one scalar call of skylight.
    pst = dt.timezone(dt.timedelta(hours=-8))
    moment = dt.datetime(2026, 3, 21, 15, 0, tzinfo=pst)
    calls = 20
    gensky_s = best_time_s(lambda: pyradiance.gensky(
        moment, latitude=lat, longitude=-lon, timezone=120, year=2026, sunny_with_sun=True),
        repeat=calls)
    scalar_s = best_time_s(lambda: sun_position(moment, lat, lon, elev), repeat=calls)
    report("sun position, one instant per call", scalar_s,
           "Radiance gensky (+s, one process per call)", gensky_s)
    report(f"sun position, {N_INSTANTS} instants over a year (skylight vectorised)", sky_s,
           f"Radiance gensky x {N_INSTANTS} calls (extrapolated)", gensky_s * N_INSTANTS)


if __name__ == "__main__":
    if sys.argv[1:] == ["--one-core"]:
        if hasattr(os, "sched_setaffinity"):
            os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
        print(json.dumps(_rates()))
    else:
        main()
