"""``skylight glare``: glare indices of calibrated fisheye pictures.

    skylight glare view.hdr
    skylight glare renders/*/luminance.hdr --csv series.csv --check checks/
    skylight glare photo.hdr --lens opencv_fisheye.txt --view west --task 812,640,30

Prints one JSON line per picture: DGP, DGPs, DGI, UGR, VCP, CGI, the vertical illuminance and
the background luminance, and the list of glare sources.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

from ..core.atomic import check_writable
from ..core.errors import SkylightError
from ..core.fisheye import check_pixels, parse_view_direction, picture_model
from ..core.glare import GlareSettings, TaskArea, evaluate_glare
from ..core.glare.check_picture import write_check_picture
from ..core.glare.report import picture_time, result_record, write_csv
from ..core.glare.sources import DEFAULT_MERGE_ANGLE_DEG, DEFAULT_PEAK_CD_M2
from ..core.imageio import read_image
from ..core.provenance import Provenance
from .arguments import COORDINATE_RANGE, add_lens_arguments, lens_from_arguments, number_list
from .output import emit

_DESCRIPTION = """\
Glare and visual comfort from calibrated fisheye pictures (pixel x 179 = luminance in cd/m2,
as Radiance pictures, skylight renders and calibrated merges are). Per picture: the vertical
illuminance at the eye Ev [lx] from exact per-pixel solid angles, the glare sources (pixels above
the threshold, merged when closer than --merge-angle, peaks above --peak split off) with their
direct illuminance [lx], the background luminance (Ev - Edir) / pi [cd/m2], and DGP (Wienold and
Christoffersen 2006), DGPs, DGI, UGR (CIE 117), VCP [%] and CGI. Sources are weighted by Guth's
position index above the line of sight and Iwata's below it."""

_EPILOG = """\
geometry: a Radiance VIEW= header (rpict -vta/-vth/-vts/-vtv) or skylight's FISHEYE= line fixes
projection, circle and orientation; otherwise as skylight import-hdr: the image circle is detected
and the projection is --projection (default equidistant), or --lens gives an OpenCV calibration.
view: the line of sight is the lens axis unless --view-direction names another (a compass
azimuth such as west or 250, up, down, or a vector X,Y,Z in world axes: +X east, +Y north, +Z up);
only the half-space in front of the eye counts.
threshold: 2000 cd/m2 by default; with --task, 5 times the task's mean luminance; --threshold
sets a luminance, --threshold-factor a multiple of the task (or, without a task, the mean)
luminance, as evalglare's -b.
no glare source: DGI, UGR and CGI are reported as 0 and VCP as 100 (as evalglare does).
outputs: one JSON line per picture on stdout; --csv FILE a table of the series (lines starting
with # record how it was made); --check FOLDER a PNG per picture (STEM.glare.png) with the
sources coloured over the grey tone-mapped picture, numbered, the task outlined in blue.
exit status: 0 done (warnings on stderr), 2 bad arguments or input (one-line message)."""


def add_parser(subparsers):
    p = subparsers.add_parser(
        "glare", help="glare indices (DGP, DGI, UGR, VCP, CGI) of calibrated fisheye pictures",
        description=_DESCRIPTION, epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("images", nargs="+", metavar="IMAGE",
                   help="calibrated fisheye HDR pictures (.hdr, .pic, .exr, .tif)")
    add_lens_arguments(p)
    p.add_argument("--view-direction", metavar="DIR",
                   help="line of sight: compass azimuth (west, 250), up, down or X,Y,Z "
                   "(default: the lens axis)")
    p.add_argument("--view-up", metavar="X,Y,Z",
                   help="direction toward the top of the view (default: the picture's up for "
                   "the lens axis, else the zenith)")
    p.add_argument("--task", metavar="X,Y,ANGLE",
                   help="task area: the cone of full opening ANGLE [deg] around the pixel at "
                   "column X, row Y [pixels from the left / top edges]")
    level = p.add_mutually_exclusive_group()
    level.add_argument("--threshold", type=float, metavar="CD_M2",
                       help="glare-source threshold luminance [cd/m2] (default 2000, or 5 x "
                       "the task luminance with --task)")
    level.add_argument("--threshold-factor", type=float, metavar="F",
                       help="threshold as F times the task luminance, or the mean luminance "
                       "without --task [-]")
    p.add_argument("--merge-angle", type=float, default=DEFAULT_MERGE_ANGLE_DEG, metavar="DEG",
                   help="source pixels closer than this belong to one source [deg] "
                   f"(default {DEFAULT_MERGE_ANGLE_DEG:.4g}: evalglare's -r 0.2)")
    peak = p.add_mutually_exclusive_group()
    peak.add_argument("--peak", type=float, default=DEFAULT_PEAK_CD_M2, metavar="CD_M2",
                      help="pixels at or above this luminance become sources of their own "
                      f"[cd/m2] (default {DEFAULT_PEAK_CD_M2:g})")
    peak.add_argument("--no-peak-extraction", action="store_true",
                      help="keep peaks inside their sources")
    p.add_argument("--csv", metavar="FILE", help="write the series as a CSV table")
    p.add_argument("--check", metavar="FOLDER",
                   help="write a glare-source check picture STEM.glare.png per picture here")
    p.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    p.set_defaults(func=run, outputs=outputs)
    return p


def outputs(args):
    """The files the command may write: --csv and the check pictures."""
    written = [("--csv", args.csv)] if args.csv else []
    if args.check:
        written += [("--check", str(Path(args.check) / f"{Path(image).stem}.glare.png"))
                    for image in args.images]
    return written


def vector_argument(text, option):
    """The three numbers X,Y,Z of the option ``option`` (a direction or position in world
    axes), each finite and within ``cli.arguments.COORDINATE_RANGE``."""
    try:
        return list(number_list(text, option, 3, *COORDINATE_RANGE))
    except SkylightError:
        raise SkylightError(f"{option} {str(text)[:40]!r}: give three numbers X,Y,Z, finite "
                            "(world axes: +X east, +Y north, +Z up), e.g. 0,-1,0") from None


def line_of_sight(text, option="--view-direction"):
    """The direction of ``option`` (``--view-direction``): a compass name or azimuth, up, down
    or X,Y,Z."""
    if text is None:
        return None
    if "," in str(text):
        return np.asarray(vector_argument(text, option))
    try:
        axis, _ = parse_view_direction(text)
    except SkylightError:
        raise SkylightError(f"{option} {text!r}: give a compass azimuth (west, 250), up, "
                            "down or X,Y,Z") from None
    return axis


def task_area(text, model):
    """The ``TaskArea`` of ``--task X,Y,ANGLE`` in a picture of geometry ``model``."""
    try:
        x, y, angle = (float(v) for v in str(text).split(","))
    except ValueError:
        raise SkylightError(f"--task {text!r}: give X,Y,ANGLE (pixel column and row, opening "
                            "angle in degrees), e.g. 400,300,30") from None
    if not (0 <= x < model.width and 0 <= y < model.height):
        raise SkylightError(f"--task {text}: pixel {x:g},{y:g} is outside the {model.width} x "
                            f"{model.height} picture")
    direction, inside = model.directions_from_coords(*model.image_coords(x + 0.5, y + 0.5))
    if not bool(inside):
        raise SkylightError(f"--task {text}: pixel {x:g},{y:g} lies outside the image circle; "
                            "choose the task inside it")
    return TaskArea(tuple(direction), angle)


def _outputs(args):
    """The check-picture paths per picture and the CSV path, checked before any work."""
    checks = {}
    if args.check:
        folder = Path(args.check)
        if not folder.is_dir():
            raise SkylightError(f"--check {folder}: folder does not exist; create it first")
        for image in args.images:
            path = folder / f"{Path(image).stem}.glare.png"
            if path in checks.values():
                raise SkylightError(f"two pictures would write {path}; give pictures with "
                                    "different names or run them separately")
            checks[image] = check_writable(path, args.overwrite)
    if args.csv:
        check_writable(args.csv, args.overwrite)
    return checks


def run(args):
    checks = _outputs(args)
    lens = lens_from_arguments(args)
    sight = line_of_sight(args.view_direction)
    up = vector_argument(args.view_up, "--view-up") if args.view_up else None
    peak = None if args.no_peak_extraction else args.peak
    records = []
    for image in args.images:
        picture = read_image(image)
        check_pixels(picture.rgb)
        model = picture_model(picture, lens)
        task = task_area(args.task, model) if args.task else None
        settings = GlareSettings(threshold_cd_m2=args.threshold,
                                 threshold_factor=args.threshold_factor, task=task,
                                 merge_angle_deg=args.merge_angle, peak_cd_m2=peak)
        result = evaluate_glare(picture.rgb, model, sight, up, settings)
        for warning in result.warnings:
            print(f"skylight glare: warning: {image}: {warning}", file=sys.stderr)
        record = Provenance.of(inputs=[image]).as_record()
        record.update(result_record(result, image, picture_time(picture.header)))
        record["geometry_from"] = model.source
        if image in checks:
            write_check_picture(checks[image], picture.rgb, result,
                                Provenance.of(" ".join(sys.argv), inputs=[image]),
                                overwrite=args.overwrite)
        record["check"] = str(checks[image]) if image in checks else None
        records.append(record)
        emit(record)
    if args.csv:
        write_csv(args.csv, records, Provenance.of(" ".join(sys.argv), inputs=args.images,
                                                   settings={"glare": records[0]["settings"]
                                                             if records else {}}),
                  overwrite=args.overwrite)
    return 0
