"""``skylight meter``: read a serial light meter, list serial ports.

    skylight meter read --model t10a|ls100 --port PORT [--count N --interval S]
    skylight meter ports

``read`` prints one JSON line per reading: ``{"time": ..., "value": ..., "unit": "lx"|"cd/m2",
"status": ...}`` (plus ``head`` for a T-10 with several receptor heads); ``ports`` one line,
``{"ports": [{"device", "description", "hwid"}, ...]}``. Needs pyserial only;
never imports Blender.
"""

import sys
import time

from ..core.errors import SkylightError
from ..core.limits import require_number, require_whole
from ..devices import meters
from ..devices.meters import RETRIES_RANGE, TIMEOUT_RANGE_S, MeterSettings
from .output import emit

#: Readings one ``meter read`` takes, and the wait between two [s].
COUNT_RANGE = (1, 1_000_000)
INTERVAL_RANGE_S = (0.0, 86_400.0)

#: The options' names, for the driver settings' error messages.
_OPTION_NAMES = {"timeout_s": "--timeout", "retries": "--retries",
                 "pc_mode_wait_s": "--pc-mode-wait"}


def add_parser(subparsers):
    parser = subparsers.add_parser("meter", help="read a Konica Minolta T-10A or LS-100 meter",
                                   description="Read a serial light meter or list serial ports.")
    actions = parser.add_subparsers(dest="meter_command", metavar="ACTION", required=True)
    read = actions.add_parser("read", help="take readings, one JSON line each")
    read.add_argument("--model", required=True, choices=("t10a", "t10", "ls100", "ls110"),
                      help="meter model")
    read.add_argument("--port", required=True,
                      help="serial port, e.g. /dev/ttyUSB0 or COM3 (or a pyserial URL)")
    read.add_argument("--count", type=int, default=1,
                      help=f"number of readings, {COUNT_RANGE[0]} to {COUNT_RANGE[1]:,} "
                      "(default 1)")
    read.add_argument("--interval", type=float, default=1.0,
                      help=f"seconds between readings, 0 to {INTERVAL_RANGE_S[1]:g} (default 1)")
    read.add_argument("--heads", default="0",
                      help="T-10 receptor heads to read, comma-separated (default 0)")
    add_reply_arguments(read)
    read.add_argument("--pc-mode-wait", type=float, default=0.5,
                      help="T-10: seconds to wait after entering PC mode, 0 to 5 (manual: 0.5)")
    read.set_defaults(func=run)
    ports = actions.add_parser("ports", help="list the serial ports found")
    ports.set_defaults(func=run)


def add_reply_arguments(parser, prefix=""):
    """The meter driver's reply options, ``--{prefix}timeout`` [s] and ``--{prefix}retries``
    (``skylight meter read`` and, with prefix ``meter-``, ``skylight capture``), with the
    defaults of ``devices.meters.MeterSettings``."""
    defaults = MeterSettings()
    parser.add_argument(f"--{prefix}timeout", type=float, default=defaults.timeout_s,
                        help=f"seconds to wait for each meter reply, {TIMEOUT_RANGE_S[0]:g} to "
                        f"{TIMEOUT_RANGE_S[1]:g} (default {defaults.timeout_s:g})")
    parser.add_argument(f"--{prefix}retries", type=int, default=defaults.retries,
                        help=f"retries per meter reading, {RETRIES_RANGE[0]} to "
                        f"{RETRIES_RANGE[1]} (default {defaults.retries})")


def _parse_heads(text):
    try:
        return tuple(int(h) for h in text.split(",") if h.strip())
    except ValueError:
        raise SkylightError(f"--heads {text!r} is not a comma-separated list of numbers") from None


def run(args):
    if args.meter_command == "ports":
        found = meters.list_ports()
        if not found:
            print("no serial ports found", file=sys.stderr)
        emit({"ports": [{key: port[key] for key in ("device", "description", "hwid")}
                        for port in found]})
        return 0
    count = require_whole(args.count, "--count", *COUNT_RANGE)
    interval = require_number(args.interval, "--interval", *INTERVAL_RANGE_S, "s")
    heads = _parse_heads(args.heads)
    settings = meters.MeterSettings(args.model, args.port, args.timeout, args.retries, heads,
                                    args.pc_mode_wait, names=_OPTION_NAMES)
    with settings.open() as meter:
        for i in range(count):
            if i:
                time.sleep(interval)
            readings = meter.read_all()
            for reading in readings:
                line = {"time": reading.time, "value": reading.value, "unit": reading.unit,
                        "status": reading.status}
                if len(heads) > 1 and reading.head is not None:
                    line["head"] = reading.head
                emit(line)
    return 0
