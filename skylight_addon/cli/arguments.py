"""What every subcommand's arguments share: the parser that takes a negative number list for
a value, the files a command reads and writes (for the check that no output is an input), and
the lens and calibration options of every command that takes them (:func:`add_lens_arguments`,
:func:`add_calibration_arguments`), read back as one ``core.fisheye.LensGeometry`` and one
``core.calibration.CalibrationRequest``.

argparse takes a token that starts with ``-`` for an option unless it is one plain negative
number, so ``--site -33.87,151.21`` (a southern site) and ``--centre -10,20`` were refused as
"expected one argument"; :class:`SkylightParser` takes any token that reads as a list of
numbers (``-33.87,151.21``, ``-1e-3,2,3``, ``-inf``) for a value. The options stay as they are:
no option of skylight looks like a number. A mistake argparse finds is one line too, as every
other error of the command line (:meth:`SkylightParser.error`).
"""

import argparse
import math
import os
import re
import sys
from pathlib import Path

from ..core.calibration import CalibrationRequest, parse_region, region_from_rows_columns
from ..core.deprecation import deprecation_note
from ..core.errors import SkylightError
from ..core.fisheye import LensGeometry, parse_lens_text
from ..core.limits import require_number
from ..core.site import parse_site, parse_time
from ..core.weather import site_and_time
from . import weather_options

#: One number as a user types it: 12, -3.5, .5, 1e-3, inf, nan (any case).
_NUMBER = r"[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf(?:inity)?|nan)"
#: A negative number, or a list of numbers that starts with one (comma, colon, x or / between).
NUMBER_LIST = re.compile(rf"^-(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf(?:inity)?|nan)"
                         rf"(?:[,:x/]{_NUMBER})*$", re.IGNORECASE)


class SkylightParser(argparse.ArgumentParser):
    """An ArgumentParser (and its subcommands' parsers) that takes a negative number list
    for an option's value: ``--site -33.87,151.21`` as ``--site=-33.87,151.21``."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NUMBER_LIST

    def error(self, message):
        """A mistake in the arguments as one line (argparse prints its usage first), exit 2."""
        self.exit(2, f"{self.prog}: error: {one_line(message)} (see {self.prog} --help)\n")


def one_line(text):
    """``text`` on one line: each character that breaks a line or controls the terminal
    (``\\r``, ``\\x1b``, U+2028 ...) written as its escape, as a value given may hold them."""
    return "".join(ch if ch.isprintable() or ch == " " else ascii(ch)[1:-1]
                   for ch in str(text))


#: Coordinates of a direction or position an option takes [m or -].
COORDINATE_RANGE = (-1e9, 1e9)

#: Entries of a folder given as an input that are checked against the outputs, at most.
FOLDER_ENTRIES = 10_000
#: Arguments that are no file: argparse's and the parser's own.
_NOT_FILES = {"func", "outputs", "command", "meter_command"}


def _candidates(text):
    """The paths a value may name: itself, and its parts after ``KIND:`` and ``NAME=`` and
    between commas (``hdr:sky.hdr,view=up``, ``desk=desk.png``, ``photo.hdr,lens_calibration=
    kb.txt``)."""
    yield text
    for part in text.split(","):
        for piece in (part, part.partition("=")[2], part.partition(":")[2]):
            if piece:
                yield piece


def input_files(args, outputs):
    """The existing files the arguments ``args`` name, outside the output options
    ``outputs`` (their dests): files given, and the files directly in a folder given."""
    found = []
    for dest, value in vars(args).items():
        if dest in _NOT_FILES or dest in outputs:
            continue
        values = value if isinstance(value, (list, tuple)) else [value]
        for text in (v for v in values if isinstance(v, str) and v):
            for path in _candidates(text):
                if os.path.isfile(path):
                    found.append(path)
                elif os.path.isdir(path):
                    found.extend(_folder_files(path))
    return list(dict.fromkeys(found))


def _folder_files(folder):
    files = []
    try:
        with os.scandir(folder) as entries:
            for count, entry in enumerate(entries):
                if count >= FOLDER_ENTRIES:
                    break
                if entry.is_file():
                    files.append(entry.path)
    except OSError:
        pass
    return files


def output_files(option, folder, names):
    """``(option, path)`` for each of ``names`` in the output folder ``folder``."""
    return [(option, str(Path(folder) / name)) for name in names]


def number_list(text, option, count=None, low=-math.inf, high=math.inf, unit="", example=""):
    """The comma-separated numbers of ``option``'s value ``text``, each finite and in
    ``low``..``high`` (``core.limits``), ``count`` of them when given; SkylightError naming
    the option, what to give and ``example``."""
    parts = str(text).split(",")
    if count is not None and len(parts) != count:
        what = f"{count} numbers" if count > 1 else "a number"
        raise SkylightError(f"{option} {str(text)[:40]!r}: give {what} separated by commas"
                            f"{', e.g. ' + example if example else ''}")
    return tuple(require_number(part.strip(), f"{option} {str(text)[:40]!r}: value",
                                low, high, unit) for part in parts)


def note_deprecated(args, old, new):
    """Print the one-line deprecation note for the flag ``old`` (replaced by ``new``) on stderr."""
    print(f"skylight {args.command}: warning: {deprecation_note(old, new)}", file=sys.stderr)


#: The lens options: each flag's argparse settings, the same for every command that takes it
#: except where a command's own (``merge``: the options of a bracket, which has no header;
#: ``fit-sky``: an upward sky's) differ. Read back by :func:`lens_from_arguments`.
LENS_ARGUMENTS = {
    "--projection": {
        None: {"help": "equidistant, equisolid, orthographic, stereographic, perspective or "
               "polynomial (default: from the header, else equidistant)"},
        "merge": {"help": "fisheye projection: equidistant (the default where a lens is "
                  "needed), equisolid, orthographic or stereographic"},
        "fit-sky": {"help": "lens projection when the header gives none"}},
    "--fov": {
        None: {"type": float, "help": "field of view across the circle [deg] (180)"},
        "merge": {"type": float, "metavar": "DEG",
                  "help": "field of view across the image circle [deg] (default 180)"},
        "fit-sky": {"type": float, "help": "field of view [deg] when the header gives none"}},
    "--poly": {None: {"help": "polynomial coefficients c1,c2,... of r/R(theta [rad])"}},
    "--lens": {   # deprecated: --lens-calibration FILE; merge's: --projection and --fov
        None: {"help": argparse.SUPPRESS},
        "merge": {"metavar": "PROJ[:FOV]", "help": argparse.SUPPRESS}},
    "--centre": {
        None: {"help": "image circle centre X,Y [pixels] (default: detected)"},
        "merge": {"metavar": "X,Y", "help": "image-circle centre [px] (default: detected)"}},
    "--radius": {
        None: {"type": float, "help": "image circle radius [pixels]"},
        "merge": {"type": float, "metavar": "R", "help": "image-circle radius [px]"}},
    "--lens-calibration": {
        None: {"metavar": "FILE", "help": "OpenCV fisheye (Kannala-Brandt) calibration file "
               "(image_size, K, D) giving projection and circle"},
        "fit-sky": {"metavar": "FILE", "help": "OpenCV fisheye calibration"}},
    "--view": {
        None: {"help": "up (sky dome) or the azimuth a vertical fisheye faces"},
        "merge": {"default": "up", "help": "lens direction: up (sky dome) or an azimuth such "
                  "as west or 270 (window view)"}},
    "--north": {
        None: {"type": float, "help": "compass azimuth at the top of an upward picture [deg] "
               "(0: north at the top)"},
        "merge": {"type": float, "default": 0.0, "metavar": "DEG", "help": "azimuth at the top "
                  "of a sky-dome picture [deg clockwise from north]"},
        "fit-sky": {"type": float, "metavar": "DEG", "help": "compass azimuth at the top of "
                    "the picture [deg] (overrides the header)"}},
    "--mirror": {None: {"action": "store_true", "default": None,
                        "help": "the picture is mirrored"}},
}
#: The lens options each command takes, in the order its help lists them.
LENS_FLAGS = {
    None: ("--projection", "--fov", "--poly", "--centre", "--radius", "--lens-calibration",
           "--lens", "--view", "--north", "--mirror"),
    "merge": ("--projection", "--fov", "--lens", "--centre", "--radius", "--view", "--north"),
    "fit-sky": ("--north", "--projection", "--fov", "--lens-calibration"),
}


def add_lens_arguments(parser, command=None, flags=None):
    """Add the lens options of ``command`` (None: a picture's, as import-hdr, glare,
    illuminance and compare take them; 'merge'; 'fit-sky') to ``parser``, or those of them
    in ``flags``."""
    for flag in LENS_FLAGS[command]:
        if flags is None or flag in flags:
            settings = LENS_ARGUMENTS[flag]
            parser.add_argument(flag, **settings.get(command, settings[None]))


def lens_from_arguments(args):
    """The ``LensGeometry`` the lens options of ``args`` give (the deprecated ``--lens`` with
    its note on stderr: a calibration file, or merge's PROJECTION[:FOV])."""
    given = {"projection": getattr(args, "projection", None), "fov_deg": getattr(args, "fov", None),
             "radius_px": getattr(args, "radius", None),
             "lens_calibration": getattr(args, "lens_calibration", None),
             "view": getattr(args, "view", None), "north_deg": getattr(args, "north", None),
             "mirrored": getattr(args, "mirror", None)}
    old = getattr(args, "lens", None)
    if old is not None and args.command == "merge":
        note_deprecated(args, "--lens PROJECTION:FOV", "--projection PROJECTION --fov FOV")
        projection, fov = parse_lens_text(old)
        given["projection"] = given["projection"] or projection
        given["fov_deg"] = fov if given["fov_deg"] is None else given["fov_deg"]
    elif old is not None:
        note_deprecated(args, "--lens FILE", "--lens-calibration FILE")
        given["lens_calibration"] = given["lens_calibration"] or old
    if getattr(args, "poly", None):
        given["coefficients"] = number_list(args.poly, "--poly", example="1.1,-0.05")
        given["projection"] = given["projection"] or "polynomial"
    if getattr(args, "centre", None):
        given["centre_px"] = number_list(args.centre, "--centre", 2, unit="px",
                                         example="1840,1228")
    return LensGeometry(**given)


#: The calibration options: as :data:`LENS_ARGUMENTS`, read back by
#: :func:`calibration_from_arguments`. The readings are one mutually exclusive group.
CALIBRATION_ARGUMENTS = {
    "--calibrate-lux": {
        None: {"type": float, "help": "measured illuminance at the camera [lx]"},
        "merge": {"type": float, "metavar": "E", "help": "illuminance measured at the lens [lx]"},
        "fit-sky": {"type": float, "metavar": "LUX", "help": "measured horizontal illuminance "
                    "at the lens [lx]: scales the picture"}},
    "--calibrate-luminance": {None: {"type": float, "metavar": "L", "help": "gray target "
                                     "luminance [cd/m2] (with --region)"}},
    "--scale": {None: {"type": float, "metavar": "FACTOR", "help": "a plain calibration factor "
                       "(recorded); one found for an hdrgen-based pipeline's picture needs "
                       "--scale-from hdrgen"}},
    "--scale-from": {None: {"choices": ("skylight", "hdrgen"), "default": "skylight",
                            "help": "whose picture --scale was found for: hdrgen converts it "
                            "to skylight's EXIF scale (x 11.2 / 12.5; "
                            "docs/file-compatibility.md)"}},
    "--region": {
        None: {"metavar": "X,Y,W,H", "help": "gray target region [px]: left and top edges, "
               "width and height (weighted by solid angle)"},
        "merge": {"metavar": "X,Y,W,H", "help": "gray target region [px]: left and top edges, "
                  "width and height (weighted by solid angle where the lens is known)"}},
    "--gray-card": {None: {"help": argparse.SUPPRESS}},  # deprecated: --calibrate-luminance
    "--meter-orientation": {None: {"choices": ("horizontal", "vertical"),
                                   "help": "meter orientation for --calibrate-lux (default "
                                   "horizontal; vertical: window view)"}},
    "--meter": {None: {"choices": ("horizontal", "vertical"),
                       "help": argparse.SUPPRESS}},  # deprecated: --meter-orientation
    "--reading-time": {None: {"default": "", "metavar": "ISO", "help": "when the meter "
                              "reading was taken, e.g. 2026-06-21T12:00-07:00"}},
}
#: The calibration options each command takes (the group first), in its help's order.
CALIBRATION_FLAGS = {
    None: (("--calibrate-lux", "--calibrate-luminance"), ("--region", "--gray-card")),
    "merge": (("--calibrate-lux", "--calibrate-luminance", "--scale"),
              ("--scale-from", "--region", "--meter-orientation", "--meter", "--reading-time")),
    "fit-sky": (("--calibrate-lux",), ()),
}


def add_calibration_arguments(parser, command=None):
    """Add the calibration options of ``command`` (None: import-hdr's; 'merge'; 'fit-sky')
    to ``parser``: its readings as one mutually exclusive group, then the rest."""
    readings, rest = CALIBRATION_FLAGS[command]
    group = parser.add_mutually_exclusive_group() if len(readings) > 1 else parser
    for flag in readings:
        settings = CALIBRATION_ARGUMENTS[flag]
        group.add_argument(flag, **settings.get(command, settings[None]))
    for flag in rest:
        settings = CALIBRATION_ARGUMENTS[flag]
        parser.add_argument(flag, **settings.get(command, settings[None]))


def calibration_from_arguments(args, meter_orientation=None):
    """The ``CalibrationRequest`` the calibration options of ``args`` give (the deprecated
    ``--gray-card`` and ``--meter`` with their notes on stderr); ``meter_orientation`` is the
    command's default plane (None: the lens's natural one)."""
    given = {"lux": getattr(args, "calibrate_lux", None),
             "luminance_cd_m2": getattr(args, "calibrate_luminance", None),
             "factor": getattr(args, "scale", None),
             "factor_from": getattr(args, "scale_from", None) or "skylight",
             "reading_time": getattr(args, "reading_time", "") or ""}
    if getattr(args, "region", None):
        given["region"] = parse_region(args.region)
    if getattr(args, "gray_card", None):
        note_deprecated(args, "--gray-card ROW0,ROW1,COL0,COL1:L",
                        "--calibrate-luminance L --region X,Y,W,H")
        rows_cols, _, lum = args.gray_card.partition(":")
        try:
            given["region"] = region_from_rows_columns(int(v) for v in rows_cols.split(","))
            given["luminance_cd_m2"] = float(lum)
        except ValueError as err:
            raise SkylightError(f"bad number in --gray-card: {err}") from err
    orientation = getattr(args, "meter_orientation", None)
    if getattr(args, "meter", None) is not None:
        note_deprecated(args, "--meter horizontal|vertical", "--meter-orientation")
        orientation = orientation or args.meter
    given["meter_orientation"] = orientation or meter_orientation
    return CalibrationRequest(**given)


def add_sky_time_arguments(parser, prefix=""):
    """Add a sky's site and time (--site, --time, --hour, the weather options) and its level
    (--dv or --lz) to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    prefix : str
        What the level options' help begins with (``"with --sky: "`` where the sky is optional).
    """
    parser.add_argument("--site", metavar="LAT,LON[,ELEV]",
                        help="latitude [deg north], longitude [deg east; west is negative], "
                        "optional elevation [m], e.g. 47.6,-122.3 (an epw:/wea: sky: default "
                        "the file's; not needed by a sky that does not need the sun: cie:1, 3, "
                        "5 and overcast with --dv or --lz, cie:N,sun=ALT,AZ, gensky -ang, hdr:)")
    parser.add_argument("--time", metavar="ISO8601",
                        help="local date and time with its UTC offset, e.g. 2026-03-21T15:00-08:00 "
                        "(not needed where --site is not)")
    parser.add_argument("--hour", type=int, metavar="N",
                        help="with an epw:/wea: sky instead of --time: hour N of the year (1 is "
                        "00:00-01:00 on January 1, local standard time); the sky is at its "
                        "middle")
    weather_options.add_arguments(parser)
    level = parser.add_mutually_exclusive_group()
    level.add_argument("--dv", type=float, metavar="LUX",
                       help=f"{prefix}horizontal diffuse illuminance of the sky (sun excluded) "
                       "[lx]")
    level.add_argument("--lz", type=float, metavar="CD_M2",
                       help=f"{prefix}zenith luminance of the sky [cd/m2]")


def site_time_from_arguments(args):
    """The site and time of ``add_sky_time_arguments``' options, a weather file's where its sky
    is one (`core.weather.site_and_time`).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments, with ``sky``.

    Returns
    -------
    site : core.site.Site or None
    when : datetime or None
    """
    return site_and_time(args.sky, parse_site(args.site) if args.site else None,
                         parse_time(args.time) if args.time else None, args.hour)
