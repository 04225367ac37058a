"""``skylight check-materials``: every material's visible reflectance and transmittance as the
renderer will use it, what a daylight study would question, and IES LM-83's defaults on request.

    skylight check-materials office.blend
    skylight check-materials classroom.glb --apply-lm83 --out classroom.blend

Prints one JSON line: each material's reflectance and transmittance (Blender's Rec.709 weighting
and Radiance's 0.265/0.670/0.065), its role (ceiling, wall, floor), its flags, the scene's own
flags and, with --apply-lm83, the materials changed. Flags go to stderr too.
"""

import sys
from pathlib import Path
import argparse

from ..core.atomic import atomic_path, check_writable
from ..core.errors import SkylightError
from .output import emit

_DESCRIPTION = """\
Reads every material the scene's meshes use (Principled, Diffuse, Glossy, Transparent, Glass,
Refraction, Translucent and Emission BSDFs, skylight's Radiance plastic, metal, trans, glass,
mirror and light groups by their Radiance arguments; an image's mean colour) and prints its
reflectance under diffuse light and its transmittance, with Blender's luminance weights
(0.2126, 0.7152, 0.0722: what the render's cd/m2 and lux use) and Radiance's (0.265, 0.670,
0.065). Flags: light emitted, a reflectance above 0.9, glossy (rough or refracting) glass,
glazing missing or a glass-named material that is opaque, colours not read. The scene may be
a .blend or a model that Blender's own importers read: .obj (wm.obj_import), .gltf or .glb
(import_scene.gltf); an IFC model is brought in by the Bonsai extension and saved as a .blend
first."""

_EPILOG = """\
--apply-lm83 gives ceilings, walls and floors (by material name, IFC class names included, or
else by the faces' orientation) IES LM-83's default reflectances, 80, 50 and 20 %, and saves the
scene to --out (never over the input).
exit status: 0 done (flags on stderr), 2 bad arguments or input (one-line message)."""

#: Scene files by suffix: how Blender reads them.
IMPORTERS = {".blend": None, ".obj": "obj", ".gltf": "gltf", ".glb": "gltf"}


def add_parser(subparsers):
    p = subparsers.add_parser(
        "check-materials", help="daylight reflectances and transmittances of a scene's "
        "materials, flags, LM-83 defaults", description=_DESCRIPTION, epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene", metavar="SCENE", help="a .blend, or an .obj, .gltf or .glb model")
    p.add_argument("--apply-lm83", action="store_true",
                   help="give ceilings, walls and floors LM-83's 80/50/20 %% reflectances")
    p.add_argument("--out", metavar="OUT.blend", help="where --apply-lm83 saves the scene")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out")
    p.set_defaults(func=run, outputs=outputs)
    return p


def _load(path):
    """Open or import ``path`` into Blender (IMPORTERS)."""
    import bpy  # Blender's module: only what runs in Blender needs it

    from ..blender.blendfile import open_blend  # needs bpy: only what runs in Blender imports it
    # needs bpy: only what runs in Blender imports it
    from ..blender.materials_check import import_model

    if IMPORTERS[path.suffix.lower()] is None:
        open_blend(path)
    else:
        bpy.ops.wm.read_factory_settings(use_empty=True)
        import_model(path)


def outputs(args):
    """The file the command may write: --out (with --apply-lm83)."""
    return [("--out", args.out)] if args.out else []


def run(args):
    path = Path(args.scene)
    if path.suffix.lower() not in IMPORTERS:
        raise SkylightError(f"{path}: give a .blend, .obj, .gltf or .glb scene")
    if not path.is_file():
        raise SkylightError(f"{path} does not exist; give the path of the scene")
    if args.apply_lm83 and not args.out:
        raise SkylightError("--apply-lm83 changes materials: give --out OUT.blend to save the "
                            "scene to (the input is never overwritten)")
    if args.out and not args.apply_lm83:
        raise SkylightError("--out saves the scene --apply-lm83 changed: add --apply-lm83")
    if args.out and Path(args.out).resolve() == path.resolve():
        raise SkylightError(f"--out {args.out} is the input; choose another file")
    if args.out and Path(args.out).suffix.lower() != ".blend":
        raise SkylightError(f"--out {args.out}: the scene is saved as a .blend")
    try:
        import bpy  # Blender's module: only what runs in Blender needs it
    except ImportError:
        raise SkylightError("check-materials needs Blender or the bpy module (pip install bpy)"
                            ) from None
    # needs bpy: only what runs in Blender imports it
    from ..blender.console import blender_stdout_to
    # needs bpy: only what runs in Blender imports it
    from ..blender.materials_check import apply_lm83, check_scene

    if args.out:
        check_writable(args.out, args.overwrite)
    with blender_stdout_to("stderr"):
        _load(path)
        scene = bpy.context.scene
        changed = apply_lm83(scene) if args.apply_lm83 else None
        report = check_scene(scene)
        if args.out:
            with atomic_path(args.out, args.overwrite) as tmp:
                Path(tmp).unlink()  # an existing file would make Blender keep a .blend1 backup
                bpy.ops.wm.save_as_mainfile(filepath=str(Path(tmp).resolve()), compress=True,
                                            copy=True)
    for flag in report["flags"]:
        print(f"skylight check-materials: note: {flag}", file=sys.stderr)
    for record in report["materials"]:
        for flag in record["flags"]:
            print(f"skylight check-materials: note: {record['name']}: {flag}", file=sys.stderr)
    summary = {"scene": str(path), **report}
    if changed is not None:
        summary.update({"lm83_applied": changed, "out": args.out})
    emit(summary)
    return 0
