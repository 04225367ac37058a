"""Radiance's thin glass: skylight's formula and its Cycles node group against Radiance's rtrace.

The reference is rtrace (pyradiance) itself: the direct irradiance under a pane of Radiance
``glass`` lit by a distant sun at several angles of incidence, divided by the irradiance
without the pane, is Radiance's T(theta). The core formula must give it to 0.1 %; the
``Radiance glass`` node group, baked by Cycles (the sensors' own bake: shadow rays through the
pane's Transparent BSDF), within 0.5 % at every angle.
"""

import subprocess

import numpy as np
import pytest

from skylight_addon.core.radiance import glass_reflectance, glass_transmittance
from skylight_addon.core.radiance.materials import transmissivity_for

#: Angles of incidence [degrees] and the issue's glass (transmissivity 0.88).
ANGLES_DEG = np.array([0.0, 20.0, 40.0, 50.0, 60.0, 70.0, 80.0, 85.0])
#: The sun's disc [degrees]: nearly a point, so that T(theta) is read at one angle (Cycles'
#: 0.533-degree disc alone reads 0.66 % above E_n cos(theta) at 85 degrees).
SUN_DEG = 0.01
#: The sensor under the pane, off the diagonal edge between its two triangles (a shadow ray
#: along that edge meets both under bpy 4.2).
SENSOR = np.array([[0.3, 0.1, 0.0]])
TRANSMISSIVITY = 0.88


def _sun_directions():
    a = np.radians(ANGLES_DEG)
    return np.stack((np.sin(a), np.zeros_like(a), np.cos(a)), axis=-1)


def rtrace_transmittance(transmissivity, directions, tmp_path):
    """Radiance's T(theta): rtrace -I -ab 0 under a large horizontal glass pane, one octree per
    sun direction, over the same without the pane."""
    radiance = pytest.importorskip("scripts.validation.radiance")
    if radiance.radiance_dir() is None:
        pytest.skip("pyradiance is not installed")
    out = []
    for k, d in enumerate(directions):
        sun = (f"void light solar 0 0 3 1000 1000 1000\n"
               f"solar source sun 0 0 4 {d[0]:.9f} {d[1]:.9f} {d[2]:.9f} {SUN_DEG}\n")
        pane = (f"void glass pane_glass 0 0 3 {transmissivity} {transmissivity} "
                f"{transmissivity}\npane_glass polygon pane 0 0 12 -50 -50 1 50 -50 1 50 50 1 "
                "-50 50 1\n")
        values = []
        for name, text in (("open", sun), ("glazed", sun + pane)):
            scene = tmp_path / f"{name}{k}.rad"
            scene.write_text(text)
            octree = radiance.oconv([scene], tmp_path / f"{name}{k}.oct")
            result = subprocess.run([radiance.radiance_tool("rtrace"), "-h", "-I", "-ab", "0",
                                     str(octree)], input="0 0 0 0 0 1\n", capture_output=True,
                                    text=True, check=True, env=radiance.radiance_env())
            values.append(float(result.stdout.split()[0]))
        out.append(values[1] / values[0])
    return np.array(out)


def test_formula_matches_rtrace(tmp_path):
    """skylight's glass_transmittance equals rtrace's T(theta) through Radiance glass, 0.1 %."""
    expected = rtrace_transmittance(TRANSMISSIVITY, _sun_directions(), tmp_path)
    ours = glass_transmittance(np.cos(np.radians(ANGLES_DEG)), TRANSMISSIVITY)
    np.testing.assert_allclose(ours, expected, rtol=1e-3)


def test_published_transmittances():
    """Radiance's manual: transmissivity 0.96 is the 88 % glass (its formula for n = 1.52:
    tn = (sqrt(.8402528435 + .0072522239 Tn^2) - .9166530661) / .0036261119 / Tn), and the
    issue's 0.88 glass transmits 0.81, 0.78 and 0.72 at 0, 45 and 60 degrees."""
    tn = (np.sqrt(.8402528435 + .0072522239 * 0.88 ** 2) - .9166530661) / .0036261119 / 0.88
    assert transmissivity_for(0.88) == pytest.approx(tn, abs=2e-4)
    assert float(glass_transmittance(1.0, tn)) == pytest.approx(0.88, abs=2e-4)
    t = glass_transmittance(np.cos(np.radians([0.0, 45.0, 60.0])), 0.88)
    np.testing.assert_allclose(t, [0.81, 0.78, 0.72], atol=0.005)


def test_energy_is_conserved():
    """T + R <= 1 at every angle, T + R = 1 for a lossless pane (transmissivity 1), and R at
    normal incidence is the two-face Fresnel value 2 r / (1 + r), r = ((n - 1) / (n + 1))^2."""
    c = np.linspace(0.001, 1.0, 200)
    for t in (0.0, 0.5, 0.88, 1.0):
        total = glass_transmittance(c, t) + glass_reflectance(c, t)
        assert np.all(total <= 1.0 + 1e-12)
    np.testing.assert_allclose(glass_transmittance(c, 1.0) + glass_reflectance(c, 1.0), 1.0,
                               atol=1e-12)
    r = ((1.52 - 1) / (1.52 + 1)) ** 2
    assert float(glass_reflectance(1.0, 1.0)) == pytest.approx(2 * r / (1 + r), rel=1e-9)


@pytest.mark.blender
def test_node_group_transmits_radiance_glass(tmp_path):
    """The Radiance glass node group in Cycles: the illuminance under the pane from a sun at
    each angle from 0 to 85 degrees, over that without the pane (as rtrace's ratio), equals
    rtrace's T(theta) within 0.5 %."""
    bpy = pytest.importorskip("bpy")
    from skylight_addon.blender import sensor_bake
    from skylight_addon.blender.materials import radiance_material
    from skylight_addon.blender.render_setup import configure_measurement_render
    from skylight_addon.blender.world import apply_world
    from skylight_addon.core.radiance import MaterialSpec
    from skylight_addon.core.world import SunLamp, WorldLighting

    expected = rtrace_transmittance(TRANSMISSIVITY, _sun_directions(), tmp_path)
    ours = []
    for d in _sun_directions():
        bpy.ops.wm.read_factory_settings(use_empty=True)
        scene = bpy.context.scene
        scene.render.engine = "CYCLES"
        apply_world(scene, WorldLighting(texture=np.zeros((8, 16, 3), np.float32),
                                         suns=[SunLamp("sun", d, 100000.0, SUN_DEG)]))
        configure_measurement_render(scene, 4, seed=1)
        open_lux = sensor_bake.measure_illuminance(scene, SENSOR, [[0.0, 0.0, 1.0]])
        mesh = bpy.data.meshes.new("pane")
        mesh.from_pydata([(-50, -50, 1), (50, -50, 1), (50, 50, 1), (-50, 50, 1)], [],
                         [(0, 1, 2, 3)])
        mesh.materials.append(radiance_material(
            MaterialSpec("glass", "pane_glass", (TRANSMISSIVITY,) * 3)))
        scene.collection.objects.link(bpy.data.objects.new("pane", mesh))
        lux = sensor_bake.measure_illuminance(scene, SENSOR, [[0.0, 0.0, 1.0]], samples=4)
        ours.append(lux[0] / open_lux[0])
    np.testing.assert_allclose(ours, expected, rtol=0.005)


@pytest.mark.blender
def test_added_glass_material_transmits_radiance_glass(tmp_path):
    """Add Radiance Material (Glass) on a selected pane: its default transmissivity 0.96 (the
    88 % clear glass) transmits rtrace's T at 60 degrees within 0.5 %; without an active mesh
    the operator is not offered."""
    bpy = pytest.importorskip("bpy")
    from skylight_addon.blender import materials, register_modules, sensor_bake, unregister_modules
    from skylight_addon.blender.render_setup import configure_measurement_render
    from skylight_addon.blender.world import apply_world
    from skylight_addon.core.world import SunLamp, WorldLighting

    d = _sun_directions()[4:5]  # 60 degrees
    expected = rtrace_transmittance(0.96, d, tmp_path)[0]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    register_modules([materials])
    try:
        scene = bpy.context.scene
        scene.render.engine = "CYCLES"
        assert not bpy.ops.skylight.add_radiance_material.poll()
        apply_world(scene, WorldLighting(texture=np.zeros((8, 16, 3), np.float32),
                                         suns=[SunLamp("sun", d[0], 100000.0, SUN_DEG)]))
        configure_measurement_render(scene, 4, seed=1)
        open_lux = sensor_bake.measure_illuminance(scene, SENSOR, [[0.0, 0.0, 1.0]])
        mesh = bpy.data.meshes.new("pane")
        mesh.from_pydata([(-50, -50, 1), (50, -50, 1), (50, 50, 1), (-50, 50, 1)], [],
                         [(0, 1, 2, 3)])
        pane = bpy.data.objects.new("pane", mesh)
        scene.collection.objects.link(pane)
        bpy.context.view_layer.objects.active = pane
        assert bpy.ops.skylight.add_radiance_material(kind="glass") == {"FINISHED"}
        lux = sensor_bake.measure_illuminance(scene, SENSOR, [[0.0, 0.0, 1.0]], samples=4)
    finally:
        unregister_modules([materials])
    assert pane.active_material.node_tree.nodes[0].node_tree.name == "Radiance glass"
    assert lux[0] / open_lux[0] == pytest.approx(expected, rel=0.005)
