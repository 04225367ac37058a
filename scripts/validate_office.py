"""Validate skylight's sensors against Radiance's rtrace on the sample office.

    python scripts/validate_office.py [--samples 65536] [--ad 16384] [--out out/validate_office.json]
        [--overwrite]

The same room (``skylight_addon.core.office_model``, built from ``scripts/office_spec.json``) is
written as Radiance polygons with the same reflectances and lit by Radiance's own gensky; skylight
renders ``sample_blends/office.blend`` under its gensky-compatible sky (``gensky:OPTIONS``). Both
compute the 64-point workplane grid; the script reports, per sky, the mean absolute relative
difference (MARD), the correlation and the means.

Materials in Radiance: the Lambertian surfaces are ``plastic`` with the diffuse reflectance as
colour and specularity 0 (pure Lambertian). The glazing is ``trans`` with colour 0.73,
specularity 0, transmissivity 1 and transmitted specularity 1: it reflects nothing, transmits 73 %
straight through (no refraction, no angular dependence) and passes sources to shadow rays as a
neutral filter, which is what the spec describes and what the office's Radiance trans node group does in Cycles.
Radiance's ``glass`` would add Fresnel reflection and an angle-dependent transmission, so it does
not model this glazing.

Sun position: both programs get the same sun (gensky's ``-ang ALT AZ``, from skylight's solar
position for the instant), so the comparison tests the sky, the transport and the sensors, not
two solar-position formulas.

Cases: clear with sun (+s), intermediate with sun (+i), overcast (-c), on March 21 15:00 and
June 21 14:00 local standard time (UTC-8) in Seattle (47.6 N, 122.3 W).
"""

import argparse
import datetime as dt
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from scripts.validation.arguments import add_out_arguments, add_trace_arguments, refuse_out  # noqa: E402
from scripts.validation.office import (BLEND, COMPARE_HEADER, SPEC, build_octree, compare,  # noqa: E402
                                       compare_columns, rtrace_lux)
from skylight_addon.core.atomic import write_json  # noqa: E402
from skylight_addon.core.office_model import load_spec, workplane_points  # noqa: E402
from skylight_addon.core.provenance import Provenance  # noqa: E402
from skylight_addon.core.site import Site  # noqa: E402
from skylight_addon.core.solar import sun_position  # noqa: E402

TZ = dt.timezone(dt.timedelta(hours=-8))
TIMES = {"mar21_1500": dt.datetime(2026, 3, 21, 15, 0, tzinfo=TZ),
         "jun21_1400": dt.datetime(2026, 6, 21, 14, 0, tzinfo=TZ)}
SKIES = {"clear": "+s", "intermediate": "+i", "overcast": "-c"}


def sun_angles(when, site=(47.6, -122.3)):
    """skylight's sun position: (altitude [deg], azimuth from south towards west [deg])."""
    pos = sun_position(when, site[0], site[1])
    return 90.0 - float(pos.zenith), (float(pos.azimuth) - 180.0 + 360.0) % 360.0


def skylight_lux(gensky_options, altitude_deg, azimuth_south_deg, samples, seed=0, when=None):
    """skylight's workplane grid [lx] under its gensky-compatible sky (bpy in this process)."""
    import bpy  # Blender's module: only what runs in Blender needs it

    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.render_job import render_scene

    bpy.ops.wm.open_mainfile(filepath=str(BLEND))
    scene = bpy.context.scene
    spec = f"gensky:-ang {altitude_deg:.4f} {azimuth_south_deg:.4f} {gensky_options}"
    with tempfile.TemporaryDirectory() as out:
        result = render_scene(scene, out, sky=spec, site=Site(47.6, -122.3), when=when,
                              samples=1, sensor_samples=samples, images=False, seed=seed,
                              sensor_objects=["workplane"])
        rows = np.loadtxt(Path(out) / "illuminance.csv", delimiter=",", skiprows=1, ndmin=2)
    return rows[:, 6], result


def run_case(sky, when, samples, ad, ab=7, seed=0):
    """One sky and instant: skylight and rtrace grids and their comparison (with timings)."""
    spec = load_spec(SPEC)
    points, normals = workplane_points(spec)
    altitude, azimuth = sun_angles(when)
    t0 = time.time()
    ours, _ = skylight_lux(SKIES[sky], altitude, azimuth, samples, seed=seed, when=when)
    t_ours = time.time() - t0
    with tempfile.TemporaryDirectory() as folder:
        octree = build_octree(folder, spec, SKIES[sky], altitude, azimuth)
        t0 = time.time()
        theirs = rtrace_lux(octree, points, normals, ab=ab, ad=ad)
        t_theirs = time.time() - t0
    figures = compare(ours, theirs)
    figures.update({"sky": sky, "gensky": SKIES[sky], "time": when.isoformat(),
                    "sun_altitude_deg": altitude, "sun_azimuth_from_south_deg": azimuth,
                    "skylight_samples": samples, "rtrace_ad": ad, "rtrace_ab": ab,
                    "skylight_seconds": t_ours, "rtrace_seconds": t_theirs,
                    "skylight_lux": ours.tolist(), "radiance_lux": theirs.tolist()})
    return figures


def main(argv=None):
    parser = argparse.ArgumentParser(description="skylight vs Radiance rtrace on the sample office")
    add_trace_arguments(parser)
    parser.add_argument("--skies", default=",".join(SKIES), help="comma-separated subset")
    parser.add_argument("--times", default=",".join(TIMES), help="comma-separated subset")
    add_out_arguments(parser)
    args = parser.parse_args(argv)
    refused = refuse_out(args, "validate_office")
    if refused is not None:
        return refused
    results = []
    print(f"{'sky':13s} {'time':26s} {COMPARE_HEADER}")
    for when_key in args.times.split(","):
        for sky in args.skies.split(","):
            r = run_case(sky, TIMES[when_key], args.samples, args.ad, args.ab)
            results.append(r)
            print(f"{sky:13s} {r['time']:26s} {compare_columns(r)}", flush=True)
    worst = max(r["mard"] for r in results)
    lowest = min(r["correlation"] for r in results)
    print(f"worst MARD {100 * worst:.2f} % (goal <= 3 %), lowest correlation {lowest:.4f} "
          "(goal >= 0.99)")
    if args.out:
        write_json(args.out, {"cases": results}, overwrite=args.overwrite,
                   provenance=Provenance.of(" ".join(sys.argv), site=Site(47.6, -122.3),
                                            inputs=[BLEND]))
    return 0 if worst <= 0.03 and lowest >= 0.99 else 1


if __name__ == "__main__":
    sys.exit(main())
