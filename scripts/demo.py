"""skylight's demo (``make demo``): calibrated CIE skies over the sample site, read back by Cycles.

Seattle (47.6 N, 122.3 W) on 2026-03-21 at 15:00 local standard time (UTC-8) under CIE sky 12
(the standard clear sky, with its sun) and the traditional CIE overcast sky:

1. generates each sky (core/lighting.py) and writes its equirectangular texture to
   ``out/demo/sky_*.exr`` (float32, RGB = L / K, with its sky, site, time, K and version);
2. renders with Cycles an unobstructed white Lambertian receiver under the sky's world and sun
   lamp (orthographic camera from above; E = pi K Y(pixel)) into ``out/demo/sensor_*.exr``;
3. prints the illuminance Cycles read next to the analytic values: Dv from the sky alone, and
   Dv + E_n cos Zs with the sun;
4. renders the sample office (``sample_blends/office.blend``) under both skies with
   ``skylight render``'s job into ``out/demo/office_*/`` (luminance.exr/.hdr, falsecolor.png,
   illuminance.csv/.png, summary.json) and prints the workplane grid's mean illuminance;
5. runs the seed paper's PBR-versus-IBL validation (``scripts/validate_ibl.py``) at a small
   size into ``out/demo/validate_ibl/``.

    python scripts/demo.py [--out out/demo [--overwrite]] [--width 2048] [--samples 256]
        [--office-samples 64] [--office-resolution 320x240]
"""

import argparse
import math
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from scripts.validation.office import BLEND  # noqa: E402
from skylight_addon.cli.sky import sky_provenance, write_equirect  # noqa: E402
from skylight_addon.core.errors import SkylightError  # noqa: E402
from skylight_addon.core.lighting import world_from_spec  # noqa: E402
from skylight_addon.core.site import Site, parse_time  # noqa: E402
from skylight_addon.core.world import WorldLighting  # noqa: E402

#: The sample site and instant.
SITE = Site(47.6, -122.3, 0.0, "Seattle")
WHEN = parse_time("2026-03-21T15:00-08:00")
SKIES = (("cie:12", "cie12"), ("cie:overcast", "overcast"))
#: The demo's own output folder: its files are the demo's, replaced on every run.
DEFAULT_OUT = REPO / "out" / "demo"


def make_sky(spec, width):
    """The sky's world lighting at the sample site and instant (default absolute levels)."""
    return world_from_spec(spec, SITE, WHEN, width=width)


def write_texture(spec, lighting, path, overwrite):
    """Write the sky texture as the ``sky`` command does (same writer and header)."""
    write_equirect(path, lighting, sky_provenance(spec, SITE, WHEN, lighting, "scripts/demo.py"),
                   overwrite=overwrite)
    return path


def sensor_scene(samples, resolution):
    """An empty Cycles scene holding the horizontal probe (white Lambertian square + camera)."""
    import bpy  # Blender's module: only what runs in Blender needs it

    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender import sensor_probe

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    sensor_probe.build_probe(scene)
    sensor_probe.set_render(scene, samples=samples, resolution=resolution)
    return scene


def read_sensor(scene, lighting, with_sun, keep_path=None, overwrite=False):
    """Horizontal illuminance [lx] Cycles reads under the sky (and its sun lamps if asked)."""
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.sensor_probe import render_illuminance_lux
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.world import apply_world

    suns = lighting.suns if with_sun else []
    apply_world(scene, WorldLighting(lighting.texture, suns, lighting.metadata,
                                     lighting.north_offset_deg))
    return render_illuminance_lux(scene, keep_path=keep_path, overwrite=overwrite)


def analytic_illuminance(lighting):
    """(Dv, Dv + E_n cos Zs) [lx] from the sky model."""
    meta = lighting.metadata
    direct = meta["direct_normal_lux"] * max(0.0, math.cos(math.radians(meta["sun_zenith_deg"])))
    return meta["diffuse_horizontal_lux"], meta["diffuse_horizontal_lux"] + direct




def render_office(spec, out, samples, resolution, overwrite):
    """Render the sample office under ``spec`` into ``out`` (the CLI's job); return its result."""
    import bpy  # Blender's module: only what runs in Blender needs it

    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.blendfile import open_blend
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.console import blender_stdout_to
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.render_job import render_scene

    with blender_stdout_to("devnull"):  # Blender's own render notes would bury the results
        open_blend(BLEND)
        return render_scene(bpy.context.scene, out, sky=spec, site=SITE, when=WHEN,
                            samples=samples, sensor_samples=4096, resolution=resolution, seed=0,
                            overwrite=overwrite, command=f"scripts/demo.py (office, {spec})")


def _shown(path):
    return path.relative_to(REPO) if path.is_relative_to(REPO) else path


def validate_ibl_small(out, overwrite):
    """The seed paper's PBR-versus-IBL validation (scripts/validate_ibl.py) at demo size, run as
    a user runs it; its lines are indented under the demo's."""
    print("PBR against IBL (scripts/validate_ibl.py at 80x60 pixels, 32 samples; the full "
          "size is its default):", flush=True)
    command = [sys.executable, str(REPO / "scripts" / "validate_ibl.py"), "--out", str(out),
               "--samples", "32", "--resolution", "80x60", "--sensor-samples", "1024",
               "--fisheye-width", "512", "--texture-width", "1024",
               *(["--overwrite"] if overwrite else [])]
    run = subprocess.run(command, capture_output=True, text=True)
    for line in run.stdout.splitlines():
        print("  " + line)
    if run.returncode != 0:
        raise SkylightError(f"scripts/validate_ibl.py failed: {run.stderr.strip()[-400:]}")


def _image_size(text):
    """``WxH`` [pixels] -> (W, H); an argparse error otherwise."""
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        width = height = 0
    if width < 1 or height < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not WIDTHxHEIGHT in pixels, e.g. 320x240")
    return width, height


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help="output folder (default out/demo, whose files each run replaces)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the demo's files in another --out folder")
    parser.add_argument("--width", type=int, default=2048, help="sky texture width [pixels]")
    parser.add_argument("--samples", type=int, default=256, help="Cycles samples per pixel")
    parser.add_argument("--resolution", type=int, default=16, help="sensor image side [pixels]")
    parser.add_argument("--office-samples", type=int, default=64,
                        help="camera samples per pixel of the office renders")
    parser.add_argument("--office-resolution", type=_image_size, default=(320, 240),
                        metavar="WxH", help="office image size WxH [pixels] (default 320x240)")
    args = parser.parse_args(argv)
    try:
        return _demo(args)
    except SkylightError as err:
        print(f"skylight demo: error: {err}", file=sys.stderr)
        return 2


def _demo(args):
    """Steps 1-5 of the module docstring with the parsed arguments; exit status 0."""
    args.out.mkdir(parents=True, exist_ok=True)
    overwrite = args.overwrite or args.out.resolve() == DEFAULT_OUT.resolve()
    start = time.perf_counter()

    scene = sensor_scene(args.samples, args.resolution)
    rows = []
    for spec, stem in SKIES:
        lighting = make_sky(spec, args.width)
        texture = write_texture(spec, lighting, args.out / f"sky_{stem}.exr", overwrite)
        dv, global_lux = analytic_illuminance(lighting)
        read_dv = read_sensor(scene, lighting, with_sun=False)
        read_global = read_sensor(scene, lighting, with_sun=True,
                                  keep_path=args.out / f"sensor_{stem}.exr",
                                  overwrite=overwrite)
        rows.append((spec, lighting, texture, dv, read_dv, global_lux, read_global))

    meta = rows[0][1].metadata
    print(f"skylight demo: {SITE.name} {SITE.latitude:g} N {-SITE.longitude:g} W, "
          f"{WHEN.isoformat()}; sun zenith {meta['sun_zenith_deg']:.2f} deg, azimuth "
          f"{meta['sun_azimuth_deg']:.2f} deg")
    print(f"Cycles: {args.samples} samples x {args.resolution}^2 pixels of a white Lambertian "
          f"horizontal receiver; textures {args.width} x {args.width // 2}")
    print(f"{'sky':<14}{'Dv [lx]':>10}{'Cycles':>10}{'error':>9}   "
          f"{'Dv+En cosZs [lx]':>17}{'Cycles':>10}{'error':>9}")
    for spec, lighting, texture, dv, read_dv, global_lux, read_global in rows:
        line = f"{spec:<14}{dv:>10.0f}{read_dv:>10.0f}{100 * (read_dv / dv - 1):>8.2f}%   "
        if lighting.suns:
            line += (f"{global_lux:>17.0f}{read_global:>10.0f}"
                     f"{100 * (read_global / global_lux - 1):>8.2f}%")
        else:
            line += f"{'(no sun)':>17}"
        print(line)
    for spec, lighting, texture, *_ in rows:
        print(lighting.metadata["description"])
        sensor = texture.with_name(texture.name.replace("sky_", "sensor_"))
        print(f"  texture {_shown(texture)}, sensor render {_shown(sensor)}")
    resolution = args.office_resolution
    print(f"sample office ({_shown(BLEND)}), {args.office_samples} samples x "
          f"{resolution[0]}x{resolution[1]}, 4096 samples per sensor:")
    for spec, stem in SKIES:
        result = render_office(spec, args.out / f"office_{stem}", args.office_samples, resolution,
                               overwrite)
        ill = result["summary"]["illuminance"]
        lum = result["summary"]["luminance"]
        print(f"  {spec:<14} workplane mean {ill['mean_lux']:8.0f} lx (min {ill['min_lux']:.0f}, "
              f"max {ill['max_lux']:.0f}, U0 {ill['uniformity_min_mean']:.2f}); view mean "
              f"{lum['mean_cd_m2']:.1f} cd/m2; outputs in {_shown(Path(result['out_dir']))}/")
    validate_ibl_small(args.out / "validate_ibl", overwrite)
    print(f"done in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
