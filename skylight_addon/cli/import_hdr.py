"""``skylight import-hdr``: a calibrated fisheye HDR as a world texture plus extracted sun lamps.

    skylight import-hdr sky.hdr --projection equisolid --view up --north 0 --out DIR
    skylight import-hdr window.hdr --view west --calibrate-lux 7965 --out DIR

Writes DIR/sky_texture.exr (equirect float, L / K), DIR/sources.json, DIR/preview.png (the
detected circle in green, sources in red) and DIR/import.json; prints one JSON line. DIR is made
when it is missing (its parent must exist).
"""

import argparse
import sys

from ..core.constants import K_LM_PER_W
from ..core.errors import SkylightError
from ..core.ibl.importer import (IMPORT_FILES, ImportOptions, import_fisheye, import_output_paths,
                                 write_import)
from ..core.ibl.sources import DEFAULT_MAX_DIAMETER_DEG, DEFAULT_MIN_SHARE, DEFAULT_PERCENTILE
from ..core.site import parse_site, parse_time
from .arguments import (add_calibration_arguments, add_lens_arguments,
                        calibration_from_arguments, lens_from_arguments, output_files)
from .output import emit

_EPILOG = """\
geometry: skylight's FISHEYE= line (skylight merge writes it) or a Radiance VIEW= header (rpict
-vta/-vth/-vts/-vtv) fixes projection, field of view and orientation; otherwise the image
circle is detected and the projection is --projection (default equidistant, 180 degrees), and
what is assumed is said on stderr and recorded. Options given override the header.
kind: a sky (lamps extracted), or an interior view (--kind interior: the illuminance at the lens
and luminance statistics in import.json, everything in the texture, no lamps); --kind auto
(the default) takes a picture whose bright region is not a dome over the field above the
horizon for an interior, and says so.
orientation: --view up (sky dome; --north = compass azimuth at the top of the picture) or a
horizontal azimuth (west, 270) for a vertical fisheye; --mirror when east is on the right of an
upward picture with north at the top.
sources: the brightest 2 % of the environment's solid angle (or --threshold cd/m2) grouped into
sources no wider than --max-diameter degrees (5) become Sun lamps; texture plus lamps keep the
picture's illuminance.
clipped sun: with a saturated sun (the merge's mask or a plateau), --calibrate-lux sets the
sun lamp at the computed position from the measurement (needs --site and --time).
exit status: 0 done (warnings on stderr), 2 bad arguments or input."""


def add_parser(subparsers):
    p = subparsers.add_parser(
        "import-hdr", help="import a fisheye HDR sky (or window view) as world texture + sun lamps",
        description=__doc__.split("\n\n")[0], epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("image", help="fisheye HDR picture (.hdr, .pic, .exr, .tif)")
    p.add_argument("--out", required=True, help="output folder (made when missing; its parent "
                   "must exist)")
    p.add_argument("--kind", choices=("auto", "sky", "interior"), default="auto",
                   help="sky (lamps), interior (statistics, no lamps) or auto (found from the "
                   "picture; the default)")
    add_lens_arguments(p)
    add_calibration_arguments(p)
    p.add_argument("--site", help="LAT,LON[,ELEV] for the sun position checks")
    p.add_argument("--time", help="ISO 8601 time with UTC offset, e.g. 2026-03-21T15:00-08:00")
    p.add_argument("--threshold", type=float, help="source threshold luminance [cd/m2]")
    p.add_argument("--percentile", type=float, default=DEFAULT_PERCENTILE,
                   help=f"share of 4 pi sr taken as sources ({DEFAULT_PERCENTILE:g})")
    p.add_argument("--max-diameter", type=float, default=DEFAULT_MAX_DIAMETER_DEG,
                   help=f"largest source [deg] ({DEFAULT_MAX_DIAMETER_DEG:g})")
    p.add_argument("--min-share", type=float, default=DEFAULT_MIN_SHARE,
                   help="sources below this share of the picture's illuminance stay in the "
                   f"texture ({DEFAULT_MIN_SHARE:g})")
    p.add_argument("--no-sources", action="store_true", help="keep everything in the texture")
    p.add_argument("--fill", choices=("auto", "ground", "black", "image"), default="auto",
                   help="uncovered directions (auto: ground for sky domes, black otherwise)")
    p.add_argument("--ground-reflectance", type=float, default=0.2, help="rho_g (0.2)")
    p.add_argument("--fill-image", help="second fisheye picture for --fill image")
    p.add_argument("--width", type=int, default=2048, help="texture width [texels] (2048)")
    p.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    p.set_defaults(func=run, outputs=outputs)


def outputs(args):
    """The files the command may write in --out."""
    return output_files("--out", args.out, IMPORT_FILES)


def _options(args):
    if (args.site is None) != (args.time is None):
        raise SkylightError("give --site and --time together (both are needed for the sun)")
    return ImportOptions(lens=lens_from_arguments(args),
                         calibration=calibration_from_arguments(args),
                         site=parse_site(args.site) if args.site else None,
                         when=parse_time(args.time) if args.site else None,
                         threshold_cd_m2=args.threshold,
                         percentile=args.percentile, max_diameter_deg=args.max_diameter,
                         min_share=args.min_share, extract=not args.no_sources, fill=args.fill,
                         ground_reflectance=args.ground_reflectance, fill_image=args.fill_image,
                         texture_width=args.width, kind=args.kind)


def run(args):
    options = _options(args)
    import_output_paths(args.out, args.overwrite)   # refuse before the import's work
    result = import_fisheye(args.image, options)
    paths = write_import(result, args.out, overwrite=args.overwrite)
    for warning in result.warnings:
        print(f"skylight import-hdr: warning: {warning}", file=sys.stderr)
    rep = result.report
    emit({
        "texture": str(paths["texture"]), "sources_json": str(paths["sources"]),
        "preview": str(paths["preview"]), "projection": result.model.projection.name,
        "geometry_from": result.model.source, "geometry_assumed": list(result.model.assumed),
        "kind": rep["kind"],
        "image_illuminance_lux": round(rep["image_illuminance_lux"], 3),
        "lamps": len(result.lighting.suns),
        "lamps_illuminance_lux": round(rep["lamps_illuminance_lux"], 3),
        "energy_balance": rep["energy_balance"],
        "calibration_factor": result.calibration.factor if result.calibration else 1.0,
        "warnings": len(result.warnings), "K_lm_per_W": K_LM_PER_W})
    return 0
