"""The headless command line: ``python scripts/skylight.py SUBCOMMAND ...``.

Also run as ``blender -b [file.blend] -P scripts/skylight.py -- SUBCOMMAND ...``. Each
subcommand is a module of this package with ``add_parser(subparsers)``, which registers its
arguments and sets ``func`` (a callable taking the parsed arguments and returning an exit
status). Modules import bpy and heavy libraries inside ``func`` only, so ``--help`` and the
meter commands work without Blender.
"""

import argparse
import importlib
import sys

from ..core.constants import SKYLIGHT_VERSION
from ..core.errors import SkylightError
from .output import command_output

#: Subcommand modules of this package, in the order ``--help`` lists them.
SUBCOMMAND_MODULES = ("sky", "render", "annual", "import_hdr", "glare", "illuminance", "compare",
                      "merge", "capture", "meter")

#: Exit status for errors a user can fix (bad arguments, bad input, missing devices).
EXIT_USAGE = 2


def note_deprecated(args, old, new):
    """Print the one-line deprecation note for the flag ``old`` (replaced by ``new``) on stderr."""
    from ..core.deprecation import deprecation_note

    print(f"skylight {args.command}: warning: {deprecation_note(old, new)}", file=sys.stderr)


def build_parser():
    """The argparse parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="skylight",
        description="Calibrated daylighting in Blender: CIE and image-based skies, renders in "
        "cd/m2 and lux, HDR assembly, tethered capture and light meters.",
    )
    parser.add_argument("--version", action="version", version=f"skylight {SKYLIGHT_VERSION}")
    subparsers = parser.add_subparsers(dest="command", metavar="SUBCOMMAND", required=True)
    for name in SUBCOMMAND_MODULES:
        importlib.import_module(f".{name}", __name__).add_parser(subparsers)
    return parser


def main(argv=None):
    """Run the command line with ``argv`` (default: sys.argv[1:]); return the exit status."""
    parser = build_parser()
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        with command_output():  # stdout is the result's JSON line alone (cli.output)
            return int(args.func(args) or 0)
    except SkylightError as err:
        print(f"skylight {args.command}: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"skylight {args.command}: interrupted", file=sys.stderr)
        return 130
