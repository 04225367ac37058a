"""Validate skylight's Perez skies of a weather file on the sample office against Radiance's
gendaylit and rtrace.

    python scripts/validate_weather.py [--samples 65536] [--ad 16384]
        [--out out/validate_weather.json] [--overwrite]

Three hours of the Chicago O'Hare TMY3 file (../shared/data/weather): a clear one (clearness bin
8), an intermediate one (bin 4) and an overcast one (bin 1), afternoons with the sun in front of
the office's west window (``HOURS``). skylight renders ``sample_blends/office.blend`` under
``epw:FILE`` at ``--hour N`` (its EPW reader, Perez sky and SPA sun); Radiance gets the same
room (scripts/validate_office.py) under ``gendaylit MONTH DAY HOUR -y YEAR -a LAT -o LON -m
MERIDIAN -W DNI DHI -d DEWPOINT`` for the middle of that hour, whose sun (Michalsky's algorithm
with the year) is within 0.04 degrees of skylight's. Both compute the 64-point workplane grid.

Two Radiance skies per hour:

* ``gendaylit``: its output as it is;
* ``exact``: the same, with gendaylit's two approximations replaced by their exact values from
  its own numbers: the sky function's normalisation scaled so that the sky's horizontal
  illuminance (rtrace's radiance integrated over the hemisphere) is gendaylit's own Dv (its
  145-point sum leaves it 0.2 to 3 % below), and the ground brightness set to rho_g (Dv + Ev sin
  h) / pi / K with gendaylit's Dv and Ev (where gendaylit approximates Dv by the CIE clear or
  intermediate sky's).

The script reports, per hour and sky, the mean absolute relative difference (MARD), the
correlation and the means; it passes (exit 0) when against the ``exact`` sky the worst MARD is
at most 3 % and the lowest correlation at least 0.99.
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

from scripts.validation.arguments import add_out_arguments, add_trace_arguments, refuse_out  # noqa: E402
from scripts.validation.office import (BLEND, COMPARE_HEADER, SPEC, compare, compare_columns,  # noqa: E402
                                       gendaylit_args, radiance_sky,
                                       rtrace_lux, scene_text)
from scripts.validation.radiance import oconv  # noqa: E402
from skylight_addon.core.atomic import write_json  # noqa: E402
from skylight_addon.core.office_model import load_spec, workplane_points  # noqa: E402
from skylight_addon.core.weather import site_and_time, read_epw  # noqa: E402

EPW = ROOT.parent / "shared" / "data" / "weather" / "USA_IL_Chicago-OHare.725300_TMY3.epw"
#: Hours of the year (= records of the file): 06-05 15:00-16:00, 05-07 16:00-17:00 and 02-24
#: 15:00-16:00 local standard time. The sunny ones have no sensor within 1.4 degrees of the sun
#: patch's edge: there Cycles renders the 0.533-degree sun's penumbra and rtrace (-dj 0) a hard
#: shadow, which would compare the shadows' models rather than the skies.
HOURS = {"clear": 3736, "intermediate": 3041, "overcast": 1312}
SKIES = ("gendaylit", "exact")
def skylight_lux(data, record, samples, seed=0):
    """skylight's workplane grid [lx] under ``epw:FILE`` at hour ``record`` (bpy here)."""
    import bpy  # Blender's module: only what runs in Blender needs it

    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.render_job import render_scene

    bpy.ops.wm.open_mainfile(filepath=str(BLEND))
    spec = f"epw:{data.path}"
    site, when = site_and_time(spec, None, None, record)
    with tempfile.TemporaryDirectory() as out:
        result = render_scene(bpy.context.scene, out, sky=spec, site=site, when=when,
                              samples=1, sensor_samples=samples, images=False, seed=seed,
                              sensor_objects=["workplane"])
        rows = np.loadtxt(Path(out) / "illuminance.csv", delimiter=",", skiprows=1, ndmin=2)
    return rows[:, 6], result


def rtrace_under(sky_text, spec, points, normals, ad, ab):
    """rtrace -I's workplane grid [lx] in the office under a sky scene description."""
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        (folder / "room.rad").write_text(scene_text(spec))
        (folder / "sky.rad").write_text(sky_text)
        octree = str(oconv([folder / "sky.rad", folder / "room.rad"], folder / "office.oct"))
        return rtrace_lux(octree, points, normals, ab=ab, ad=ad)


def run_hour(name, samples, ad, ab=7, seed=0, epw=EPW):
    """One hour: skylight's grid against rtrace's under both Radiance skies (with timings)."""
    data = read_epw(epw)
    record = HOURS[name]
    spec = load_spec(SPEC)
    points, normals = workplane_points(spec)
    t0 = time.time()
    ours, result = skylight_lux(data, record, samples, seed=seed)
    t_ours = time.time() - t0
    weather = result["summary"]["lighting"]["weather"]
    figures = {"hour": name, "record": record, "interval": [weather["interval_start"],
                                                            weather["interval_end"]],
               "sun_instant": weather["sun_instant"],
               "clearness_bin": result["summary"]["lighting"]["clearness_bin"],
               "skylight_samples": samples, "rtrace_ad": ad, "rtrace_ab": ab,
               "skylight_seconds": t_ours, "skylight_lux": ours.tolist(),
               "gendaylit": " ".join(map(str, gendaylit_args(data, record)))}
    for sky in SKIES:
        theirs = rtrace_under(radiance_sky(data, record, exact=sky == "exact"), spec, points,
                              normals, ad, ab)
        figures[sky] = dict(compare(ours, theirs), radiance_lux=theirs.tolist())
    return figures


def main(argv=None):
    parser = argparse.ArgumentParser(description="skylight's EPW Perez skies vs Radiance's "
                                     "gendaylit and rtrace on the sample office")
    add_trace_arguments(parser)
    parser.add_argument("--hours", default=",".join(HOURS), help="comma-separated subset")
    add_out_arguments(parser)
    args = parser.parse_args(argv)
    if not EPW.is_file():
        print(f"validate_weather: error: {EPW} is missing (the shared data folder)",
              file=sys.stderr)
        return 2
    refused = refuse_out(args, "validate_weather")
    if refused is not None:
        return refused
    results = []
    print(f"{'hour':13s} {'bin':>3s} {'Radiance sky':12s} {COMPARE_HEADER}")
    for name in args.hours.split(","):
        r = run_hour(name, args.samples, args.ad, args.ab)
        results.append(r)
        for sky in SKIES:
            print(f"{name:13s} {r['clearness_bin']:3d} {sky:12s} {compare_columns(r[sky])}",
                  flush=True)
    worst = {sky: max(r[sky]["mard"] for r in results) for sky in SKIES}
    lowest = min(r["exact"]["correlation"] for r in results)
    print(f"worst MARD: against gendaylit with its exact level and ground "
          f"{100 * worst['exact']:.2f} % (goal <= 3 %), as it is {100 * worst['gendaylit']:.2f} "
          f"%; lowest correlation {lowest:.4f} (goal >= 0.99)")
    if args.out:
        write_json(args.out, results, overwrite=args.overwrite)
    return 0 if worst["exact"] <= 0.03 and lowest >= 0.99 else 1


if __name__ == "__main__":
    sys.exit(main())
