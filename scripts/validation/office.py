"""The office of ``scripts/office_spec.json`` in Radiance, shared by the validations: its scene
(materials and polygons), its skies, ``rtrace -I``'s illuminance of its sensors, the weather
file's gendaylit sky of a record, and the figures comparing skylight with Radiance.
"""

import subprocess
from pathlib import Path

import numpy as np
from skylight_addon.core.office_model import office_polygons

from .radiance import (GLOWS, gendaylit, gendaylit_values, gensky, oconv, radiance_env,
                       radiance_tool, sky_function, sky_scene, traced_horizontal_illuminance)

ROOT = Path(__file__).resolve().parent.parent.parent
SPEC = ROOT / "scripts" / "office_spec.json"
BLEND = ROOT / "sample_blends" / "office.blend"
#: Radiance's luminous efficacy and RGB luminance weights for its standard primaries.
RADIANCE_K = 179.0
RADIANCE_WEIGHTS = (0.265, 0.670, 0.065)


def scene_text(spec):
    """The office as Radiance primitives: materials, then one polygon per office polygon."""
    lines = []
    for name, values in spec["materials"].items():
        if isinstance(values, dict):
            rho = float(values["diffuse"])
            lines.append(f"void plastic {name}\n0\n0\n5 {rho:g} {rho:g} {rho:g} 0 0\n")
    tau = float(spec["window"]["glazing"]["visible_transmittance"])
    lines.append(f"void trans glazing\n0\n0\n7 {tau:g} {tau:g} {tau:g} 0 0 1 1\n")
    for index, poly in enumerate(office_polygons(spec)):
        coords = " ".join(f"{c:.6g}" for v in poly.vertices for c in v)
        lines.append(f"{poly.material} polygon {poly.group}.{index}\n0\n0\n"
                     f"{3 * len(poly.vertices)} {coords}\n")
    return "\n".join(lines)


def sky_text(gensky_options, altitude_deg, azimuth_south_deg):
    """gensky's sky for the sun at (altitude, azimuth from south towards west) plus the glows."""
    return sky_scene(gensky(["-ang", f"{altitude_deg:.4f}", f"{azimuth_south_deg:.4f}",
                             *gensky_options.split()]))


def rtrace_lux(octree, points, normals, ab=7, ad=4096, lw=1e-5, processes=1):
    """Illuminance [lx] from ``rtrace -I`` at the points (no ambient cache: -aa 0).

    ``processes`` > 1 runs rtrace's own multiprocessing (``-n``)."""
    rays = "\n".join(" ".join(f"{v:.6g}" for v in (*p, *n)) for p, n in zip(points, normals))
    args = [radiance_tool("rtrace"), "-h", "-I", "-ab", str(ab), "-ad", str(ad), "-as", "0",
            "-aa", "0", "-lw", f"{lw:g}", "-dj", "0", "-ds", "0", "-dt", "0", "-dc", "1",
            "-st", "0", "-ss", "0", *(["-n", str(processes)] if processes > 1 else []), octree]
    out = subprocess.run(args, input=rays, check=True, capture_output=True, text=True,
                         env=radiance_env()).stdout
    rgb = np.array([[float(v) for v in line.split()[:3]] for line in out.strip().splitlines()])
    return RADIANCE_K * rgb @ np.asarray(RADIANCE_WEIGHTS)


def build_octree(folder, spec, gensky_options, altitude_deg, azimuth_south_deg):
    """Write the sky and the room into ``folder`` and compile them with oconv; return the octree."""
    folder = Path(folder)
    (folder / "room.rad").write_text(scene_text(spec))
    (folder / "sky.rad").write_text(sky_text(gensky_options, altitude_deg, azimuth_south_deg))
    return str(oconv([folder / "sky.rad", folder / "room.rad"], folder / "office.oct"))


def compare(a, b):
    """MARD of ``a`` against ``b`` [1], Pearson correlation, and both means [lx]."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return {"mard": float(np.mean(np.abs(a - b) / b)), "correlation": float(np.corrcoef(a, b)[0, 1]),
            "max_abs_rel": float(np.max(np.abs(a - b) / b)),
            "mean_skylight_lux": float(a.mean()), "mean_radiance_lux": float(b.mean())}


#: The table columns of `compare`'s figures (`compare_columns`), after the case's own.
COMPARE_HEADER = (f"{'MARD':>7s} {'corr':>7s} {'max':>7s} {'skylight':>10s} {'Radiance':>10s}  "
                  "[lx, workplane mean]")


def compare_columns(figures):
    """`compare`'s figures as the columns under ``COMPARE_HEADER``."""
    return (f"{100 * figures['mard']:6.2f}% {figures['correlation']:7.4f} "
            f"{100 * figures['max_abs_rel']:6.1f}% {figures['mean_skylight_lux']:10.1f} "
            f"{figures['mean_radiance_lux']:10.1f}")


_SUN_SOLID_ANGLE_SR = 2.0 * np.pi * (1.0 - np.cos(np.radians(0.2665)))


def gendaylit_args(data, record):
    """gendaylit's arguments for a record: the middle of its hour, the file's site, meridian
    and year, its DNI, DHI and dew point."""
    i = record - 1
    when = data.sun_instant(i)
    site = data.site
    return [when.month, when.day, f"{when.hour + when.minute / 60:.4f}", "-y", when.year,
            "-a", site.latitude, "-o", -site.longitude, "-m", -15.0 * data.utc_offset_hours,
            "-W", data.values["direct_normal_irradiance_w_m2"][i],
            data.values["diffuse_horizontal_irradiance_w_m2"][i],
            "-d", data.values["dew_point_c"][i]]


def radiance_sky(data, record, exact, ground_reflectance=0.2, dew_point_c=None):
    """gendaylit's sky for a record (module docstring), as it is or with its exact level and
    ground; with the glows. ``dew_point_c``: gendaylit's dew point in place of the record's."""
    args = gendaylit_args(data, record)
    if dew_point_c is not None:
        args[args.index("-d") + 1] = dew_point_c
    text = gendaylit(args)
    if not exact:
        return text + GLOWS
    values = gendaylit_values(text)
    watts, lumens = (gendaylit_values(gendaylit(args + ["-O", n])) for n in (1, 2))
    dv = float(data.values["diffuse_horizontal_irradiance_w_m2"][record - 1]
               * lumens["skyfunc"][0] / watts["skyfunc"][0])
    ev = RADIANCE_K * values["solar_radiance"] * _SUN_SOLID_ANGLE_SR
    scale = dv / traced_horizontal_illuminance(sky_function(text, blend=False),
                                               values["sun_direction"])
    ground = ground_reflectance * (dv + ev * values["sun_direction"][2]) / np.pi / RADIANCE_K
    skyfunc = values["skyfunc"]
    lines = text.splitlines()
    lines[-1] = "10 " + " ".join(f"{v:.6e}" for v in [skyfunc[0] * scale, ground, *skyfunc[2:]])
    return "\n".join(lines) + "\n" + GLOWS
