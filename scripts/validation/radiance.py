"""Radiance itself, from the pyradiance wheel, as the peer of the sky tests, the sky benchmark
and the office validation (``benchmarks/bench_sky.py`` and ``scripts/validate_office.py`` import
it as ``scripts.validation.radiance`` with the repository root on ``sys.path``; pyradiance is a test-only
dependency, so this lives beside the tests and not in the add-on).

``radiance_tool(name)`` and ``radiance_env()`` run any Radiance program of the wheel;
``gensky(args)`` runs gensky; ``sky_scene(gensky_text)`` puts its output under the usual sky and
ground glows (skyfunc glow, source at infinity) and ``oconv(scenes, octree)`` compiles scene
files. ``trace_sky(gensky_text, directions)`` returns what Radiance's rtrace sees along each
direction from the origin [W/(sr m2)] (-ab 0, so each value is the sky function itself);
``sun_irradiance(gensky_text, normal)`` is rtrace -I's direct irradiance of a surface facing
``normal`` [W/m2].

Perez skies: ``gendaylit(args)`` runs gendaylit and ``gendaylit_values(text)`` reads what it
prints (clearness, brightness, the skyfunc's arguments, the sun's radiance and direction);
``sky_function(text, blend)`` keeps only its sky function, as perezlum.cal's ``skybright`` (the
Perez sky blended with the ground brightness near the horizon) or ``intersky`` (the Perez sky
itself); ``traced_horizontal_illuminance(text, sun)`` integrates what rtrace sees of a sky over
the upper hemisphere, L cos(zenith) d omega [lx].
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
        import pyradiance  # the validations' peer, not skylight's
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


def gendaylit(args):
    """gendaylit's printed output for an argument list such as [3, 21, 12.5, "-W", 600, 120]."""
    return subprocess.run([radiance_tool("gendaylit"), *map(str, args)], check=True,
                          capture_output=True, text=True, env=radiance_env()).stdout


def gendaylit_values(text):
    """From gendaylit's output: epsilon, delta and precipitable water [cm] as printed, the
    skyfunc's ten arguments (normalisation, ground brightness, a, b, c, d, e, sun direction),
    the sun's radiance (0 without a sun) and its unit direction."""
    lines = text.splitlines()
    printed = next(line for line in lines if line.startswith("# epsilon")).split()[-3:]
    args = [float(v) for v in lines[-1].split()[1:]]
    solar = 0.0
    for i, line in enumerate(lines):
        if line.startswith("void light solar"):
            solar = float(lines[i + 3].split()[1])
    sun = np.array(args[7:10])
    return {"epsilon": float(printed[0]), "delta": float(printed[1]),
            "water_cm": float(printed[2]), "skyfunc": args, "solar_radiance": solar,
            "sun_direction": sun / np.linalg.norm(sun)}


def sky_function(text, blend=True):
    """gendaylit's sky function alone (no sun source): perezlum.cal's ``skybright`` or, with
    ``blend=False``, its ``intersky``."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("void brightfunc skyfunc"))
    body = "\n".join(lines[start:]) + "\n"
    return body if blend else body.replace("2 skybright perezlum.cal", "2 intersky perezlum.cal")


def traced_horizontal_illuminance(sky_text, sun_direction, nodes=12, azimuths=144):
    """K times the integral of rtrace's radiance of ``sky_text`` (a sky without a sun) times
    cos(zenith) over the upper hemisphere [lx]: Gauss-Legendre panels in the angle from the sun
    (edges 0, 1, 5, 15, 40, 90, 180 degrees, where the circumsolar peak needs them) times a
    midpoint rule in the azimuth about the sun."""
    s = np.asarray(sun_direction, dtype=np.float64)
    s = s / np.linalg.norm(s)
    u = np.cross(s, [0.0, 0.0, 1.0])
    u = u / np.linalg.norm(u) if np.linalg.norm(u) > 1e-9 else np.array([1.0, 0.0, 0.0])
    v = np.cross(s, u)
    x, w = np.polynomial.legendre.leggauss(nodes)
    edges = np.radians([0.0, 1.0, 5.0, 15.0, 40.0, 90.0, 180.0])
    gamma = np.concatenate([0.5 * (b - a) * x + 0.5 * (a + b) for a, b in zip(edges, edges[1:])])
    w_gamma = np.concatenate([0.5 * (b - a) * w for a, b in zip(edges, edges[1:])])
    psi = (np.arange(azimuths) + 0.5) * 2.0 * np.pi / azimuths
    g, p = np.meshgrid(gamma, psi, indexing="ij")
    dirs = (np.cos(g)[..., None] * s + np.sin(g)[..., None]
            * (np.cos(p)[..., None] * u + np.sin(p)[..., None] * v)).reshape(-1, 3)
    weights = (np.sin(g) * w_gamma[:, None]).reshape(-1) * (2.0 * np.pi / azimuths)
    weights *= np.maximum(dirs[:, 2], 0.0)
    up = weights > 0.0
    return 179.0 * float(np.sum(trace_sky(sky_text, dirs[up]) * weights[up]))
