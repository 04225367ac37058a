"""Solar position throughput: skylight's vectorised SPA next to pvlib's SPA and Radiance's gensky.

Goal (issue 2): over 10^6 instants per second vectorised. The peers run in the same process and on
the same instants: pvlib's ``spa_python`` (NREL SPA, numpy mode) on all of them, and Radiance's
``gensky`` (from the pyradiance wheel), which computes one sun position per run, per call.
"""

import datetime as dt
import time

import numpy as np

from benchmarks.common import best_time_s, report
from skylight_addon.core.solar import sun_position

N_INSTANTS = 10**6
SEATTLE = (47.6, -122.3, 56.0)  # latitude [deg N], longitude [deg E], elevation [m]


def _instants(n, seed=2026):
    """``n`` random UTC instants over 1900..2100, as datetime64[s]."""
    rng = np.random.default_rng(seed)
    seconds = rng.integers(0, 200 * 365.25 * 86400, n)
    return np.datetime64("1900-01-01T00:00:00") + seconds.astype("timedelta64[s]")


def main():
    import pandas as pd
    import pvlib
    import pyradiance

    lat, lon, elev = SEATTLE
    when = _instants(N_INSTANTS)
    sky_s = best_time_s(lambda: sun_position(when, lat, lon, elev, delta_t=67.0), repeat=3)
    cpu_start = time.process_time()
    sun_position(when, lat, lon, elev, delta_t=67.0)
    cpu_s = time.process_time() - cpu_start
    print(f"skylight sun_position over {N_INSTANTS} instants: {N_INSTANTS / sky_s:.3g} instants/s "
          f"wall, {N_INSTANTS / cpu_s:.3g} instants/s CPU time (goal > 1e6)", flush=True)

    times = pd.DatetimeIndex(when).tz_localize("UTC")
    pv_s = best_time_s(lambda: pvlib.solarposition.spa_python(
        times, lat, lon, altitude=elev, delta_t=67.0, how="numpy"), repeat=1)
    report(f"sun position, {N_INSTANTS} instants", sky_s, "pvlib spa_python (numpy)", pv_s)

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
    report(f"sun position, {N_INSTANTS} instants (skylight vectorised)", sky_s,
           f"Radiance gensky x {N_INSTANTS} calls (extrapolated)", gensky_s * N_INSTANTS)


if __name__ == "__main__":
    main()
