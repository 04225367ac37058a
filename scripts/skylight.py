"""skylight's headless entry point.

    python scripts/skylight.py SUBCOMMAND [options]           (bpy module)
    blender -b [file.blend] -P scripts/skylight.py -- SUBCOMMAND [options]

Under Blender the arguments after ``--`` are skylight's. ``--help`` lists the subcommands.
"""

import sys
from pathlib import Path


def _skylight_argv(argv):
    """The arguments meant for skylight: after ``--`` when Blender runs this script."""
    if "--" in argv:
        return argv[argv.index("--") + 1 :]
    return argv[1:]


def _run():
    repo_root = str(Path(__file__).resolve().parent.parent)
    if repo_root not in sys.path:
        sys.path.insert(0, repo_root)
    from skylight_addon.cli import main

    return main(_skylight_argv(sys.argv))


if __name__ == "__main__":
    sys.exit(_run())
