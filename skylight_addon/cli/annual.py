"""``skylight annual``: a year of daylight at a scene's sensors from a weather file.

    skylight annual --blend sample_blends/office.blend --epw chicago.epw --out out/annual
    skylight annual --blend office.blend --epw chicago.epw --out out/annual --mf 2 \\
        --samples 2048 --scheduler tcp://10.0.0.5:8786

Measures the scene's daylight coefficients with Cycles (on a local Dask cluster, or the one at
--scheduler), multiplies them with the hourly Perez skies of the weather file, and writes
annual.npz, annual.csv, metrics.csv, metrics.json and a heat map per metric into --out; prints
the grid's metrics as one JSON line.
"""

import argparse
import sys
from pathlib import Path

from ..core.annual.cluster import (CONNECT_TIMEOUT_RANGE_S, CONNECT_TIMEOUT_S,
                                   check_job_options)
from ..core.annual.outputs import ANNUAL_FILES
from ..core.annual.progressive import parse_target
from ..core.annual.settings import AnnualSettings
from ..core.annual.sky_matrix import GENDAYMTX_WATER_CM
from ..core.errors import SkylightError
from ..core.sky.perez import parse_water
from .arguments import output_files
from .output import emit

_DESCRIPTION = """\
Annual climate-based daylight: daylight coefficients of the scene's sensor grids measured by
Cycles (a Reinhart sky of MF 1, 2 or 4 and the year's suns), times the hourly Perez skies of an
EPW or WEA weather file (as Radiance's gendaymtx makes them). Outputs in --out: annual.npz and
annual.csv (hourly illuminance [lx]), metrics.csv (per sensor: DA and cDA 300 lx, UDI bands,
hours of direct sun >= 1000 lx), metrics.json (sDA 300/50 %, ASE 1000/250 h per IES LM-83,
EN 17037's daylight provision) and heat maps (da.png, cda.png, udi_useful.png,
udi_exceeded.png, direct_sun_hours.png). Ctrl-C cancels and leaves no outputs."""

_EPILOG = """\
examples:
  skylight annual --blend sample_blends/office.blend \\
      --epw ../shared/data/weather/USA_IL_Chicago-OHare.725300_TMY3.epw --out out/annual
  skylight annual --blend office.blend --epw site.epw --out out/annual --mf 4 --samples 4096 \\
      --scheduler tcp://scheduler.example:8786
  skylight annual --blend office.blend --epw site.epw --out out/annual --target sda=1,da=2 \
      --time-limit 60
exit status: 0 done, 2 bad arguments or input, 130 interrupted."""


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "annual", help="a year of daylight: coefficients on Dask, sDA, ASE, DA, UDI, EN 17037",
        description=_DESCRIPTION, epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--blend", required=True, metavar="FILE.blend",
                        help="scene with sensor grids (the grids' faces are the sensors)")
    parser.add_argument("--epw", required=True, metavar="FILE",
                        help="weather file: an EnergyPlus .epw or a Radiance .wea")
    parser.add_argument("--out", required=True, metavar="FOLDER", help="output folder (created)")
    parser.add_argument("--mf", type=int, choices=(1, 2, 4), default=1,
                        help="Reinhart sky subdivision: 1 (145 patches), 2 (577) or 4 (2305); "
                        "default 1")
    parser.add_argument("--samples", default=1024, metavar="N",
                        help="Cycles samples per sensor in each bake (default 1024)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="a Dask scheduler, e.g. tcp://HOST:8786, whose workers have skylight "
                        "and the bpy module; default: a local cluster")
    parser.add_argument("--workers", metavar="N",
                        help="local worker processes (default: one per CPU, as the free memory "
                        "allows, 1 GiB each; at most one per core and per GiB of available "
                        "memory); each runs its own Blender")
    parser.add_argument("--connect-timeout", type=float, default=CONNECT_TIMEOUT_S,
                        metavar="S", help="seconds a --scheduler has to answer (default "
                        f"{CONNECT_TIMEOUT_S:g}, at most {CONNECT_TIMEOUT_RANGE_S[1]:g})")
    parser.add_argument("--method", choices=("auto", "render", "bake"), default="auto",
                        help="sky patches and indirect suns: render (all in each pass of one "
                        "render; Blender 4.5+), bake (one bake each), auto (render where it "
                        "can; default)")
    parser.add_argument("--passes", type=int, metavar="N",
                        help="independent passes of the render method, each of --samples "
                        "camera samples per sensor (default 4, or as many as workers with the same "
                        "samples in all; 32 at most, the default with --target or --time-limit)")
    parser.add_argument("--target", metavar="NAME=POINTS,...",
                        help="stop the passes once every named standard error is within its "
                        "points, e.g. sda=1,da=2 (sda, ase, mean_da, mean_cda, mean_udi, "
                        "en17037_target, en17037_minimum of the grid; da, cda, udi per sensor, "
                        "the largest)")
    parser.add_argument("--time-limit", type=float, metavar="SECONDS",
                        help="stop the passes after the first that ends past SECONDS from the "
                        "start (the direct suns and one pass always run)")
    parser.add_argument("--device", type=str.lower, choices=("auto", "cpu", "gpu"),
                        default="auto",
                        help="Cycles' device on the workers: a GPU where Cycles has one (CUDA, "
                        "OptiX, HIP, Metal, oneAPI) with auto (default), the CPU, or a GPU "
                        "(an error where there is none); recorded in metrics.json")
    parser.add_argument("--glare", action="store_true",
                        help="annual glare (imageless DGP) at every camera of the scene: the "
                        "share of occupied hours at DGP >= 0.35/0.40/0.45 and EN 17037's class")
    parser.add_argument("--glare-view", action="append", metavar="CAMERA",
                        help="a camera to give annual glare (repeatable; implies --glare)")
    parser.add_argument("--sensors", action="append", metavar="OBJECT",
                        help="sensor grid to measure (repeatable; default: every grid)")
    parser.add_argument("--seed", default=0, help="Cycles noise seed (default 0)")
    parser.add_argument("--water", metavar="CM|dew",
                        help="precipitable water of the hourly skies [cm] (default gendaymtx's "
                        "2.004), or dew: each record's from its dew point")
    parser.add_argument("--sun-at", choices=("middle", "stamp"), default="middle",
                        help="each record's sun at its interval's middle (default) or its stamp")
    parser.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    parser.set_defaults(func=run, outputs=outputs)
    return parser


def outputs(args):
    """The files the command may write in --out."""


    return output_files("--out", args.out, ANNUAL_FILES)


def bake_task(job, batch):
    """The task each Dask worker runs: ``blender.annual_bake.bake_batch``, imported here, in the
    task's own thread. Blender's module must be loaded and used by one thread, and a worker
    loads a task's function in another (its event loop's); this function imports nothing of
    Blender until it runs."""
    from ..blender.annual_bake import bake_batch  # needs bpy: only what runs in Blender imports it

    return bake_batch(job, batch)


def run(args):
    # before Blender loads or a cluster starts (the scheduler is contacted by the job)
    samples, seed, workers, _, timeout_s = check_job_options(
        args.samples, args.seed, args.workers, args.scheduler, args.connect_timeout)
    if not Path(args.blend).is_file():
        raise SkylightError(f"{args.blend} does not exist; give the path of a .blend file")
    target = parse_target(args.target)
    try:
        import bpy  # noqa: F401
    except ImportError:
        raise SkylightError("annual needs the bpy module (pip install bpy)") from None
    from ..blender.annual_job import run_annual  # needs bpy: only what runs in Blender imports it

    settings = AnnualSettings(
        mf=args.mf, samples=samples, seed=seed, scheduler=args.scheduler, workers=workers,
        connect_timeout_s=timeout_s, overwrite=args.overwrite, sensor_objects=args.sensors,
        command=" ".join(sys.argv),
        water_cm=(GENDAYMTX_WATER_CM if args.water is None else parse_water(args.water,
                                                                            "--water")),
        sun_at=args.sun_at, method=args.method, passes=args.passes, target=target,
        time_limit_s=args.time_limit, device=args.device,
        glare_views=args.glare_view or ([] if args.glare else None))
    result = run_annual(
        args.blend, args.epw, args.out, bake_task, settings,
        progress=lambda fraction, message: print(f"[{100 * fraction:3.0f}%] {message}",
                                                 file=sys.stderr, flush=True))
    grid = result["summary"]["grid"]
    emit({"out": result["out_dir"], "files": [Path(f).name for f in result["files"]],
          **{k: grid[k] for k in ("sda_percent", "ase_percent", "mean_da",
                                  "en17037_minimum_level_met")},
          "stopped_by": result["summary"]["stopped_by"],
          **({"glare": result["summary"]["glare"]} if result["summary"]["glare"] else {}),
          "passes": result["summary"]["passes"],
          "seconds": result["summary"]["seconds"]})
    return 0
