"""``skylight capture``: a tethered bracket with meter readings, into a resumable session folder.

    skylight capture --plan dual-aperture --meter t10a:PORT --site LAT,LON[,ELEV] --out DIR
    skylight capture --resume DIR

Blocks until the session is complete and prints a progress line per frame. A failure keeps
every frame and reading already taken; ``--resume`` takes only the missing frames. Needs
python-gphoto2 and pyserial; never imports Blender.
"""

import datetime as _dt
import sys

from ..core.errors import SkylightError
from .meter import add_reply_arguments


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "capture", help="capture an exposure bracket with a tethered camera and a meter",
        description="Capture a bracket (seed paper section 2.1) with meter readings before and "
        "after, into a session folder that can be resumed.")
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--out", metavar="SESSION_DIR", help="new session folder")
    what.add_argument("--resume", metavar="SESSION_DIR", help="resume an interrupted session")
    parser.add_argument("--plan", choices=("dual-aperture", "single-aperture"),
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
    parser.set_defaults(func=run)


def _range(text, what):
    from ..devices.bracket_plan import require_shutter

    parts = text.split(":")
    if len(parts) != 2:
        raise SkylightError(f"{what} {text!r} must be LONGEST:SHORTEST, e.g. 15:1/30")
    return require_shutter(parts[0], what), require_shutter(parts[1], what)


def make_plan(args, shutter_labels):
    """The BracketPlan the arguments ask for, on the camera's shutter choices."""
    from ..devices import bracket_plan as bp

    if args.plan == "single-aperture":
        return bp.single_aperture_plan(shutter_labels, args.aperture,
                                       bp.require_shutter(args.longest, "--longest"),
                                       bp.require_shutter(args.shortest, "--shortest"), args.step)
    return bp.dual_aperture_plan(shutter_labels, args.long_aperture,
                                 _range(args.long_range, "--long-range"), args.short_aperture,
                                 _range(args.short_range, "--short-range"), args.nd, args.step)


def parse_meter(text):
    """``"t10a:/dev/ttyUSB0"`` -> ("t10a", "/dev/ttyUSB0")."""
    model, sep, port = str(text).partition(":")
    if not sep or not model or not port:
        raise SkylightError(f"--meter {text!r} must be MODEL:PORT, e.g. t10a:/dev/ttyUSB0")
    return model.lower(), port


def _prompt(args):
    def prompt(message):
        print(f"** {message}", flush=True)
        if not args.yes and sys.stdin is not None and sys.stdin.isatty():
            input("   press Enter when done ")
    return prompt


def check_arguments(args):
    """Check every argument that needs no camera, before anything is connected or created.

    Returns ``(site, when, plan_values, meter)``: the parsed site and time (new sessions), the
    plan's shutter times [s] and the meter's (model, port) or None. Raises SkylightError naming
    the argument and what to write.
    """
    from pathlib import Path

    from ..core.site import parse_site, parse_time
    from ..devices import bracket_plan as bp
    from ..devices.meters import meter_class

    if not args.step > 0:
        raise SkylightError(f"--step {args.step:g} must be a positive number of stops (1, 2 or 3)")
    for option in ("aperture", "long_aperture", "short_aperture"):
        if not getattr(args, option) > 0:
            raise SkylightError(f"--{option.replace('_', '-')} {getattr(args, option):g} must be "
                                "a positive f-number such as 4 or 16")
    if not args.nd >= 0:
        raise SkylightError(f"--nd {args.nd:g} must be an optical density of 0 or more")
    if args.delete_from_card and args.target != "card":
        raise SkylightError("--delete-from-card needs --target card (with --target ram the "
                            "camera keeps nothing to delete)")
    if not args.meter_timeout > 0 or args.meter_retries < 0 or args.busy_retries < 0:
        raise SkylightError("--meter-timeout must be positive and --meter-retries and "
                            "--busy-retries 0 or more")
    plan_values = {"longest": bp.require_shutter(args.longest, "--longest"),
                   "shortest": bp.require_shutter(args.shortest, "--shortest"),
                   "long_range": _range(args.long_range, "--long-range"),
                   "short_range": _range(args.short_range, "--short-range")}
    meter = None
    if args.meter:
        meter = parse_meter(args.meter)
        meter_class(meter[0])  # an unknown model lists the known ones
    from ..devices.session import MANIFEST_NAME

    site = when = None
    if args.resume:
        if not (Path(args.resume) / MANIFEST_NAME).is_file():
            raise SkylightError(f"--resume {args.resume}: no capture session there (no "
                                f"{MANIFEST_NAME}); give the folder of an interrupted capture")
    else:
        site = parse_site(args.site) if args.site else None
        when = parse_time(args.time) if args.time else _dt.datetime.now(_dt.timezone.utc)
        folder = Path(args.out)
        if (folder / MANIFEST_NAME).exists():
            raise SkylightError(f"{folder} already holds a capture session; resume it with "
                                f"`skylight capture --resume {folder}` or choose another folder")
        if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
            raise SkylightError(f"--out {folder} exists and is not an empty folder; give a new "
                                "folder for the session")
    return site, when, plan_values, meter


def _open_meter(meter_arg, args):
    """The opened meter of ``(model, port)`` with the ``--meter-*`` options, or None."""
    if not meter_arg:
        return None
    from ..devices.meters import open_meter

    from .meter import meter_options

    model, port = meter_arg
    return open_meter(model, port, **meter_options(model, args.meter_timeout, args.meter_retries))


def run(args):
    from ..devices.camera import Camera
    from ..devices.session import CaptureSession

    # Every argument is checked before the camera is connected or the session folder is made.
    site, when, _, meter_arg = check_arguments(args)
    folder = args.resume or args.out
    camera = Camera(busy_retries=args.busy_retries)
    meter = None
    try:
        if args.resume:
            session = CaptureSession.open(folder)
            if session.complete:
                print(f"session {folder} is already complete")
                return 0
            device = (session.manifest.get("meter") or {}).get("device")
            if meter_arg is None and device:
                meter_arg = parse_meter(f"{device['model']}:{device['port']}")
            print(f"resuming {folder}: {len(session.missing)} frame(s) missing", flush=True)
            meter = _open_meter(meter_arg, args)
        else:
            # the meter first: a wrong port leaves no session folder behind (a session resumed
            # without --meter would otherwise complete without any reading)
            meter = _open_meter(meter_arg, args)
            camera.connect()
            plan = make_plan(args, camera.choices("shutter"))
            settings = {"iso": args.iso, "whitebalance": args.white_balance,
                        "capturetarget": args.target, "imageformat": args.format}
            session = CaptureSession.create(folder, plan, site=site, when=when, lens=args.lens,
                                            camera_profile=args.camera_profile,
                                            camera_settings=settings,
                                            auto_range=args.auto_range,
                                            delete_from_camera=args.delete_from_card)
            for line in plan.summary():
                print(f"plan: {line}", flush=True)
        session.run(camera, meter, progress=lambda e: print(e["message"], flush=True),
                    prompt=_prompt(args))
    except KeyboardInterrupt:
        if _has_session(folder):
            print(f"the session keeps everything taken so far; resume with "
                  f"`skylight capture --resume {folder}`", file=sys.stderr)
        raise
    except SkylightError as err:
        if _has_session(folder):
            raise SkylightError(f"{err} -- the session keeps everything taken so far; resume "
                                f"with `skylight capture --resume {folder}`") from err
        raise
    finally:
        camera.close()
        if meter is not None:
            meter.close()
    warning = session.manifest["meter"].get("warning")
    if warning:
        print(f"warning: {warning}", flush=True)
    return 0


def _has_session(folder):
    from pathlib import Path

    from ..devices.session import MANIFEST_NAME

    return (Path(folder) / MANIFEST_NAME).is_file()
