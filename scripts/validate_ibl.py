"""The seed paper's theoretical validation (its section 3.1, Fig. 8-10), with skylight.

    python scripts/validate_ibl.py [--quick] [--samples 256] [--resolution 160x120]
        [--fisheye 1024] [--sensor-samples 4096] [--out out/validate_ibl]

The sample office (``sample_blends/office.blend``) is rendered with Cycles

(a) PBR: under skylight's gensky-compatible sky (``gensky:+s``, ``+i``, ``-c``) with its sun
    lamp, Seattle (47.6 N, 122.3 W) on March 21 at 15:00 standard time;
(b) IBL: under a 180-degree fisheye HDR of the same sky made by skylight (``skylight sky
    --format fisheye``: footprint-mean pixels, the sun disk in it) and imported with its
    concentrated sources extracted (``hdr:`` sky spec);
(c) the per-pixel relative error |IBL - PBR| / PBR as a false-colour PNG and its mean per sky
    (the paper: 6.8, 8.8 and 1.3 %; goal: at most 2 %);
(d) the June 21 14:00 clear-sky workplane grid, PBR against IBL: a scatter plot and the
    correlation (the paper: at least 0.97; goal: at least 0.995);
(e) IBL without source extraction against IBL with it at equal samples (Fig. 10): their mean
    errors against PBR and the pixel noise (the error's spread between two seeds).

Extraction here takes sources above 10^6 cd/m2 (the sun's disk; the 2-percentile default groups
the circumsolar sky into a 5-degree source whose lamp would blur the sun's shadows); both the
PBR and the IBL renders use the same seed and samples. Figures go to PNGs, numbers to
``results.json`` in the output folder.
"""

import argparse
import datetime as dt
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

BLEND = ROOT / "sample_blends" / "office.blend"
TZ = dt.timezone(dt.timedelta(hours=-8))
MARCH = dt.datetime(2026, 3, 21, 15, 0, tzinfo=TZ)
JUNE = dt.datetime(2026, 6, 21, 14, 0, tzinfo=TZ)
SKIES = {"clear": "+s", "intermediate": "+i", "overcast": "-c"}
PAPER_MEAN_ERROR = {"clear": 0.068, "intermediate": 0.088, "overcast": 0.013}
SOURCE_THRESHOLD_CD_M2 = 1e6


def _render(spec, when, out, samples, resolution, sensor_samples, seed, images=True):
    """Render the office under ``spec``: (luminance image [cd/m2] or None, workplane lux)."""
    import bpy

    from skylight_addon.blender.render_job import render_scene
    from skylight_addon.core.imageio import read_exr
    from skylight_addon.core.site import Site

    bpy.ops.wm.open_mainfile(filepath=str(BLEND))
    render_scene(bpy.context.scene, out, sky=spec, site=Site(47.6, -122.3), when=when,
                 samples=samples, sensor_samples=sensor_samples, resolution=resolution,
                 seed=seed, images=images, sensor_objects=["workplane"], overwrite=True)
    lux = np.loadtxt(Path(out) / "illuminance.csv", delimiter=",", skiprows=1, ndmin=2)[:, 6]
    lum = read_exr(Path(out) / "luminance.exr")[0]["Y"] if images else None
    return lum, lux


def _fisheye(folder, sky, when, width):
    from skylight_addon.core.ibl.fisheye_sky import write_sky_fisheye
    from skylight_addon.core.site import Site

    path = Path(folder) / f"{sky}.hdr"
    summary = write_sky_fisheye(path, f"gensky:{SKIES[sky]}", Site(47.6, -122.3), when,
                                width=width, overwrite=True)
    return path, summary


def mean_relative_error(test, reference, floor_fraction=1e-3):
    """Mean of |test - reference| / reference over pixels brighter than a floor [1]."""
    ref = np.asarray(reference, dtype=np.float64)
    ok = ref > floor_fraction * np.median(ref[ref > 0])
    return float(np.mean(np.abs(np.asarray(test)[ok] - ref[ok]) / ref[ok]))


def _error_png(path, test, reference, title):
    from skylight_addon.core.atomic import atomic_path
    from skylight_addon.core.outputs.falsecolor import falsecolor_image

    ref = np.asarray(reference, dtype=np.float64)
    err = np.where(ref > 0, 100 * np.abs(test - ref) / np.where(ref > 0, ref, 1), np.nan)
    picture = falsecolor_image(np.minimum(err, 20.0), log=False, value_range=(0.0, 20.0),
                               title=title, unit="%")
    with atomic_path(path, True) as tmp:
        picture.save(tmp, format="PNG")


def _scatter_png(path, x, y, title):
    from PIL import Image, ImageDraw

    size, pad = 420, 50
    img = Image.new("RGB", (size, size), "white")
    draw = ImageDraw.Draw(img)
    hi = float(max(np.max(x), np.max(y))) * 1.05
    lo = 0.0

    def xy(a, b):
        return (pad + (a - lo) / (hi - lo) * (size - 2 * pad),
                size - pad - (b - lo) / (hi - lo) * (size - 2 * pad))

    draw.rectangle([pad, pad, size - pad, size - pad], outline="black")
    draw.line([xy(lo, lo), xy(hi, hi)], fill=(150, 150, 150))
    for a, b in zip(x, y):
        cx, cy = xy(a, b)
        draw.ellipse([cx - 3, cy - 3, cx + 3, cy + 3], outline=(200, 0, 0))
    draw.text((pad, 10), title, fill="black")
    draw.text((pad, size - pad + 8), f"PBR [lx] (0 .. {hi:.0f})", fill="black")
    draw.text((5, pad - 14), "IBL [lx]", fill="black")
    from skylight_addon.core.atomic import atomic_path

    with atomic_path(path, True) as tmp:
        img.save(tmp, format="PNG")


def run(out, samples=256, resolution=(160, 120), fisheye=1024, sensor_samples=4096, seed=0,
        skies=tuple(SKIES)):
    """Run (a)-(e); write PNGs and results.json into ``out``; return the results dict."""
    from skylight_addon.core.atomic import write_json

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results = {"settings": {"samples": samples, "resolution": list(resolution),
                            "fisheye_width": fisheye, "sensor_samples": sensor_samples,
                            "seed": seed, "source_threshold_cd_m2": SOURCE_THRESHOLD_CD_M2},
               "march21_1500": {}, "paper_mean_error": PAPER_MEAN_ERROR}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for sky in skies:
            t0 = time.time()
            fish, fsum = _fisheye(tmp, sky, MARCH, fisheye)
            pbr, pbr_lux = _render(f"gensky:{SKIES[sky]}", MARCH, tmp / f"pbr_{sky}", samples,
                                   resolution, sensor_samples, seed)
            ibl_spec = f"hdr:{fish},threshold={SOURCE_THRESHOLD_CD_M2:g}"
            ibl, ibl_lux = _render(ibl_spec, MARCH, tmp / f"ibl_{sky}", samples, resolution,
                                   sensor_samples, seed)
            err = mean_relative_error(ibl, pbr)
            _error_png(out / f"error_{sky}_mar21.png", ibl, pbr,
                       f"|IBL - PBR| / PBR, {sky}, Mar 21 15:00: mean {100 * err:.2f} %")
            results["march21_1500"][sky] = {
                "mean_pixel_error": err, "workplane_mean_pbr_lux": float(pbr_lux.mean()),
                "workplane_mean_ibl_lux": float(ibl_lux.mean()),
                "workplane_mard": float(np.mean(np.abs(ibl_lux - pbr_lux) / pbr_lux)),
                "fisheye_vs_sky_horizontal": fsum["relative_difference"],
                "seconds": round(time.time() - t0, 1)}
            print(f"(c) {sky:12s} mean pixel error {100 * err:5.2f} % (paper "
                  f"{100 * PAPER_MEAN_ERROR[sky]:.1f} %), workplane PBR "
                  f"{pbr_lux.mean():8.1f} lx, IBL {ibl_lux.mean():8.1f} lx", flush=True)
            if sky == "clear":
                # (e) the same picture without extraction, same samples; and a second seed of
                # both for the noise
                noext, _ = _render(f"hdr:{fish},extract=0", MARCH, tmp / "noext", samples,
                                   resolution, sensor_samples, seed)
                noext2, _ = _render(f"hdr:{fish},extract=0", MARCH, tmp / "noext2", samples,
                                    resolution, sensor_samples, seed + 1)
                ibl2, _ = _render(ibl_spec, MARCH, tmp / "ibl2", samples, resolution,
                                  sensor_samples, seed + 1)
                e_no = mean_relative_error(noext, pbr)
                _error_png(out / "error_clear_no_extraction.png", noext, pbr,
                           f"IBL without extraction vs PBR: mean {100 * e_no:.2f} %")
                results["extraction"] = {
                    "mean_error_with_extraction": err, "mean_error_without_extraction": e_no,
                    "noise_with_extraction": mean_relative_error(ibl2, ibl),
                    "noise_without_extraction": mean_relative_error(noext2, noext)}
                print(f"(e) clear: error vs PBR with extraction {100 * err:.2f} %, without "
                      f"{100 * e_no:.2f} %; seed-to-seed noise with "
                      f"{100 * results['extraction']['noise_with_extraction']:.2f} %, without "
                      f"{100 * results['extraction']['noise_without_extraction']:.2f} %",
                      flush=True)
        # (d) June 21 14:00 clear-sky workplane grid
        fish, _ = _fisheye(tmp, "clear", JUNE, fisheye)
        _, pbr_lux = _render("gensky:+s", JUNE, tmp / "pbr_june", 1, resolution, sensor_samples,
                             seed, images=False)
        _, ibl_lux = _render(f"hdr:{fish},threshold={SOURCE_THRESHOLD_CD_M2:g}", JUNE,
                             tmp / "ibl_june", 1, resolution, sensor_samples, seed, images=False)
        corr = float(np.corrcoef(pbr_lux, ibl_lux)[0, 1])
        _scatter_png(out / "workplane_jun21_scatter.png", pbr_lux, ibl_lux,
                     f"Jun 21 14:00 clear: workplane IBL vs PBR, r = {corr:.4f}")
        results["june21_1400_workplane"] = {
            "correlation": corr, "pbr_lux": pbr_lux.tolist(), "ibl_lux": ibl_lux.tolist(),
            "mard": float(np.mean(np.abs(ibl_lux - pbr_lux) / pbr_lux))}
        print(f"(d) June 21 14:00 clear workplane: correlation {corr:.5f} (paper >= 0.97, goal "
              f">= 0.995), MARD {100 * results['june21_1400_workplane']['mard']:.2f} %",
              flush=True)
    worst = max(v["mean_pixel_error"] for v in results["march21_1500"].values())
    results["goal_met"] = bool(worst <= 0.02 and corr >= 0.995)
    write_json(out / "results.json", results, overwrite=True)
    return results


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="tiny renders (CI scale)")
    parser.add_argument("--samples", type=int, default=256, help="camera samples per pixel")
    parser.add_argument("--resolution", default="160x120", help="camera image WxH [px]")
    parser.add_argument("--fisheye", type=int, default=1024, help="fisheye sky width [px]")
    parser.add_argument("--sensor-samples", type=int, default=4096, help="samples per sensor")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=str(ROOT / "out" / "validate_ibl"))
    args = parser.parse_args(argv)
    if args.quick:
        args.samples, args.resolution, args.fisheye, args.sensor_samples = 8, "48x36", 256, 256
    resolution = tuple(int(v) for v in args.resolution.lower().split("x"))
    res = run(args.out, args.samples, resolution, args.fisheye, args.sensor_samples, args.seed)
    print(json.dumps({"goal_met": res["goal_met"], "out": args.out}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
