"""``skylight fit-sky``: which CIE sky a calibrated fisheye sky photograph shows, at what level.

    skylight fit-sky sky.hdr --site 47.6,-122.3 --time 2026-03-21T15:00-08:00 --out fit/
    skylight fit-sky sky.hdr --sun 40,180 --sun-mask 12 --min-altitude 5 --mask trees.png

Prints one JSON line (the best sky, its level, the top of the ranking, the Perez fit, the sun);
with --out writes fit.json (everything), fit.png (the photograph's patch luminances beside the
fitted sky's, and their residual) and residual.png. The fitted sky renders as ``--sky
fit:sky.hdr`` wherever --sky is taken.
"""

import sys
import argparse

from ..core.constants import K_LM_PER_W
from ..core.errors import SkylightError
from ..core.site import parse_site, parse_time
from ..core.skyfit import FitOptions, fit_sky
from ..core.skyfit.outputs import NAMES, fit_output_paths, write_fit
from .arguments import (add_calibration_arguments, add_lens_arguments, lens_from_arguments,
                        output_files)
from .output import emit

_EPILOG = """\
method: the picture's lens from its VIEW= or FISHEYE= header (or --projection/--fov or
--lens-calibration); the sun from --sun, or --site and --time, or the brightest concentrated
source (as import-hdr extracts it); pixels within --sun-mask degrees of the sun, below
--min-altitude, light in the --mask picture (obstructions) or saturated are left out; the 145
Tregenza patches' mean luminances are compared with each of the 15 CIE general skies (ISO
15469), the traditional CIE overcast sky and gensky's intermediate sky, each at the zenith
luminance that fits best (least squares of the log ratios); ranked by the RMS log ratio (or
--rank-by rms_relative_luminance). The Perez all-weather sky is fitted too (clearness and
brightness, then its five coefficients); the sun's direct illuminance is the extracted
source's.
exit status: 0 done, 2 bad arguments or input (one line on stderr)."""


def add_parser(subparsers):
    p = subparsers.add_parser(
        "fit-sky", help="classify a calibrated fisheye sky photograph as a CIE sky and fit its "
        "level", description=__doc__.split("\n\n")[0], epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("image", help="calibrated fisheye HDR sky picture (.hdr, .pic, .exr)")
    p.add_argument("--out", metavar="DIR", help="write fit.json, fit.png and residual.png here "
                   "(made when missing; its parent must exist)")
    p.add_argument("--sun", metavar="ALT,AZ", help="the sun's altitude and azimuth (clockwise "
                   "from north) [deg]")
    p.add_argument("--site", help="LAT,LON[,ELEV] for the sun's position (with --time)")
    p.add_argument("--time", help="ISO 8601 time with UTC offset, e.g. 2026-03-21T15:00-08:00")
    p.add_argument("--sun-mask", type=float, default=10.0, metavar="DEG",
                   help="leave out the pixels within this angle of the sun [deg] (default 10)")
    p.add_argument("--min-altitude", type=float, default=0.0, metavar="DEG",
                   help="leave out the pixels below this altitude [deg] (default 0)")
    p.add_argument("--mask", metavar="PNG", help="obstruction mask of the picture's size: light "
                   "pixels (>= 128) are left out")
    p.add_argument("--min-coverage", type=float, default=0.5, metavar="SHARE",
                   help="share of a patch's solid angle that must be left (default 0.5)")
    add_lens_arguments(p, "fit-sky", ("--north",))
    add_calibration_arguments(p, "fit-sky")
    add_lens_arguments(p, "fit-sky", ("--projection", "--fov", "--lens-calibration"))
    p.add_argument("--rank-by", choices=("rms_log", "rms_relative_luminance"),
                   default="rms_log", help="the residual the ranking is by (default rms_log)")
    p.add_argument("--no-perez", action="store_true", help="leave the Perez fit out")
    p.add_argument("--overwrite", action="store_true", help="allow replacing the outputs")
    p.set_defaults(func=run, outputs=outputs)
    return p


def _options(args):
    sun = None
    if args.sun:
        try:
            sun = tuple(float(v) for v in args.sun.split(","))
        except ValueError:
            sun = ()
        if len(sun) != 2:
            raise SkylightError(f"--sun {args.sun}: give ALT,AZ in degrees, e.g. 40,180")
    if (args.site is None) != (args.time is None):
        raise SkylightError("give --site and --time together (both are needed for the sun)")
    return FitOptions(sun=sun, site=parse_site(args.site) if args.site else None,
                      when=parse_time(args.time) if args.time else None,
                      sun_mask_deg=args.sun_mask, min_altitude_deg=args.min_altitude,
                      mask=args.mask, calibrate_lux=args.calibrate_lux,
                      min_coverage=args.min_coverage, lens=lens_from_arguments(args)).checked()


def summary(result, paths=None):
    """The JSON line of a fit: best sky, level, top five, Perez, sun, outputs."""
    best = result.best
    perez = result.perez.as_dict()
    return {"image": result.observation.image, "best": best.label, "best_name": best.name,
            "zenith_luminance_cd_m2": best.zenith_luminance_cd_m2,
            "diffuse_horizontal_lux": best.diffuse_horizontal_lux,
            "rms_log": best.rms_log, "rms_relative_luminance": best.rms_relative_luminance,
            "rank_by": result.rank_by,
            "ranking": [{"sky": f.label, "rms_log": f.rms_log,
                         "rms_relative_luminance": f.rms_relative_luminance,
                         "zenith_luminance_cd_m2": f.zenith_luminance_cd_m2}
                        for f in result.ranking[:5]],
            "perez": {k: perez.get(k) for k in ("fitted", "parameters", "rms_log",
                                                 "zenith_luminance_cd_m2", "reason")
                      if k in perez},
            "sun": result.observation.sun.as_dict(),
            "patches_used": int(result.observation.valid.sum()),
            "fit_json": None if paths is None else str(paths["json"]),
            "figure": None if paths is None else str(paths["figure"]),
            "residual_map": None if paths is None else str(paths["residual"]),
            "sky_spec": f"fit:{result.observation.image}", "K_lm_per_W": K_LM_PER_W}


def outputs(args):
    """The files the command may write in --out."""
    return output_files("--out", args.out, NAMES.values()) if args.out else []


def run(args):
    options = _options(args)
    inputs = [p for p in (args.image, args.mask, args.lens_calibration) if p]
    if args.out:
        fit_output_paths(args.out, inputs, args.overwrite)   # refuse before the work
    result = fit_sky(args.image, options, args.rank_by, perez=not args.no_perez)
    for note in result.observation.notes:
        print(f"skylight fit-sky: note: {note}", file=sys.stderr)
    paths = None
    if args.out:
        paths = write_fit(result, args.out, " ".join(sys.argv), args.overwrite, inputs[1:])
    emit(summary(result, paths))
    return 0
