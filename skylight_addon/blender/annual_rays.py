"""Direct sun coefficients of many suns in one Cycles render: a custom camera whose rays start at
the sensors and go toward the suns.

The direct illuminance of a sun of normal illuminance E_n at a sensor facing n is

    E = E_n max(0, n . s) T(p, s)   [lx]

with T the transmittance of the scene along the ray from the sensor's point p toward the sun s:
1 in the open, 0 behind anything opaque, the glazing's transmittance through a Transparent
BSDF. Cycles' bake of one Sun lamp of angular diameter 0 with every bounce limit 0 gives
exactly this, one shadow ray per sensor and sample (``annual_bake``); a bake costs about
20-70 ms whatever its samples, most of it Blender's and Cycles' set-up, which made a year's
4025 suns the bulk of the annual job.

Here the shadow rays are a render's camera rays instead: a custom (OSL) camera [1] whose pixel
(j, i) is the ray from sensor i toward sun j; in a world that only camera rays see (a uniform
white background, every lamp off, every bounce limit 0) a pixel is the colour the ray carries
to the sky, T through each transparent surface and 0 at anything opaque, which is what a
shadow ray carries to a sun. One sample per pixel is exact (the ray is fixed); one render
measures a thousand suns at every sensor in a fraction of a second. Camera and shadow rays see
the same surfaces when every object's camera visibility is its shadow visibility (set here on
the worker's copy of the scene) and no material depends on the ray's type (a Light Path node;
``annual_job`` uses the bake for such scenes). Custom cameras are Blender 4.5's.

References
----------
.. [1] Blender manual, "Custom Camera" (Cycles, Open Shading Language): a camera shader maps a
   raster position in [0, 1]^2 to a ray's position, direction and throughput in camera space.
"""

import hashlib
import os
import tempfile

import bpy
import numpy as np

from ..core.constants import LUMINANCE_WEIGHTS
from ..core.errors import SkylightError
from . import sensor_grids
from .sensor_probe import render_rgb
from .shader_nodes import WHITE, one_shader

#: Most sensors (image rows) and suns (columns) in one render: the shader holds them as arrays.
MAX_SENSORS_PER_RENDER = 1024
MAX_SUNS_PER_RENDER = 1024
#: Blender's smallest image side [px].
MIN_SIDE = 4
#: Name of the camera and of the world made here.
NAME = "skylight sun rays"


def ray_camera_available():
    """Whether this Blender has Cycles' custom (OSL) cameras (4.5 and later, built with OSL)."""
    if bpy.app.version < (4, 5, 0) or not getattr(bpy.app.build_options, "cycles_osl", False):
        return False
    return "CUSTOM" in bpy.types.Camera.bl_rna.properties["type"].enum_items.keys()


def _floats(values):
    return ", ".join(f"{v:.9g}" for v in np.asarray(values, dtype=np.float64).ravel())


def camera_shader(points, directions):
    """OSL source of the camera: pixel column j, row i (from the bottom) is the ray from
    ``points[i]`` [m] toward ``directions[j]`` (unit vectors), world axes.

    Camera space is the world's with z negated (a camera at the origin, unrotated, looks down
    the world's -Z, and Cycles' camera space looks down +Z)."""
    n, m = len(points), len(directions)
    return f"""shader skylight_sun_rays(
    output point position = 0,
    output vector direction = 0,
    output color throughput = 1)
{{
    float origins[{3 * n}] = {{ {_floats(points)} }};
    float towards[{3 * m}] = {{ {_floats(directions)} }};
    point raster = camera_shader_raster_position();
    int j = clamp((int)floor(raster[0] * {m}), 0, {m - 1});
    int i = clamp((int)floor(raster[1] * {n}), 0, {n - 1});
    position = point(origins[3 * i], origins[3 * i + 1], -origins[3 * i + 2]);
    direction = vector(towards[3 * j], towards[3 * j + 1], -towards[3 * j + 2]);
}}
"""


def compile_shader(source):
    """Cycles' OSL compiler's bytecode of ``source``."""
    import _cycles  # exists inside Blender only

    folder = tempfile.mkdtemp(prefix="skylight-osl-")
    osl, oso = os.path.join(folder, "rays.osl"), os.path.join(folder, "rays.oso")
    try:
        with open(osl, "w") as handle:
            handle.write(source)
        if not _cycles.osl_compile(osl, oso):
            raise SkylightError("Cycles could not compile the annual job's camera shader; run the "
                                "annual job with a bpy built with OSL (the pip wheel is)")
        with open(oso) as handle:
            return handle.read()
    finally:
        for path in (osl, oso):
            if os.path.exists(path):
                os.remove(path)
        os.rmdir(folder)


def measurement_pixels(scene, filter_width):
    """A render whose pixel (x, y) is its camera's rays and nothing else: no adaptive sampling,
    a box filter ``filter_width`` [px] wide, full resolution of square pixels, no border,
    motion blur, transparency, compositing or sequencer."""
    cycles = scene.cycles
    cycles.use_adaptive_sampling = False
    cycles.pixel_filter_type = "BOX"
    cycles.filter_width = filter_width
    render = scene.render
    render.use_compositing = render.use_sequencer = False
    render.use_border = render.use_motion_blur = False
    render.film_transparent = False
    render.resolution_percentage = 100
    render.pixel_aspect_x = render.pixel_aspect_y = 1.0


def shader_camera(scene, name):
    """Give ``scene`` a new camera ``name`` at the origin, unrotated, whose rays a compiled OSL
    shader (`use_camera_shader`) sets; clipping from 1e-6 to 1e9 [m] so that no ray is cut."""
    camera = bpy.data.cameras.new(name)
    camera.type = "CUSTOM"
    camera.custom_mode = "INTERNAL"
    camera.clip_start = 1e-6
    camera.clip_end = 1e9
    holder = bpy.data.objects.new(name, camera)
    scene.collection.objects.link(holder)
    scene.camera = holder


def use_camera_shader(scene, source):
    """Compile the OSL ``source`` and make it the rays of the scene's camera (`shader_camera`)."""
    code = compile_shader(source)
    camera = scene.camera.data
    camera.custom_bytecode = code
    camera.custom_bytecode_hash = hashlib.md5(code.encode(), usedforsecurity=False).hexdigest()


def prepare_scene(scene):
    """Set the worker's copy of ``scene`` up for the rays (module docstring): a world seen by
    camera rays only, camera visibility as shadow visibility, sensor grids hidden, every
    bounce limit 0, one sample through a box filter of 0.01 px (the ray of a pixel is its
    centre's), no compositing; then the camera."""
    for obj in scene.objects:
        obj.visible_camera = obj.visible_shadow
    for grid in sensor_grids.sensor_grids(scene):
        grid.hide_render = True
    world = bpy.data.worlds.new(NAME)
    one_shader(world, "ShaderNodeBackground", "ShaderNodeOutputWorld",
               {"Color": WHITE, "Strength": 1.0})
    scene.world = world
    seen = world.cycles_visibility
    seen.camera = True
    seen.diffuse = seen.glossy = seen.transmission = seen.scatter = False
    cycles = scene.cycles
    cycles.max_bounces = cycles.diffuse_bounces = cycles.glossy_bounces = 0
    cycles.transmission_bounces = cycles.volume_bounces = 0
    cycles.samples = 1
    measurement_pixels(scene, filter_width=0.01)
    settings = scene.render.image_settings
    settings.file_format = "OPEN_EXR"
    settings.color_depth = "32"
    settings.color_mode = "RGB"
    shader_camera(scene, NAME)


def _padded(rows):
    """``rows`` with its last row repeated up to Blender's smallest image side."""
    return np.concatenate([rows, np.repeat(rows[-1:], max(0, MIN_SIDE - len(rows)), axis=0)])


def transmittance(scene, points, directions):
    """T (sensors, suns) [1]: the luminance of each ray's colour, one render."""
    count, suns = len(points), len(directions)
    points, directions = _padded(points), _padded(directions)
    use_camera_shader(scene, camera_shader(points, directions))
    scene.render.resolution_x = len(directions)
    scene.render.resolution_y = len(points)
    rgb = render_rgb(scene)[::-1]  # bottom row first: row i is sensor i
    return rgb[:count, :suns].astype(np.float64) @ np.asarray(LUMINANCE_WEIGHTS)


def direct_sun_coefficients(scene, points, normals, directions):
    """The direct coefficients [lx per lx of normal illuminance] of suns ``directions`` (M, 3)
    (unit vectors, world axes) at sensors ``points`` (N, 3) [m] facing ``normals`` (N, 3):
    shape (M, N). ``scene`` was made ready by :func:`prepare_scene`."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    directions = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    directions = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    result = np.empty((len(directions), len(points)))
    for start in range(0, len(points), MAX_SENSORS_PER_RENDER):
        rows = slice(start, start + MAX_SENSORS_PER_RENDER)
        for first in range(0, len(directions), MAX_SUNS_PER_RENDER):
            columns = slice(first, first + MAX_SUNS_PER_RENDER)
            seen = transmittance(scene, points[rows], directions[columns])
            cosine = np.clip(normals[rows] @ directions[columns].T, 0.0, None)
            result[columns, rows] = (seen * cosine).T
    return result
