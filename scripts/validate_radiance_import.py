"""Validate the Radiance import and its materials against rtrace on hand-made multi-file rooms.

    python scripts/validate_radiance_import.py [--samples 8192] [--ad 4096] [--seeds 0,1,2]
        [--out out/validate_radiance_import.json] [--overwrite]

Each room of ``scripts/validation/rooms.py`` (``glass_metal``: Radiance glass, metal fins from an
``!xform -a`` array, a metal shelf, plastic; ``trans_mirror``: a diffusing trans window, a rough
metal shelf, a mirror) is imported by skylight from its .rad files and rendered under its
gensky-compatible sky (an oblique clear sky with sun, and an overcast one), and rtrace runs on
the original files (oconv runs the !xform lines) under gensky's sky. Per case and seed: the
grid means, their ratio, the MARD, and per sensor the difference from rtrace's reading scaled by
that ratio, over the combined noise.
"""

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from scripts.validation.rooms import CASES, SKIES, compare_case  # noqa: E402
from skylight_addon.core.atomic import check_writable, write_json  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description="skylight's Radiance import vs rtrace")
    parser.add_argument("--samples", type=int, default=8192, help="skylight samples per sensor")
    parser.add_argument("--ad", type=int, default=4096, help="rtrace ambient divisions")
    parser.add_argument("--seeds", default="0,1,2", help="skylight seeds, comma-separated")
    parser.add_argument("--out", help="write all figures as JSON here")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    args = parser.parse_args(argv)
    if args.out:
        check_writable(args.out, args.overwrite)
    results = []
    print(f"{'case':13s} {'sky':10s} {'seed':>4s} {'ratio':>7s} {'MARD':>6s} {'|z|max':>6s} "
          f"{'<=2 sigma':>9s} {'skylight':>9s} {'Radiance':>9s}  [lx, grid means]")
    for case in CASES:
        for sky in SKIES:
            for seed in (int(s) for s in args.seeds.split(",")):
                with tempfile.TemporaryDirectory() as folder:
                    r = compare_case(folder, case, sky, args.samples, args.ad, seeds=(seed,))
                results.append(r)
                print(f"{case:13s} {sky:10s} {seed:4d} {r['mean_ratio']:7.4f} "
                      f"{100 * r['mard']:5.1f}% {r['max_abs_z']:6.2f} "
                      f"{100 * r['share_within_2_sigma']:8.0f}% {r['skylight_mean_lux']:9.1f} "
                      f"{r['radiance_mean_lux']:9.1f}", flush=True)
    worst = max(abs(r["mean_ratio"] - 1) for r in results)
    print(f"worst grid-mean difference {100 * worst:.2f} % (goal <= 2 %)")
    if args.out:
        write_json(args.out, {"cases": results}, overwrite=args.overwrite)
    return 0 if worst <= 0.02 else 1


if __name__ == "__main__":
    sys.exit(main())
