"""Radiance's annual daylight tools from the pyradiance wheel, the peer of the annual tests,
``scripts/validate_annual.py`` and ``benchmarks/bench_annual.py``.

``weather_tape(epw, folder)`` converts an EPW with Radiance's epw2wea; ``gendaymtx(wea, args)``
returns gendaymtx's matrix as (records, patches) luminance / K [W/(sr m2)] with Radiance's RGB
weights, and ``gendaymtx_suns(wea, folder, mf)`` the solar sources of its ``-D``/``-M`` output
with the record each belongs to; ``sun_coefficients`` is rcontrib -ab 0's direct illuminance of
suns of 1 lx at the sensors, for any sun directions.
"""

import subprocess
import time
from pathlib import Path

import numpy as np
from skylight_addon.core.annual.reinhart import patch_count

from .office import scene_text
from .radiance import oconv, radiance_env, radiance_tool

#: Radiance's RGB luminance weights and gendaymtx's sky colour.
RADIANCE_WEIGHTS = np.array([0.265, 0.670, 0.065])
SKY_COLOUR = np.array([0.96, 1.004, 1.118])


def weather_tape(epw, folder):
    """epw2wea's WEA of ``epw`` in ``folder``; its path."""
    wea = Path(folder) / (Path(epw).stem + ".wea")
    subprocess.run([radiance_tool("epw2wea"), str(epw), str(wea)], check=True,
                   capture_output=True, env=radiance_env())
    return wea


def read_matrix(data, rows, columns):
    """A Radiance float matrix without header (``-of -h``) as (columns, rows) luminance / K."""
    values = np.frombuffer(data, dtype=np.float32).reshape(rows, columns, 3)
    return (values @ RADIANCE_WEIGHTS).T


def gendaymtx(wea, args=(), mf=1, records=8760):
    """gendaymtx's sky matrix of ``wea`` with ``args`` (e.g. ["-s"]): (records, patches)
    luminance / K [W/(sr m2)]."""
    out = subprocess.run([radiance_tool("gendaymtx"), "-h", "-of", "-m", str(mf), *args,
                          str(wea)], check=True, capture_output=True, env=radiance_env()).stdout
    return read_matrix(out, patch_count(mf), records)


def gendaymtx_suns(wea, folder, mf=1):
    """gendaymtx -D's solar sources: (scene file, modifier file, 0-based hour of the year of
    each sun).

    Its sources are named by the minutes since January 1 00:00 of their record's middle."""
    folder = Path(folder)
    suns, modifiers = folder / "suns.rad", folder / "suns.mod"
    subprocess.run([radiance_tool("gendaymtx"), "-h", "-d", "-m", str(mf), "-D", str(suns), "-M",
                    str(modifiers), str(wea)], check=True, capture_output=True,
                   env=radiance_env())
    minutes = np.array([int(name[len("solar"):]) for name in modifiers.read_text().split()])
    return suns, modifiers, (minutes - 30) // 60


SKY_RECEIVER = """#@rfluxmtx h=u u=Y
void glow ground_glow
0
0
4 1 1 1 0

ground_glow source ground
0
0
4 0 0 -1 180

#@rfluxmtx h=r{mf} u=Y
void glow sky_glow
0
0
4 1 1 1 0

sky_glow source sky
0
0
4 0 0 1 180
"""


def _rays(points, normals):
    return "\n".join(" ".join(f"{v:.6g}" for v in (*p, *n)) for p, n in zip(points, normals)) + "\n"


def _black_room(spec):
    """The office spec with every opaque surface black (the direct-only daylight matrix)."""
    black = {**spec, "materials": {name: ({**v, "diffuse": 0.0} if isinstance(v, dict) else v)
                                   for name, v in spec["materials"].items()}}
    return black


def rfluxmtx(room_text, points, normals, folder, mf, ab, ad, lw=1e-5, processes=1):
    """rfluxmtx's daylight matrix of the sensors to the Reinhart sky and ground: its file."""
    folder = Path(folder)
    (folder / "sky_receiver.rad").write_text(SKY_RECEIVER.format(mf=mf))
    (folder / "room.rad").write_text(room_text)
    out = folder / f"dc_ab{ab}.mtx"
    with open(out, "wb") as handle:
        subprocess.run([radiance_tool("rfluxmtx"), "-I+", "-y", str(len(points)), "-ab", str(ab),
                        "-ad", str(ad), "-lw", f"{lw:g}", "-n", str(processes), "-",
                        "sky_receiver.rad", "room.rad"], input=_rays(points, normals).encode(),
                       stdout=handle, check=True, env=radiance_env(), cwd=folder)
    return out


def dctimestep(matrix, sky, folder, name):
    """dctimestep's product of a daylight matrix file and a sky matrix file: (records, sensors)
    illuminance [lx] (Radiance's RGB weights, K = 179)."""
    out = subprocess.run([radiance_tool("dctimestep"), "-od", str(matrix), str(sky)],
                         check=True, capture_output=True, env=radiance_env(), cwd=folder).stdout
    body = out[out.index(b"\n\n") + 2:]
    header = out[:out.index(b"\n\n")].decode()
    rows = int(header.split("NROWS=")[1].split()[0])
    columns = int(header.split("NCOLS=")[1].split()[0])
    values = np.frombuffer(body, dtype=np.float64).reshape(rows, columns, 3)
    return 179.0 * (values @ RADIANCE_WEIGHTS).T


def direct_suns(room_text, suns, modifiers, points, normals, folder, records, sun_records):
    """rcontrib -ab 0's direct sun of every gendaymtx -D sun at the sensors, placed in its
    record: (records, sensors) illuminance [lx]."""
    folder = Path(folder)
    (folder / "room.rad").write_text(room_text)
    octree = oconv([suns, folder / "room.rad"], folder / "suns.oct")
    names = Path(modifiers).read_text().split()
    out = subprocess.run([radiance_tool("rcontrib"), "-h", "-I+", "-ab", "0", "-V+", "-dj", "0",
                          "-ds", "0", "-dt", "0", "-dc", "1", "-lw", "1e-5", "-faf", "-M",
                          str(modifiers), str(octree)], input=_rays(points, normals).encode(),
                         check=True, capture_output=True, env=radiance_env(), cwd=folder).stdout
    values = np.frombuffer(out, dtype=np.float32).reshape(len(points), len(names), 3)
    lux = 179.0 * (values @ RADIANCE_WEIGHTS)
    total = np.zeros((records, len(points)))
    total[sun_records] = lux.T
    return total


def sun_coefficients(room_text, directions, points, normals, folder):
    """rcontrib -ab 0's direct illuminance [lx] at the sensors of a sun of 1 lx normal
    illuminance toward each of ``directions`` (unit vectors, Radiance's axes): (suns, sensors).

    Each sun is a 0.533 degree ``source`` of its own ``light`` modifier whose radiance makes
    1 lx over the source's solid angle 2 pi (1 - cos(a / 2)); rcontrib traces its centre
    (-dj 0), as for gendaymtx -D's suns."""
    folder = Path(folder)
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    half = np.radians(0.533 / 2)
    radiance = 1.0 / (179.0 * 2 * np.pi * (1 - np.cos(half)))
    sources = "".join(f"void light solar{k}\n0\n0\n3 {radiance:.9g} {radiance:.9g} "
                      f"{radiance:.9g}\n\nsolar{k} source sun{k}\n0\n0\n4 {d[0]:.9g} "
                      f"{d[1]:.9g} {d[2]:.9g} 0.533\n\n" for k, d in enumerate(directions))
    (folder / "coefficient_suns.rad").write_text(sources)
    (folder / "coefficient_suns.mod").write_text(
        "\n".join(f"solar{k}" for k in range(len(directions))) + "\n")
    count = len(directions)
    lux = direct_suns(room_text, folder / "coefficient_suns.rad", folder / "coefficient_suns.mod",
                      points, normals, folder, count, np.arange(count))
    return lux


def five_phase(spec, points, normals, wea, hours_of_year, folder, mf=1, ab=7, ad=4096,
               processes=1):
    """Radiance's 5-phase-style annual illuminance of the sensors [lx], (records, sensors):
    the 2-phase sky (rfluxmtx to Reinhart, gendaymtx, dctimestep), less the smeared sun's
    direct part (rfluxmtx -ab 1 in a black room times gendaymtx -d), plus the direct sun of
    gendaymtx -D's suns (rcontrib -ab 0). Also the direct sun alone, and the seconds taken.
    ``hours_of_year``: the 0-based hour of the year of each of the tape's records."""
    folder = Path(folder)
    started = time.time()
    for name, args in (("sky.mtx", []), ("sun.mtx", ["-d"])):
        out = subprocess.run([radiance_tool("gendaymtx"), "-of", "-m", str(mf), *args, str(wea)],
                             check=True, capture_output=True, env=radiance_env()).stdout
        (folder / name).write_bytes(out)
    dc = rfluxmtx(scene_text(spec), points, normals, folder, mf, ab, ad, processes=processes)
    dc_direct = rfluxmtx(scene_text(_black_room(spec)), points, normals, folder, mf, 1, ad,
                         processes=processes)
    two_phase = dctimestep(dc, folder / "sky.mtx", folder, "two_phase")
    smeared_direct = dctimestep(dc_direct, folder / "sun.mtx", folder, "smeared")
    suns, modifiers, sun_hours = gendaymtx_suns(wea, folder, mf)
    record_of = {int(h): i for i, h in enumerate(hours_of_year)}
    direct = direct_suns(scene_text(spec), suns, modifiers, points, normals, folder,
                         len(hours_of_year), [record_of[int(h)] for h in sun_hours])
    return two_phase - smeared_direct + direct, direct, time.time() - started
