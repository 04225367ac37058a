"""Illuminance at sensors, measured by baking tiny white patches with Cycles.

For the measurement a temporary mesh of tiny square patches (1 cm, at the sensor's point facing
along its normal) with a white Lambertian material (albedo 1) is baked with Cycles' ``DIFFUSE``
bake, direct + indirect light, colour excluded. That pass is the diffuse *lighting* arriving at
the patch: for a Lambertian surface of albedo 1 the outgoing radiance is E / pi, so each patch's
illuminance is

    E_v = pi * K * Y(texel)  [lx]   (K = 179 lm/W, Y the Rec.709 luminance of the texel)

This uses the same path tracer and the same light sampling (sun lamps by next-event estimation,
multiple importance sampling with BSDF rays, all bounces) as a camera render, is exact in
expectation, and costs one texel per patch: 64 sensors at 1024 samples are 65 536 paths. It was
chosen over a 180-degree fisheye per sensor (one render per point, and the sun's 0.5-degree disk
covers a pixel or two, so its contribution is noisy and depends on the pixel filter) and over an
orthographic camera per patch (one render per direction). Each patch is tied to its own texel by
its UV layout; margin 0 keeps texels apart.

:func:`measure_sensors` gives every sensor several patches, each an independent *batch* of
samples (16 patches of 256 samples rather than one of 4096: the same number of paths and, with
the portals below, the same noise, for 10 to 20 % more CPU time on the sample office;
benchmarks/bench_render.py), so each reading comes with a standard error estimated from its own
batches (``core.sensor_batches``), and samples more where the error is above a target. The
batches must be independent: every bake has its own hashed seed
(``core.sensor_batches.bake_seed``), a sensor's batches are scattered over the bake's texels,
and the bake samples with Cycles' blue-noise pattern (``BakeSettings.sampling_pattern``). The
tabulated Sobol pattern repeats: at 256 samples a texel sums a whole table of a finite set, so
batch values repeat exactly and keep that set's bias whatever the seed (measured in
``core.sensor_batches`` and docs/monte-carlo.md). Where a Blender lacks the blue-noise pattern
(before 4.2) the tabulated one is used and the record says so. ``measure_illuminance`` bakes
one patch per sensor, as the earlier release did.

The measurement does not change the scene: the patches exist only during the bake and are
invisible to every ray except that they are the bake's surface (all ray visibility off except the
camera flag, which Cycles requires to keep an object, and no camera ray exists during a bake), so
they cast no shadows and reflect nothing; the grid objects themselves are camera-only and fully
transparent, and are hidden from rendering during the bake.

The sky's sampling and the sampling pattern are ``blender.bake_sampling``'s, the window portals
``blender.bake_portals``'s, the sensors' placement on surfaces ``blender.scene_rays``'s.

Accuracy (tests/test_render_measurement.py, 256 samples): uniform sky pi L, CIE traditional
overcast 7 pi Lz / 9, sun E_n cos(i) on tilted sensors, all within 1 %; against Radiance's rtrace
on the sample office, see scripts/validate_office.py.
"""

import math
from contextlib import contextmanager

import bpy
import numpy as np

from ..core.constants import K_LM_PER_W
from ..core.errors import SkylightError
from ..core.photometry import white_surface_illuminance_lux
from ..core.sensor_batches import sample_sensors
from .bake_portals import (PORTAL_MAP_RESOLUTION, add_portals, scene_has_portals,
                           window_portal_plan)
from .bake_sampling import BakeSettings, set_sampling_pattern, world_for_diffuse_sampling
from .sensor_grids import RAY_FLAGS, patch_mesh, sensor_grids
from .shader_nodes import white_lambertian


#: Side of the temporary bake patches [m].
PATCH_SIZE_M = 0.01


def _bake_material(image):
    material = white_lambertian("skylight bake white")
    nodes = material.node_tree.nodes
    texture = nodes.new("ShaderNodeTexImage")
    texture.image = image
    nodes.active = texture
    return material


def _layout_uvs(mesh, width, height):
    """Put face i inside texel (i % width, i // width), away from the texel's borders."""
    layer = mesh.uv_layers.new(name="skylight bake")
    corners = np.array(((0.1, 0.1), (0.9, 0.1), (0.9, 0.9), (0.1, 0.9)))
    faces = np.arange(len(mesh.polygons))
    cells = np.stack([faces % width, faces // width], axis=1).astype(np.float64)
    uv = (cells[:, None, :] + corners[None, :, :]) / np.array([width, height], dtype=np.float64)
    layer.data.foreach_set("uv", uv.astype(np.float32).ravel())  # loops are 4 per face, in order


def _bake_rgb(scene, points_m, normals, samples=None, seed=None, settings=BakeSettings(),
              indirect_only=False):
    """The baked diffuse lighting [W/(sr m2)] (N, 3) on white patches at ``points_m`` facing
    ``normals``: one texel each (module docstring), the scene left as it was. ``indirect_only``:
    only the light that reaches the patches after a bounce (the bake's indirect pass; light
    through transparent surfaces is direct)."""
    points = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    count = len(points)
    if count == 0:
        raise SkylightError("no sensor points to measure")
    width = min(count, 256)
    height = -(-count // width)
    with _bake_patches(scene, points, normals, width, height) as (patches, image), \
            _bake_scene(scene, settings, samples, seed), \
            _active_only(bpy.context.view_layer, patches):
        # The bake's settings go to the operator only: the scene's own bake settings stay the user's.
        result = bpy.ops.object.bake(type="DIFFUSE",
                                     pass_filter={"INDIRECT"} if indirect_only
                                     else {"DIRECT", "INDIRECT"},
                                     margin=0, use_clear=True, target="IMAGE_TEXTURES",
                                     use_selected_to_active=False)
        if "FINISHED" not in result:
            raise SkylightError("Cycles could not bake the sensors; check the scene renders")
        pixels = np.empty(width * height * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
    return pixels.reshape(height, width, 4)[..., :3].reshape(-1, 3)[:count].astype(np.float64)


@contextmanager
def _bake_patches(scene, points, normals, width, height):
    """The temporary white patches (one texel of a ``width`` x ``height`` float image each),
    seen by camera rays only; yields (object, image) and removes them again."""
    mesh = patch_mesh("skylight bake patches", points, normals, PATCH_SIZE_M)
    _layout_uvs(mesh, width, height)
    image = bpy.data.images.new("skylight bake", width, height, alpha=False, float_buffer=True)
    image.colorspace_settings.name = "Non-Color"
    material = _bake_material(image)
    mesh.materials.append(material)
    patches = bpy.data.objects.new("skylight bake patches", mesh)
    scene.collection.objects.link(patches)
    for flag in RAY_FLAGS:
        setattr(patches, flag, False)
    patches.visible_camera = True  # Cycles drops an object with no visibility at all
    try:
        yield patches, image
    finally:
        bpy.data.objects.remove(patches)
        bpy.data.meshes.remove(mesh)
        bpy.data.materials.remove(material)
        bpy.data.images.remove(image)


@contextmanager
def _bake_scene(scene, settings, samples, seed):
    """The scene set for the bake, and restored after: the sensor grids hidden from the render,
    the window portals of ``settings`` added, the world sampled for diffuse light, the sampling
    pattern, ``samples`` and ``seed`` (None: the scene's)."""
    hidden = [g for g in sensor_grids(scene) if not g.hide_render]
    cycles = scene.cycles
    old_samples, old_seed = cycles.samples, cycles.seed
    rectangles, _ = window_portal_plan(scene, settings)
    portals = []
    world = world_for_diffuse_sampling(scene) if settings.diffuse_sky else None
    old_world = ((world.cycles.sampling_method, world.cycles.sample_map_resolution)
                 if world is not None else None)
    old_pattern = cycles.sampling_pattern
    try:
        for grid in hidden:
            grid.hide_render = True
        portals = add_portals(scene, rectangles)
        if world is not None:
            if portals or scene_has_portals(scene):
                # Portals need the world as a lamp; a small map keeps its set-up cheap.
                world.cycles.sampling_method = "MANUAL"
                world.cycles.sample_map_resolution = PORTAL_MAP_RESOLUTION
            else:
                world.cycles.sampling_method = "NONE"
        set_sampling_pattern(cycles, settings.sampling_pattern)
        if samples is not None:
            cycles.samples = int(samples)
        if seed is not None:
            cycles.seed = int(seed)
        yield
    finally:
        cycles.samples, cycles.seed = old_samples, old_seed
        set_sampling_pattern(cycles, old_pattern)
        if world is not None:
            world.cycles.sampling_method, world.cycles.sample_map_resolution = old_world
        for obj in portals:
            light = obj.data
            bpy.data.objects.remove(obj)
            bpy.data.lights.remove(light)
        for grid in hidden:
            grid.hide_render = False


@contextmanager
def _active_only(view_layer, obj):
    """``obj`` the only selected object and the active one, the selection restored after."""
    previous_active = view_layer.objects.active
    previous_selection = [o for o in view_layer.objects if o.select_get()]
    try:
        for o in previous_selection:
            o.select_set(False)
        obj.select_set(True)
        view_layer.objects.active = obj
        yield
    finally:
        for o in previous_selection:
            if o.name in view_layer.objects:
                o.select_set(True)
        if previous_active is not None and previous_active.name in view_layer.objects:
            view_layer.objects.active = previous_active


def measure_illuminance(scene, points_m, normals, samples=None, settings=BakeSettings()):
    """Illuminance [lx] at ``points_m`` (N, 3) [m] on surfaces facing ``normals`` (N, 3).

    One bake, one texel per sensor (see the module docstring). The scene's Cycles settings
    apply (call ``render_setup.configure_measurement_render`` first); ``samples`` overrides the
    sample count for the bake only. ``settings`` (:class:`BakeSettings`) chooses how the bake
    samples light; the scene is left as it was. :func:`measure_sensors` gives standard errors.
    """
    return white_surface_illuminance_lux(_bake_rgb(scene, points_m, normals, samples,
                                                   settings=settings))


def measure_channel_illuminance(scene, points_m, normals, samples=None,
                                settings=BakeSettings(), indirect_only=False):
    """The bake of :func:`measure_illuminance`, each colour channel apart: pi K v_c [lx] for
    the baked value v of each sensor, shape (N, 3), the illuminance that channel's light alone
    would give as white light. In a scene of grey materials the channels do not mix, so three
    light sources coloured red, green and blue are measured in one bake (annual daylight's
    coefficients). ``indirect_only``: the bake's indirect pass alone (``_bake_rgb``).
    """
    return math.pi * K_LM_PER_W * _bake_rgb(scene, points_m, normals, samples,
                                            settings=settings, indirect_only=indirect_only)


def measure_sensors(scene, points_m, normals, plan, seed=0, settings=BakeSettings(), stream=0):
    """Illuminance [lx] with its standard error at ``points_m`` facing ``normals``, sampled by
    ``plan`` (``core.sensor_batches.SamplingPlan``: fixed samples or to a precision).

    A generator: it yields ``(fraction, message)`` after each bake (a caller may stop between
    bakes) and returns a ``core.sensor_batches.SensorSampling``. Each batch is one patch and
    texel of its own in a bake; bake k is seeded ``core.sensor_batches.bake_seed(seed,
    stream, k)``.
    """
    points = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)

    def bake(indices, samples, bake_seed):
        rgb = _bake_rgb(scene, points[indices], normals[indices], samples, seed=bake_seed,
                        settings=settings)
        return white_surface_illuminance_lux(rgb)
    return (yield from sample_sensors(bake, len(points), plan, seed=seed, stream=stream))
