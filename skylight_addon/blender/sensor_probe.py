"""An unobstructed illuminance probe rendered by Cycles.

A white Lambertian square (albedo 1, facing +Z unless told otherwise) seen face-on by an
orthographic camera that sees nothing else: a pixel's radiance is E / pi, so the illuminance on
the square is E_v = pi * K * Y(pixel) [lx] (DESIGN.md: K = 179 lm/W). It checks that a world
and its sun lamps deliver the illuminance the sky model says (Dv, and Dv + E_n cos Zs with the
sun).
"""

import os
import tempfile

import bpy
import numpy as np
from mathutils import Vector

from ..core.atomic import atomic_path
from ..core.photometry import white_surface_illuminance_lux
from .console import blender_stdout_to
from .shader_nodes import white_lambertian

PROBE_NAME = "skylight probe"


def build_probe(scene, normal=(0.0, 0.0, 1.0), size_m=2.0, height_m=1.0):
    """Add the white receiver and an orthographic camera looking at it; make the camera active.

    Parameters
    ----------
    scene : bpy.types.Scene
    normal : sequence of 3 float
        Direction the receiver faces in world axes (default up: horizontal illuminance).
    size_m : float
        Side of the square receiver [m]; the camera sees its central half (by side).
    height_m : float
        Camera distance from the receiver along ``normal`` [m] (cameras neither block nor
        receive light).
    """
    facing = Vector(normal).normalized()
    rotation = facing.to_track_quat("Z", "Y").to_euler()
    half = 0.5 * size_m
    mesh = bpy.data.meshes.new(PROBE_NAME)
    mesh.from_pydata([(-half, -half, 0), (half, -half, 0), (half, half, 0), (-half, half, 0)],
                     [], [(0, 1, 2, 3)])
    mesh.materials.append(white_lambertian(PROBE_NAME + " white"))
    receiver = bpy.data.objects.new(PROBE_NAME, mesh)
    receiver.rotation_euler = rotation
    scene.collection.objects.link(receiver)
    camera_data = bpy.data.cameras.new(PROBE_NAME)
    camera_data.type = "ORTHO"
    camera_data.ortho_scale = half
    camera = bpy.data.objects.new(PROBE_NAME + " camera", camera_data)
    camera.location = facing * height_m
    camera.rotation_euler = rotation  # a camera looks along its local -Z
    scene.collection.objects.link(camera)
    scene.camera = camera
    return receiver


def set_render(scene, samples=128, resolution=8, seed=0):
    """Deterministic direct-light-only Cycles settings (no denoiser, no adaptive sampling)."""
    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    cycles.device = "CPU"
    cycles.samples = int(samples)
    cycles.seed = int(seed)
    cycles.use_animated_seed = False
    cycles.use_adaptive_sampling = False
    cycles.use_denoising = False
    cycles.max_bounces = 0  # direct light only: nothing else in the scene to bounce from
    cycles.sample_clamp_direct = 0.0
    cycles.sample_clamp_indirect = 0.0
    render = scene.render
    render.resolution_x = render.resolution_y = int(resolution)
    render.resolution_percentage = 100
    render.film_transparent = False
    render.use_persistent_data = False
    settings = render.image_settings
    settings.file_format = "OPEN_EXR"
    settings.color_depth = "32"
    settings.color_mode = "RGB"
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0


def render_illuminance_lux(scene, keep_path=None, overwrite=False):
    """Render the probe and return the illuminance on it, pi K Y(mean pixel) [lx].

    ``keep_path``: also keep the rendered float EXR there (radiance, W/(sr m2) per pixel).
    """
    rgb = render_rgb(scene, keep_path, overwrite)
    return float(white_surface_illuminance_lux(rgb.reshape(-1, 3).mean(axis=0)))


def render_rgb(scene, keep_path=None, overwrite=False):
    """Render ``scene`` to a float EXR and return its pixels, shape (H, W, 3) (row 0 = top)."""
    if keep_path is not None:
        with atomic_path(keep_path, overwrite) as tmp:
            return _render_to(scene, tmp)
    fd, path = tempfile.mkstemp(prefix="skylight-probe-", suffix=".exr")
    os.close(fd)
    try:
        return _render_to(scene, path)
    finally:
        os.unlink(path)


def _render_to(scene, path):
    scene.render.filepath = str(path)
    with blender_stdout_to("devnull"):
        bpy.ops.render.render(write_still=True, scene=scene.name)
    image = bpy.data.images.load(str(path))
    try:
        width, height = image.size
        pixels = np.empty(width * height * image.channels, dtype=np.float32)
        image.pixels.foreach_get(pixels)
        return pixels.reshape(height, width, image.channels)[::-1, :, :3].copy()
    finally:
        bpy.data.images.remove(image)
