"""Small Radiance rooms written by hand as multi-file scenes, and both programs run on them.

``write_room(folder, case)`` writes a room as a Radiance modeller would: ``materials.rad``, the
shell, parts placed with ``!xform`` (translations, rotations, an array of fins), a sensor file
``sensors.pts`` and the top file ``scene.rad`` that ties them together. ``rtrace_grid`` runs
Radiance (oconv in the scene's folder, which runs the ``!xform`` lines with Radiance's own xform,
then rtrace -I) on the original files under gensky's sky; ``skylight_grid`` imports the same
files with ``skylight.import_radiance`` and measures the grid with skylight's render job under
its gensky-compatible sky.

Cases (``CASES``): ``glass_metal`` (a glazed south window, three exterior metal fins made by an
``!xform -a`` array, a metal light shelf, plastic surfaces, one with a specular part, a
plastic cylinder), ``trans_mirror`` (the window of diffusing ``trans``, a rough metal shelf
and a mirror on the west wall, where the sun does not reach it directly).
"""

import datetime as dt
import os
import subprocess
import tempfile
from pathlib import Path

import numpy as np
from scipy import stats

from .radiance import gensky, radiance_dir, radiance_env, radiance_tool, sky_scene
from skylight_addon.core.sensor_batches import DEFAULT_BATCHES
from skylight_addon.core.site import Site

#: Radiance's luminous efficacy and RGB luminance weights for its standard primaries.
RADIANCE_K = 179.0
RADIANCE_WEIGHTS = np.array([0.265, 0.670, 0.065])

ROOM = (4.0, 5.0, 2.8)            # interior x (east), y (north), z [m]
WINDOW = ((0.8, 3.2), (0.9, 2.3))  # opening in the south wall (y = 0): x and z ranges [m]

_MATERIALS = """# materials of the test room
void plastic floor_mat
0
0
5 0.22 0.2 0.18 0.02 0.05

void plastic wall_mat
0
0
5 0.55 0.55 0.5 0 0

void plastic ceiling_mat
0
0
5 0.75 0.75 0.75 0 0

void plastic column_mat
0
0
5 0.4 0.45 0.5 0 0
"""

_CASE_MATERIALS = {
    "glass_metal": """
void glass pane_mat
0
0
3 0.88 0.88 0.88

void metal fin_mat
0
0
5 0.8 0.8 0.82 0.9 0.2

void alias shelf_mat fin_mat
""",
    "trans_mirror": """
void trans pane_mat
0
0
7 0.8 0.8 0.8 0.04 0 0.6 0.5

void metal shelf_mat
0
0
5 0.7 0.7 0.7 0.5 0.25

void mirror mirror_mat
0
0
3 0.85 0.85 0.85
""",
}


def _rect(material, name, corners):
    coords = "\n".join(" ".join(f"{c:g}" for c in p) for p in corners)
    return f"{material} polygon {name}\n0\n0\n{3 * len(corners)}\n{coords}\n"


def _reversed(rect_text):
    """A polygon primitive of ``_rect`` with its vertex order reversed (its front flipped)."""
    head, coords = rect_text.rsplit("\n", 1)[0].split("\n")[:4], rect_text.split("\n")[4:-1]
    return "\n".join(head + coords[::-1]) + "\n"


def _shell():
    """Floor, ceiling and walls of the room facing in (each rectangle below is listed facing
    out, then reversed); the south wall around the window."""
    x, y, z = ROOM
    (wx0, wx1), (wz0, wz1) = WINDOW
    parts = [
        _rect("floor_mat", "floor", [(0, 0, 0), (0, y, 0), (x, y, 0), (x, 0, 0)]),
        _rect("ceiling_mat", "ceiling", [(0, 0, z), (x, 0, z), (x, y, z), (0, y, z)]),
        _rect("wall_mat", "north", [(0, y, 0), (0, y, z), (x, y, z), (x, y, 0)]),
        _rect("wall_mat", "east", [(x, 0, 0), (x, y, 0), (x, y, z), (x, 0, z)]),
        _rect("wall_mat", "west", [(0, 0, 0), (0, 0, z), (0, y, z), (0, y, 0)]),
    ]
    for k, (a0, a1, b0, b1) in enumerate([(0, x, 0, wz0), (0, x, wz1, z), (0, wx0, wz0, wz1),
                                          (wx1, x, wz0, wz1)]):
        parts.append(_rect("wall_mat", f"south.{k}", [(a0, 0, b0), (a1, 0, b0), (a1, 0, b1),
                                                       (a0, 0, b1)]))
    parts = [_reversed(p) for p in parts]
    parts.append("column_mat cylinder pipe\n0\n0\n7\n0.3 4.6 2.5 3.7 4.6 2.5 0.08\n")
    return "# the room's shell\n" + "\n".join(parts)


def _scene(case):
    (wx0, wx1), (wz0, wz1) = WINDOW
    lines = ["# the test room: materials, shell, window, shelf and fins",
             "!xform materials.rad", "!xform shell.rad",
             f"!xform -n window -s {wx1 - wx0:g} -rx 90 -t {wx0:g} 0 {wz0:g} parts/unit.rad",
             "!xform -n shelf -m shelf_mat -s 0.6 -t 0.8 -0.6 0.9 parts/strip.rad"]
    if case == "glass_metal":
        lines.append("!xform -n fin -rz 90 -rx 0 -t 1.4 0 0.9 -a 3 -t 0.8 0 0 parts/fin.rad")
    else:  # a mirror on the west wall, out of the sun's direct reach
        lines.append("!xform -n mirror -m mirror_mat -s 0.6 -ry 90 -t 0.01 1.0 2.7 "
                     "parts/strip.rad")
    return "\n".join(lines) + "\n"


def write_room(folder, case="glass_metal"):
    """Write the case's files into ``folder``; returns (scene.rad, sensors.pts) paths."""
    folder = Path(folder)
    (folder / "parts").mkdir(parents=True, exist_ok=True)
    (folder / "materials.rad").write_text(_MATERIALS + _CASE_MATERIALS[case])
    (folder / "shell.rad").write_text(_shell())
    (wx0, wx1), (wz0, wz1) = WINDOW
    aspect = (wz1 - wz0) / (wx1 - wx0)
    # A unit-wide pane in the xy plane, 'aspect' deep; -rx 90 stands it up in the wall plane.
    (folder / "parts" / "unit.rad").write_text(
        _rect("pane_mat", "pane", [(0, 0, 0), (1, 0, 0), (1, aspect, 0), (0, aspect, 0)]))
    # A 4 x 1 strip of the modifier given by -m (the light shelf outside the window).
    (folder / "parts" / "strip.rad").write_text(
        _rect("any_mat", "top", [(0, 0, 0), (4, 0, 0), (4, 1, 0), (0, 1, 0)]))
    # A vertical fin 0.5 m deep (along x before -rz 90 turns it to face east-west), 1.4 m high.
    (folder / "parts" / "fin.rad").write_text(
        _rect("fin_mat", "blade", [(0, 0, 0), (0, 0, 1.4), (-0.5, 0, 1.4), (-0.5, 0, 0)]))
    (folder / "scene.rad").write_text(_scene(case))
    xs = np.linspace(0.5, ROOM[0] - 0.5, 4)
    ys = np.linspace(0.6, ROOM[1] - 0.6, 5)
    rows = [f"{x:g} {y:g} 0.8 0 0 1" for y in ys for x in xs]
    (folder / "sensors.pts").write_text("\n".join(rows) + "\n")
    return folder / "scene.rad", folder / "sensors.pts"


def _env():
    env = radiance_env()
    env["PATH"] = os.pathsep.join((str(radiance_dir() / "bin"), env.get("PATH", "")))
    return env


def rtrace_grid(scene_rad, points_file, gensky_args, ab=10, ad=2048, lw=1e-6):
    """Radiance's illuminance [lx] at the sensors: the original scene under gensky's sky
    (oconv runs the !xform lines in the scene's folder), rtrace -I without an ambient cache.
    The weight limit must be low (1e-6): at 1e-5 rtrace drops the deeper ambient samples
    behind a diffusing ``trans`` window and reads 3 % low; and ten bounces, since with seven
    it reads 0.3 to 0.5 % low in these rooms under the clear sky (mean of three runs each)."""
    scene_rad = Path(scene_rad)
    folder = scene_rad.parent
    with tempfile.TemporaryDirectory() as tmp:
        sky = Path(tmp) / "sky.rad"
        sky.write_text(sky_scene(gensky(gensky_args)))
        octree = Path(tmp) / "scene.oct"
        with open(octree, "wb") as out:
            subprocess.run([radiance_tool("oconv"), "-f", str(sky), scene_rad.name], check=True,
                           stdout=out, stderr=subprocess.DEVNULL, env=_env(), cwd=folder)
        rays = Path(points_file).read_text()
        out = subprocess.run([radiance_tool("rtrace"), "-h", "-I", "-ab", str(ab), "-ad",
                              str(ad), "-as", "0", "-aa", "0", "-lw", f"{lw:g}", "-u+",
                              str(octree)], input=rays, check=True, capture_output=True,
                             text=True, env=_env()).stdout
    rgb = np.array(out.split(), dtype=np.float64).reshape(-1, 3)
    return RADIANCE_K * rgb @ RADIANCE_WEIGHTS


def skylight_grid(scene_rad, points_file, gensky_args, samples, seed=0):
    """skylight's illuminance [lx] and its standard error at the sensors: the scene imported by
    ``import_radiance`` into a fresh file, measured by the render job under ``gensky:ARGS``."""

    import bpy  # Blender's module: only what runs in Blender needs it

    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.radiance_import import import_radiance
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.render_job import render_scene
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.render_setup import configure_measurement_render

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    result = import_radiance(scene, [str(scene_rad)], [str(points_file)])
    configure_measurement_render(scene, 1, seed=seed)
    grid = next(iter(result["sensor_grids"]))
    with tempfile.TemporaryDirectory() as out:
        render_scene(scene, out, sky="gensky:" + " ".join(map(str, gensky_args)),
                     site=Site(47.6, -122.3),
                     when=dt.datetime(2026, 3, 21, 12, 0, tzinfo=dt.timezone.utc),
                     samples=1, sensor_samples=samples, images=False, seed=seed,
                     sensor_objects=[grid])
        rows = np.loadtxt(Path(out) / "illuminance.csv", delimiter=",", skiprows=1, ndmin=2)
    return rows[:, 6], rows[:, 7], result


#: The rooms.
CASES = ("glass_metal", "trans_mirror")
#: The skies of the comparisons: gensky's arguments (an oblique sun from 30 degrees west of
#: south at 35 degrees altitude with a clear sky, and an overcast sky).
SKIES = {"clear_sun": ["-ang", 35, 30, "+s"], "overcast": ["-ang", 35, 30, "-c"]}


def compare_case(folder, case, sky, samples, ad=4096, rtrace_runs=3, seeds=(0,),
                 false_alarm=1e-3):
    """Both programs on one room and sky: the level (the grid means [lx] and their ratio) and
    the pattern (per sensor, skylight's reading against rtrace's scaled by that ratio, over the
    combined noise), with the limit that noise alone passes.

    skylight runs once per seed in ``seeds`` (its estimate their mean, its standard error from
    the runs' batch standard errors); rtrace runs ``rtrace_runs`` times (-u+), its noise the
    spread of the runs pooled over the sensors as a relative error. Splitting level from
    pattern keeps a uniform difference of the programs (about 1 %: the grid-mean ratio, judged
    on its own) from reading as noise out of bounds as the noise shrinks. ``z_limit`` is the
    Student-t quantile that all the sensors' pattern differences stay inside with probability
    ``1 - false_alarm`` when only noise separates the programs (Bonferroni over the sensors,
    degrees of freedom by Welch-Satterthwaite).
    """
    scene_rad, points = write_room(folder, case)
    runs = np.array([rtrace_grid(scene_rad, points, SKIES[sky], ad=ad)
                     for _ in range(rtrace_runs)])
    theirs = runs.mean(axis=0)
    # rtrace's relative noise pooled over the sensors (its ambient noise scales with the level):
    # an estimate of as many degrees of freedom as sensors times (runs - 1), where one sensor's
    # own spread of two runs has one and makes the ratios below heavy-tailed
    relative = runs / theirs - 1.0
    theirs_dof = relative.shape[1] * (rtrace_runs - 1)
    pooled = np.sqrt(np.sum(relative ** 2) / theirs_dof)
    theirs_var = (theirs * pooled) ** 2 / rtrace_runs
    estimates = [skylight_grid(scene_rad, points, SKIES[sky], samples, seed=seed)[:2]
                 for seed in seeds]
    ours = np.mean([value for value, _ in estimates], axis=0)
    ours_var = np.sum([error ** 2 for _, error in estimates], axis=0) / len(seeds) ** 2
    ours_dof = len(seeds) * (DEFAULT_BATCHES - 1)
    ratio = ours.mean() / theirs.mean()
    scaled_var = ratio ** 2 * theirs_var
    combined = ours_var + scaled_var
    dof = combined ** 2 / (ours_var ** 2 / ours_dof + scaled_var ** 2 / theirs_dof)
    z = (ours - ratio * theirs) / np.sqrt(combined)
    z_limit = stats.t.isf(false_alarm / (2 * z.size), dof.min())
    return {"case": case, "sky": sky, "skylight_mean_lux": float(ours.mean()),
            "radiance_mean_lux": float(theirs.mean()), "mean_ratio": float(ratio),
            "mard": float(np.mean(np.abs(ours - theirs) / theirs)),
            "z": z.tolist(), "max_abs_z": float(np.max(np.abs(z))), "z_limit": float(z_limit),
            "share_within_2_sigma": float(np.mean(np.abs(z) <= 2.0)),
            "skylight_samples": samples, "skylight_seeds": list(seeds), "rtrace_ad": ad,
            "rtrace_runs": rtrace_runs}
