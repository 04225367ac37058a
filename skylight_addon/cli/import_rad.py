"""``skylight import-rad``: a Radiance scene (and its sensor files) as a new .blend file.

    skylight import-rad room.rad [glazing.rad ...] [points.pts ...] --out room.blend
    skylight import-rad model.rad --sensors grid.pts --scale 0.001 --north 20 --out model.blend

The .rad files are read in order as oconv reads them (``!xform`` lines evaluated by skylight,
no other command run), each material becomes its Radiance-equivalent Cycles material, and each
.pts file (``x y z dx dy dz`` a line) a sensor grid; the file is saved atomically with skylight's
measurement render settings. Prints one JSON line; the notes (what was skipped or approximated)
go to stderr.
"""

import sys
import argparse
from pathlib import Path

from ..core.atomic import atomic_path, check_writable
from ..core.errors import SkylightError
from ..core.limits import require_whole
from ..core.radiance import DEFAULT_TOLERANCE_M
from .output import emit

_EPILOG = """\
files: relative !xform paths are taken from the first scene file's folder, and no file outside
it is read unless named here. Commands other than !xform (!genbox, !gensky ...) are not run:
each is one note on stderr; run them yourself and name their output here.
units and axes: metres times --scale; +Y is north unless --north gives the direction of the
model's north (degrees clockwise from its +Y).
materials: plastic, metal, trans, glass, dielectric (as thin glass), mirror; glow, light and
illum per --emitters (refused by default: a daylight model's light is the sky); patterns and
textures per --patterns. A gensky sky in the files is left out (skylight render gives the sky).
exit status: 0 done (notes on stderr), 2 bad arguments or input."""


def add_parser(subparsers):
    p = subparsers.add_parser(
        "import-rad", help="import a Radiance scene (.rad, !xform, .pts sensors) as a .blend",
        description=__doc__.split("\n\n")[0], epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("files", nargs="+", help=".rad scene files, in order, and .pts sensor files")
    p.add_argument("--sensors", action="append", default=[], metavar="PTS",
                   help="a sensor file (x y z dx dy dz a line); may be repeated")
    p.add_argument("--out", required=True, help="the .blend file to write")
    p.add_argument("--tolerance", type=float, default=DEFAULT_TOLERANCE_M,
                   help=f"chord tolerance of curved surfaces [m] ({DEFAULT_TOLERANCE_M:g})")
    p.add_argument("--scale", type=float, default=1.0, help="metres per model unit (1)")
    p.add_argument("--north", type=float, default=0.0,
                   help="direction of the model's north, degrees clockwise from its +Y (0)")
    p.add_argument("--emitters", choices=("refuse", "emit", "skip"), default="refuse",
                   help="light sources: refuse (default), emit or skip")
    p.add_argument("--patterns", choices=("ignore", "refuse"), default="ignore",
                   help="patterns and textures: ignore with a note (default) or refuse")
    p.add_argument("--samples", type=int, default=256, help="the file's render samples (256)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    p.set_defaults(func=run, outputs=outputs)


def outputs(args):
    """The file the command writes: --out."""
    return [("--out", args.out)]


def run(args):


    samples = require_whole(args.samples, "--samples", 1, 1_000_000)
    scenes = [f for f in args.files if not f.lower().endswith(".pts")]
    sensors = [f for f in args.files if f.lower().endswith(".pts")] + list(args.sensors)
    out = Path(args.out)
    if out.suffix.lower() != ".blend":
        raise SkylightError(f"--out {out} is no .blend file; give a path ending in .blend")
    if any(out.resolve() == Path(f).resolve() for f in [*scenes, *sensors]):
        raise SkylightError(f"--out {out} is one of the inputs; give another path")
    if not out.parent.is_dir():
        raise SkylightError(f"the folder of --out {out} does not exist; make it first")
    check_writable(out, args.overwrite)  # before the import's work

    import bpy  # Blender's module: only what runs in Blender needs it

    # needs bpy: only what runs in Blender imports it
    from ..blender.console import blender_stdout_to
    # needs bpy: only what runs in Blender imports it
    from ..blender.radiance_import import import_radiance
    # needs bpy: only what runs in Blender imports it
    from ..blender.render_setup import configure_measurement_render

    with blender_stdout_to("stderr"):  # Blender's own messages stay off stdout
        bpy.ops.wm.read_factory_settings(use_empty=True)
        scene = bpy.context.scene
        scene.render.engine = "CYCLES"
        result = import_radiance(scene, scenes, sensors, tolerance_m=args.tolerance,
                                 scale=args.scale, north_deg=args.north, emitters=args.emitters,
                                 patterns=args.patterns)
        configure_measurement_render(scene, samples, seed=0)
        for note in result["notes"]:
            print(f"skylight import-rad: note: {note}", file=sys.stderr)
        with atomic_path(out, args.overwrite) as tmp:
            Path(tmp).unlink()  # saving over an existing file would make Blender keep a .blend1
            bpy.ops.wm.save_as_mainfile(filepath=str(Path(tmp).resolve()), compress=True,
                                        copy=True)
    emit({"out": str(out), "objects": len(result["objects"]), "faces": result["faces"],
          "materials": result["materials"], "sensor_grids": result["sensor_grids"],
          "files": result["files"], "notes": len(result["notes"])})
    return 0
