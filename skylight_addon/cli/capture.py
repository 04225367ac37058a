"""``skylight capture``: a tethered bracket with meter readings, into a resumable session folder.

    skylight capture --plan dual-aperture --meter t10a:PORT --site LAT,LON[,ELEV] --out DIR
    skylight capture --resume DIR

Blocks until the session is complete, with a progress line per frame on stderr, and prints
one JSON line (the session folder and its frames). A failure keeps
every frame and reading already taken; ``--resume`` takes only the missing frames. Needs
python-gphoto2 and pyserial; never imports Blender.
"""

import datetime as _dt
import sys
from pathlib import Path

from ..core.errors import SkylightError
from ..core.limits import require_whole
from ..core.site import parse_site, parse_time
from ..devices.capture import PLAN_KINDS, PlanSettings, CaptureRequest, NewSession, run_capture
from ..devices.manifest import ManifestError
from ..devices.meters import MeterSettings
from ..devices.session import check_new_folder, has_session, no_session_message
from .meter import add_reply_arguments
from .output import emit


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "capture", help="capture an exposure bracket with a tethered camera and a meter",
        description="Capture a bracket (seed paper section 2.1) with meter readings before and "
        "after, into a session folder that can be resumed.")
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--out", metavar="SESSION_DIR", help="new session folder")
    what.add_argument("--resume", metavar="SESSION_DIR", help="resume an interrupted session")
    parser.add_argument("--plan", choices=PLAN_KINDS,
                        default="dual-aperture", help="bracket plan (default dual-aperture)")
    parser.add_argument("--step", type=float, default=3.0, help="stops between frames (default 3)")
    parser.add_argument("--aperture", type=float, default=5.6,
                        help="single-aperture plan: f-number (default 5.6)")
    parser.add_argument("--longest", default="15", help="single-aperture plan: longest [s]")
    parser.add_argument("--shortest", default="1/8000", help="single-aperture plan: shortest [s]")
    parser.add_argument("--long-aperture", type=float, default=4.0,
                        help="dual-aperture plan: f-number of the long frames (default 4)")
    parser.add_argument("--long-range", default="15:1/30",
                        help="dual-aperture plan: LONGEST:SHORTEST of the long frames [s]")
    parser.add_argument("--short-aperture", type=float, default=16.0,
                        help="dual-aperture plan: f-number of the short frames (default 16)")
    parser.add_argument("--short-range", default="1/15:1/8000",
                        help="dual-aperture plan: LONGEST:SHORTEST of the short frames [s]")
    parser.add_argument("--nd", type=float, default=3.0,
                        help="dual-aperture plan: optical density of the ND filter on the short "
                        "frames (default 3.0; 0 for none)")
    parser.add_argument("--auto-range", action="store_true",
                        help="test shots first; shorten/extend the range by Ward's rule")
    parser.add_argument("--meter", metavar="MODEL:PORT",
                        help="meter read before and after the bracket, e.g. t10a:/dev/ttyUSB0")
    add_reply_arguments(parser, prefix="meter-")
    parser.add_argument("--site", help="LAT,LON[,ELEV] of the camera (degrees, metres)")
    parser.add_argument("--time", help="ISO 8601 time with offset (default now)")
    parser.add_argument("--iso", default="100", help="ISO (default 100)")
    parser.add_argument("--white-balance", default="Daylight",
                        help="white balance (default Daylight)")
    parser.add_argument("--target", choices=("ram", "card"), default="ram",
                        help="capture target (default ram: nothing left on the card)")
    parser.add_argument("--format", default="jpeg", help="jpeg, raw or raw+jpeg (default jpeg)")
    parser.add_argument("--delete-from-card", action="store_true",
                        help="with --target card: delete each file from the card after download")
    parser.add_argument("--lens", default="", help="lens, for the record")
    parser.add_argument("--camera-profile", default="", help="camera/lens profile name or file")
    parser.add_argument("--yes", action="store_true",
                        help="do not wait for Enter at filter changes (print them only)")
    parser.add_argument("--busy-retries", type=int, default=5,
                        help="retries when the camera is busy (default 5)")
    parser.set_defaults(func=run, outputs=outputs)


def outputs(args):
    """The session folder: a new one, or the resumed one (whose files are its own, read and
    written by the session, so not inputs to protect)."""
    return [("--out", args.out)] if args.out else [("--resume", args.resume)]


def _range(text, what):
    """``LONGEST:SHORTEST`` -> the two shutter texts."""
    parts = text.split(":")
    if len(parts) != 2:
        raise SkylightError(f"{what} {text!r} must be LONGEST:SHORTEST, e.g. 15:1/30")
    return tuple(parts)


#: The command-line names of the plan's shutter settings, for its error messages.
_PLAN_NAMES = {"longest": "--longest", "shortest": "--shortest",
               "long_range": "--long-range", "short_range": "--short-range",
               "step_stops": "--step", "aperture": "--aperture",
               "long_aperture": "--long-aperture", "short_aperture": "--short-aperture",
               "nd_density": "--nd"}

#: The command-line names of the meter driver's settings, for their error messages.
METER_OPTION_NAMES = {"timeout_s": "--meter-timeout", "retries": "--meter-retries"}

#: Retries of a capture the camera answered busy (-110).
BUSY_RETRIES_RANGE = (0, 20)


def plan_settings(args):
    """The PlanSettings the arguments ask for."""
    return PlanSettings(args.plan, args.step, args.aperture, args.longest, args.shortest,
                        args.long_aperture, _range(args.long_range, "--long-range"),
                        args.short_aperture, _range(args.short_range, "--short-range"),
                        args.nd, names=_PLAN_NAMES)


def _prompt(args):
    def prompt(message):
        print(f"** {message}", file=sys.stderr, flush=True)
        if not args.yes and sys.stdin is not None and sys.stdin.isatty():
            input("   press Enter when done ")
    return prompt


def capture_request(args):
    """The CaptureRequest of the arguments, every one checked before anything is connected or
    created (SkylightError naming the argument and what to write)."""


    if args.delete_from_card and args.target != "card":
        raise SkylightError("--delete-from-card needs --target card (with --target ram the "
                            "camera keeps nothing to delete)")
    require_whole(args.busy_retries, "--busy-retries", *BUSY_RETRIES_RANGE)
    plan = plan_settings(args).check()
    reply = {"timeout_s": args.meter_timeout, "retries": args.meter_retries,
             "names": METER_OPTION_NAMES}
    meter = MeterSettings.parse(args.meter, **reply) if args.meter else MeterSettings(**reply)
    if args.resume:
        if not has_session(args.resume):
            raise SkylightError(f"--resume: {no_session_message(args.resume)}")
        return CaptureRequest(Path(args.resume), None, meter, args.busy_retries)
    check_new_folder(args.out)
    new = NewSession(plan, site=parse_site(args.site) if args.site else None,
                     when=parse_time(args.time) if args.time else
                     _dt.datetime.now(_dt.timezone.utc),
                     lens=args.lens, camera_profile=args.camera_profile,
                     camera_settings={"iso": args.iso, "whitebalance": args.white_balance,
                                      "capturetarget": args.target, "imageformat": args.format},
                     auto_range=args.auto_range, delete_from_camera=args.delete_from_card)
    return CaptureRequest(Path(args.out), new, meter, args.busy_retries)


def run(args):
    request = capture_request(args)  # before the camera is connected or the folder is made
    try:
        session = run_capture(request, prompt=_prompt(args),
                              progress=lambda event: print(event["message"], file=sys.stderr,
                                                           flush=True))
    except KeyboardInterrupt:
        if has_session(request.folder):
            print(f"the session keeps everything taken so far; resume with "
                  f"`skylight capture --resume {request.folder}`", file=sys.stderr)
        raise
    except SkylightError as err:
        if has_session(request.folder) and not isinstance(err, ManifestError):
            raise SkylightError(f"{err} -- the session keeps everything taken so far; resume "
                                f"with `skylight capture --resume {request.folder}`") from err
        raise
    emit({"session": str(session.folder), "frames": len(session.manifest.get("frames", []))})
    return 0
