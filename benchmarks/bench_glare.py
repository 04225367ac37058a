"""Glare indices of a calibrated fisheye: ``skylight glare`` beside Radiance's ``evalglare``.

The pictures: a room seen through a 180-degree angular fisheye (Radiance -vta, grey) with a
window of 3000 cd/m2 filling 11 % of the view and the sun, a 0.53-degree disk of 4800 lx normal
(through a fabric), in the window: 1000 x 1000 and 4000 x 4000 pixels. Both programs run with
their defaults (2000 cd/m2, merge angle 0.1 rad, peak extraction from 50 000 cd/m2), measured in
the same run, each as a user runs it:

- one picture: ``skylight glare PICTURE`` in a fresh process (start-up, reading, the exact
  per-pixel solid angles of the lens, the evaluation, the JSON line) beside ``evalglare -d``;
- a series of 4 pictures through the same lens (``skylight glare P1 P2 P3 P4``: the solid
  angles are computed once), per picture, beside evalglare's time for one;
- the evaluation alone (``core.glare.evaluate_glare`` on the pixels in memory, lens geometry
  cached, as a renderer calls it) beside evalglare's time for one picture.

Each line prints both indices (DGP, UGR) so that the ratio is read at equal results, and the
split of skylight's time (reading, solid angles, evaluation).
"""

import json
import math
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.common import best_time_s, report

SIZES = (1000, 4000)
SERIES = 4
ROOT = Path(__file__).resolve().parent.parent


def _picture(path, n):
    """Write the benchmark picture of n x n pixels (module docstring)."""
    from skylight_addon.core.fisheye import FisheyeModel, Projection, oriented
    from skylight_addon.core.imageio import write_hdr

    model = oriented(FisheyeModel(n, n, Projection("equidistant", 180)), "north")
    lum = np.full((n, n), 60.0)
    lum[int(0.2 * n):int(0.5 * n), int(0.25 * n):int(0.62 * n)] = 3000.0
    az, el = math.radians(-10.0), math.radians(25.0)
    sun = np.array([math.sin(az) * math.cos(el), math.cos(az) * math.cos(el), math.sin(el)])
    diameter = math.radians(0.533)
    row, col = (int(v) for v in model.pixel_of_directions(sun))
    pad = int(math.ceil(math.degrees(diameter) / (180.0 / n))) + 2
    sub = (np.arange(8) + 0.5) / 8
    for r in range(row - pad, row + pad + 1):
        for c in range(col - pad, col + pad + 1):
            px, py = np.meshgrid(c + sub, r + sub)
            dirs, _ = model.directions_from_coords(*model.image_coords(px, py))
            share = float(np.mean(dirs @ sun >= math.cos(diameter / 2)))
            omega = 2 * math.pi * (1 - math.cos(diameter / 2))
            lum[r, c] = lum[r, c] * (1 - share) + share * 4800.0 / omega
    lum = np.where(model.inside_mask(), lum, 0.0)
    write_hdr(path, np.repeat((lum / 179.0)[..., None], 3, axis=-1),
              ["SKYLIGHT_BENCH= glare benchmark picture"], view=model.radiance_view(),
              overwrite=True)


def _skylight(*pictures):
    start = time.perf_counter()
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), "glare",
                          *map(str, pictures)], capture_output=True, text=True, check=True)
    elapsed = time.perf_counter() - start
    return elapsed, [json.loads(line) for line in run.stdout.splitlines()
                     if line.startswith("{")]


def _evalglare(picture):
    from tests.glare_peer import evalglare_binary

    start = time.perf_counter()
    run = subprocess.run([str(evalglare_binary()), "-d", str(picture)], capture_output=True,
                         text=True, check=True)
    elapsed = time.perf_counter() - start
    line = next(ln for ln in run.stdout.splitlines() if ln.startswith("dgp,"))
    names, values = line.split(": ")
    return elapsed, dict(zip(names.split(","), map(float, values.split())))


def _split(picture):
    """skylight's time to read, to compute the lens's solid angles, to evaluate [s]."""
    from skylight_addon.core.fisheye import _local_geometry, _world_geometry, picture_model
    from skylight_addon.core.glare import evaluate_glare
    from skylight_addon.core.imageio import read_image

    start = time.perf_counter()
    image = read_image(picture)
    read = time.perf_counter() - start
    model = picture_model(image)
    _local_geometry.cache_clear()
    _world_geometry.cache_clear()
    start = time.perf_counter()
    model.geometry()
    geometry = time.perf_counter() - start
    evaluate = best_time_s(lambda: evaluate_glare(image.rgb, model), 3)
    result = evaluate_glare(image.rgb, model)
    return read, geometry, evaluate, result


def main():
    sys.path.insert(0, str(ROOT))
    with tempfile.TemporaryDirectory() as folder:
        for n in SIZES:
            picture = Path(folder) / f"room{n}.hdr"
            _picture(picture, n)
            repeat = 3 if n <= 1000 else 1
            peer = [_evalglare(picture) for _ in range(repeat)]
            ours = [_skylight(picture) for _ in range(repeat)]
            peer_s, theirs = min(t for t, _ in peer), peer[-1][1]
            ours_s, record = min(t for t, _ in ours), ours[-1][1][0]
            copies = []
            for k in range(SERIES):
                copy = Path(folder) / f"room{n}_{k}.hdr"
                shutil.copyfile(picture, copy)
                copies.append(copy)
            series_s = _skylight(*copies)[0] / SERIES
            read, geometry, evaluate, result = _split(picture)
            print(f"{n} x {n}: DGP skylight {record['dgp']:.4f} evalglare {theirs['dgp']:.4f}, "
                  f"UGR {record['ugr']:.3f} / {theirs['ugr']:.3f}, E_v {record['ev_lux']:.1f} / "
                  f"{theirs['E_v']:.1f} lx, {record['source_count']} sources", flush=True)
            print(f"{n} x {n}: skylight's split: read {read:.3f} s, exact solid angles (once per "
                  f"lens) {geometry:.3f} s, evaluation {evaluate:.3f} s", flush=True)
            report(f"glare {n}x{n}, one picture (fresh process)", ours_s, "evalglare -d", peer_s)
            report(f"glare {n}x{n}, per picture of a series of {SERIES} (same lens)", series_s,
                   "evalglare -d", peer_s)
            report(f"glare {n}x{n}, evaluation of pixels in memory (geometry cached)", evaluate,
                   "evalglare -d", peer_s)
            assert abs(result.dgp - theirs["dgp"]) < 0.005


if __name__ == "__main__":
    main()
