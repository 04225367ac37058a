"""The Radiance node groups against Radiance's rtrace, one material at a time.

Reference: rtrace (pyradiance) on the same scene, a 100 m square plate of the Radiance material
under a sun 40 degrees from the zenith (black sky) or under a uniform sky (black below the
horizon). Sensors 1 m above the plate face down (reflection) and 1 m below it face up
(transmission); a sensor above facing up normalises each program's readings by its own sun or
sky (E_n cos 40 deg, pi L), so the ratios compare the materials alone. Each ratio agrees within
2 %, and the glass under the uniform sky also with the hemispherical integral of Radiance's
T(theta) (analytic).

Under the sun the reflecting surfaces are rough (Radiance's direct calculation and Cycles'
next-event estimation both see the sun in a rough lobe); a sharp reflection of the sun seen by a
diffuse sensor is a caustic neither program samples well, so the sharp ones (mirror, plastic
with roughness 0, glass) are checked under the sky.
"""

import subprocess

import numpy as np
import pytest

from skylight_addon.core.radiance import MaterialSpec, glass_transmittance

pytestmark = pytest.mark.blender
bpy = pytest.importorskip("bpy")
radiance = pytest.importorskip("scripts.validation.radiance")

SUN = np.array([np.sin(np.radians(40.0)), 0.0, np.cos(np.radians(40.0))])
#: Sensors: reference above facing up, two above facing down, one below facing up.
POINTS = np.array([[0, 0, 1.0], [0, 0, 1.0], [0.7, 0.4, 1.0], [0, 0, -1.0]])
NORMALS = np.array([[0, 0, 1.0], [0, 0, -1.0], [0, 0, -1.0], [0, 0, 1.0]])
#: (name, Radiance material line, sky): the materials checked.
CASES = [
    ("plastic_rough", "plastic 0 0 5 0.5 0.45 0.4 0.05 0.1", "sun"),
    ("metal_rough", "metal 0 0 5 0.8 0.8 0.75 0.9 0.1", "sun"),
    ("trans", "trans 0 0 7 0.7 0.7 0.7 0.04 0.05 0.6 0.5", "sun"),
    ("plastic_pure", "plastic 0 0 5 0.5 0.45 0.4 0.05 0", "sky"),
    ("metal_pure", "metal 0 0 5 0.8 0.8 0.75 0.9 0", "sky"),
    ("mirror", "mirror 0 0 3 0.85 0.85 0.85", "sky"),
    ("glass", "glass 0 0 3 0.88 0.88 0.88", "sky"),
]
SAMPLES = 2048


def _spec(line):
    words = line.split()
    kind, reals = words[0], [float(w) for w in words[4:]]
    color = tuple(reals[:3])
    if kind == "glass":
        return MaterialSpec("glass", "plate_mat", color)
    if kind == "mirror":
        return MaterialSpec("mirror", "plate_mat", color)
    if kind == "trans":
        return MaterialSpec("trans", "plate_mat", color, reals[3], reals[4], reals[5], reals[6])
    return MaterialSpec(kind, "plate_mat", color, reals[3], reals[4])


def _rtrace_ratios(material_line, sky, folder):
    if radiance.radiance_dir() is None:
        pytest.skip("pyradiance is not installed")
    if sky == "sun":
        light = ("void light solar 0 0 3 1e6 1e6 1e6\n"
                 f"solar source sun 0 0 4 {SUN[0]:.9f} {SUN[1]:.9f} {SUN[2]:.9f} 0.533\n")
    else:
        light = "void glow sky_glow 0 0 4 100 100 100 0\nsky_glow source sky 0 0 4 0 0 1 180\n"
    plate = (f"void {material_line.split()[0]} plate_mat {' '.join(material_line.split()[1:])}\n"
             "plate_mat polygon plate 0 0 12 -50 -50 0 50 -50 0 50 50 0 -50 50 0\n")
    (folder / "plate.rad").write_text(light + plate)
    octree = radiance.oconv([folder / "plate.rad"], folder / "plate.oct")
    rays = "".join(f"{p[0]} {p[1]} {p[2]} {n[0]} {n[1]} {n[2]}\n" for p, n in zip(POINTS, NORMALS))
    out = subprocess.run([radiance.radiance_tool("rtrace"), "-h", "-I", "-ab", "2", "-ad",
                          "8192", "-aa", "0", "-lw", "1e-6", "-u+", str(octree)], input=rays,
                         capture_output=True, text=True, check=True,
                         env=radiance.radiance_env()).stdout
    rgb = np.array(out.split(), dtype=float).reshape(-1, 3)
    e = rgb @ np.array([0.265, 0.670, 0.065])
    return e[1:] / e[0]


def _cycles_ratios(spec, sky):
    from skylight_addon.blender import sensor_bake
    from skylight_addon.blender.materials import radiance_material
    from skylight_addon.blender.render_setup import configure_measurement_render
    from skylight_addon.blender.world import apply_world
    from skylight_addon.core.equirect import texel_directions
    from skylight_addon.core.world import SunLamp, WorldLighting

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    if sky == "sun":
        lighting = WorldLighting(texture=np.zeros((8, 16, 3), np.float32),
                                 suns=[SunLamp("sun", SUN, 100000.0)])
    else:
        up = texel_directions(256, 128)[..., 2] > 0
        lighting = WorldLighting(texture=np.repeat(np.where(up, 100.0, 0.0)[..., None], 3,
                                                   axis=-1).astype(np.float32))
    apply_world(scene, lighting)
    configure_measurement_render(scene, SAMPLES, seed=3)
    mesh = bpy.data.meshes.new("plate")
    mesh.from_pydata([(-50, -50, 0), (50, -50, 0), (50, 50, 0), (-50, 50, 0)], [],
                     [(0, 1, 2, 3)])
    mesh.materials.append(radiance_material(spec))
    scene.collection.objects.link(bpy.data.objects.new("plate", mesh))
    lux = sensor_bake.measure_illuminance(scene, POINTS, NORMALS, samples=SAMPLES)
    return lux[1:] / lux[0]


@pytest.mark.parametrize("name, line, sky", CASES, ids=[c[0] for c in CASES])
def test_node_group_matches_rtrace(tmp_path, name, line, sky):
    """Reflected (two sensors above, facing down) and transmitted (below, facing up) light of
    the plate over the unobstructed reading: Cycles' node group against rtrace within 2 % of
    the unobstructed reading (1 % where the value is above 0.2)."""
    theirs = _rtrace_ratios(line, sky, tmp_path)
    ours = _cycles_ratios(_spec(line), sky)
    np.testing.assert_allclose(ours, theirs, atol=0.02, rtol=0.01, err_msg=name)
    if name == "glass":
        x, w = np.polynomial.legendre.leggauss(64)  # E / (pi L) = 2 int_0^1 T(c) c dc
        c = 0.5 * (x + 1.0)
        hemispherical = float(np.sum(w * glass_transmittance(c, 0.88) * c))
        assert ours[2] == pytest.approx(hemispherical, rel=0.01)
