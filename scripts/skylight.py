"""skylight's headless entry point.

    python scripts/skylight.py SUBCOMMAND [options]           (bpy module)
    blender -b [file.blend] -P scripts/skylight.py -- SUBCOMMAND [options]

Under Blender the arguments after ``--`` are skylight's. ``--help`` lists the subcommands.
"""

import sys
from pathlib import Path

REPO_ROOT = str(Path(__file__).resolve().parent.parent)
if REPO_ROOT not in sys.path:
    sys.path.insert(0, REPO_ROOT)

from skylight_addon.cli import main  # noqa: E402


def _skylight_argv(argv):
    """The arguments meant for skylight: after ``--`` when Blender runs this script."""
    if "--" in argv:
        return argv[argv.index("--") + 1 :]
    return argv[1:]


def _run():
    return main(_skylight_argv(sys.argv))


if __name__ == "__main__":
    sys.exit(_run())
