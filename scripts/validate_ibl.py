"""The seed paper's theoretical validation of image-based lighting (section 3.1, Fig. 8-10).

    python scripts/validate_ibl.py [--out out/validate_ibl] [--samples 256] [--resolution 320x240]
        [--sensor-samples 16384] [--fisheye-width 1024] [--texture-width 2048]
        [--skies clear,intermediate,overcast] [--overwrite]

The sample office (``sample_blends/office.blend``) in Seattle (47.6 N, 122.3 W, UTC-8) is lit

* PBR: by a gensky-compatible sky (``gensky:+s``, ``+i``, ``-c``: the sky model's texture and
  its explicit sun lamp, ``core/lighting.py``);
* IBL: by a 180-degree equidistant fisheye HDR of the same sky made by skylight
  (``core/ibl/fisheye_sky.py``: footprint-mean pixels with the sun disk, ``VIEW=`` header),
  imported as ``hdr:SKY.hdr,min_share=0.001,fill_image=GROUND.hdr`` (``core/ibl/importer.py``:
  pixels above the top 2 percentile grouped into sources of at most 5 degrees and turned into
  sun lamps, the rest resampled into the world texture). The directions below the horizon,
  which no sky picture holds, come from a second fisheye of the same model looking down, so
  that both techniques see the same ground: gensky's ground is not uniform but blends into the
  sky over the 15 degrees below the horizon (Radiance's skybright.cal), 2 to 7 % more light
  from the lower hemisphere than a uniform ground, and a west window sends exactly those
  directions onto the ceiling and the upper walls;
* IBL, ground fill: the sky picture alone with the importer's default ground (uniform, of
  reflectance 0.2 lit by the picture's horizontal illuminance): what a sky photograph gives;
  its error against PBR is mostly that horizon blend;
* IBL without extraction: the picture of sky and ground imported with ``extract=0`` (all of it
  in the texture, the sun included, left to Cycles' importance sampling of the world).

Sources under 0.1 % of the picture's illuminance stay in the texture (``min_share=0.001``): the
clear sky's top 2 percentile also holds some 80 patches of circumsolar sky of about 0.02 % each;
as lamps they change nothing measurable but triple the render time and decorrelate the
comparison below.

The script writes into ``--out``:

* ``fig8.png`` and ``fig8_{sky}_{pbr,ibl,error,error_ground_fill}.png`` (March 21 15:00): PBR
  and IBL luminance in false colour (same scale) and the per-pixel relative error
  |IBL - PBR| / PBR in per cent, of IBL and of IBL with the uniform ground fill;
* ``fig9_scatter.png`` (June 21 14:00, clear sky): the 64 workplane sensors, IBL against PBR;
* ``fig10_sensors.png`` and ``fig10_error_images.png``: IBL without extraction against IBL with
  it at equal samples (the June grid, and the March 21 clear-sky error pictures);
* ``validate_ibl.json``: every number below, the settings, the lamps and the timings;
* ``fisheye_*.hdr`` and ``ground_*.hdr`` (the pictures) and ``renders/`` (every render job's
  outputs).

The mean error
--------------
The paper's metric is the mean over the picture's pixels of |IBL - PBR| / PBR. Between two
independent Monte Carlo renders it measures noise: this office is lit mostly by interreflected
sunlight, and a pixel of two independent renders differs by far more than 2 % at any sample
count affordable on a CPU (``mean_error_independent_seeds``). So every variant is rendered with
the same two seeds (half the samples each) and compared seed by seed (common random numbers:
the same camera rays, pixel-filter offsets and BSDF bounces in both renders; only the light
sampling differs), which keeps the expectation of IBL - PBR and removes most of the noise the
two renders share. Reported per sky:

* ``mean_error``: the mean over all pixels of |I - P| / P, with I and P the two-seed means (the
  paper's metric); ``mean_error_interior``: the same without the pixels that see the sky through
  the window (found by ray casting from the camera, dilated by a pixel); ``mean_error_window``:
  those pixels alone;
* ``noise_floor``: the mean of |(I1 - P1) - (I2 - P2)| / 2 / P, which holds the comparison's
  noise and none of its bias: a mean error close to its noise floor measures noise, not the
  method;
* ``mean_luminance_ratio``: mean(I) / mean(P) - 1 over the interior pixels;
* the workplane grid (64 sensors baked with many samples, little noise): mean ratio, mean
  absolute relative difference (MARD), the Pearson correlation of the values and of their
  logarithms, and the noise of the grid from its two seeds.

The paper measured 6.8, 8.8 and 1.3 % (clear, intermediate, overcast) and a grid correlation of at
least 0.97; the goal here is at most 2 % on every sky and a correlation of at least 0.995.
"""

import argparse
import math
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from scripts.validation.office import BLEND  # noqa: E402
from skylight_addon.core.atomic import write_json  # noqa: E402
from skylight_addon.core.equirect import angles_from_direction  # noqa: E402
from skylight_addon.core.errors import SkylightError  # noqa: E402
from skylight_addon.core.ibl.fisheye_sky import write_sky_fisheye  # noqa: E402
from skylight_addon.core.imageio import read_exr  # noqa: E402
from skylight_addon.core.imageio.png import write_png  # noqa: E402
from skylight_addon.core.lighting import world_from_spec  # noqa: E402
from skylight_addon.core.pictures.draw import auto_range  # noqa: E402
from skylight_addon.core.pictures.falsecolor import falsecolor_image  # noqa: E402
from skylight_addon.core.pictures.plot import Axes, draw_title, log_limits, tile  # noqa: E402
from skylight_addon.core.provenance import Provenance  # noqa: E402
from skylight_addon.core.site import Site, parse_time  # noqa: E402

SITE = Site(47.6, -122.3, 0.0, "Seattle")
#: The record of the validation's figures and JSON.
PROVENANCE = Provenance.of("scripts/validate_ibl.py", site=SITE, inputs=[BLEND])
MARCH = parse_time("2026-03-21T15:00-08:00")
JUNE = parse_time("2026-06-21T14:00-08:00")
#: gensky options of the three skies.
SKIES = {"clear": "+s", "intermediate": "+i", "overcast": "-c"}
#: Import options of the IBL variants (``hdr:SKY`` + these; {ground}: the ground picture).
IBL_OPTIONS = {"ibl": ",min_share=0.001,fill_image={ground}",
               "ibl_ground_fill": ",min_share=0.001",
               "ibl_noext": ",extract=0,fill_image={ground}"}
#: The two seeds every variant is rendered with (common random numbers, module docstring).
SEEDS = (1, 2)
GRID = "workplane"
#: The seed paper's figures (section 3.1) and this validation's goal.
PAPER = {"mean_error": {"clear": 0.068, "intermediate": 0.088, "overcast": 0.013},
         "correlation_min": 0.97}
GOAL = {"mean_error_max": 0.02, "correlation_min": 0.995}
#: False-colour range of the error pictures [%].
ERROR_RANGE_PERCENT = (0.0, 10.0)
#: False-colour range of the own-noise pictures [%].
NOISE_RANGE_PERCENT = (0.0, 20.0)


@dataclass
class Settings:
    """Sizes of a run (the defaults are the full-size validation)."""

    #: Camera samples per pixel of each variant, split over the two seeds.
    samples: int = 256
    #: Camera image (width, height) [px].
    resolution: tuple = (320, 240)
    #: Samples per workplane sensor of each variant, split over the two seeds.
    sensor_samples: int = 16384
    #: Fisheye picture side [px].
    fisheye_width: int = 1024
    #: World texture width [texels], PBR and IBL alike.
    texture_width: int = 2048
    #: The March 21 skies (keys of SKIES).
    skies: tuple = tuple(SKIES)


# --- lighting --------------------------------------------------------------------------------


def write_pictures(out, sky, when, settings, overwrite):
    """Write the sky's 180-degree equidistant fisheye HDR and the ground's (looking down).

    Returns the two paths and the sky picture's summary (its horizontal illuminance beside the
    model's).
    """
    stamp = when.strftime("%b%d_%H%M").lower()
    spec = f"gensky:{SKIES[sky]}"
    sky_path = Path(out) / f"fisheye_{sky}_{stamp}.hdr"
    ground_path = Path(out) / f"ground_{sky}_{stamp}.hdr"
    if "," in str(sky_path):
        raise SkylightError(f"the output folder {out} holds a comma, which hdr: sky specs "
                            "cannot; choose --out without one")
    summary = write_sky_fisheye(sky_path, spec, SITE, when, width=settings.fisheye_width,
                                projection="equidistant", overwrite=overwrite,
                                command="scripts/validate_ibl.py")
    write_sky_fisheye(ground_path, spec, SITE, when, width=settings.fisheye_width,
                      projection="equidistant", overwrite=overwrite,
                      command="scripts/validate_ibl.py (the ground)", view="down")
    return sky_path, ground_path, summary


def sky_specs(sky, sky_picture, ground_picture):
    """The sky spec of each variant: ``pbr`` and those of IBL_OPTIONS."""
    specs = {"pbr": f"gensky:{SKIES[sky]}"}
    specs.update({v: f"hdr:{sky_picture}" + opts.format(ground=ground_picture)
                  for v, opts in IBL_OPTIONS.items()})
    return specs


def lightings(specs, when, settings, variants):
    """The ``WorldLighting`` of each variant (core/lighting.py's ``world_from_spec``)."""
    return {v: world_from_spec(specs[v], SITE, when, width=settings.texture_width)
            for v in variants}


def lamps_summary(lighting):
    """The lamps of a lighting as plain numbers (for the JSON)."""
    out = []
    for lamp in lighting.suns:
        zenith, azimuth = angles_from_direction(np.asarray(lamp.direction, dtype=np.float64))
        out.append({"name": lamp.name, "zenith_deg": float(zenith), "azimuth_deg": float(azimuth),
                    "normal_illuminance_lux": float(lamp.normal_illuminance_lux),
                    "angular_diameter_deg": float(lamp.angular_diameter_deg)})
    return out


# --- rendering -------------------------------------------------------------------------------


def open_office():
    """The sample office's scene, freshly loaded."""
    import bpy  # Blender's module: only what runs in Blender needs it

    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.console import blender_stdout_to

    with blender_stdout_to("devnull"):
        bpy.ops.wm.open_mainfile(filepath=str(BLEND))
    return bpy.context.scene


def render_variant(scene, lighting, folder, settings, images=True, overwrite=False, label=""):
    """Render ``lighting`` once per seed (half the samples each).

    Returns a dict of per-seed lists: ``luminance`` (H, W) [cd/m2] (when ``images``), ``lux``
    (64,) [lx] and ``seconds``.
    """
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.console import blender_stdout_to
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.render_job import render_scene
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.world import apply_world

    apply_world(scene, lighting)
    halves = {"luminance": [], "lux": [], "seconds": []}
    for seed in SEEDS:
        target = Path(folder) / f"seed{seed}"
        t0 = time.perf_counter()
        with blender_stdout_to("devnull"):
            render_scene(scene, target, samples=max(1, settings.samples // len(SEEDS)),
                         sensor_samples=max(1, settings.sensor_samples // len(SEEDS)),
                         resolution=tuple(settings.resolution), images=images, seed=seed,
                         sensor_objects=[GRID], overwrite=overwrite,
                         command=f"scripts/validate_ibl.py {label} seed {seed}")
        halves["seconds"].append(round(time.perf_counter() - t0, 2))
        if images:
            channels, _ = read_exr(target / "luminance.exr")
            halves["luminance"].append(channels["Y"].astype(np.float64))
        table = np.loadtxt(target / "illuminance.csv", delimiter=",", skiprows=1, ndmin=2)
        halves["lux"].append(table[:, 6])
    return halves


def window_mask(scene, width, height, subsamples=2):
    """Pixels (H, W) whose footprint sees the sky through the window, dilated by one pixel.

    Rays from the camera (``subsamples`` squared per pixel) pass through the glazing and the
    sensor grids, as Cycles' camera rays do, and count when they leave the scene.
    """
    import bpy  # Blender's module: only what runs in Blender needs it
    from mathutils import Vector  # Blender's module: only what runs in Blender needs it

    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender import cameras, sensor_grids

    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    view = cameras.camera_view(scene.camera, width, height)
    if view["projection"] != "perspective":
        raise ValueError("the window mask is made for the office's perspective camera")
    origin = Vector(view["position_m"])
    forward, up = Vector(view["direction"]), Vector(view["up"])
    right = forward.cross(up)
    tx = math.tan(math.radians(view["hfov_deg"]) / 2)
    ty = math.tan(math.radians(view["vfov_deg"]) / 2)
    passing = {o.name for o in scene.objects if sensor_grids.is_sensor_grid(o) or any(
        s.material is not None and s.material.name == "glazing" for s in o.material_slots)}
    offsets = [(k + 0.5) / subsamples for k in range(subsamples)]
    sky = np.zeros((height, width), dtype=bool)
    for row in range(height):
        for col in range(width):
            sky[row, col] = any(
                _escapes(scene, depsgraph, origin, (forward + ((2 * (col + ox) / width - 1) * tx)
                                                    * right + ((1 - 2 * (row + oy) / height) * ty)
                                                    * up).normalized(), passing)
                for oy in offsets for ox in offsets)
    grown = sky.copy()
    grown[1:] |= sky[:-1]
    grown[:-1] |= sky[1:]
    rows = grown.copy()
    grown[:, 1:] |= rows[:, :-1]
    grown[:, :-1] |= rows[:, 1:]
    return grown


def _escapes(scene, depsgraph, origin, direction, passing, hops=8):
    """Whether a ray from ``origin`` leaves the scene, crossing only ``passing`` objects."""
    point = origin
    for _ in range(hops):
        hit, location, _, _, obj, _ = scene.ray_cast(depsgraph, point, direction)
        if not hit:
            return True
        if obj is None or obj.name not in passing:
            return False
        point = location + 1e-4 * direction
    return False


# --- metrics ---------------------------------------------------------------------------------


def compare_images(pbr, ibl, window):
    """The mean-error figures of the module docstring for two two-seed renders.

    Returns (figures dict, P (H, W) [cd/m2], I (H, W) [cd/m2], |I - P| / P (H, W) [1]).
    """
    p1, p2 = pbr["luminance"]
    i1, i2 = ibl["luminance"]
    p, i = (p1 + p2) / 2, (i1 + i2) / 2
    valid = p > 0
    safe = np.where(valid, p, 1.0)
    rel = np.where(valid, np.abs(i - p) / safe, np.nan)
    noise = np.where(valid, np.abs((i1 - p1) - (i2 - p2)) / 2 / safe, np.nan)
    independent = np.where(valid, np.abs(i1 - p2) / safe, np.nan)
    own = i > 0
    ibl_noise = np.abs(i1 - i2)[own] / 2 / i[own]
    pbr_noise = np.abs(p1 - p2)[valid] / 2 / p[valid]
    interior = valid & ~window
    seen = valid & window
    figures = {
        "mean_error": float(np.nanmean(rel)),
        "mean_error_interior": float(np.nanmean(rel[interior])),
        "mean_error_window": float(np.nanmean(rel[seen])) if seen.any() else None,
        "noise_floor": float(np.nanmean(noise)),
        "noise_floor_interior": float(np.nanmean(noise[interior])),
        "median_error": float(np.nanmedian(rel)),
        "p95_error": float(np.nanpercentile(rel, 95)),
        "mean_error_independent_seeds": float(np.nanmean(independent)),
        "ibl_self_noise": float(ibl_noise.mean()), "pbr_self_noise": float(pbr_noise.mean()),
        "mean_luminance_ratio": float(i[interior].mean() / p[interior].mean() - 1),
        "mean_luminance_pbr_cd_m2": float(p.mean()),
        "mean_luminance_ibl_cd_m2": float(i.mean()),
        "pixels": int(valid.sum()), "window_pixels": int(seen.sum()),
    }
    return figures, p, i, rel


def _self_noise(halves):
    """|I1 - I2| / 2 / I per pixel [1] (NaN where I = 0)."""
    a, b = halves
    mean = (a + b) / 2
    return np.where(mean > 0, np.abs(a - b) / 2 / np.where(mean > 0, mean, 1), np.nan)


def compare_grids(pbr_lux, ibl_lux):
    """Workplane figures: means [lx], ratio, MARD, max, correlations, noise (two seeds)."""
    p = np.mean(pbr_lux, axis=0)
    i = np.mean(ibl_lux, axis=0)
    rel = np.abs(i - p) / p
    noise = np.abs((ibl_lux[0] - pbr_lux[0]) - (ibl_lux[1] - pbr_lux[1])) / 2 / p
    return {"mean_pbr_lux": float(p.mean()), "mean_ibl_lux": float(i.mean()),
            "mean_ratio": float(i.mean() / p.mean() - 1), "mard": float(rel.mean()),
            "max_abs_rel": float(rel.max()), "correlation": float(np.corrcoef(p, i)[0, 1]),
            "correlation_log": float(np.corrcoef(np.log(p), np.log(i))[0, 1]),
            "noise_floor": float(noise.mean()),
            "ibl_self_noise": float(np.mean(np.abs(ibl_lux[0] - ibl_lux[1]) / 2 / i)),
            "pbr_self_noise": float(np.mean(np.abs(pbr_lux[0] - pbr_lux[1]) / 2 / p)),
            "pbr_lux": p.tolist(), "ibl_lux": i.tolist()}


# --- figures ---------------------------------------------------------------------------------


def _save(image, path, overwrite):
    return write_png(path, image, PROVENANCE, overwrite=overwrite)


def error_picture(rel, title, value_range=ERROR_RANGE_PERCENT):
    """False colour of a relative error image [1], drawn in per cent (0 to 10 % by default)."""
    return falsecolor_image(100 * rel, log=False, value_range=value_range, steps=10,
                            title=title, unit="%")


def luminance_pictures(p, i, title_p, title_i):
    """False colour of the PBR and IBL luminance [cd/m2] on the same (PBR's) scale."""
    scale = auto_range(p, True)
    return (falsecolor_image(p, value_range=scale, title=title_p),
            falsecolor_image(i, value_range=scale, title=title_i))


def scatter_figure(pbr_lux, series, title_lines):
    """Each series (label, lux, colour, marker) against PBR per sensor, log axes, 1:1 line."""
    from PIL import Image, ImageDraw  # optional wheel (core.optional)

    im = Image.new("RGB", (720, 720), "white")
    draw = ImageDraw.Draw(im)
    lim = log_limits(np.concatenate([pbr_lux] + [s[1] for s in series]))
    axes = Axes(draw, (100, 110, 690, 640), lim, lim, True, True)
    axes.frame("PBR illuminance [lx]", "IBL illuminance [lx]")
    axes.line(np.array(lim), np.array(lim), (120, 120, 120))
    draw_title(draw, title_lines)
    for k, (label, values, colour, marker) in enumerate(series):
        axes.points(pbr_lux, values, colour, marker=marker)
        axes.legend(k, label, colour)
    return im


def sensors_figure(pbr_lux, series, title_lines):
    """Per-sensor illuminance of each technique (log) and each series' deviation from PBR."""
    from PIL import Image, ImageDraw  # optional wheel (core.optional)

    im = Image.new("RGB", (1400, 720), "white")
    draw = ImageDraw.Draw(im)
    draw_title(draw, title_lines)
    index = np.arange(1, len(pbr_lux) + 1)
    values = np.concatenate([pbr_lux] + [s[1] for s in series])
    left = Axes(draw, (90, 150, 660, 650), (0, len(pbr_lux) + 1), log_limits(values),
                 False, True)
    left.frame("sensor (x-major order)", "illuminance [lx]")
    left.line(index, pbr_lux, (0, 0, 0), 2)
    left.points(index, pbr_lux, (0, 0, 0), radius=2.5, marker="s")
    left.legend(0, "PBR (sky model + sun lamp)", (0, 0, 0), above=True)
    deviations = [100 * (s[1] / pbr_lux - 1) for s in series]
    span = max(2.0, float(np.max(np.abs(np.concatenate(deviations)))) * 1.1)
    right = Axes(draw, (800, 150, 1370, 650), (0, len(pbr_lux) + 1), (-span, span))
    right.frame("sensor (x-major order)", "IBL / PBR - 1 [%]")
    right.line(np.array([0, len(pbr_lux) + 1]), np.zeros(2), (120, 120, 120))
    for k, ((label, vals, colour, marker), dev) in enumerate(zip(series, deviations)):
        left.line(index, vals, colour, 1)
        left.points(index, vals, colour, radius=3, marker=marker)
        left.legend(k + 1, label, colour, above=True)
        right.line(index, dev, colour, 1)
        right.points(index, dev, colour, radius=3, marker=marker)
        right.legend(k + 1, label, colour, above=True)
    return im


# --- the run ---------------------------------------------------------------------------------


def _pct(x):
    return f"{100 * x:.2f} %"


def march_sky(scene, sky, window, settings, out, overwrite, results):
    """Render one March 21 sky in every variant; figures, Fig. 8 pictures, Fig. 10 pictures."""
    t0 = time.perf_counter()
    sky_picture, ground_picture, summary = write_pictures(out, sky, MARCH, settings, overwrite)
    results["fisheyes"][f"{sky}_mar21_1500"] = summary
    variants = ("pbr", "ibl", "ibl_ground_fill") + (("ibl_noext",) if sky == "clear" else ())
    specs = sky_specs(sky, sky_picture, ground_picture)
    lights = lightings(specs, MARCH, settings, variants)
    results["seconds"][f"{sky}_pictures_and_imports"] = round(time.perf_counter() - t0, 2)
    done = {}
    for variant in variants:
        results["lamps"][f"{sky}_mar21_1500_{variant}"] = lamps_summary(lights[variant])
        done[variant] = render_variant(scene, lights[variant],
                                       Path(out) / "renders" / f"mar21_1500_{sky}_{variant}",
                                       settings, overwrite=overwrite, label=f"{sky} {variant}")
        results["seconds"][f"{sky}_{variant}"] = round(sum(done[variant]["seconds"]), 2)
    compared = {}
    for variant in variants[1:]:
        figures, p, i, rel = compare_images(done["pbr"], done[variant], window)
        figures["grid"] = compare_grids(done["pbr"]["lux"], done[variant]["lux"])
        figures["spec"] = specs[variant]
        compared[variant] = (figures, p, i, rel)
    figures, p, i, rel = compared["ibl"]
    figures["pbr_spec"] = specs["pbr"]
    figures["ground_fill"] = compared["ibl_ground_fill"][0]
    label = f"{sky} (gensky {SKIES[sky]}), March 21 15:00"
    gf = figures["ground_fill"]
    pictures = luminance_pictures(p, i, f"PBR, {label}", f"IBL, {label}") + (
        error_picture(rel, f"|IBL - PBR| / PBR, {sky}: mean {_pct(figures['mean_error'])} "
                           f"(noise floor {_pct(figures['noise_floor'])})"),
        error_picture(compared["ibl_ground_fill"][3],
                      f"uniform ground fill, {sky}: mean {_pct(gf['mean_error'])} (noise floor "
                      f"{_pct(gf['noise_floor'])})"))
    for name, picture in zip(("pbr", "ibl", "error", "error_ground_fill"), pictures):
        _save(picture, Path(out) / f"fig8_{sky}_{name}.png", overwrite)
    fig10 = None
    if "ibl_noext" in compared:
        nx, _, _, rel_n = compared["ibl_noext"]
        figures["no_extraction"] = nx
        fig10 = [error_picture(rel, f"IBL, sources extracted: mean {_pct(figures['mean_error'])}"
                                    f", noise floor {_pct(figures['noise_floor'])}"),
                 error_picture(rel_n, f"IBL, no extraction: mean {_pct(nx['mean_error'])}, "
                                      f"noise floor {_pct(nx['noise_floor'])}")]
        # the pictures' own noise, |I1 - I2| / 2 / I, with and without extraction
        fig10 += [error_picture(_self_noise(done[v]["luminance"]),
                                f"own noise, {name}: mean {_pct(f['ibl_self_noise'])}",
                                NOISE_RANGE_PERCENT)
                  for v, name, f in (("ibl", "extracted", figures),
                                     ("ibl_noext", "no extraction", nx))]
    return figures, pictures, fig10


def june_grid(scene, settings, out, overwrite, results, log):
    """The June 21 14:00 clear-sky workplane in every variant; Fig. 9 and Fig. 10's plots."""
    t0 = time.perf_counter()
    sky_picture, ground_picture, summary = write_pictures(out, "clear", JUNE, settings,
                                                          overwrite)
    results["fisheyes"]["clear_jun21_1400"] = summary
    specs = sky_specs("clear", sky_picture, ground_picture)
    grids = {}
    for variant, lighting in lightings(specs, JUNE, settings, tuple(specs)).items():
        results["lamps"][f"clear_jun21_1400_{variant}"] = lamps_summary(lighting)
        grids[variant] = render_variant(
            scene, lighting, Path(out) / "renders" / f"jun21_1400_clear_{variant}", settings,
            images=False, overwrite=overwrite, label=f"june clear {variant}")["lux"]
    results["seconds"]["june_grid"] = round(time.perf_counter() - t0, 2)
    june = {v: compare_grids(grids["pbr"], grids[v]) for v in specs if v != "pbr"}
    for v in june:
        june[v]["spec"] = specs[v]
    results["june21_1400_clear_grid"] = june
    ext, nox = june["ibl"], june["ibl_noext"]
    pbr_lux = np.asarray(ext["pbr_lux"])
    _save(scatter_figure(pbr_lux, [("IBL, sources extracted", np.asarray(ext["ibl_lux"]),
                                    (30, 90, 220), "o")],
                         ["Fig. 9: workplane (64 sensors), June 21 14:00, clear sky (gensky +s)",
                          f"r = {ext['correlation']:.6f} (of the logarithms "
                          f"{ext['correlation_log']:.6f}), MARD {_pct(ext['mard'])}, "
                          f"mean IBL / PBR - 1 = {_pct(ext['mean_ratio'])}",
                          f"{settings.sensor_samples} samples per sensor"]),
          Path(out) / "fig9_scatter.png", overwrite)
    _save(sensors_figure(pbr_lux, [
        ("IBL, sources extracted", np.asarray(ext["ibl_lux"]), (30, 90, 220), "o"),
        ("IBL, no extraction", np.asarray(nox["ibl_lux"]), (220, 40, 40), "s")],
        ["Fig. 10: workplane, June 21 14:00, clear sky, equal samples "
         f"({settings.sensor_samples} per sensor)",
         f"extracted: MARD {_pct(ext['mard'])}, r {ext['correlation']:.5f}, own noise "
         f"{_pct(ext['ibl_self_noise'])};   no extraction: MARD {_pct(nox['mard'])}, "
         f"r {nox['correlation']:.5f}, own noise {_pct(nox['ibl_self_noise'])}"]),
        Path(out) / "fig10_sensors.png", overwrite)
    log(f"June 21 grid: r = {ext['correlation']:.5f}, MARD {_pct(ext['mard'])}, mean "
        f"{_pct(ext['mean_ratio'])}; without extraction r = {nox['correlation']:.5f}, MARD "
        f"{_pct(nox['mard'])}; own noise {_pct(nox['ibl_self_noise'])} without extraction, "
        f"{_pct(ext['ibl_self_noise'])} with, PBR {_pct(ext['pbr_self_noise'])}", flush=True)
    return ext, nox


def run_validation(out, settings=None, overwrite=False, log=print):
    """Run the whole validation into ``out``; return the results (also ``validate_ibl.json``)."""
    settings = settings or Settings()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    results = {"settings": asdict(settings), "seeds": list(SEEDS),
               "ibl_options": IBL_OPTIONS, "metric": METRICS, "paper": PAPER, "goal": GOAL,
               "march21_1500": {}, "lamps": {}, "fisheyes": {}, "seconds": {}}
    scene = open_office()
    t0 = time.perf_counter()
    window = window_mask(scene, *settings.resolution)
    results["seconds"]["window_mask"] = round(time.perf_counter() - t0, 2)
    fig8_columns, fig10_pictures = [], None

    for sky in settings.skies:
        figures, pictures, fig10 = march_sky(scene, sky, window, settings, out, overwrite,
                                             results)
        results["march21_1500"][sky] = figures
        fig8_columns.append(pictures)
        fig10_pictures = fig10 or fig10_pictures
        gf = figures["ground_fill"]
        log(f"{sky:13s} mean error {_pct(figures['mean_error'])} (interior "
            f"{_pct(figures['mean_error_interior'])}, window "
            f"{_pct(figures['mean_error_window'] or 0.0)}; noise floor "
            f"{_pct(figures['noise_floor'])}); workplane mean "
            f"{_pct(figures['grid']['mean_ratio'])}, MARD {_pct(figures['grid']['mard'])}",
            flush=True)
        log(f"{'':13s} with the uniform ground fill: mean error {_pct(gf['mean_error'])} "
            f"(noise floor {_pct(gf['noise_floor'])}); workplane mean "
            f"{_pct(gf['grid']['mean_ratio'])}", flush=True)
        if "no_extraction" in figures:
            nx = figures["no_extraction"]
            log(f"{'':13s} without extraction: mean error {_pct(nx['mean_error'])} (noise floor "
                f"{_pct(nx['noise_floor'])}); workplane mean {_pct(nx['grid']['mean_ratio'])}, "
                f"MARD {_pct(nx['grid']['mard'])}; own pixel noise {_pct(nx['ibl_self_noise'])} "
                f"(with extraction {_pct(figures['ibl_self_noise'])}, PBR "
                f"{_pct(figures['pbr_self_noise'])})", flush=True)

    if fig8_columns:
        rows = [[column[r] for column in fig8_columns] for r in range(4)]
        _save(tile(rows, "Fig. 8, March 21 15:00, Seattle (" + ", ".join(settings.skies) + "): "
                         "PBR; IBL; |IBL - PBR| / PBR; the same for IBL with a uniform ground "
                         f"fill ({settings.samples} samples per pixel)"),
              out / "fig8.png", overwrite)
    if fig10_pictures:
        _save(tile([fig10_pictures[:2], fig10_pictures[2:]],
                   "Fig. 10: March 21 15:00 clear sky at equal samples ("
                   f"{settings.samples} per pixel): |IBL - PBR| / PBR (top), own noise (bottom)"),
              out / "fig10_error_images.png", overwrite)

    ext, nox = june_grid(scene, settings, out, overwrite, results, log)

    march = results["march21_1500"]
    results["goal_met"] = {
        "mean_error": bool(march) and all(m["mean_error"] <= GOAL["mean_error_max"]
                                          for m in march.values()),
        "correlation": ext["correlation"] >= GOAL["correlation_min"]}
    results["seconds"]["total"] = round(time.perf_counter() - started, 1)
    write_json(out / "validate_ibl.json", results, overwrite=overwrite, provenance=PROVENANCE)
    log(f"goal (mean error <= 2 % on every sky, r >= 0.995): {results['goal_met']}; "
        f"{results['seconds']['total']:.0f} s; figures and validate_ibl.json in {out}")
    return results


#: What each figure in validate_ibl.json means (also written into it).
METRICS = {
    "mean_error": "mean over pixels of |I - P| / P; I, P: means of the renders of the two seeds "
                  "(the same seeds for PBR and IBL: common random numbers)",
    "mean_error_interior": "mean_error without the pixels that see the sky through the window",
    "mean_error_window": "mean_error over the pixels that see the sky through the window",
    "noise_floor": "mean over pixels of |(I1 - P1) - (I2 - P2)| / 2 / P: the comparison's noise",
    "mean_error_independent_seeds": "mean of |I1 - P2| / P: renders of different seeds at half "
                                    "the samples each (noise-dominated)",
    "mean_luminance_ratio": "mean(I) / mean(P) - 1 over the interior pixels",
    "ibl_self_noise": "mean over pixels of |I1 - I2| / 2 / I: the IBL picture's own noise "
                      "(pbr_self_noise: the same of PBR)",
    "grid.mard": "mean over the 64 workplane sensors of |I - P| / P",
    "grid.noise_floor": "mean over the sensors of |(I1 - P1) - (I2 - P2)| / 2 / P",
    "grid.ibl_self_noise": "mean of |I1 - I2| / 2 / I: the IBL grid's own noise",
}


def _resolution(text):
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"resolution {text!r} is not WIDTHxHEIGHT") from None
    return width, height


def main(argv=None):
    defaults = Settings()
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "validate_ibl")
    parser.add_argument("--samples", type=int, default=defaults.samples,
                        help="camera samples per pixel of each variant (over two seeds)")
    parser.add_argument("--resolution", type=_resolution, default=defaults.resolution,
                        help="camera image WIDTHxHEIGHT [px]")
    parser.add_argument("--sensor-samples", type=int, default=defaults.sensor_samples,
                        help="samples per workplane sensor of each variant (over two seeds)")
    parser.add_argument("--fisheye-width", type=int, default=defaults.fisheye_width,
                        help="fisheye sky picture side [px]")
    parser.add_argument("--texture-width", type=int, default=defaults.texture_width,
                        help="world texture width [texels]")
    parser.add_argument("--skies", default=",".join(defaults.skies),
                        help="March 21 skies: comma-separated subset of " + ",".join(SKIES))
    parser.add_argument("--overwrite", action="store_true", help="replace earlier outputs")
    args = parser.parse_args(argv)
    skies = tuple(s.strip() for s in args.skies.split(",") if s.strip())
    unknown = [s for s in skies if s not in SKIES]
    if unknown:
        parser.error(f"unknown sky {unknown[0]!r}; choose from {', '.join(SKIES)}")
    settings = Settings(args.samples, tuple(args.resolution), args.sensor_samples,
                        args.fisheye_width, args.texture_width, skies)

    try:
        results = run_validation(args.out, settings, overwrite=args.overwrite)
    except SkylightError as err:   # e.g. earlier outputs without --overwrite: one line, status 2
        print(f"validate_ibl: error: {err}", file=sys.stderr)
        return 2
    met = results["goal_met"]
    return 0 if met["mean_error"] and met["correlation"] else 1


if __name__ == "__main__":
    sys.exit(main())
