"""HDR merge of a 10-frame bracket at the EOS 5D's 12.8 Mpixel (4368 x 2912), against OpenCV.

Synthetic 8-bit JPEG frames (EXIF exposure) of a smooth sky-like radiance map through a gamma
response are written to a temporary folder. Measured in the same run, each in a fresh process:

- skylight: ``merge_bracket`` streaming from the files (read, fold in, drop, frame by frame),
  with the known response; wall time, peak traced numpy memory (tracemalloc) and peak RSS;
- OpenCV: ``cv2.imread`` of all frames + ``MergeDebevec`` with the same response.

Goals: skylight no slower than OpenCV (ratio >= 1) and peak memory under three full-resolution
float32 RGB images (3 * 4368 * 2912 * 3 * 4 bytes = 458 MB).
"""

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

WIDTH, HEIGHT, FRAMES = 4368, 2912, 10
LIMIT_BYTES = 3 * WIDTH * HEIGHT * 3 * 4


def _response_codes(x):
    return np.clip(np.round(255.0 * np.clip(x, 0.0, 1.0) ** (1 / 2.2)), 0, 255).astype(np.uint8)


def _log_response():
    z = np.arange(256) / 255.0
    g = np.log(np.maximum(z, 0.5 / 255) ** 2.2)
    return np.stack([g, g, g], axis=1)


def _radiance(rows, cols):
    """The synthetic scene's radiance at picture rows/columns (green channel) [relative]."""
    xs = np.linspace(0.0, 1.0, WIDTH, dtype=np.float32)[cols][None, :]
    ys = np.linspace(0.0, 1.0, HEIGHT, dtype=np.float32)[rows][:, None]
    return 10.0 ** (-1.0 + 5.0 * xs + 0.5 * np.sin(ys * 12.0) * np.cos(xs * 9.0))


def _times():
    return [2.0 ** k / 4000.0 for k in range(0, 2 * FRAMES, 2)][:FRAMES]


def make_frames(folder):
    """Write the 10 synthetic JPEG frames (1/4000 s .. 65 s in 2-stop steps, f/5.6, ISO 100)."""
    import OpenImageIO as oiio

    rng = np.random.default_rng(0)
    paths = []
    for j, t in enumerate(_times()):
        codes = np.empty((HEIGHT, WIDTH, 3), dtype=np.uint8)
        for r0 in range(0, HEIGHT, 512):
            e = _radiance(slice(r0, r0 + 512), slice(None))
            for c, k in enumerate((0.8, 1.0, 1.3)):
                x = e * (k * t)
                x = x * (1.0 + 0.01 * rng.standard_normal(x.shape, dtype=np.float32))
                codes[r0:r0 + 512, :, c] = _response_codes(x)
        path = Path(folder) / f"frame_{j:02d}.jpg"
        spec = oiio.ImageSpec(WIDTH, HEIGHT, 3, "uint8")
        spec.attribute("ExposureTime", float(t))
        spec.attribute("FNumber", 5.6)
        spec.attribute("Exif:PhotographicSensitivity", 100)
        spec.attribute("Compression", "jpeg:95")
        out = oiio.ImageOutput.create(str(path))
        out.open(str(path), spec)
        out.write_image(codes)
        out.close()
        paths.append(str(path))
    return paths


def _worker_skylight(paths, trace):
    import tracemalloc

    from skylight_addon.core.hdr.frames import load_bracket
    from skylight_addon.core.hdr.merge import merge_bracket
    from skylight_addon.core.hdr.response import ResponseCurve

    response = ResponseCurve(_log_response(), "gamma 2.2")
    if trace:
        tracemalloc.start()
    start = time.perf_counter()
    bracket = load_bracket(paths)
    result = merge_bracket(bracket, response, deghost=True)
    elapsed = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1] if trace else None
    return {"seconds": elapsed, "traced_peak_bytes": peak,
            "sample": result.rgb[::97, ::97, 1].ravel().tolist()}


def _worker_opencv(paths):
    import cv2

    crf = np.exp(_log_response()[:, ::-1]).astype(np.float32).reshape(256, 1, 3)
    start = time.perf_counter()
    imgs = [cv2.imread(p) for p in paths]
    times = np.array(_times(), np.float32)
    hdr = cv2.createMergeDebevec().process(imgs, times * 100 / 100 / 5.6 ** 2, crf)
    elapsed = time.perf_counter() - start
    return {"seconds": elapsed, "sample": hdr[::97, ::97, 1].ravel().tolist()}


def _run_worker(kind, paths, trace=False):
    code = ("import json, resource, sys; sys.path.insert(0, %r); import benchmarks.bench_hdr as b; "
            "r = b._worker_%s(%r%s); r['max_rss_bytes'] = resource.getrusage(resource.RUSAGE_SELF)"
            ".ru_maxrss * 1024; print(json.dumps(r))") % (
        str(Path(__file__).resolve().parent.parent), kind, paths, ", %r" % trace if kind == "skylight" else "")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _baseline_rss():
    code = ("import resource, numpy, OpenImageIO, cv2, scipy.sparse; "
            "import skylight_addon.core.hdr.merge; "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=str(Path(__file__).resolve().parent.parent))
    return int(out.stdout.strip())


def main():
    from benchmarks.common import report

    with tempfile.TemporaryDirectory(prefix="skylight-bench-hdr-") as folder:
        start = time.perf_counter()
        paths = make_frames(folder)
        print(f"made {FRAMES} frames {WIDTH}x{HEIGHT} in {time.perf_counter() - start:.1f} s", flush=True)
        best_sky, best_cv = None, None
        for _ in range(2):
            sky = _run_worker("skylight", paths)
            cv = _run_worker("opencv", paths)
            best_sky = sky if best_sky is None or sky["seconds"] < best_sky["seconds"] else best_sky
            best_cv = cv if best_cv is None or cv["seconds"] < best_cv["seconds"] else best_cv
        report(f"merge {FRAMES} x {WIDTH}x{HEIGHT} 8-bit JPEG (read + merge)", best_sky["seconds"],
               "OpenCV imread+MergeDebevec", best_cv["seconds"])
        traced = _run_worker("skylight", paths, trace=True)
        base = _baseline_rss()
        mb = 1e6
        print(f"skylight peak memory: traced numpy {traced['traced_peak_bytes'] / mb:.0f} MB, "
              f"RSS {best_sky['max_rss_bytes'] / mb:.0f} MB ({(best_sky['max_rss_bytes'] - base) / mb:.0f} MB "
              f"above the {base / mb:.0f} MB of the loaded libraries); "
              f"goal < {LIMIT_BYTES / mb:.0f} MB (3 float32 RGB images); OpenCV RSS "
              f"{best_cv['max_rss_bytes'] / mb:.0f} MB", flush=True)
        a, b = np.array(best_sky["sample"]), np.array(best_cv["sample"])
        e = _radiance(slice(None, None, 97), slice(None, None, 97)).ravel()
        x = e[:, None] * np.array(_times())[None, :]
        covered = np.any((x > 0.02) & (x < 0.9), axis=1)
        truth = e * 5.6 ** 2  # x / H with H = t * ISO / 100 / N^2
        for label, v in (("skylight", a), ("OpenCV", b)):
            err = np.abs(v[covered] / truth[covered] - 1.0)
            print(f"accuracy against the synthetic truth ({covered.sum()} sampled pixels, green): "
                  f"{label} median {np.median(err):.4f}, 95th percentile {np.percentile(err, 95):.4f}")


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    os.chdir(Path(__file__).resolve().parent.parent)
    main()
