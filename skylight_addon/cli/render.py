"""``skylight render``: calibrated Cycles renders of a .blend under a sky.

    skylight render --blend sample_blends/office.blend --sky cie:12 --site 47.6,-122.3 \\
        --time 2026-03-21T15:00-08:00 --out out/office
    blender -b sample_blends/office.blend -P scripts/skylight.py -- render --sky cie:12 ...

Writes luminance.exr / luminance.hdr / falsecolor.png (camera), illuminance.csv /
illuminance.png (sensors) and summary.json into --out, and prints the summary's key figures as
one JSON line.
"""

import argparse
import sys
from pathlib import Path

from ..core.compare.match import PhotoMatch, parse_match_spec
from ..core.constants import K_LM_PER_W
from ..core.errors import SkylightError
from ..core.image_limits import (check_render_size, check_samples, check_seed,
                                 check_sky_level, check_texture_width)
from ..core.limits import require_number, require_positive
from ..core.outputs.render import OUTPUT_FILES
from ..core.pictures.draw import check_range
from ..core.sensor_batches import check_quantile, parse_precision
from . import weather_options
from .arguments import (add_sky_time_arguments, note_deprecated, output_files,
                        site_time_from_arguments)
from .glare import line_of_sight, vector_argument
from .output import emit

_DESCRIPTION = f"""\
Render a scene with Cycles set up for measurement (no tone mapping, clamping or denoising):
pixels become luminance [cd/m2] = K * Y(RGB) with K = {K_LM_PER_W:g} lm/W, and every sensor grid
(mesh objects marked as skylight sensors, one sensor per face) reads illuminance [lx].
Outputs in --out: luminance.exr (R, G, B scene-linear and Y in cd/m2), luminance.hdr (Radiance
RGBE, pixel x 179 = cd/m2, with VIEW=), falsecolor.png, illuminance.csv
(x,y,z,nx,ny,nz,lux,lux_stderr), illuminance.png (plan-view heat map), illuminance_error.png
(each sensor's relative standard error) and summary.json.
Sensors are sampled in independent batches until every sensor's relative standard error is at
most --precision (default 1 %) or --time-limit is reached; --sensor-samples N samples each
sensor N times instead. A sensor lying on a surface is measured 1 mm above it (a note says so);
one inside a solid is an error."""

_EPILOG = """\
examples:
  skylight render --blend sample_blends/office.blend --sky cie:12 --site 47.6,-122.3 \\
      --time 2026-03-21T15:00-08:00 --out out/office
  skylight render --blend office.blend --sky cie:overcast --site 47.6,-122.3 \\
      --time 2026-03-21T15:00-08:00 --no-images --sensors workplane --out out/overcast
  skylight render --blend office.blend --sky gensky:"+s" ... \\
      --camera-projection fisheye-equidistant --resolution 512x512 --glare --out out/glare
  skylight render --blend office.blend --sky epw:USA_IL_Chicago-OHare.725300_TMY3.epw \\
      --hour 4000 --no-images --out out/june16
  skylight render --blend office.blend --sky hdr:sky.hdr,view=up --match interior.hdr \\
      --out out/ibl
  skylight render --blend office.blend --sky cie:12 ... --match photo.hdr,lens_calibration=kb.txt \\
      --camera-position 4.2,2.2,1.2 --view-direction west --out out/cie
  skylight render --blend office.blend --sky cie:overcast --dv 10000 --no-images \\
      --precision 1% --precision-quantile 0.95 --out out/df
matched camera (--match): the photograph's projection, field of view, image circle and size
  from its VIEW= or FISHEYE= header (or the lens options after it, as an hdr: sky takes them);
  placed at --camera-position, else at --camera's, else where the header says (Radiance's -vp),
  else at the scene camera's; looking along --view-direction, else as that camera or the header.
exit status: 0 done, 2 bad arguments or input (one-line message on stderr)."""


def _resolution(text):
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 640x480, got {text!r}")
    if width < 1 or height < 1:
        raise argparse.ArgumentTypeError(f"resolution must be positive, got {text!r}")
    return width, height


def value_range(text):
    try:
        low, high = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected MIN,MAX in cd/m2 such as 10,10000, "
                                         f"got {text!r}")
    return low, high


def falsecolor_options(scale, value_range):
    """Keywords of ``render_scene`` for the false-colour picture's scale (checked first)."""
    log = scale != "linear"
    if value_range is not None:
        check_range(*value_range, log=log)
    options = {}
    if not log:
        options["falsecolor_log"] = False
    if value_range is not None:
        options["falsecolor_range"] = value_range
    return options


def photo_match(args):
    """The ``core.compare.match.PhotoMatch`` of ``--match`` and its pose options, or None."""
    pose = (args.camera_position, args.view_direction, args.view_up)
    if args.match is None:
        if any(v is not None for v in pose):
            raise SkylightError("--camera-position, --view-direction and --view-up place a "
                                "camera matched to a photograph; give --match PHOTO with them")
        return None
    if args.camera_projection is not None or args.resolution is not None or args.no_images:
        raise SkylightError("--match renders the photograph's picture, in its own projection "
                            "and size; leave out --camera-projection, --resolution and "
                            "--no-images")

    photograph, geometry = parse_match_spec(args.match)
    position = (tuple(vector_argument(args.camera_position, "--camera-position"))
                if args.camera_position else None)
    direction = line_of_sight(args.view_direction)
    up = tuple(vector_argument(args.view_up, "--view-up")) if args.view_up else None
    return PhotoMatch(photograph, geometry, position,
                      None if direction is None else tuple(direction), up)


#: The camera projections --camera-projection takes (``blender.cameras.PROJECTIONS``).
CAMERA_PROJECTIONS = ("perspective", "fisheye-equidistant", "fisheye-equisolid")
#: Default --time-limit of sampling sensors to a precision [s].
DEFAULT_TIME_LIMIT_S = 600.0
#: Longest --time-limit [s]: 30 days.
MAX_TIME_LIMIT_S = 30 * 86_400.0
#: Default --precision: a relative standard error of 1 %, so that a reading is within 5 % of
#: the exact value at 5 of its standard errors (docs/monte-carlo.md: every sensor of the
#: roof-opening case within 5 % on every seed).
DEFAULT_PRECISION = "1%"


def _sky_level(args):
    """``render_scene``'s ``sky_level`` from --dv / --lz (checked), or None."""
    for name, key in (("dv", "diffuse_horizontal_lux"), ("lz", "zenith_luminance")):
        value = getattr(args, name)
        if value is None:
            continue
        if args.sky is None:
            raise SkylightError(f"--{name} sets the level of a --sky; give the sky too")
        return {key: check_sky_level(f"--{name}", value)}
    return None


def _sensor_sampling(args):
    """``render_scene``'s keywords for how the sensors are sampled (checked)."""
    if args.sensor_samples is not None:
        if args.precision is not None:
            raise SkylightError("give --precision or --sensor-samples, not both")
        return {"sensor_samples": args.sensor_samples}
    require_positive(args.time_limit, "--time-limit", MAX_TIME_LIMIT_S, "s")
    return {"precision": parse_precision(args.precision or DEFAULT_PRECISION),
            "precision_quantile": check_quantile(args.precision_quantile),
            "time_limit_s": args.time_limit}


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "render", help="calibrated Cycles render: luminance images [cd/m2] and sensors [lx]",
        description=_DESCRIPTION, epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--blend", metavar="FILE.blend",
                        help="scene to render (default: the file Blender has open)")
    parser.add_argument("--sky", metavar="SPEC",
                        help="cie:1..15, cie:overcast, gensky:\"OPTIONS\", perez:dni=W,dhi=W, "
                        "epw:FILE, wea:FILE (see `skylight sky -h`) "
                        "or hdr:IMAGE[,KEY=VALUE...] (a fisheye HDR picture; keys such as view, "
                        "north, projection, fov, mirror, lux, as the options of `skylight "
                        "import-hdr`), or fit:IMAGE (the CIE or Perez sky fitted to a calibrated "
                        "sky photograph, `skylight fit-sky -h`); default: keep the scene's world "
                        "and sun lamps")
    add_sky_time_arguments(parser, prefix="with --sky: ")
    parser.add_argument("--north", type=float, metavar="DEG",
                        help="north offset with --sky: angle from the scene's +Y axis to true "
                        "north, counter-clockwise seen from above [degrees] (default: the "
                        "scene's site setting, else 0)")
    parser.add_argument("--width", type=int, metavar="N",
                        help="sky texture width with --sky [px] (default: the scene's site "
                        "setting, else 2048)")
    parser.add_argument("--out", required=True, metavar="FOLDER", help="output folder (created)")
    parser.add_argument("--samples", type=int, default=256, metavar="N",
                        help="camera samples per pixel (default 256)")
    parser.add_argument("--precision", metavar="P",
                        help="sample the sensors until their relative standard error is at "
                        "most P, e.g. 2%% or 0.02 (default 1%%, unless --sensor-samples is "
                        "given)")
    parser.add_argument("--precision-quantile", type=float, default=1.0, metavar="Q",
                        help="with --precision: the fraction of the sensors that must reach it "
                        "(default 1: every sensor; 0.5: the median)")
    parser.add_argument("--time-limit", type=float, default=DEFAULT_TIME_LIMIT_S, metavar="S",
                        help="with --precision: start no batch of samples that would end "
                        f"after S seconds of sampling (default {DEFAULT_TIME_LIMIT_S:g})")
    parser.add_argument("--sensor-samples", type=int, metavar="N",
                        help="a fixed number of samples per sensor instead of --precision (in "
                        "16 batches, rounded up to a multiple of 16)")
    parser.add_argument("--resolution", type=_resolution, metavar="WxH",
                        help="image size in pixels (default: the scene's)")
    parser.add_argument("--camera", metavar="NAME", help="camera object (default: scene camera)")
    parser.add_argument("--match", metavar="PHOTO[,KEY=VALUE...]",
                        help="render through a camera matched to this calibrated fisheye "
                        "photograph, onto its pixels (keys: lens_calibration, projection, fov, "
                        "centre=X:Y, radius, view, north)")
    parser.add_argument("--camera-position", metavar="X,Y,Z",
                        help="with --match: where the photograph was taken [m, scene axes]")
    parser.add_argument("--view-direction", metavar="DIR",
                        help="with --match: the optical axis, a compass azimuth (west, 250), up, "
                        "down or X,Y,Z")
    parser.add_argument("--view-up", metavar="X,Y,Z",
                        help="with --match: a direction toward the top of the picture (default "
                        "the zenith; north when looking up or down)")
    parser.add_argument("--camera-projection", choices=CAMERA_PROJECTIONS,
                        help="override the camera's projection (fisheyes are 180 deg and square)")
    parser.add_argument("--projection", choices=CAMERA_PROJECTIONS,
                        help=argparse.SUPPRESS)  # deprecated: --camera-projection
    parser.add_argument("--sensors", action="append", metavar="OBJECT",
                        help="sensor grid object to measure (repeatable; default: every grid)")
    parser.add_argument("--sensor-points", metavar="FILE.csv",
                        help="extra sensors from a CSV of x,y,z,nx,ny,nz (after the grids "
                        "--sensors selects)")
    parser.add_argument("--no-images", action="store_true", help="sensors only, no camera render")
    parser.add_argument("--glare", action="store_true",
                        help="the fisheye camera picture's glare indices (DGP, DGPs, DGI, UGR, "
                        "VCP, CGI, Ev and the sources, as skylight glare evaluates a picture) "
                        "into summary.json")
    parser.add_argument("--seed", type=int, default=0, help="Cycles noise seed (default 0)")
    parser.add_argument("--adaptive-threshold", type=float, metavar="NOISE",
                        help="adaptive sampling with this noise threshold (default: off)")
    parser.add_argument("--falsecolor-scale", choices=("log", "linear"), default="log",
                        help="falsecolor.png's scale (default log, like Radiance's falsecolor)")
    parser.add_argument("--falsecolor-range", type=value_range, metavar="MIN,MAX",
                        help="falsecolor.png's legend range [cd/m2], e.g. 10,10000 (default: "
                        "from the image); a log scale needs MIN > 0")
    parser.add_argument("--device", type=str.upper, choices=("AUTO", "CPU", "GPU"), default="CPU",
                        help="Cycles' device: CPU (default), GPU (CUDA, OptiX, HIP, Metal or "
                        "oneAPI; an error where there is none) or AUTO (a GPU where there is "
                        "one); recorded in the outputs' metadata")
    parser.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    parser.set_defaults(func=run, outputs=outputs)
    return parser


def outputs(args):
    """The files the command may write in --out."""
    return output_files("--out", args.out, OUTPUT_FILES)


#: Each sensor grid's figures in the printed line (summary.json has them all).
GRID_KEYS = ("mean_lux", "min_lux", "max_lux", "uniformity_min_mean", "max_relative_error")


def camera_projection(args):
    """The camera projection ``--camera-projection`` asks for (None: the camera's own); the
    deprecated ``--projection`` (a lens's word) with its note on stderr."""
    if args.projection is not None:
        note_deprecated(args, "render --projection", "--camera-projection")
        return args.camera_projection or args.projection
    return args.camera_projection


def run(args):
    # The arguments first: a mistake in them is reported without waiting for Blender to load.
    args.camera_projection = camera_projection(args)
    check_samples(args.samples)
    if args.sensor_samples is not None:
        check_samples(args.sensor_samples, "--sensor-samples")
    check_seed(args.seed)
    if args.width is not None:
        check_texture_width(args.width)
    if args.resolution is not None:
        check_render_size(*args.resolution)
    if args.north is not None:
        require_number(args.north, "--north")
    sampling = _sensor_sampling(args)
    sky_level = _sky_level(args)
    if args.adaptive_threshold is not None:  # leave it out for no adaptive sampling
        require_positive(args.adaptive_threshold, "--adaptive-threshold")
    falsecolor = falsecolor_options(args.falsecolor_scale, args.falsecolor_range)
    match = photo_match(args)

    args.sky = weather_options.sky_with_options(args)
    site, when = site_time_from_arguments(args)
    try:
        import bpy  # Blender's module: only what runs in Blender needs it
    except ImportError:
        raise SkylightError("render needs Blender or the bpy module (pip install bpy)") from None
    from ..blender.blendfile import open_blend  # needs bpy: only what runs in Blender imports it
    from ..blender.render_job import render_scene  # needs bpy: only what runs in Blender imports it

    if args.blend:
        open_blend(args.blend)
    scene = bpy.context.scene
    result = render_scene(
        scene, args.out, sky=args.sky, site=site, when=when, samples=args.samples, **sampling,
        resolution=args.resolution, camera_name=args.camera,
        sensor_objects=args.sensors, sensor_points_csv=args.sensor_points,
        images=not args.no_images, seed=args.seed, device=args.device,
        camera_projection=args.camera_projection,
        adaptive_threshold=args.adaptive_threshold, overwrite=args.overwrite, **falsecolor,
        north_offset_deg=args.north, texture_width=args.width, sky_level=sky_level,
        match=match, glare=args.glare,
        command=" ".join(sys.argv),
        progress=lambda fraction, message: print(f"[{100 * fraction:3.0f}%] {message}",
                                                 file=sys.stderr, flush=True))
    summary = result["summary"]
    for note in summary.get("notes", []):
        print(f"skylight render: note: {note}", file=sys.stderr, flush=True)
    line = {"out": result["out_dir"], "files": [Path(f).name for f in result["files"]],
            "render_seconds": summary["render_seconds"], **summary["daylight"]}
    if "illuminance" in summary:
        figures = summary["illuminance"]
        line["grids"] = {name: {key: grid[key] for key in GRID_KEYS}
                         for name, grid in figures["grids"].items()}
        line["relative_error_median"] = figures["all"]["median_relative_error"]
        line["relative_error_max"] = figures["all"]["max_relative_error"]
        sampling_record = figures.get("sampling", {})
        if sampling_record.get("reached") is not None:
            line["precision_reached"] = sampling_record["reached"]
            line["sensor_sampling_stopped_by"] = sampling_record["stopped_by"]
    if "luminance" in summary:
        line["luminance_mean_cd_m2"] = summary["luminance"]["mean_cd_m2"]
    if "glare" in summary:
        line.update({name: summary["glare"][name] for name in ("dgp", "ev_lux")})
    match = summary.get("view", {}).get("match")
    if match:
        line["matched_to"] = match["photograph"]
        for note in match["cycles"]["notes"]:
            print(f"skylight render: note: {note}", file=sys.stderr)
    emit(line)
    return 0
