"""The options the office validations against rtrace share, and their early check of --out."""

import sys
from pathlib import Path

from skylight_addon.core.atomic import check_writable
from skylight_addon.core.errors import SkylightError


def add_trace_arguments(parser):
    """Add --samples (skylight's per sensor), --ad and --ab (rtrace's) to ``parser``."""
    parser.add_argument("--samples", type=int, default=65536, help="skylight samples per sensor")
    parser.add_argument("--ad", type=int, default=16384, help="rtrace ambient divisions")
    parser.add_argument("--ab", type=int, default=7, help="rtrace ambient bounces")


def add_out_arguments(parser):
    """Add --out (the JSON of all figures) and --overwrite to ``parser``."""
    parser.add_argument("--out", help="write all figures as JSON here")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing --out file")


def refuse_out(args, program):
    """Before the long runs: make --out's folder and check the file may be written.

    Returns 2 (the exit status) after the error on stderr when it may not, else None.
    """
    if not args.out:
        return None
    try:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        check_writable(args.out, args.overwrite)
    except (SkylightError, OSError) as err:
        print(f"{program}: error: {err}", file=sys.stderr)
        return 2
    return None
