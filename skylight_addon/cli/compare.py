"""``skylight compare``: a captured HDR picture against renders made to match it.

    skylight compare photo.hdr ibl/luminance.hdr cie/luminance.hdr --labels HDR,IBL,CIE \\
        --regions desk=desk.png window=120,40,80,60 --out out/compare
    skylight compare photo.hdr ibl/luminance.hdr --blend office.blend --regions desk \\
        walls=west_wall+other_walls --align --out out/compare

Writes Table 1 (table1.csv, .json, .png), falsecolor.png, ratio.png, distributions.png,
regions.csv and regions.png (with regions) and compare.json into --out, and prints the key
figures as one JSON line.
"""

import argparse
import shlex
import sys
from pathlib import Path

import numpy as np

from ..core.compare.regions import label_regions, mask_region, parse_region_specs, rectangle_region
from ..core.compare.report import OUTPUT_FILES, CompareOptions, compare_pictures
from ..core.errors import SkylightError
from ..core.fisheye import header_position, picture_model
from ..core.imageio import read_image
from .arguments import add_lens_arguments, lens_from_arguments, output_files
from .glare import line_of_sight, vector_argument
from .output import emit
from .render import value_range

_DESCRIPTION = """\
Compare a captured, calibrated HDR picture (pixel x 179 = luminance in cd/m2) with one or more
renders of the same view (skylight render --match CAPTURED makes them land on its pixels), as
the seed paper's section 3.2 does: Table 1 (minimum, maximum, mean, median and standard
deviation [cd/m2], per pixel over the image circle, a column per picture and region), the false
colour of each picture side by side on one scale, each render over the captured picture pixel
by pixel, the cumulative distributions of luminance, the regions' means and their ratios, and
the illuminance at the lens of each picture. The captured picture's misregistration against
the first render (a shift of the circle centre, a rotation about it) is measured by image
correlation and reported; --align corrects every render by it before the pixels are compared:
list the render most like the photograph first."""

_EPILOG = """\
regions (--regions SPEC ...): NAME=MASK.png (white or opaque pixels; the captured picture's
  size), NAME=X,Y,W,H (a rectangle [px]: left and top edges, width and height), NAME=OBJECT or
  NAME=OBJECT+OBJECT (scene objects of --blend, as the render's camera sees them: its position
  and direction from the first render's header, or --camera-position and --view-direction), or
  a folder of PNG masks (named by their files). Without NAME= a region is named by its file or
  objects.
geometry: the captured picture's VIEW= or FISHEYE= header, or the lens options (as import-hdr
  and glare take them); each render's own header (the captured one's where it has none).
exit status: 0 done (notes on stderr), 2 bad arguments or input (one-line message)."""


def add_parser(subparsers):
    p = subparsers.add_parser(
        "compare", help="a captured HDR picture against matched renders: Table 1, false "
        "colour, ratios, distributions, regions", description=_DESCRIPTION, epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("captured", metavar="CAPTURED", help="the calibrated HDR photograph")
    p.add_argument("simulated", nargs="+", metavar="SIMULATED",
                   help="renders of the same view (luminance.hdr of skylight render --match)")
    p.add_argument("--out", required=True, metavar="FOLDER", help="output folder (created)")
    p.add_argument("--labels", metavar="A,B,...",
                   help="one label per picture, the captured one's first (default: file names)")
    p.add_argument("--regions", nargs="+", default=[], metavar="SPEC",
                   help="regions to report (see below)")
    p.add_argument("--blend", metavar="FILE.blend",
                   help="the scene whose objects --regions names (needs Blender or bpy)")
    p.add_argument("--camera-position", metavar="X,Y,Z",
                   help="with object regions: the camera's position [m] (default: the first "
                   "render's header)")
    p.add_argument("--view-direction", metavar="DIR",
                   help="with object regions: the camera's axis, a compass azimuth, up, down or "
                   "X,Y,Z (default: the first render's header)")
    p.add_argument("--view-up", metavar="X,Y,Z",
                   help="with object regions: toward the top of the picture")
    p.add_argument("--align", action="store_true",
                   help="correct the misregistration measured on the first render, on every "
                   "render, before comparing pixels")
    p.add_argument("--falsecolor-scale", choices=("log", "linear"), default="log",
                   help="the false colour's scale (default log)")
    p.add_argument("--falsecolor-range", type=value_range, metavar="MIN,MAX",
                   help="its range [cd/m2] (default: from the pictures)")
    p.add_argument("--ratio-range", type=float, default=4.0, metavar="F",
                   help="the ratio picture spans 1/F to F (default 4)")
    add_lens_arguments(p)
    p.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    p.set_defaults(func=run, outputs=outputs)
    return p


def outputs(args):
    """The files the command may write in --out."""
    return output_files("--out", args.out, OUTPUT_FILES)


def _object_regions(args, specs, shape):
    """The regions of scene objects (``objects`` specs) as the first render's camera sees them."""
    if not args.blend:
        names = ", ".join(s.name for s in specs)
        raise SkylightError(f"--regions {names}: no such mask file; scene objects need the "
                            "scene: give --blend FILE.blend")
    try:
        import bpy  # Blender's module: only what runs in Blender needs it
    except ImportError:
        raise SkylightError("regions of scene objects need Blender or the bpy module (pip "
                            "install bpy)") from None
    from ..blender.blendfile import open_blend  # needs bpy: only what runs in Blender imports it
    # needs bpy: only what runs in Blender imports it
    from ..blender.scene_regions import object_labels

    render = read_image(args.simulated[0])
    model = picture_model(render)
    position = header_position(render.header, render.view)
    if args.camera_position:
        position = vector_argument(args.camera_position, "--camera-position")
    if position is None:
        raise SkylightError(f"{args.simulated[0]}'s header gives no camera position; give "
                            "--camera-position X,Y,Z (and --view-direction)")
    if args.view_direction:
        axis = np.asarray(line_of_sight(args.view_direction), dtype=np.float64)
        up = vector_argument(args.view_up, "--view-up") if args.view_up else (
            (0.0, 1.0, 0.0) if abs(axis[2]) > 0.999 * np.linalg.norm(axis) else (0.0, 0.0, 1.0))
        model = model.with_orientation(axis=tuple(axis), up_hint=tuple(up))
    if (model.height, model.width) != tuple(shape):
        raise SkylightError(f"{args.simulated[0]} is not the captured picture's size")
    open_blend(args.blend)
    labels = object_labels(bpy.context.scene, model, position,
                           [(s.name, s.value) for s in specs])
    return label_regions(labels, [s.name for s in specs],
                         f"scene objects of {args.blend} seen from {tuple(position)}")


def regions_of(args, shape):
    """The regions of ``--regions`` for pictures of ``shape`` (H, W), in the given order."""
    specs = parse_region_specs(args.regions)
    objects = [s for s in specs if s.kind == "objects"]
    found = {r.name: r for r in (_object_regions(args, objects, shape) if objects else [])}
    for spec in specs:
        if spec.kind == "mask":
            found[spec.name] = mask_region(spec.name, spec.value, shape)
        elif spec.kind == "rectangle":
            found[spec.name] = rectangle_region(spec.name, spec.value, shape)
    return [found[s.name] for s in specs]


def run(args):
    labels = tuple(v.strip() for v in args.labels.split(",")) if args.labels else None
    shape = read_image(args.captured).rgb.shape[:2] if args.regions else None
    regions = regions_of(args, shape) if args.regions else []
    options = CompareOptions(labels=labels, geometry=lens_from_arguments(args),
                             align=args.align, falsecolor_log=args.falsecolor_scale == "log",
                             falsecolor_range=args.falsecolor_range, ratio_factor=args.ratio_range,
                             overwrite=args.overwrite,
                             command=" ".join(shlex.quote(a) for a in sys.argv))
    result = compare_pictures(
        args.captured, args.simulated, args.out, regions, options,
        progress=lambda fraction, message: print(f"[{100 * fraction:3.0f}%] {message}",
                                                 file=sys.stderr, flush=True))
    summary = result["summary"]
    for note in summary["notes"]:
        print(f"skylight compare: note: {note}", file=sys.stderr)
    first = summary["pictures"][0]["label"]
    line = {"out": result["out_dir"], "files": [Path(f).name for f in result["files"]],
            "mean_cd_m2": summary["region_means_cd_m2"]["image circle"],
            "ratio_of_means": summary["ratio_of_means"]["image circle"],
            "illuminance_at_lens_lux": summary["illuminance_at_lens_lux"],
            "misregistration_px": summary["alignment"]["largest_displacement_px"],
            "captured": first}
    if len(summary["region_means_cd_m2"]) > 1:
        line["region_ratio_of_means"] = {k: v for k, v in summary["ratio_of_means"].items()
                                         if k != "image circle"}
    emit(line)
    return 0
