"""Sky texture generation: skylight's 2048 x 1024 texture next to Radiance rendering the same sky.

Goal (issue 2): under 0.2 s on one core for 2048 x 1024. skylight makes the texture of a gensky
+s sky (and of CIE sky 12) with ``sky_texture``; the peer, in the same run, is Radiance (from
the pyradiance wheel) doing the equivalent: gensky, oconv of the usual skyfunc glow scene (sky
and ground glows), and ``rpict -vta`` (angular fisheye over the whole sphere, -vh 360 -vv 360,
-ab 0) at the same pixel count (1448 x 1448 = 2.1 Mpixel, one sample per pixel).
"""

import subprocess
import tempfile
import time
from pathlib import Path

from benchmarks.common import best_time_s, report
from skylight_addon.core.sky import CIESky, GenskySky, sky_texture
from scripts.validation.radiance import gensky, oconv, radiance_env, radiance_tool, sky_scene

WIDTH = 2048
FISHEYE = 1448  # 1448^2 = 2 096 704 pixels, as 2048 x 1024 = 2 097 152
GENSKY_ARGS = ["-ang", "35", "20", "+s", "-t", "2.45"]


def _radiance_render(folder):
    """gensky + oconv + rpict -vta of the whole sphere [wall seconds of the three processes]."""
    start = time.perf_counter()
    scene = Path(folder) / "sky.rad"
    scene.write_text(sky_scene(gensky(GENSKY_ARGS)))
    octree = oconv([scene], Path(folder) / "sky.oct")
    with open(Path(folder) / "sky.hdr", "wb") as out:
        subprocess.run([radiance_tool("rpict"), "-vta", "-vp", "0", "0", "0", "-vd", "0", "0", "1",
                        "-vu", "0", "1", "0", "-vh", "360", "-vv", "360", "-x", str(FISHEYE),
                        "-y", str(FISHEYE), "-ab", "0", "-ps", "1", "-pj", "0", "-dj", "0",
                        str(octree)], check=True, stdout=out, env=radiance_env(), cwd=folder)
    return time.perf_counter() - start


def main():
    gensky_model = GenskySky(" ".join(GENSKY_ARGS))
    cie_model = CIESky(12, 55.0, 200.0)
    gensky_s = best_time_s(lambda: sky_texture(gensky_model, WIDTH), repeat=5)
    cie_s = best_time_s(lambda: sky_texture(cie_model, WIDTH), repeat=5)
    print(f"skylight sky_texture {WIDTH}x{WIDTH // 2}: gensky +s {gensky_s:.4f} s, "
          f"CIE 12 {cie_s:.4f} s (goal < 0.2 s on one core: "
          f"{'met' if max(gensky_s, cie_s) < 0.2 else 'NOT met'})", flush=True)
    with tempfile.TemporaryDirectory() as folder:
        peer_s = min(_radiance_render(folder) for _ in range(2))
    peer = f"Radiance gensky + rpict -vta {FISHEYE}x{FISHEYE}"
    report(f"sky texture {WIDTH}x{WIDTH // 2} (gensky +s)", gensky_s, peer, peer_s)
    report(f"sky texture {WIDTH}x{WIDTH // 2} (CIE 12)", cie_s, peer, peer_s)


if __name__ == "__main__":
    main()
