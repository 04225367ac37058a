"""Validate the CIE skies in Cycles at high sample counts: horizontal illuminance errors per sky.

For each CIE general sky (1-15) and the traditional overcast sky, at sun altitudes of 10, 35 and
60 degrees, an unobstructed white Lambertian receiver seen by an orthographic camera reads the
horizontal illuminance from the world texture alone (compared with the model's Dv, an exact
quadrature) and, for the skies with a sun, from the texture and the Sun lamp (compared with
Dv + E_n cos Zs). Prints one line per sky and the worst error; exit status 1 when any error
reaches the tolerance.

    python scripts/validate_sky.py [--samples 1024] [--resolution 16] [--width 2048]
"""

import argparse
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from skylight_addon.core.sky import CIESky, sky_texture  # noqa: E402
from skylight_addon.core.world import WorldLighting  # noqa: E402

SKIES = (*range(1, 16), "overcast")
SUN_ZENITHS_DEG = (80.0, 55.0, 30.0)
SUN_AZIMUTH_DEG = 200.0


def sky_errors(scene, sky, sun_zenith_deg, width):
    """(Dv error, Dv + E_n cos Zs error or None) of one sky, relative [-]."""
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.sensor_probe import render_illuminance_lux
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.world import apply_world

    model = CIESky(sky, sun_zenith_deg, SUN_AZIMUTH_DEG)
    texture = sky_texture(model, width=width)
    apply_world(scene, WorldLighting(texture, [], model.metadata), pack=False)
    diffuse_error = render_illuminance_lux(scene) / model.diffuse_horizontal_lux - 1.0
    if model.sun is None:
        return diffuse_error, None
    apply_world(scene, WorldLighting(texture, [model.sun], model.metadata), pack=False)
    expected = model.diffuse_horizontal_lux + model.direct_normal_lux * math.cos(
        math.radians(sun_zenith_deg))
    return diffuse_error, render_illuminance_lux(scene) / expected - 1.0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=1024, help="Cycles samples per pixel")
    parser.add_argument("--resolution", type=int, default=16, help="receiver image side [pixels]")
    parser.add_argument("--width", type=int, default=2048, help="sky texture width [pixels]")
    parser.add_argument("--tolerance", type=float, default=0.01, help="relative tolerance [-]")
    args = parser.parse_args(argv)

    import bpy  # Blender's module: the validation runs with it

    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender import sensor_probe

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    sensor_probe.build_probe(scene)
    sensor_probe.set_render(scene, samples=args.samples, resolution=args.resolution)
    print(f"Cycles {args.samples} samples x {args.resolution}^2 pixels, texture {args.width} wide; "
          f"errors in % at sun zenith {', '.join(f'{z:g}' for z in SUN_ZENITHS_DEG)} deg "
          "(Dv / with sun: Dv + E_n cos Zs)")
    start, worst = time.perf_counter(), 0.0
    for sky in SKIES:
        cells = []
        for sun_zenith in SUN_ZENITHS_DEG:
            diffuse, with_sun = sky_errors(scene, sky, sun_zenith, args.width)
            worst = max(worst, abs(diffuse), abs(with_sun or 0.0))
            cells.append(f"{100 * diffuse:+6.3f}" + (f" / {100 * with_sun:+6.3f}"
                                                     if with_sun is not None else " /    -   "))
        print(f"cie:{sky!s:<9} " + "   ".join(cells))
    print(f"worst |error| {100 * worst:.3f} % (tolerance {100 * args.tolerance:g} %), "
          f"{time.perf_counter() - start:.1f} s")
    return 0 if worst < args.tolerance else 1


if __name__ == "__main__":
    sys.exit(main())
