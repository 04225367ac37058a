"""The hemisphere render's coefficients (``blender.annual_camera``) against exact integrals, and
against the sensors' bakes on the sample office.

Under a sky patch of radiance 1 bounded by altitudes l..h and azimuths a0..a1, an open sensor
facing up receives E = integral of cos(theta) d(omega) = (a1 - a0) (sin^2 h - sin^2 l) / 2, so
its coefficient is K times that [lx]; a sensor facing a horizontal direction sees half the
ground (pi K / 2 from patch 0) and the whole sky and ground add up to pi K. In the office the
coefficients are compared with the bake path (``annual_bake``, itself checked against Radiance
in test_annual_job.py) through the hourly sky illuminance of the Chicago year, within the
noise measured from two seeds of each.
"""

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from skylight_addon.blender.annual_rays import ray_camera_available  # noqa: E402

pytestmark = [pytest.mark.blender,
              pytest.mark.skipif(not ray_camera_available(),
                                 reason="custom cameras are Blender 4.5's: the bake path stays")]

K = 179.0
SAMPLES = 4096


def _empty_scene_coefficients(seed, suns=()):
    from skylight_addon.blender.annual_camera import hemisphere_coefficients
    from skylight_addon.blender.render_setup import configure_measurement_render

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    configure_measurement_render(scene, SAMPLES, seed=seed, threads=1)
    points = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [2.0, 2.0, 1.0]])
    normals = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    return hemisphere_coefficients(scene, 1, np.asarray(suns).reshape(-1, 3), points, normals,
                                   0.0)


def test_open_sensors_against_exact_integrals():
    """Per patch within 4.5 standard errors of the exact integral, the whole sphere pi K, half
    of it ground for a vertical sensor, and an indirect sun in an empty scene gives nothing
    (no surface to bounce from). A patch's variance is taken as c^2 times its exact value (its
    hits are a share of the sensor's samples), c fitted to the scatter of the two seeds."""
    from skylight_addon.core.annual import reinhart

    sun = reinhart.patch_directions(1)[[30]]
    (a, sun_a), (b, _) = (_empty_scene_coefficients(seed, sun) for seed in (1, 2))
    low, high, start, end = (np.radians(x) for x in reinhart.patch_bounds_deg(1))
    exact = K * (end - start) * (np.sin(high) ** 2 - np.sin(low) ** 2) / 2.0
    exact[0] = 0.0
    mean = (a + b) / 2.0
    for sensor in (0, 3):  # facing up
        c2 = np.mean((a[1:, sensor] - b[1:, sensor]) ** 2 / 4.0 / exact[1:])
        assert np.all(np.abs(mean[1:, sensor] - exact[1:]) <= 4.5 * np.sqrt(c2 * exact[1:]))
        assert mean[0, sensor] == 0.0
        assert np.median(np.abs(mean[1:, sensor] / exact[1:] - 1.0)) < 0.05
    for sensor in (1, 2):  # facing east and north
        assert mean[0, sensor] == pytest.approx(math.pi * K / 2.0, rel=0.01)
    assert mean.sum(axis=0) == pytest.approx(np.full(4, math.pi * K), rel=0.001)
    assert np.all(sun_a == 0.0)


def test_many_suns_against_a_lit_plane():
    """300 indirect suns (more than Cycles keeps light groups of light samples apart, 256:
    they go in renders of ``MAX_SUN_GROUPS``) over a white diffuse plane of albedo 0.8 seen by
    sensors facing down: a sun of altitude a lights the plane with sin(a) lx per lx of normal
    illuminance, whose radiance 0.8 sin(a) / pi fills the sensor's view, so its coefficient is
    exactly 0.8 sin(a). Each sun's ratio to it (the mean of 16 sensors) within 6 %, and the
    mean ratio within 2 % over the first 255 suns and over the last 45 (a sun past Cycles'
    256 groups had 0 in its own pass and lit another's)."""
    from skylight_addon.blender.annual_camera import MAX_SUN_GROUPS, hemisphere_coefficients
    from skylight_addon.blender.render_setup import configure_measurement_render
    from skylight_addon.core.annual import reinhart

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    configure_measurement_render(scene, 1024, seed=3, threads=1)
    mesh = bpy.data.meshes.new("plane")
    half = 1.0e4
    mesh.from_pydata([(-half, -half, 0.0), (half, -half, 0.0), (half, half, 0.0),
                      (-half, half, 0.0)], [], [(0, 1, 2, 3)])
    material = bpy.data.materials.new("white")
    if bpy.app.version < (5, 0, 0):
        material.use_nodes = True
    bsdf = material.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.8, 0.8, 0.8, 1.0)
    bsdf.inputs["Roughness"].default_value = 1.0
    for name in ("Specular IOR Level", "Coat Weight", "Sheen Weight"):
        if name in bsdf.inputs:
            bsdf.inputs[name].default_value = 0.0
    mesh.materials.append(material)
    scene.collection.objects.link(bpy.data.objects.new("plane", mesh))
    directions = reinhart.patch_directions(2)
    directions = directions[directions[:, 2] > math.sin(math.radians(10.0))][:300]
    assert len(directions) == 300 > MAX_SUN_GROUPS
    points = np.array([[x, y, 1.0] for x in (0.0, 3.0) for y in (0.0, 3.0)] * 4)
    normals = np.tile([0.0, 0.0, -1.0], (len(points), 1))
    _, suns = hemisphere_coefficients(scene, 1, directions, points, normals, 0.0)
    exact = 0.8 * directions[:, 2]
    ratio = (suns / exact[:, None]).mean(axis=1)
    print(f"ratio to 0.8 sin(a): {ratio.min():.4f} to {ratio.max():.4f}")
    assert np.all(np.abs(ratio - 1.0) <= 0.06)
    for part in (slice(0, MAX_SUN_GROUPS), slice(MAX_SUN_GROUPS, None)):
        assert ratio[part].mean() == pytest.approx(1.0, abs=0.02)


@pytest.mark.slow
def test_office_against_the_bakes(tmp_path):
    """The sample office at 4 sensors: the hourly sky illuminance (sky matrix x coefficients)
    of the render at 16 x the bakes' samples and of the bakes, each twice (seeds apart): their
    means within 3 standard errors of each other, sensor by sensor in rms within 2 times the
    noise the repeats show, and the indirect suns' year within 10 %."""
    from annual_scene import EPW, reduced_office
    from skylight_addon.blender import annual_job
    from skylight_addon.blender.annual_bake import _lamps_off, bake_batch
    from skylight_addon.blender.annual_camera import hemisphere_coefficients
    from skylight_addon.blender.blendfile import open_blend
    from skylight_addon.blender.render_setup import configure_measurement_render
    from skylight_addon.core.annual import reinhart
    from skylight_addon.core.annual.illuminance import centre_patches
    from skylight_addon.core.annual.plan import Batch, CoefficientJob
    from skylight_addon.core.annual.sky_matrix import sky_matrix
    from skylight_addon.core.weather import read_weather

    if not EPW.is_file():
        pytest.skip(f"the weather file is not at {EPW} (the shared data beside the checkout)")
    blend = reduced_office(tmp_path, step=4)
    points, normals, _, channels, north, _ = annual_job._read_scene(blend, ["workplane"])
    sky = sky_matrix(read_weather(EPW), 1)
    centres = reinhart.patch_directions(1)[centre_patches(sky)]
    job = CoefficientJob(blend.read_bytes(), blend.name, points, normals, 1, 256, channels, 1,
                         north)
    baked, rendered = [], []
    for seed in (0, 5000):
        baked.append((bake_batch(job, Batch("s", "sky", tuple(range(146)), (0, 146), seed)),
                      bake_batch(job, Batch("i", "sun-indirect", tuple(map(tuple, centres)),
                                            (0, len(centres)), seed + 300))))
        open_blend(blend)
        scene = bpy.context.scene
        _lamps_off(scene)
        configure_measurement_render(scene, 16 * 256, seed=seed, threads=1)
        rendered.append(hemisphere_coefficients(scene, 1, centres, points, normals, north))
    hours = np.flatnonzero(sky.sky.sum(axis=1) > 0)

    def year(pair):
        return [sky.sky[hours] @ dc for dc, _ in pair]

    (b0, b1), (r0, r1) = year(baked), year(rendered)
    noise_b, noise_r = np.std(b0 - b1) / 2.0, np.std(r0 - r1) / 2.0  # of each mean of two
    difference = (r0 + r1) / 2.0 - (b0 + b1) / 2.0
    se_mean = math.hypot(noise_b, noise_r) / math.sqrt(difference.size)
    print(f"sky year: render {np.mean(r0 + r1) / 2:.1f} lx, bake {np.mean(b0 + b1) / 2:.1f} lx, "
          f"rms difference {np.sqrt(np.mean(difference ** 2)):.1f} lx, noise "
          f"{math.hypot(noise_b, noise_r):.1f} lx")
    assert abs(difference.mean()) <= 3.0 * se_mean + 0.005 * np.mean(b0)
    assert np.sqrt(np.mean(difference ** 2)) <= 2.0 * math.hypot(noise_b, noise_r)
    indirect_b = np.mean([i for _, i in baked])
    indirect_r = np.mean([i for _, i in rendered])
    assert indirect_r == pytest.approx(indirect_b, rel=0.10)
