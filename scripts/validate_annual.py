"""Validate ``skylight annual`` on the sample office for the Chicago TMY3 year against Radiance.

    python scripts/validate_annual.py [--mf 1] [--samples 1024] [--ab 7] [--ad 4096]
        [--workers 2] [--out out/validate_annual.json] [--overwrite]

skylight runs the annual job on ``sample_blends/office.blend`` (its 64-point workplane grid)
and the EPW of ../shared/data/weather. Radiance gets the same room (scripts/validate_office.py)
and the same weather tape (epw2wea):

* over the year: the 5-phase-style result (scripts/validation/annual.py: rfluxmtx to Reinhart MF,
  gendaymtx, dctimestep for the sky; the smeared sun's direct part from rfluxmtx -ab 1 in a
  black room replaced by rcontrib -ab 0 on gendaymtx -D's suns). Reported: DA 300 per sensor
  (the largest difference, goal 3 points), sDA 300/50 % and ASE 1000/250 h (goal: within 2
  points), the annual sums;
* per hour: ``rtrace -I`` under ``gendaylit`` of the hour (``HOURS``: 24 hours of the year, at
  least 8 with the sun on the workplane), with gendaymtx's dew point (11 deg C): the grid
  mean (goal 3 %) and each point above 100 lx (goal 10 %).

Exit status 0 when every goal is met.
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from scripts.validation.annual import five_phase, weather_tape  # noqa: E402
from scripts.validation.office import BLEND, SPEC, radiance_sky, rtrace_lux, scene_text  # noqa: E402
from scripts.validation.radiance import oconv  # noqa: E402
from skylight_addon.cli.annual import bake_task  # noqa: E402
from skylight_addon.core.annual import metrics  # noqa: E402
from skylight_addon.core.annual.settings import AnnualSettings  # noqa: E402
from skylight_addon.core.annual.sky_matrix import DEW_POINT_C  # noqa: E402
from skylight_addon.core.atomic import write_json  # noqa: E402
from skylight_addon.core.office_model import load_spec  # noqa: E402
from skylight_addon.core.weather import read_epw  # noqa: E402

EPW = ROOT.parent / "shared" / "data" / "weather" / "USA_IL_Chicago-OHare.725300_TMY3.epw"
#: (month, day, hour starting) of the per-hour comparison, local standard time: the 21st of
#: every month at 10:00 and at 15:00 (afternoons put the sun through the west window).
HOURS = tuple((m, 21, h) for m in range(1, 13) for h in (10, 15))


def rtrace_hour(epw, hour_of_year, points, normals, folder, ab=7, ad=4096, exact=True):
    """rtrace -I's illuminance [lx] of the sensors under gendaylit's sky of the record at
    ``hour_of_year`` (0-based), with gendaymtx's dew point; ``exact``: with gendaylit's level
    and ground made exact from its own numbers (scripts/validate_weather.py: its 145-point sum
    leaves the sky 0.2 to 3 % below its own Dv)."""
    data = read_epw(epw)
    folder = Path(folder)
    (folder / "hour_sky.rad").write_text(radiance_sky(data, int(hour_of_year) + 1, exact,
                                                      dew_point_c=DEW_POINT_C))
    (folder / "hour_room.rad").write_text(scene_text(_spec()))
    octree = oconv([folder / "hour_sky.rad", folder / "hour_room.rad"], folder / "hour.oct")
    return rtrace_lux(str(octree), points, normals, ab=ab, ad=ad, processes=2)


def _spec():
    return load_spec(SPEC)


def _grid(total, direct, occupied):
    per_sensor = metrics.sensor_metrics(total, direct, occupied)
    return per_sensor, metrics.grid_metrics(per_sensor, total, occupied)


def main(argv=None):
    parser = argparse.ArgumentParser(description="skylight annual vs Radiance on the office")
    parser.add_argument("--mf", type=int, default=1, choices=(1, 2, 4))
    parser.add_argument("--samples", type=int, default=1024)
    parser.add_argument("--ab", type=int, default=7)
    parser.add_argument("--ad", type=int, default=4096)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", help="write the figures as JSON here")
    parser.add_argument("--overwrite", action="store_true")
    args = parser.parse_args(argv)
    if not EPW.is_file():
        print(f"validate_annual: error: {EPW} is missing (the shared data folder)",
              file=sys.stderr)
        return 2
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.annual_job import run_annual

    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        t0 = time.time()
        run_annual(BLEND, EPW, folder / "skylight", bake_task,
                   AnnualSettings(mf=args.mf, samples=args.samples, workers=args.workers,
                                  sensor_objects=["workplane"]),
                   progress=lambda f, m: print(f"  [{100 * f:3.0f}%] {m}", flush=True))
        ours_s = time.time() - t0
        npz = np.load(folder / "skylight" / "annual.npz")
        points, normals = npz["points_m"], npz["normals"]
        wea = weather_tape(EPW, folder)
        total, direct, theirs_s = five_phase(_spec(), points, normals, wea, np.arange(8760),
                                             folder, mf=args.mf, ab=args.ab, ad=args.ad,
                                             processes=2)
        ours = npz["illuminance_lux"].astype(float)
        occupied = npz["occupied"]
        mine, grid = _grid(ours, npz["direct_sun_lux"].astype(float), occupied)
        theirs, their_grid = _grid(total, direct, occupied)
        da_diff = 100 * np.max(np.abs(mine["da"] - theirs["da"]))
        figures = {"mf": args.mf, "samples": args.samples, "ab": args.ab, "ad": args.ad,
                   "skylight_seconds": ours_s, "radiance_seconds": theirs_s,
                   "da_max_difference_points": da_diff,
                   "sda": [grid["sda_percent"], their_grid["sda_percent"]],
                   "ase": [grid["ase_percent"], their_grid["ase_percent"]],
                   "annual_sum_ratio": float(ours.sum() / total.sum()), "hours": []}
        print(f"year: DA max difference {da_diff:.2f} points (goal 3); sDA {grid['sda_percent']:.1f}"
              f" vs {their_grid['sda_percent']:.1f} %, ASE {grid['ase_percent']:.1f} vs "
              f"{their_grid['ase_percent']:.1f} % (goal 2 points); sum ratio "
              f"{figures['annual_sum_ratio']:.4f}; {ours_s:.0f} s vs Radiance {theirs_s:.0f} s")
        worst_mean = worst_point = 0.0
        for month, day, start in HOURS:
            record = int(np.flatnonzero((npz["month"] == month) & (npz["day"] == day)
                                        & (npz["start_hour"] == start))[0])
            if npz["sky"][record].sum() == 0:
                continue
            rt = rtrace_hour(EPW, record, points, normals, folder, ab=args.ab, ad=args.ad)
            e = ours[record]
            mean = abs(e.mean() / rt.mean() - 1)
            lit = rt > 100
            point = float(np.max(np.abs(e[lit] / rt[lit] - 1))) if lit.any() else 0.0
            sunny = bool(npz["direct_sun_lux"][record].max() > 0)
            worst_mean, worst_point = max(worst_mean, mean), max(worst_point, point)
            figures["hours"].append({"month": month, "day": day, "start": start, "sunny": sunny,
                                     "mean_skylight": float(e.mean()),
                                     "mean_rtrace": float(rt.mean()), "mean_rel": mean,
                                     "max_point_rel": point})
            print(f"  {month:2d}-{day:02d} {start:02d}:00 {'sun' if sunny else '   '} mean "
                  f"{e.mean():8.1f} vs {rt.mean():8.1f} lx ({100 * mean:5.2f} %), worst point "
                  f"{100 * point:5.1f} %", flush=True)
    print(f"hours: worst mean {100 * worst_mean:.2f} % (goal 3), worst point "
          f"{100 * worst_point:.1f} % (goal 10)")
    if args.out:
        write_json(args.out, figures, overwrite=args.overwrite)
    ok = (da_diff <= 3 and abs(figures["sda"][0] - figures["sda"][1]) <= 2
          and abs(figures["ase"][0] - figures["ase"][1]) <= 2 and worst_mean <= 0.03
          and worst_point <= 0.10)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
