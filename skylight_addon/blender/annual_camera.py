"""Every sky patch's and every indirect sun's daylight coefficient at every sensor in one Cycles
render: a custom camera whose pixel i samples sensor i's hemisphere, and each light source in a
light group of its own.

The camera (an OSL camera shader [1], Blender 4.5 and later) gives pixel i = (row * width +
column) the rays of sensor i: a sample's position inside the pixel, (u, v) in [0, 1)^2 (a box
pixel filter of one pixel makes it uniform), is mapped to the cosine-weighted direction

    d = sqrt(u) cos(2 pi v) t + sqrt(u) sin(2 pi v) b + sqrt(1 - u) n

about the sensor's normal n (Malley's method), and the ray carries throughput pi: the pixel's
mean is then the irradiance E = integral of L cos(theta) d(omega) [W/m2] at the sensor, and the
illuminance is K Y(pixel) [lx], as the bake of white patches measures it (``sensors``), with
the light transport of every source shared by the same paths as Radiance's rcontrib shares it.

The light sources, each in its own light group [2] so that the render writes each one's share
of every pixel apart:

* each Reinhart sky patch (ground included) is a part of a sphere of emitting triangles around
  the sensors, radius ``DOME_RADIUS_FACTOR`` times the scene's size (the directions from any
  sensor to a patch are off by at most 1e-3 rad), radiance 1 (an Emission shader of strength 1:
  the texel value 1 of a world texture), split into triangles of ``DOME_STEP_DEG`` at most;
  The dome is not sampled by next-event estimation (its material's emission sampling is
  off): the paths find it through the windows by their BSDF rays, as the bakes find a smooth
  sky by their cosine-weighted rays (``sensors``), and the light samples all go to the suns.
  On the office at 16 sensors and 1024 samples this left the hourly sky illuminance's noise
  the same (44 against 41 lx rms per hour and sensor, two seeds) and the indirect suns'
  0.6 times as large, in the same time;
* each indirect sun (a patch centre) is a Sun lamp of 0.533 degrees that camera rays do not see
  (so it lights the sensors only after a bounce: the indirect part), of strength
  ``SUN_STRENGTH_W_M2`` (the coefficient is divided by it). The light samples are shared among
  the suns by Cycles' light distribution (in proportion to their power: evenly), not by its
  light tree: with the office's 86 suns the tree made a camera path cost 3 to 4 times as
  much (66,000-95,000 against 228,000-278,000 paths per second and thread at 64 to 4,096
  sensors) for 0.67 times the variance of the hourly illuminance (40.8 against 49.8 lx rms
  per hour and sensor over three seeds), so that at equal time the distribution's noise is
  the smaller (a sun's share of the light samples is then independent of the shading
  point's normal, which changes the noise, not the mean);
* a light sample's light group goes by its place in the view layer's list, and only the
  first 256 places are told apart (measured: with 256 groups every sun's light was in its
  own pass; with 350 and more the suns past the 256th lit other groups' passes, as an 8-bit
  index would), so the suns' groups are listed first and a year's suns are rendered
  ``MAX_SUN_GROUPS`` at a time, the sky patches (whose light the paths find by their own
  rays, not by light samples: any number of groups) with the first.

The camera's first hit is the path's first bounce, where the bake's white patch is its zeroth,
so the render's bounce limits are the bake's less one: the same paths.

The direct suns stay rays (``annual_rays``). Blender without custom cameras (4.2 LTS) keeps the
bakes (``annual_bake``).

References
----------
.. [1] Blender manual, "Custom Camera" (Cycles, Open Shading Language).
.. [2] Blender manual, "Light Groups" (Render > Layers > Light Groups): a pass per group.
"""

import math
import os
import tempfile

import bpy
import numpy as np
from mathutils import Vector

from ..core.annual import reinhart
from ..core.constants import K_LM_PER_W, LUMINANCE_WEIGHTS, SUN_ANGULAR_DIAMETER_DEG
from ..core.errors import SkylightError
from ..core.imageio.exr_scanlines import read_scanline_exr
from ..core.sun_path import site_to_world
from . import sensor_grids
from .annual_rays import MIN_SIDE, measurement_pixels, shader_camera, use_camera_shader
from .console import blender_stdout_to
from .shader_nodes import WHITE, one_shader

#: Most sensors in one render (the shader holds their points and normals as arrays: 0.09 s to
#: compile at 4,096). Each render pays the scene's set-up again (3 s with the 3,047 light
#: groups of MF 4); a 64 x 64 picture at MF 4 is 150 MB of passes.
MAX_SENSORS_PER_RENDER = 4096
#: The dome's radius in sizes of the scene's bounding box (at least ``MIN_DOME_RADIUS_M``).
DOME_RADIUS_FACTOR = 1000.0
MIN_DOME_RADIUS_M = 1000.0
#: Largest side of the dome's triangles [deg].
DOME_STEP_DEG = 3.0
#: Most suns in one render (module docstring: the light groups of light samples).
MAX_SUN_GROUPS = 255
#: Strength of each indirect sun [W/m2] (it only scales the render's values).
SUN_STRENGTH_W_M2 = 0.05
#: Name of everything made here.
NAME = "skylight hemisphere"


def _floats(values):
    return ", ".join(f"{v:.9g}" for v in np.asarray(values, dtype=np.float64).ravel())


def camera_shader(points, normals, width, height):
    """OSL source of the sensors' camera (module docstring) for a picture of ``width`` x
    ``height`` pixels: pixel column j, row i from the bottom is sensor ``i * width + j`` (the
    last sensor's for the pixels past the last); world axes, camera space with z negated."""
    n = len(points)
    return f"""shader skylight_hemisphere(
    output point position = 0,
    output vector direction = 0,
    output color throughput = {math.pi:.9g})
{{
    float origins[{3 * n}] = {{ {_floats(points)} }};
    float normals[{3 * n}] = {{ {_floats(normals)} }};
    point raster = camera_shader_raster_position();
    float x = raster[0] * {width}, y = raster[1] * {height};
    int j = clamp((int)floor(x), 0, {width - 1});
    int i = clamp((int)floor(y), 0, {height - 1});
    int k = min(i * {width} + j, {n - 1});
    float su = clamp(x - j, 0.0, 1.0), sv = clamp(y - i, 0.0, 1.0);
    vector nz = vector(normals[3 * k], normals[3 * k + 1], normals[3 * k + 2]);
    vector helper = fabs(nz[2]) < 0.9 ? vector(0, 0, 1) : vector(1, 0, 0);
    vector t = normalize(cross(helper, nz));
    vector b = cross(nz, t);
    float r = sqrt(su), phi = {2.0 * math.pi:.9g} * sv;
    vector d = r * cos(phi) * t + r * sin(phi) * b + sqrt(max(0.0, 1.0 - su)) * nz;
    position = point(origins[3 * k], origins[3 * k + 1], -origins[3 * k + 2]);
    direction = vector(d[0], d[1], -d[2]);
}}
"""


def _group_name(kind, index):
    return f"{kind}{index:05d}"


def _dome_mesh(bounds, patch, centre, radius, north_offset_deg):
    """The triangles of ``patch`` on a sphere of ``radius`` about ``centre`` [m], facing in;
    ``bounds``: ``reinhart.patch_bounds_deg`` of the sky's subdivision."""
    low, high, start, end = (float(b[patch]) for b in bounds)
    rows = max(1, math.ceil((high - low) / DOME_STEP_DEG))
    columns = max(3, math.ceil((end - start) / DOME_STEP_DEG))
    altitude = np.radians(np.linspace(low, high, rows + 1))
    azimuth = np.radians(np.linspace(start, end, columns + 1))
    alt, azi = np.meshgrid(altitude, azimuth, indexing="ij")
    site = np.stack((np.cos(alt) * np.sin(azi), np.cos(alt) * np.cos(azi), np.sin(alt)), -1)
    vertices = centre + radius * site_to_world(site.reshape(-1, 3), north_offset_deg)
    faces = []
    for r in range(rows):
        for c in range(columns):
            a, b = r * (columns + 1) + c, r * (columns + 1) + c + 1
            d, e = a + columns + 1, b + columns + 1
            faces.append((a, d, e, b))  # inward-facing seen from the centre
    mesh = bpy.data.meshes.new(f"{NAME} {patch}")
    mesh.from_pydata(vertices.tolist(), [], faces)
    mesh.validate()
    return mesh


def _emission_material():
    material = bpy.data.materials.new(NAME)
    one_shader(material, "ShaderNodeEmission", "ShaderNodeOutputMaterial",
               {"Color": WHITE, "Strength": 1.0})
    material.cycles.emission_sampling = "NONE"  # reached by BSDF rays only (module docstring)
    return material


def _scene_size(scene):
    """The diagonal of the bounding box of the scene's rendered meshes [m] (1 if none)."""
    corners = [tuple(obj.matrix_world @ Vector(corner)) for obj in scene.objects
               if obj.type == "MESH" and not obj.hide_render for corner in obj.bound_box]
    if not corners:
        return 1.0
    coords = np.array(corners)
    return float(np.linalg.norm(coords.max(axis=0) - coords.min(axis=0)))


def prepare_scene(scene, mf, sun_directions, points, north_offset_deg):
    """Set the worker's copy of ``scene`` up for the hemisphere render: black world, every lamp
    off (``annual_bake`` did), sensor grids hidden, the dome's patches and the indirect suns
    ``sun_directions`` (site axes) each in its light group, the bounce limits one less, a box
    filter of one pixel, an uncompressed multilayer EXR; then the camera. Returns the
    patches' and the suns' objects, each set to its light group (named by
    :func:`_group_name`), which :func:`_use_groups` lists in the view layer for a render."""
    for grid in sensor_grids.sensor_grids(scene):
        grid.hide_render = True
    world = bpy.data.worlds.new(NAME)
    if bpy.app.version < (5, 0, 0):
        world.use_nodes = True
    background = world.node_tree.nodes.get("Background") or world.node_tree.nodes.new(
        "ShaderNodeBackground")
    background.inputs["Strength"].default_value = 0.0
    scene.world = world
    material = _emission_material()
    centre = np.asarray(points, dtype=np.float64).reshape(-1, 3).mean(axis=0)
    radius = max(MIN_DOME_RADIUS_M, DOME_RADIUS_FACTOR * _scene_size(scene))
    patches, suns = [], []
    bounds = reinhart.patch_bounds_deg(mf)
    for patch in range(reinhart.patch_count(mf)):
        mesh = _dome_mesh(bounds, patch, centre, radius, north_offset_deg)
        mesh.materials.append(material)
        obj = bpy.data.objects.new(mesh.name, mesh)
        scene.collection.objects.link(obj)
        obj.lightgroup = _group_name("p", patch)
        obj.visible_shadow = False  # an emitter at the horizon must not shade the ground's
        patches.append(obj)
    directions = site_to_world(np.asarray(sun_directions, dtype=np.float64).reshape(-1, 3),
                               north_offset_deg)
    for index, direction in enumerate(directions):
        light = bpy.data.lights.new(f"{NAME} sun {index}", "SUN")
        light.energy = SUN_STRENGTH_W_M2
        light.angle = math.radians(SUN_ANGULAR_DIAMETER_DEG)
        obj = bpy.data.objects.new(light.name, light)
        # A Sun lamp shines along its local -Z: turn -Z toward -direction.
        obj.rotation_mode = "QUATERNION"
        obj.rotation_quaternion = Vector(tuple(direction)).to_track_quat("Z", "Y")
        obj.visible_camera = False
        scene.collection.objects.link(obj)
        obj.lightgroup = _group_name("s", index)
        suns.append(obj)
    cycles = scene.cycles
    cycles.use_light_tree = False  # module docstring: the light tree's cost per sun
    for attribute in ("max_bounces", "diffuse_bounces", "glossy_bounces",
                      "transmission_bounces"):
        setattr(cycles, attribute, max(0, getattr(cycles, attribute) - 1))
    measurement_pixels(scene, filter_width=1.0)
    settings = scene.render.image_settings
    if hasattr(settings, "media_type"):
        settings.media_type = "MULTI_LAYER_IMAGE"
    settings.file_format = "OPEN_EXR_MULTILAYER"
    settings.color_depth = "32"
    settings.exr_codec = "NONE"  # read by core.imageio.exr_scanlines: any number of channels
    shader_camera(scene, NAME)
    return patches, suns


def _use_groups(scene, patches, suns, chunk):
    """Render the suns ``chunk`` (a slice of ``suns``), and the patches with the first chunk
    only: the view layer lists their light groups, the suns' first (module docstring), and
    every other source is left out of the render. Returns the groups' names in the order of
    the coefficients' rows."""
    layer = scene.view_layers[0]
    while len(layer.lightgroups):
        layer.lightgroups.remove(layer.lightgroups[0])
    shown = suns[chunk]
    with_patches = chunk.start == 0
    for obj in suns:
        obj.hide_render = True
    for obj in shown:
        obj.hide_render = False
        layer.lightgroups.add(name=obj.lightgroup)
    for obj in patches:
        obj.hide_render = not with_patches
        if with_patches:
            layer.lightgroups.add(name=obj.lightgroup)
    return [obj.lightgroup for obj in (patches if with_patches else [])] + \
        [obj.lightgroup for obj in shown]


def _render_groups(scene, groups, points, normals):
    """K Y of each light group's pass at each sensor, (groups, sensors) [lx per unit]."""
    count = len(points)
    width = max(MIN_SIDE, min(count, int(math.ceil(math.sqrt(count)))))
    height = max(MIN_SIDE, -(-count // width))
    use_camera_shader(scene, camera_shader(points, normals, width, height))
    scene.render.resolution_x, scene.render.resolution_y = width, height
    folder = tempfile.mkdtemp(prefix="skylight-hemisphere-")
    path = os.path.join(folder, "groups.exr")
    try:
        scene.render.filepath = path
        with blender_stdout_to("devnull"):
            bpy.ops.render.render(write_still=True, scene=scene.name)
        channels = read_scanline_exr(path)
    finally:
        if os.path.exists(path):
            os.remove(path)
        os.rmdir(folder)
    passes = _group_passes(channels)
    weights = np.asarray(LUMINANCE_WEIGHTS)
    rows = np.empty((len(groups), count))
    for g, name in enumerate(groups):
        if name not in passes or len(passes[name]) != 3:
            raise SkylightError(f"the render wrote no pass for light group {name}; run the "
                                "annual job with --method bake on this Blender")
        rgb = np.stack([passes[name][c] for c in "RGB"], axis=-1)[::-1]
        rows[g] = K_LM_PER_W * (rgb.reshape(-1, 3)[:count].astype(np.float64) @ weights)
    return rows


def _group_passes(channels):
    """The light groups' passes among the render's ``channels`` (``...Combined_GROUP.C``): a
    dict of group -> component -> values, found in one look at each channel's name (a search
    per group took seconds with the 3,000 groups of MF 4)."""
    passes = {}
    for key, values in channels.items():
        _, marker, tail = key.rpartition("Combined_")
        group, dot, component = tail.rpartition(".")
        if marker and dot and component in "RGB" and len(component) == 1:
            passes.setdefault(group, {})[component] = values
    return passes


def hemisphere_coefficients(scene, mf, sun_directions, points, normals, north_offset_deg):
    """The sky patches' coefficients (patches, sensors) [lx per unit texel value] and the
    indirect suns' (suns, sensors) [lx per lx of normal illuminance] at ``points`` facing
    ``normals`` (world axes), from one render per ``MAX_SENSORS_PER_RENDER`` sensors
    (module docstring); ``scene`` is the worker's copy, its lamps off and Cycles set up."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    patches, suns = prepare_scene(scene, mf, sun_directions, points, north_offset_deg)
    rows = np.empty((len(patches) + len(suns), len(points)))
    chunks = [slice(first, first + MAX_SUN_GROUPS)
              for first in range(0, max(1, len(suns)), MAX_SUN_GROUPS)]
    for chunk in chunks:
        groups = _use_groups(scene, patches, suns, chunk)
        first = 0 if chunk.start == 0 else len(patches) + chunk.start
        for start in range(0, len(points), MAX_SENSORS_PER_RENDER):
            part = slice(start, start + MAX_SENSORS_PER_RENDER)
            rows[first:first + len(groups), part] = _render_groups(scene, groups, points[part],
                                                                   normals[part])
    count = reinhart.patch_count(mf)
    return rows[:count], rows[count:] / (K_LM_PER_W * SUN_STRENGTH_W_M2)
