"""``skylight merge``: assemble an HDR picture from an exposure bracket.

    skylight merge IMG_*.JPG --recover --save-profile 5d.json --out sky.hdr
    skylight merge capture/ --profile 5d.json --vignetting sigma8mm.json --projection equidistant \\
        --nd 0.001 --nd-fnumber 16 --calibrate-lux 64200 --reading-time 2026-06-21T12:00-07:00 \\
        --out sky.hdr

Prints one JSON line: the files written, the saturated and ghost fractions, the absolute
scale, the calibration factor (when calibrated) and any notes (EXIF/list mismatches, what the
lens geometry assumes), which also go to stderr, one line each.
"""

import argparse
import shlex
import sys
from pathlib import Path

from ..core.errors import SkylightError
from ..core.hdr.output import sidecar_paths
from ..core.hdr.pipeline import AssembleOptions, assemble_hdr, parse_numbers
from .arguments import (
    add_calibration_arguments,
    add_lens_arguments,
    calibration_from_arguments,
    lens_from_arguments,
)
from .output import emit

_DESCRIPTION = """\
Merge an exposure bracket (8/16-bit JPEG, TIFF or PNG with EXIF exposure, or camera RAW read
linearly) into a Radiance .hdr or OpenEXR picture. The camera response comes from a camera
profile JSON or an hdrgen .rsp file (--profile), or is recovered from the bracket (--recover:
Debevec-Malik 1997, or Robertson 2003); RAW needs none. Frames at two apertures (e.g. f/4
without filter and f/16 with an ND filter) are merged per aperture, corrected for each
aperture's vignetting and combined. The pixels are in Radiance's absolute units from the frames'
EXIF (t, N, ISO): luminance [cd/m2] = K * Y (K = 179 lm/W), by the meter constant K_m = 12.5 of
ISO 2720 (a mid-grey pixel of a frame at t, N, S is K_m N^2 / (t S) cd/m2), hdrgen's scale; a
meter reading (--calibrate-lux, --calibrate-luminance) or a factor (--scale) calibrates them.
The lens options go into the picture's header (VIEW=, or FISHEYE= where Radiance has no view
type), so import-hdr, glare and illuminance read them from the file. Beside the picture it
writes STEM.saturated.png (255 = saturated in every frame, value a lower bound; also the EXR
channel 'saturated') and STEM.merge.json (how it was made)."""

_EPILOG = """\
exposure list (--exposures FILE): lines 'FILE SECONDS [F_NUMBER [ISO]]', or one 'SECONDS' per
  line for the frames in file-name order; EXIF wins where both exist (mismatches are reported).
vignetting file: JSON {"format": "skylight-vignetting", "apertures": [{"f_number": 4,
  "angles_deg": [0, 5, ...], "relative_luminance": [1, ...]}]}; a table (CSV or columns)
  with a header: angle_deg or r (radius, 1 at the circle), relative_luminance or correction
  (1 / V), optionally f_number; or a Radiance .cal file for pcomb (ro, go, bo from ri(1), ...
  and x, y, xres, yres). Radii and .cal positions are those of a square picture of the circle
  in --vignetting-projection / --vignetting-fov (default equidistant; a .cal's field the lens's
  own, as an hdrgen pipeline's crop keeps it, a table's 180; said when assumed),
  --vignetting-size pixels wide (default the circle's diameter).
exit status: 0 done, 2 bad arguments or input (one-line message on stderr)."""


def _transmittance(text):
    text = text.strip()
    try:
        if "/" in text:
            num, den = text.split("/", 1)
            return float(num) / float(den)
        return float(text)
    except (ValueError, ZeroDivisionError):
        raise SkylightError(f"--nd {text!r}: give the filter's transmittance, e.g. 0.001 or 1/1000")


def add_parser(subparsers):
    p = subparsers.add_parser("merge", help="assemble an HDR picture from an exposure bracket",
                              description=_DESCRIPTION, epilog=_EPILOG,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("frames", nargs="+", metavar="FRAMES", help="frame files or a capture folder")
    p.add_argument("--out", required=True, help="output picture (.hdr, .pic or .exr); a "
                   "missing folder is made (its parent must exist)")
    resp = p.add_mutually_exclusive_group()
    resp.add_argument("--profile", metavar="FILE", help="camera profile JSON or hdrgen .rsp file")
    resp.add_argument("--recover", nargs="?", const="debevec", choices=("debevec", "robertson"),
                      help="recover the response from the bracket (default method: debevec)")
    p.add_argument("--save-profile", metavar="FILE", help="save the recovered response as a profile")
    p.add_argument("--exposures", metavar="FILE", help="list file of exposures (frames without EXIF)")
    p.add_argument("--vignetting", metavar="FILE", help="vignetting: per-aperture "
                   "measurements (JSON), a table, or a Radiance .cal file")
    p.add_argument("--vignetting-projection", metavar="PROJECTION",
                   help="projection of the picture a .cal file or a table of radii was "
                   "written for (default equidistant)")
    p.add_argument("--vignetting-fov", type=float, metavar="DEG",
                   help="its field of view [deg] (default: for a .cal file the lens's own "
                   "(--fov), for a table of radii 180)")
    p.add_argument("--vignetting-size", type=int, metavar="PX",
                   help="its width and height [px] (default the image circle's diameter)")
    add_lens_arguments(p, "merge")
    p.add_argument("--nd", default="1", metavar="FACTOR",
                   help="ND filter transmittance, e.g. 0.001 (frames shot through the filter)")
    p.add_argument("--nd-fnumber", type=float, metavar="N",
                   help="only frames at this f-number went through the ND filter")
    p.add_argument("--nd-colour-patches", metavar="FILE",
                   help="24 ColorChecker patch values (CSV r,g,b or JSON) through the ND filter")
    p.add_argument("--nd-chart", metavar="IMAGE",
                   help="HDR picture (.hdr/.exr) of a ColorChecker shot through the ND filter")
    p.add_argument("--chart-corners", metavar="X1,Y1,...,X4,Y4",
                   help="the chart grid's corners in --nd-chart [px]: top-left (patch 1), "
                        "top-right (6), bottom-right (24), bottom-left (19)")
    add_calibration_arguments(p, "merge")
    p.add_argument("--no-deghost", action="store_true",
                   help="plain weighted average even where frames disagree (static scenes)")
    p.add_argument("--align", action="store_true", help="align hand-held frames (MTB, shifts)")
    p.add_argument("--white-balance", default="camera",
                   help="RAW white balance: camera, daylight, auto or r,g,b,g2")
    p.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    p.set_defaults(func=run, outputs=outputs)


def outputs(args):
    """The files the command may write: the picture, its mask and record, --save-profile."""
    written = [("--out", args.out)]
    if Path(args.out).name:
        written += [("--out", str(path)) for path in sidecar_paths(args.out)]
    return written + ([("--save-profile", args.save_profile)] if args.save_profile else [])


def run(args):
    options = AssembleOptions(
        frames=args.frames, out=args.out, exposure_list=args.exposures, profile=args.profile,
        recover=args.recover, save_profile=args.save_profile, vignetting=args.vignetting,
        lens=lens_from_arguments(args),
        nd_transmittance=_transmittance(args.nd), nd_f_number=args.nd_fnumber,
        nd_colour_patches=args.nd_colour_patches, nd_chart_image=args.nd_chart,
        chart_corners=(parse_numbers(args.chart_corners, 8, "--chart-corners")
                       if args.chart_corners else None),
        calibration=calibration_from_arguments(args, meter_orientation="horizontal"),
        vignetting_projection=args.vignetting_projection,
        vignetting_fov_deg=args.vignetting_fov, vignetting_size_px=args.vignetting_size,
        deghost=not args.no_deghost, align=args.align,
        white_balance=args.white_balance, overwrite=args.overwrite,
        command=" ".join(shlex.quote(a) for a in sys.argv))
    result = assemble_hdr(options)
    merge = result.record["merge"]
    summary = {"written": [str(p) for p in result.written],
               "saturated_fraction": merge.get("saturated_fraction"),
               "ghost_fraction": merge.get("ghost_fraction"),
               "response": result.record["response"],
               "absolute": result.record["absolute_scale"]["absolute"],
               "absolute_factor": result.record["absolute_scale"]["factor"],
               "calibration_factor": (result.record.get("calibration") or {}).get("factor"),
               "notes": result.notes}
    for note in result.warnings:
        print(f"skylight merge: note: {note}", file=sys.stderr)
    emit(summary)
    return 0
