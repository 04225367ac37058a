"""Perez sky textures: skylight's 2048 x 1024 texture of an hour next to Radiance rendering the
same hour's sky.

skylight builds the ``PerezSky`` of a clear Chicago hour (DNI 926, DHI 84 W/m2, sun at 42
degrees, clearness bin 8) and its texture with ``sky_texture``; the peer, in the same run, is
Radiance (pyradiance wheel): gendaylit, oconv of the usual skyfunc glow scene and ``rpict -vta``
of the whole sphere (-ab 0) at the same pixel count (1448 x 1448 = 2.1 Mpixel, one sample per
pixel), as benchmarks/bench_sky.py does for gensky.
"""

import subprocess
import tempfile
import time
from pathlib import Path

from benchmarks.bench_sky import FISHEYE, WIDTH
from benchmarks.common import best_time_s, report
from skylight_addon.core.sky import PerezSky, sky_texture
from scripts.validation.radiance import gendaylit, oconv, radiance_env, radiance_tool, sky_scene

#: gendaylit's hour (March 15, 13:30 local standard time at Chicago O'Hare) and its values.
GENDAYLIT_ARGS = ["3", "15", "13.5", "-y", "2026", "-a", "41.98", "-o", "87.92", "-m", "90",
                  "-W", "926", "84", "-d", "-4.4"]


def _radiance_render(folder):
    """gendaylit + oconv + rpict -vta of the whole sphere [wall seconds of the three processes]."""
    start = time.perf_counter()
    scene = Path(folder) / "sky.rad"
    scene.write_text(sky_scene(gendaylit(GENDAYLIT_ARGS)))
    octree = oconv([scene], Path(folder) / "sky.oct")
    with open(Path(folder) / "sky.hdr", "wb") as out:
        subprocess.run([radiance_tool("rpict"), "-vta", "-vp", "0", "0", "0", "-vd", "0", "0", "1",
                        "-vu", "0", "1", "0", "-vh", "360", "-vv", "360", "-x", str(FISHEYE),
                        "-y", str(FISHEYE), "-ab", "0", "-ps", "1", "-pj", "0", "-dj", "0",
                        str(octree)], check=True, stdout=out, env=radiance_env(), cwd=folder)
    return time.perf_counter() - start


def _skylight():
    sky = PerezSky(48.3, 201.0, day_of_year=74, direct_normal_irradiance_w_m2=926,
                   diffuse_horizontal_irradiance_w_m2=84, dew_point_c=-4.4)
    return sky_texture(sky, WIDTH)


def main():
    ours_s = best_time_s(_skylight, repeat=5)
    with tempfile.TemporaryDirectory() as folder:
        peer_s = min(_radiance_render(folder) for _ in range(2))
    report(f"Perez sky (model and texture {WIDTH}x{WIDTH // 2})", ours_s,
           f"Radiance gendaylit + rpict -vta {FISHEYE}x{FISHEYE}", peer_s)


if __name__ == "__main__":
    main()
