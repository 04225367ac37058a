"""``skylight sky``: a CIE, gensky-compatible or Perez sky as a float EXR texture and/or a .blend
world.

    skylight sky --sky cie:12 --site 47.6,-122.3 --time 2026-03-21T15:00-08:00 --out sky.exr
    skylight sky --sky cie:overcast --lz 5000 ... --blend in.blend --save out.blend
    skylight sky --sky epw:chicago.epw --hour 4000 --out sky.exr

Prints one JSON line: the sun's position, the zenith luminance, Dv, E_n, the ground luminance
and K.
"""

import sys
from pathlib import Path
import argparse

from ..core.atomic import check_writable, atomic_path
from ..core.constants import K_LM_PER_W
from ..core.errors import SkylightError
from ..core.ibl.fisheye_sky import write_sky_fisheye
from ..core.image_limits import check_sky_level, check_texture_width
from ..core.imageio.exr import write_exr
from ..core.lighting import world_from_spec
from ..core.provenance import Provenance
from ..core.sky.model import summary_levels
from . import weather_options
from .arguments import add_sky_time_arguments, site_time_from_arguments
from .output import emit

_DESCRIPTION = f"""\
Generate a sky for a site and an instant: the 15 CIE general skies (CIE S 011/E:2003),
the traditional CIE overcast sky, a Radiance-gensky-compatible sky, or the Perez all-weather
sky of an irradiance or of a weather file's hour (EPW, WEA). The sky is written as
an equirectangular float32 OpenEXR in Cycles' mapping (top row = zenith, middle column = +X =
east, a quarter of the width = +Y = north) whose RGB is L / K (K = {K_LM_PER_W:g} lm/W), so
luminance [cd/m2] = K * (0.2126 R + 0.7152 G + 0.0722 B); the sun is not in the texture but
a Sun lamp of strength E_n / K [W/m2] (with --save). Prints one JSON line with the sun's
zenith and azimuth [deg], Lz [cd/m2], Dv, E_n and global horizontal illuminance [lx], the
ground luminance [cd/m2] and K [lm/W]."""

_EPILOG = """\
sky specs:
  cie:1 .. cie:15     CIE general skies (12 is the CIE standard clear sky, 1 the overcast)
  cie:overcast        traditional CIE overcast sky, L = Lz (1 + 2 cos Z) / 3
  CIE options         after the type: ,turbidity=T (default 2.45), ,ground=RHO (ground
                      reflectance, default 0.2), ,en=LUX (the sun's direct normal illuminance;
                      0 removes the sun), e.g. cie:12,turbidity=3.5,ground=0.3
  gensky:"OPTIONS"    Radiance gensky's skies and options: +s -s +i -i -c -u, -t TURBIDITY,
                      -g GROUND_REFLECTANCE, -b/-B/-r/-R levels, e.g. gensky:"+s -t 2.45"
  perez:dni=W,dhi=W   Perez all-weather sky (Perez 1993 distribution, Perez 1990 efficacy) of a
                      direct normal and diffuse horizontal irradiance [W/m2]; or
                      perez:en=LUX,dv=LUX (illuminances); options ,dew=DEG_C (dew point),
                      ,ground=RHO
  epw:FILE, wea:FILE  the Perez sky of an EnergyPlus or Radiance weather file's hour: --hour N
                      (1 = 00:00-01:00 on January 1, local standard time; the sky at the middle
                      of the hour) or the record holding --time (an EPW value is the mean over
                      the hour ending at its stamp); the file gives --site unless it is given;
                      options ,ground=RHO (default: the file's albedo, else 0.2),
                      ,levels=illuminance (the file's illuminance columns instead of DNI/DHI)
  fit:IMAGE           the CIE or Perez sky fitted to a calibrated fisheye sky photograph, at
                      its fitted level, with the picture's sun (see skylight fit-sky -h)
levels: without --dv or --lz the sky model's own default level for the sun's altitude is used
(Perez skies take theirs from the irradiance and refuse --dv/--lz). A Perez sky needs the sun up
and some diffuse light: another hour is an error that says so.
examples:
  skylight sky --sky cie:12 --site 47.6,-122.3 --time 2026-03-21T15:00-08:00 --out sky.exr
  skylight sky --sky cie:overcast --lz 5000 --site 47.6,-122.3 --time 2026-03-21T15:00-08:00 \\
      --blend office.blend --save office_overcast.blend
  skylight sky --sky epw:USA_IL_Chicago-OHare.725300_TMY3.epw --hour 4000 --out sky.exr
  blender -b -P scripts/skylight.py -- sky --sky gensky:"+s" --site 47.6,-122.3 \\
      --time 2026-03-21T15:00-08:00 --out sky.exr
exit status: 0 done, 2 bad arguments or input (one-line message on stderr)."""


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "sky", help="generate a CIE or gensky sky texture (EXR) and/or a .blend world and sun",
        description=_DESCRIPTION, epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sky", required=True, metavar="SPEC",
                        help="cie:1..15, cie:overcast or gensky:\"OPTIONS\" (see below)")
    add_sky_time_arguments(parser)
    parser.add_argument("--width", type=int, default=2048, metavar="N",
                        help="texture width [pixels], even; the height is N/2 (default 2048)")
    parser.add_argument("--north", type=float, default=0.0, metavar="DEG",
                        help="north offset: angle from the scene's +Y axis to true north, "
                        "counter-clockwise seen from above [deg] (default 0; 90 puts north "
                        "along -X); applied in Blender by a Mapping node, never to the EXR's "
                        "pixels; with --format fisheye the picture's top (the scene's +Y) is at "
                        "compass azimuth DEG, as import-hdr --north reads it")
    parser.add_argument("--out", metavar="SKY.exr", help="write the texture to this EXR file")
    parser.add_argument("--format", choices=("equirect", "fisheye"), default="equirect",
                        help="equirect world texture (default) or a 180-degree fisheye picture "
                        "(.hdr with a Radiance VIEW= header, footprint-mean pixels, sun disk in)")
    parser.add_argument("--projection", default="equidistant",
                        help="fisheye projection for --format fisheye: equidistant (rpict -vta), "
                        "equisolid, orthographic (-vth), stereographic (-vts)")
    parser.add_argument("--blend", metavar="IN.blend",
                        help="open this .blend first (needs Blender or the bpy module; not with "
                        "--format fisheye)")
    parser.add_argument("--save", metavar="OUT.blend",
                        help="set the scene's world (packed texture) and sun lamps and save "
                        "the .blend here (the current scene when --blend is not given)")
    parser.add_argument("--overwrite", action="store_true",
                        help="allow replacing existing output files")
    parser.set_defaults(func=run, outputs=outputs)
    return parser


def outputs(args):
    """The files the command may write: --out and --save."""
    return [(option, path) for option, path in (("--out", args.out), ("--save", args.save))
            if path]


def run(args):
    # Only a sky that needs the sun needs --site and --time; its model says so when they lack.
    args.sky = weather_options.sky_with_options(args)
    site, when = site_time_from_arguments(args)
    if args.format == "fisheye":
        _check_fisheye_arguments(args)
        summary = write_sky_fisheye(
            args.out, args.sky, site, when, args.dv, args.lz, args.width, args.projection,
            overwrite=args.overwrite, command=" ".join(sys.argv), north_deg=args.north)
        summary.update({"site": None if site is None else site.as_text(),
                        "time": None if when is None else when.isoformat()})
        emit(summary)
        return 0
    _check_arguments(args)
    lighting = world_from_spec(
        args.sky, site, when, diffuse_horizontal_lux=args.dv, zenith_luminance=args.lz,
        width=args.width, north_offset_deg=args.north)
    provenance = sky_provenance(args.sky, site, when, lighting, " ".join(sys.argv))
    for note in lighting.metadata.get("weather", {}).get("notes", []):
        print(f"skylight sky: note: {note}", file=sys.stderr, flush=True)
    if args.out:
        write_equirect(args.out, lighting, provenance, overwrite=args.overwrite)
    if args.save:
        save_blend(args.blend, args.save, lighting, overwrite=args.overwrite)
    summary = {"sky": args.sky, "site": provenance.site, "time": provenance.time}
    summary.update(summary_levels(lighting.metadata))
    if "weather" in lighting.metadata:
        summary["weather"] = _weather_summary(lighting.metadata["weather"])
    summary.update({"K_lm_per_W": K_LM_PER_W, "out": args.out, "save": args.save})
    emit(summary)
    return 0


def _weather_summary(weather):
    """The weather record's file, record, interval, sun instant and time convention."""
    summary = {key: weather[key] for key in ("file", "record", "line", "interval_start",
                                             "interval_end", "sun_instant", "time_convention")}
    summary.update({key: weather.get(key) for key in ("sun_at", "precipitable_water")})
    summary["closes_with"] = (weather.get("irradiance_closure") or {}).get("closes_with")
    return summary


def _check_output(option, path, overwrite):
    if Path(path).exists() and not overwrite:
        raise SkylightError(f"{option} {path} already exists; choose another name or add "
                            "--overwrite")
    check_writable(path, overwrite)


def _check_levels(args):
    """--dv [lx] and --lz [cd/m2], when given, are positive and finite."""
    for name in ("dv", "lz"):
        value = getattr(args, name)
        if value is not None:
            check_sky_level(f"--{name}", value)


def _check_fisheye_arguments(args):
    for option in ("blend", "save"):
        if getattr(args, option):
            raise SkylightError(f"--{option} sets up a scene's world, which --format fisheye does "
                                "not make; drop --format fisheye (equirect world) or drop "
                                f"--{option}")
    if not args.out:
        raise SkylightError("--format fisheye needs --out SKY.hdr")
    if args.width < 16:
        raise SkylightError(f"--width {args.width}: a fisheye picture needs at least 16 pixels")
    check_texture_width(args.width)
    _check_levels(args)


def _check_arguments(args):
    check_texture_width(args.width)
    if args.width % 2:
        raise SkylightError(f"--width {args.width} must be an even number of pixels, at least 8")
    _check_levels(args)
    if args.out:
        if Path(args.out).suffix.lower() != ".exr":
            raise SkylightError(f"--out {args.out}: the texture is written as OpenEXR; "
                                "name it .exr")
        _check_output("--out", args.out, args.overwrite)
    if args.blend and not args.save:
        raise SkylightError("--blend needs --save OUT.blend (where to save the scene with its sky)")
    if args.blend and not Path(args.blend).is_file():
        raise SkylightError(f"--blend {args.blend} does not exist")
    if args.save:
        if Path(args.save).suffix.lower() != ".blend":
            raise SkylightError(f"--save {args.save}: name the saved scene .blend")
        _check_output("--save", args.save, args.overwrite)


def sky_provenance(spec, site, when, lighting, command=""):
    """How a sky output was made (``core.provenance``): sky, site, time, the north offset, the
    sky's levels (``core.sky.model.summary_levels``) and, for a weather sky, its record."""
    settings = {"north_offset_deg": float(lighting.north_offset_deg)}
    settings.update(summary_levels(lighting.metadata))
    if "weather" in lighting.metadata:
        settings["weather"] = _weather_summary(lighting.metadata["weather"])
    return Provenance.of(command, spec, site, when, settings=settings)


def write_equirect(path, lighting, provenance, overwrite=False):
    """Write the equirectangular texture (RGB = L / K, float32, row 0 = zenith) as an EXR."""
    texture = lighting.texture
    channels = {"R": texture[..., 0], "G": texture[..., 1], "B": texture[..., 2]}
    return write_exr(path, channels, overwrite=overwrite, provenance=provenance)


def save_blend(blend_in, blend_out, lighting, overwrite=False):
    """Open ``blend_in`` (or keep the current file), apply the sky and sun, save ``blend_out``."""
    try:
        import bpy  # Blender's module: only what runs in Blender needs it
    except ImportError:
        raise SkylightError("--save needs Blender or the bpy module (pip install bpy)") from None
    from ..blender.blendfile import open_blend  # needs bpy: only what runs in Blender imports it
    # needs bpy: only what runs in Blender imports it
    from ..blender.console import blender_stdout_to
    from ..blender.world import apply_world  # needs bpy: only what runs in Blender imports it

    with blender_stdout_to("stderr"):
        if blend_in:
            open_blend(blend_in)
        apply_world(bpy.context.scene, lighting)
        with atomic_path(blend_out, overwrite) as tmp:
            Path(tmp).unlink()  # an existing file would make Blender keep a .blend1 backup of it
            bpy.ops.wm.save_as_mainfile(filepath=str(Path(tmp).resolve()), compress=True,
                                        copy=True)
    return blend_out

