"""Radiance itself, from the pyradiance wheel, as the peer of the sky tests, the sky benchmark
and the office validation (``benchmarks/bench_sky.py`` and ``scripts/validate_office.py`` import
it as ``tests.radiance_sky`` with the repository root on ``sys.path``; pyradiance is a test-only
dependency, so this lives beside the tests and not in the add-on).

``radiance_tool(name)`` and ``radiance_env()`` run any Radiance program of the wheel;
``gensky(args)`` runs gensky; ``sky_scene(gensky_text)`` puts its output under the usual sky and
ground glows (skyfunc glow, source at infinity) and ``oconv(scenes, octree)`` compiles scene
files. ``trace_sky(gensky_text, directions)`` returns what Radiance's rtrace sees along each
direction from the origin [W/(sr m2)] (-ab 0, so each value is the sky function itself);
``sun_irradiance(gensky_text, normal)`` is rtrace -I's direct irradiance of a surface facing
``normal`` [W/m2].
"""

import os
import subprocess
import tempfile
from pathlib import Path

import numpy as np

GLOWS = """
skyfunc glow sky_glow
0
0
4 1 1 1 0

sky_glow source sky
0
0
4 0 0 1 180

skyfunc glow ground_glow
0
0
4 1 1 1 0

ground_glow source ground
0
0
4 0 0 -1 180
"""


def radiance_dir():
    """The pyradiance package folder (bin/ and lib/), or None when pyradiance is missing."""
    try:
        import pyradiance
    except ImportError:
        return None
    folder = Path(pyradiance.__file__).resolve().parent
    return folder if (folder / "bin" / "gensky").exists() else None


def radiance_env():
    """The environment for Radiance programs: RAYPATH with pyradiance's library (skybright.cal)."""
    env = dict(os.environ)
    env["RAYPATH"] = os.pathsep.join((".", str(radiance_dir() / "lib")))
    return env


def radiance_tool(name):
    """Path of the Radiance program ``name`` shipped in the pyradiance wheel."""
    folder = radiance_dir()
    path = None if folder is None else folder / "bin" / name
    if path is None or not path.exists():
        raise FileNotFoundError(f"Radiance program {name} not found (pip install pyradiance)")
    return str(path)


def gensky(args):
    """gensky's printed output for an argument list such as ["-ang", "45", "180", "+s"]."""
    return subprocess.run([radiance_tool("gensky"), *map(str, args)], check=True,
                          capture_output=True, text=True, env=radiance_env()).stdout


def sky_scene(gensky_text):
    """gensky's output with the sky and ground glows: a complete sky scene description."""
    return gensky_text + GLOWS


def oconv(scenes, octree):
    """Compile the scene files ``scenes`` into ``octree`` (in the octree's folder); its path."""
    octree = Path(octree)
    with open(octree, "wb") as out:
        subprocess.run([radiance_tool("oconv"), *map(str, scenes)], check=True, stdout=out,
                       env=radiance_env(), cwd=octree.parent)
    return octree


def _octree(gensky_text, folder):
    scene = Path(folder) / "sky.rad"
    scene.write_text(sky_scene(gensky_text))
    return oconv([scene], Path(folder) / "sky.oct")


def _rtrace(gensky_text, rays, options):
    with tempfile.TemporaryDirectory() as folder:
        octree = _octree(gensky_text, folder)
        text = "\n".join(" ".join(f"{v:.9f}" for v in ray) for ray in rays) + "\n"
        out = subprocess.run([radiance_tool("rtrace"), "-h", "-ab", "0", *options, str(octree)],
                             input=text, check=True, capture_output=True, text=True,
                             env=radiance_env(), cwd=folder).stdout
    return np.array(out.split(), dtype=np.float64).reshape(-1, 3)


def trace_sky(gensky_text, directions):
    """Radiance of the sky (and ground) seen along unit directions (N, 3) [W/(sr m2)], grey."""
    d = np.asarray(directions, dtype=np.float64)
    rays = np.hstack((np.zeros_like(d), d))
    return _rtrace(gensky_text, rays, ["-ov"])[:, 0]


def sun_irradiance(gensky_text, normal):
    """Direct irradiance [W/m2] on a surface at the origin facing ``normal`` (rtrace -I -ab 0)."""
    ray = np.hstack((np.zeros(3), np.asarray(normal, dtype=np.float64)))[None, :]
    return float(_rtrace(gensky_text, ray, ["-I"])[0, 0])


def fibonacci_directions(n):
    """n unit vectors spread evenly over the whole sphere (a Fibonacci lattice), (n, 3)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (1.0 + 5.0 ** 0.5) * k
    r = np.sqrt(1.0 - z * z)
    return np.stack((r * np.cos(phi), r * np.sin(phi), z), axis=-1)


def printed_values(gensky_text):
    """From gensky's output: ground ambient level (the printed string), the skyfunc's real
    arguments after the sky type (zenith, ground[, F2, sun direction]) and the sun's radiance
    (0 without a sun)."""
    lines = gensky_text.splitlines()
    ambient = next(line for line in lines if "Ground ambient level" in line).split()[-1]
    sky_args = [float(v) for v in lines[-1].split()[2:]]
    solar = 0.0
    for i, line in enumerate(lines):
        if line.startswith("void light solar"):
            solar = float(lines[i + 3].split()[1])
    return ambient, sky_args, solar
