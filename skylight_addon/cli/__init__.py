"""The headless command line: ``python scripts/skylight.py SUBCOMMAND ...``.

Also run as ``blender -b [file.blend] -P scripts/skylight.py -- SUBCOMMAND ...``. Each
subcommand is a module of this package with ``add_parser(subparsers)``, which registers its
arguments and sets ``func`` (a callable taking the parsed arguments and returning an exit
status) and, for a command that writes files, ``outputs`` (a callable giving the ``(option,
path)`` of each file it may write, checked against the files it reads before it runs). Modules
import bpy and the bpy glue (``blender/``) inside ``func`` only, so ``--help``, the meter
commands and the pure commands work without Blender; all else is imported at their top.
"""

import errno
import importlib
import sys

from ..core.atomic import check_not_inputs, name_too_long, protecting
from ..core.constants import SKYLIGHT_VERSION
from ..core.errors import SkylightError
from .arguments import SkylightParser, input_files, note_deprecated, one_line  # noqa: F401
from .output import command_output

#: Subcommand modules of this package, in the order ``--help`` lists them.
SUBCOMMAND_MODULES = ("sky", "render", "annual", "import_hdr", "import_rad", "glare",
                      "illuminance", "compare", "merge", "capture", "meter", "fit_sky",
                      "check_materials")

#: Exit status for errors a user can fix (bad arguments, bad input, missing devices).
EXIT_USAGE = 2


def build_parser():
    """The argparse parser with every subcommand registered."""
    parser = SkylightParser(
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
            outputs = args.outputs(args) if getattr(args, "outputs", None) else []
            inputs = input_files(args, {option.lstrip("-").replace("-", "_")
                                        for option, _ in outputs})
            check_not_inputs(outputs, inputs)  # no output replaces an input, --overwrite or not
            with protecting(inputs):
                return int(args.func(args) or 0)
    except SkylightError as err:
        print(f"skylight {args.command}: error: {one_line(err)}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as err:
        if err.errno != errno.ENAMETOOLONG:
            raise
        # a path given that the file system cannot hold, met wherever it is first looked up
        print(f"skylight {args.command}: error: {one_line(name_too_long(err.filename))}",
              file=sys.stderr)
        return EXIT_USAGE
    except MemoryError:  # a picture or a job larger than this machine can hold
        print(f"skylight {args.command}: error: not enough memory for this input; free memory, "
              "or give a smaller picture or job", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"skylight {args.command}: interrupted", file=sys.stderr)
        return 130
