"""Illuminance sensors: grids of faces that read lux, measured by baking tiny white patches.

A sensor grid is a mesh object with the custom property ``skylight_sensor = True``. Each face is
one sensor at the face's centre facing along the face's normal (any direction: workplanes face
up, an eye-point sensor faces horizontally). Grids are made by "Add sensor grid" (over the
selected faces of a mesh, at a height and spacing) or from a CSV of ``x,y,z,nx,ny,nz``.

How illuminance is measured
---------------------------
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

How the sky is sampled during the bake
--------------------------------------
A skylight sky (a world made by ``world.apply_world``) whose texture is smooth (its sun and other
concentrated sources pulled out into lamps; checked with ``core.sky_sampling``) is sampled by the
patches' own cosine-weighted diffuse rays instead of its importance map: for the bake the
world's importance sampling (``world.cycles.sampling_method``) is set to ``NONE`` and put back
afterwards. Both estimators are unbiased (a diffuse ray that escapes to the sky counts with its
full weight); what differs is the cost. Indoors most shadow rays aimed at the sky by its
importance map end on a wall, and the map is rebuilt for every bake: with it the sample
office's workplane grid (clear sky with sun, 2 CPUs) took 1.8 times the CPU time per sample at
the same noise, plus 0.3 s of set-up per bake (benchmarks/bench_render.py). A smooth sky seen by
a Lambertian patch is what cosine-weighted sampling does well (a uniform sky has no variance at
all). Other worlds, and a sky with the sun still in its texture, keep their importance map.

Light through windows: where the scene has glazing (faces whose material transmits: a
Transparent, Glass or Refraction BSDF, or a Principled BSDF with transmission) and no light
portals of its own, the bake adds Cycles light portals over the glazing (two per rectangle, one
facing each way, since a portal serves the points in front of it): every glazing face gets
one, a portal per pane up to 64 panes, beyond that the panes of a facade merged into few
rectangles (``core.window_portals``: adjacent panes of a plane joined, whole planes where that
still leaves more than 64), and what was done is in the render's record and notes
(:func:`window_portal_plan`). A room of 20 panes reads the same with its portals, merged or
not, as without any, at lower noise (tests/test_window_portals.py).
Next-event estimation then aims shadow rays at the sky through the window from every bounce,
instead of waiting for a diffuse ray to find it. A portal needs the world as a lamp, so a
diffuse-sampled sky gets an importance map of ``PORTAL_MAP_RESOLUTION`` pixels during the bake
(set-up in milliseconds; Cycles' automatic map would take the texture's full size). Portals
change how light is sampled, not what arrives (Cycles weighs portal and BSDF samples by multiple
importance sampling): under a clear pane closing a roof opening the readings stay within 0.3 %
of the exact sky component while their noise falls 35-fold (tests/test_sensor_precision.py).
They cut the office's noise most where the sky through the window dominates (overcast, 3 times
faster to 2 %) and cost a little where the sun patch's interreflections do
(benchmarks/bench_render.py). A refracting glass blocks shadow rays, so a portal behind one
only costs time.

Sensors on surfaces: before measuring, a sensor lying on a surface (or within 1 mm of one along
its normal) is moved 1 mm above it, with a note, and a sensor inside a solid is an error naming
it (``core.sensor_placement``, against the scene's render geometry: :func:`place_sensors`).

The measurement does not change the scene: the patches exist only during the bake and are
invisible to every ray except that they are the bake's surface (all ray visibility off except the
camera flag, which Cycles requires to keep an object, and no camera ray exists during a bake), so
they cast no shadows and reflect nothing; the grid objects themselves are camera-only and fully
transparent, and are hidden from rendering during the bake.

Blender's UI reads the values back: after a measurement each grid face holds its lux in the face
attribute ``skylight_lux`` and its standard error in ``skylight_lux_stderr``; the grid's
material writes the lux to the ``Illuminance`` AOV while letting camera rays through unchanged,
so the render result's Illuminance pass shows lux on the sensor surfaces.

Accuracy (tests/test_render_measurement.py, 256 samples): uniform sky pi L, CIE traditional
overcast 7 pi Lz / 9, sun E_n cos(i) on tilted sensors, all within 1 %; against Radiance's rtrace
on the sample office, see scripts/validate_office.py.
"""


import dataclasses
import math

import bpy
import numpy as np
from bpy_extras.io_utils import ImportHelper
from mathutils import Matrix, Vector
from mathutils.bvhtree import BVHTree

from ..core.constants import K_LM_PER_W
from ..core.errors import SkylightError
from ..core.photometry import white_surface_illuminance_lux
from ..core.pictures.draw import format_value
from ..core.sensor_batches import sample_sensors
from ..core.sensor_placement import place_sensors as place_on_surfaces
from ..core.sensor_points import grid_in_polygon, read_sensor_points
from ..core.sky_sampling import MAX_COSINE_VARIANCE, cosine_sampling_variance
from ..core.window_portals import plan_portals
from .reporting import reports_errors
from .results import grid_result, stats_line
from .sidebar import DaylightPanel, order_of, region_width
from .text import wrapped_labels
from .world import TAG as SKY_TAG

#: Custom property that marks a mesh object as a sensor grid.
SENSOR_KEY = "skylight_sensor"
#: Face attribute holding each sensor's last measured illuminance [lx].
LUX_ATTRIBUTE = "skylight_lux"
#: Face attribute holding the standard error of that reading [lx] (NaN: fewer than 2 batches).
LUX_STDERR_ATTRIBUTE = "skylight_lux_stderr"
#: Names of the calibrated render passes (AOVs).
ILLUMINANCE_AOV = "Illuminance"
#: Side of the temporary bake patches [m].
PATCH_SIZE_M = 0.01
#: Material of sensor grids (transparent, writes the Illuminance AOV).
GRID_MATERIAL = "skylight sensor"

_RAY_FLAGS = ("visible_diffuse", "visible_glossy", "visible_transmission",
              "visible_volume_scatter", "visible_shadow")


# --- grids --------------------------------------------------------------------------------


def is_sensor_grid(obj):
    """Whether ``obj`` is a mesh object marked as a sensor grid."""
    return obj is not None and obj.type == "MESH" and bool(obj.get(SENSOR_KEY, False))


def sensor_grids(scene):
    """Every sensor grid object in ``scene``, sorted by name (a stable order)."""
    return sorted((o for o in scene.objects if is_sensor_grid(o)), key=lambda o: o.name)


def find_sensor_grid(scene, name):
    """The sensor grid called ``name`` in ``scene``; SkylightError if it is missing or not one."""
    obj = scene.objects.get(name)
    if obj is None:
        names = ", ".join(o.name for o in sensor_grids(scene)) or "none"
        raise SkylightError(f"no object {name!r} in the scene (sensor grids: {names})")
    if not is_sensor_grid(obj):
        raise SkylightError(f"object {name!r} is not a skylight sensor grid; make it with "
                            "'Add sensor grid' or mark a mesh as one")
    return obj


def sensor_points(obj):
    """World-space sensor positions [m] and unit normals, one per face, in face order."""
    mesh = obj.data
    world = obj.matrix_world
    normal_matrix = world.to_3x3().inverted_safe().transposed()
    points, normals = [], []
    for poly in mesh.polygons:
        points.append(tuple(world @ poly.center))
        n = normal_matrix @ poly.normal
        normals.append(tuple(n.normalized()))
    return np.asarray(points, dtype=np.float64).reshape(-1, 3), \
        np.asarray(normals, dtype=np.float64).reshape(-1, 3)


def _grid_material():
    """Transparent to camera rays; writes the face attribute ``skylight_lux`` to the AOV."""
    material = bpy.data.materials.get(GRID_MATERIAL)
    if material is not None:
        return material
    material = bpy.data.materials.new(GRID_MATERIAL)
    if bpy.app.version < (5, 0, 0):
        material.use_nodes = True
    material.diffuse_color = (1.0, 0.4, 0.0, 0.5)
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    transparent = nodes.new("ShaderNodeBsdfTransparent")
    transparent.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    output = nodes.new("ShaderNodeOutputMaterial")
    output.target = "CYCLES"
    links.new(transparent.outputs["BSDF"], output.inputs["Surface"])
    attribute = nodes.new("ShaderNodeAttribute")
    attribute.attribute_type = "GEOMETRY"
    attribute.attribute_name = LUX_ATTRIBUTE
    aov = nodes.new("ShaderNodeOutputAOV")
    if hasattr(aov, "aov_name"):
        aov.aov_name = ILLUMINANCE_AOV
    else:
        aov.name = ILLUMINANCE_AOV
    links.new(attribute.outputs["Fac"], aov.inputs["Value"])
    return material


def mark_sensor_grid(obj):
    """Make mesh ``obj`` a sensor grid: the marker, camera-only visibility, the grid material."""
    if obj.type != "MESH":
        raise SkylightError(f"{obj.name!r} is not a mesh; a sensor grid is a mesh of sensor faces")
    obj[SENSOR_KEY] = True
    for flag in _RAY_FLAGS:
        setattr(obj, flag, False)
    obj.visible_camera = True
    obj.display_type = "WIRE"
    obj.show_wire = True
    mesh = obj.data
    mesh.materials.clear()
    mesh.materials.append(_grid_material())
    if LUX_ATTRIBUTE not in mesh.attributes:
        mesh.attributes.new(LUX_ATTRIBUTE, "FLOAT", "FACE")
    return obj


def _square(center, normal, size):
    """Corners of a square of side ``size`` centred at ``center``, counter-clockwise about ``normal``."""
    n = Vector(normal).normalized()
    t = n.orthogonal().normalized()
    b = n.cross(t)
    h = 0.5 * size
    c = Vector(center)
    return [c + h * (sx * t + sy * b) for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]


def _patch_mesh(name, points, normals, size):
    """A mesh of one square face per point (face i has vertices 4i .. 4i + 3)."""
    corners = [v[:] for p, n in zip(points, normals) for v in _square(p, n, size)]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(corners, [], np.arange(len(corners)).reshape(-1, 4).tolist())
    mesh.update()
    return mesh


def create_sensor_grid(scene, name, points_m, normals, cell_size_m=0.25, collection=None):
    """Add a sensor grid object: one square face of side ``cell_size_m`` [m] per sensor.

    Faces are centred on ``points_m`` (N, 3) [m] and face along ``normals`` (N, 3), in order.
    """
    points = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    if len(points) == 0:
        raise SkylightError("a sensor grid needs at least one point")
    if len(points) != len(normals):
        raise SkylightError("sensor points and normals differ in number")
    mesh = _patch_mesh(name, points, normals, cell_size_m)
    obj = bpy.data.objects.new(name, mesh)
    (collection or scene.collection).objects.link(obj)
    return mark_sensor_grid(obj)


def grid_over_faces(obj, face_indices, height_m, spacing_m):
    """Sensor points [m] and normals over faces of mesh ``obj`` (world space), ``height_m`` above them."""
    world = obj.matrix_world
    normal_matrix = world.to_3x3().inverted_safe().transposed()
    points, normals = [], []
    for index in face_indices:
        poly = obj.data.polygons[index]
        corners = [tuple(world @ obj.data.vertices[v].co) for v in poly.vertices]
        n = (normal_matrix @ poly.normal).normalized()
        grid = grid_in_polygon(corners, tuple(n), spacing_m, height_m)
        points.extend(grid)
        normals.extend([tuple(n)] * len(grid))
    if not points:
        raise SkylightError(f"no sensor fits on the selected faces at {spacing_m} m spacing; "
                            "use a smaller spacing")
    return np.asarray(points), np.asarray(normals)


def store_illuminance(obj, illuminance_lux, stderr_lux=None):
    """Write measured lux into the grid's face attribute (read by the Illuminance AOV) and, when
    given, each reading's standard error [lx] into ``skylight_lux_stderr``."""
    mesh = obj.data
    for name, values in ((LUX_ATTRIBUTE, illuminance_lux), (LUX_STDERR_ATTRIBUTE, stderr_lux)):
        if values is None:
            continue
        attribute = mesh.attributes.get(name) or mesh.attributes.new(name, "FLOAT", "FACE")
        attribute.data.foreach_set("value", np.asarray(values, dtype=np.float32).ravel())
    mesh.update()


def ensure_illuminance_aov(view_layer):
    """Register the Illuminance AOV (a value, lux) on ``view_layer``."""
    if ILLUMINANCE_AOV not in [a.name for a in view_layer.aovs]:
        aov = view_layer.aovs.add()
        aov.name = ILLUMINANCE_AOV
        aov.type = "VALUE"


# --- measurement --------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class BakeSettings:
    """How a sensor bake samples the light (module docstring). Each choice is unbiased; they
    differ in speed, and in whether texels are independent.

    Attributes
    ----------
    sampling_pattern : str or None
        Cycles' sampling pattern for the bake; ``BLUE_NOISE`` gives every texel its own
        randomisation that does not repeat (the tabulated Sobol one repeats: module
        docstring). None keeps the scene's.
    window_portals : bool
        Light portals over the glazing during the bake.
    diffuse_sky : bool
        A smooth skylight sky sampled by the patches' diffuse rays instead of its importance map.
    """

    sampling_pattern: str = "BLUE_NOISE"
    window_portals: bool = True
    diffuse_sky: bool = True


def _bake_material(image):
    material = bpy.data.materials.new("skylight bake white")
    if bpy.app.version < (5, 0, 0):
        material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    diffuse.inputs["Roughness"].default_value = 0.0
    output = nodes.new("ShaderNodeOutputMaterial")
    links.new(diffuse.outputs["BSDF"], output.inputs["Surface"])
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


#: Largest cosine-sampling variance of each sky image seen in this session, by session_uid and size.
_SKY_VARIANCE = {}


def _sky_cosine_variance(world):
    """Largest ``core.sky_sampling`` V [1] of a skylight world's sky texture (None: no texture).

    Kept per image for the session (the image is read once); an image with unsaved edits to its
    pixels is read again each time. The value only chooses the faster of two unbiased ways to
    sample the sky, so an out-of-date one costs time, never accuracy.
    """
    nodes = world.node_tree.nodes if world.node_tree is not None else ()
    image = next((n.image for n in nodes
                  if n.bl_idname == "ShaderNodeTexEnvironment" and n.image is not None), None)
    if image is None or min(image.size) < 2 or image.channels < 3:
        return None
    key = (image.session_uid, tuple(image.size))
    if key in _SKY_VARIANCE and not image.is_dirty:
        return _SKY_VARIANCE[key]
    width, height = image.size
    pixels = np.empty(width * height * image.channels, dtype=np.float32)
    image.pixels.foreach_get(pixels)
    texture = pixels.reshape(height, width, image.channels)[::-1, :, :3]  # bottom row first
    variance = float(cosine_sampling_variance(texture).max())
    if not image.is_dirty:
        _SKY_VARIANCE[key] = variance
    return variance


def _world_for_diffuse_sampling(scene):
    """The scene's world where the bake samples it by diffuse rays alone, else None.

    That is a skylight sky (``world.apply_world``) whose texture cosine-weighted rays sample
    well everywhere (``core.sky_sampling``: no sun or other small bright source left in it).
    """
    world = scene.world
    if world is None or not world.get(SKY_TAG) or world.library is not None:
        return None
    variance = _sky_cosine_variance(world)
    if variance is None or variance > MAX_COSINE_VARIANCE:
        return None
    return world


def sky_sampling_method(scene, settings=BakeSettings()):
    """How the sensors' bake samples the scene's world: ``"diffuse rays"`` or ``"importance map"``
    (module docstring), for the outputs' metadata."""
    diffuse = settings.diffuse_sky and _world_for_diffuse_sampling(scene) is not None
    return "diffuse rays" if diffuse else "importance map"


def _transmits(material):
    """Whether a material lets light through (a Transparent, Glass or Refraction BSDF, or a
    Principled BSDF with transmission): glazing."""
    if material is None or material.node_tree is None:
        return False
    return _tree_transmits(material.node_tree)


def _tree_transmits(tree, depth=0):
    """Whether a node tree (or a node group inside it, 8 levels deep) transmits light."""
    for node in tree.nodes:
        if node.bl_idname in _TRANSMITTING_NODES:
            return True
        if (node.bl_idname == "ShaderNodeGroup" and node.node_tree is not None and depth < 8
                and _tree_transmits(node.node_tree, depth + 1)):
            return True
        if node.bl_idname == "ShaderNodeBsdfPrincipled":
            weight = node.inputs.get("Transmission Weight") or node.inputs.get("Transmission")
            if weight is not None and (weight.is_linked or weight.default_value > 0.0):
                return True
    return False


_TRANSMITTING_NODES = {"ShaderNodeBsdfTransparent", "ShaderNodeBsdfGlass",
                       "ShaderNodeBsdfRefraction"}


def _glazing_slots(obj):
    """Whether each material slot of ``obj`` transmits light (``_transmits``)."""
    return [_transmits(slot.material) for slot in obj.material_slots]


def _render_geometry(scene):
    """World-space triangles of everything the sensors' rays can meet: (vertices (V, 3) [m],
    triangles (T, 3), object name of each triangle, whether each triangle transmits light).

    Meshes (and curves, text ... as meshes) visible to diffuse rays, instances included; sensor
    grids and objects hidden from rendering are left out.
    """
    depsgraph = bpy.context.evaluated_depsgraph_get()
    vertices, triangles, names, transmits = [], [], [], []
    offset = 0
    for instance in depsgraph.object_instances:
        obj = instance.object
        original = obj.original
        if (obj.type not in {"MESH", "CURVE", "SURFACE", "FONT", "META"} or
                is_sensor_grid(original) or original.hide_render or not obj.visible_diffuse):
            continue
        mesh = obj.to_mesh()
        try:
            mesh.calc_loop_triangles()
            count = len(mesh.loop_triangles)
            if count == 0:
                continue
            co = np.empty(3 * len(mesh.vertices), dtype=np.float64)
            mesh.vertices.foreach_get("co", co)
            tris = np.empty(3 * count, dtype=np.int64)
            mesh.loop_triangles.foreach_get("vertices", tris)
            material_index = np.empty(count, dtype=np.int64)
            mesh.loop_triangles.foreach_get("material_index", material_index)
            glazing = np.array(_glazing_slots(obj) or [False])
            matrix = np.array(instance.matrix_world, dtype=np.float64)
            co = co.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3]
            vertices.append(co)
            triangles.append(tris.reshape(-1, 3) + offset)
            names.extend([original.name] * count)
            transmits.append(glazing[np.clip(material_index, 0, len(glazing) - 1)])
            offset += len(co)
        finally:
            obj.to_mesh_clear()
    if not vertices:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), [], np.zeros(0, dtype=bool)
    return (np.concatenate(vertices), np.concatenate(triangles), names,
            np.concatenate(transmits))


def _ray_caster(scene):
    """``core.sensor_placement``'s ray caster over the scene's render geometry."""

    vertices, triangles, names, transmits = _render_geometry(scene)
    if len(triangles) == 0:
        return lambda origin, direction, distance: None
    tree = BVHTree.FromPolygons(vertices.tolist(), triangles.tolist(), all_triangles=True,
                                epsilon=0.0)

    def cast(origin, direction, distance):
        location, normal, index, hit = tree.ray_cast(Vector(origin), Vector(direction),
                                                     float(distance))
        if location is None:
            return None
        return float(hit), np.array(normal), names[index], bool(transmits[index])
    return cast


def place_sensors(scene, points_m, normals, labels):
    """``core.sensor_placement.place_sensors`` against the scene's render geometry: sensors on
    surfaces lifted, sensors inside solids refused (SkylightError naming the sensor)."""
    return place_on_surfaces(points_m, normals, _ray_caster(scene), labels)


#: Importance map of a diffuse-sampled sky while portals are in the scene [px] (module doc).
PORTAL_MAP_RESOLUTION = 32


def _glazing_rectangles(scene):
    """Rectangles over the scene's glazing faces (materials that transmit): (centre, axis u,
    axis v, normal, width, height) in world space."""
    rectangles = []
    depsgraph = bpy.context.evaluated_depsgraph_get()
    for instance in depsgraph.object_instances:
        obj = instance.object
        if obj.type != "MESH" or is_sensor_grid(obj.original) or obj.original.hide_render:
            continue
        glazing = _glazing_slots(obj)
        if not any(glazing):
            continue
        matrix = np.array(instance.matrix_world, dtype=np.float64)
        mesh = obj.to_mesh()
        try:
            for poly in mesh.polygons:
                if not glazing[min(poly.material_index, len(glazing) - 1)]:
                    continue
                corners = np.array([mesh.vertices[v].co for v in poly.vertices], dtype=np.float64)
                rectangle = _bounding_rectangle(corners @ matrix[:3, :3].T + matrix[:3, 3])
                if rectangle is not None:
                    rectangles.append(rectangle)
        finally:
            obj.to_mesh_clear()
    return rectangles


def window_portal_plan(scene, settings=BakeSettings()):
    """The portal rectangles the sensors' bake adds over the glazing and the report of how the
    panes were merged (``core.window_portals.plan_portals``); none where the scene has portals
    of its own or the settings add none (the report says which)."""
    if not settings.window_portals:
        return [], {"portals": 0, "portal_lamps": 0, "text": "window portals off"}
    if _scene_has_portals(scene):
        return [], {"portals": 0, "portal_lamps": 0,
                    "text": "the scene's own light portals are used, none added"}
    return plan_portals(_glazing_rectangles(scene))


def _bounding_rectangle(corners):
    """The rectangle in a planar polygon's plane that bounds it, along its longest edge:
    (centre, u, v, normal, width, height), or None for a degenerate polygon."""
    centre = corners.mean(axis=0)
    normal = np.zeros(3)
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):  # twice the area, along the normal
        normal += np.cross(a - centre, b - centre)
    length = np.linalg.norm(normal)
    if length < 1e-12:
        return None
    normal /= length
    edges = np.roll(corners, -1, axis=0) - corners
    u = edges[np.argmax(np.linalg.norm(edges, axis=1))]
    u = u - normal * (u @ normal)
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    a, b = (corners - centre) @ u, (corners - centre) @ v
    centre = centre + u * 0.5 * (a.max() + a.min()) + v * 0.5 * (b.max() + b.min())
    return centre, u, v, normal, float(a.max() - a.min()), float(b.max() - b.min())


def _add_portals(scene, rectangles):
    """Two portal lamps per rectangle, one facing each side (a portal serves the points in
    front of it; which side is the room is not known). Returns the objects made."""
    made = []
    for centre, u, v, normal, width, height in rectangles:
        for side in (1.0, -1.0):
            light = bpy.data.lights.new("skylight portal", "AREA")
            light.shape = "RECTANGLE"
            light.size, light.size_y = width, height
            light.cycles.is_portal = True
            obj = bpy.data.objects.new("skylight portal", light)
            z = -side * normal  # an area lamp (and a portal) faces its local -Z
            x = u
            y = np.cross(z, x)
            matrix = np.identity(4)
            matrix[:3, 0], matrix[:3, 1], matrix[:3, 2], matrix[:3, 3] = x, y, z, centre
            obj.matrix_world = Matrix(matrix.tolist())
            scene.collection.objects.link(obj)
            made.append(obj)
    return made


def _scene_has_portals(scene):
    return any(obj.type == "LIGHT" and obj.data.type == "AREA" and obj.data.cycles.is_portal
               and not obj.hide_render for obj in scene.objects)


#: The pattern a bake falls back to where the running Blender lacks the one asked for.
FALLBACK_PATTERN = "TABULATED_SOBOL"


def _set_sampling_pattern(cycles, pattern):
    """Set Cycles' sampling pattern (``FALLBACK_PATTERN`` where the running Blender lacks
    ``pattern``); returns the old one."""
    old = cycles.sampling_pattern
    for choice in ((pattern, FALLBACK_PATTERN) if pattern is not None else ()):
        try:
            cycles.sampling_pattern = choice
            break
        except TypeError:
            continue
    return old


def bake_sampling_pattern(scene, settings=BakeSettings()):
    """The sampling pattern the sensors' bake uses in the running Blender, for the record."""
    cycles = scene.cycles
    old = _set_sampling_pattern(cycles, settings.sampling_pattern)
    used = cycles.sampling_pattern
    _set_sampling_pattern(cycles, old)
    return used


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
    mesh = _patch_mesh("skylight bake patches", points, normals, PATCH_SIZE_M)
    _layout_uvs(mesh, width, height)
    image = bpy.data.images.new("skylight bake", width, height, alpha=False, float_buffer=True)
    image.colorspace_settings.name = "Non-Color"
    material = _bake_material(image)
    mesh.materials.append(material)
    patches = bpy.data.objects.new("skylight bake patches", mesh)
    scene.collection.objects.link(patches)
    for flag in _RAY_FLAGS:
        setattr(patches, flag, False)
    patches.visible_camera = True  # Cycles drops an object with no visibility at all

    view_layer = bpy.context.view_layer
    previous_active = view_layer.objects.active
    previous_selection = [o for o in view_layer.objects if o.select_get()]
    hidden = [g for g in sensor_grids(scene) if not g.hide_render]
    cycles = scene.cycles
    old_samples, old_seed = cycles.samples, cycles.seed
    rectangles, _ = window_portal_plan(scene, settings)
    portals = []
    world = _world_for_diffuse_sampling(scene) if settings.diffuse_sky else None
    old_world = ((world.cycles.sampling_method, world.cycles.sample_map_resolution)
                 if world is not None else None)
    old_pattern = cycles.sampling_pattern
    try:
        for grid in hidden:
            grid.hide_render = True
        portals = _add_portals(scene, rectangles)
        if world is not None:
            if portals or _scene_has_portals(scene):
                # Portals need the world as a lamp; a small map keeps its set-up cheap.
                world.cycles.sampling_method = "MANUAL"
                world.cycles.sample_map_resolution = PORTAL_MAP_RESOLUTION
            else:
                world.cycles.sampling_method = "NONE"
        _set_sampling_pattern(cycles, settings.sampling_pattern)
        for o in previous_selection:
            o.select_set(False)
        patches.select_set(True)
        view_layer.objects.active = patches
        if samples is not None:
            cycles.samples = int(samples)
        if seed is not None:
            cycles.seed = int(seed)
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
    finally:
        cycles.samples, cycles.seed = old_samples, old_seed
        _set_sampling_pattern(cycles, old_pattern)
        if world is not None:
            world.cycles.sampling_method, world.cycles.sample_map_resolution = old_world
        for obj in portals:
            light = obj.data
            bpy.data.objects.remove(obj)
            bpy.data.lights.remove(light)
        for grid in hidden:
            grid.hide_render = False
        bpy.data.objects.remove(patches)
        bpy.data.meshes.remove(mesh)
        bpy.data.materials.remove(material)
        bpy.data.images.remove(image)
        for o in previous_selection:
            if o.name in view_layer.objects:
                o.select_set(True)
        if previous_active is not None and previous_active.name in view_layer.objects:
            view_layer.objects.active = previous_active
    return pixels.reshape(height, width, 4)[..., :3].reshape(-1, 3)[:count].astype(np.float64)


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


# --- operators and panel ------------------------------------------------------------------


class SKYLIGHT_OT_add_sensor_grid(bpy.types.Operator):
    """Add a sensor grid over the selected faces of the active mesh (all faces in Object Mode)"""

    bl_idname = "skylight.add_sensor_grid"
    bl_label = "Add Sensor Grid"
    bl_options = {"REGISTER", "UNDO"}

    height: bpy.props.FloatProperty(name="Height", description="Height above the faces",
                                    default=0.8, subtype="DISTANCE", unit="LENGTH")
    spacing: bpy.props.FloatProperty(name="Spacing", description="Distance between sensors",
                                     default=0.5, min=0.01, subtype="DISTANCE", unit="LENGTH")

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        if obj is None or obj.type != "MESH":
            cls.poll_message_set("Select the mesh (a floor) to lay the grid over")
            return False
        if is_sensor_grid(obj):
            cls.poll_message_set("The active object is a sensor grid; select the floor")
            return False
        return True

    @reports_errors
    def execute(self, context):
        obj = context.active_object
        was_edit = obj.mode == "EDIT"
        if was_edit:
            bpy.ops.object.mode_set(mode="OBJECT")
        faces = [p.index for p in obj.data.polygons if p.select] if was_edit else []
        faces = faces or [p.index for p in obj.data.polygons]
        points, normals = grid_over_faces(obj, faces, self.height, self.spacing)
        grid = create_sensor_grid(context.scene, f"{obj.name} sensors", points, normals,
                                  cell_size_m=0.9 * self.spacing)
        _make_active(context, grid)
        self.report({"INFO"}, f"{grid.name}: {len(points)} sensors")
        return {"FINISHED"}


def _make_active(context, grid):
    """The new grid selected, active, and the Sensors list's active row."""
    for obj in context.view_layer.objects:
        obj.select_set(obj == grid)
    context.view_layer.objects.active = grid
    index = list(context.scene.objects).index(grid)
    settings = context.scene.skylight_sensor_list
    if settings.active_grid != index:
        settings.active_grid = index


class SKYLIGHT_OT_sensor_grid_from_csv(bpy.types.Operator, ImportHelper):
    """Add a sensor grid from a CSV file of x,y,z,nx,ny,nz rows (metres, normal)"""

    bl_idname = "skylight.sensor_grid_from_csv"
    bl_label = "Sensor Grid from CSV"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".csv"
    filter_glob: bpy.props.StringProperty(default="*.csv;*.txt", options={"HIDDEN"})
    cell_size: bpy.props.FloatProperty(name="Cell Size", default=0.2, min=0.001,
                                       subtype="DISTANCE", unit="LENGTH",
                                       description="Side of each sensor's face (display only)")

    @reports_errors
    def execute(self, context):
        points, normals = read_sensor_points(self.filepath)
        name = bpy.path.display_name_from_filepath(self.filepath) or "sensors"
        grid = create_sensor_grid(context.scene, name, points, normals,
                                  cell_size_m=self.cell_size)
        _make_active(context, grid)
        return {"FINISHED"}


class SKYLIGHT_OT_mark_sensor_grid(bpy.types.Operator):
    """Mark the selected meshes as sensor grids (one sensor per face centre, along its normal)"""

    bl_idname = "skylight.mark_sensor_grid"
    bl_label = "Mark as Sensor Grid"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        meshes = [o for o in context.selected_objects if o.type == "MESH"]
        if not meshes:
            self.report({"ERROR"}, "select one or more meshes to mark as sensor grids")
            return {"CANCELLED"}
        for obj in meshes:
            mark_sensor_grid(obj)
        return {"FINISHED"}


class SKYLIGHT_UL_sensor_grids(bpy.types.UIList):
    """The scene's sensor grids, with their sensor counts and, after a render, their mean."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname,
                  index=0, flt_flag=0):
        result = grid_result(item)
        figures = result.statistics() if result is not None else None
        split = layout.split(factor=0.55, align=True)
        split.prop(item, "name", text="", emboss=False, icon="LIGHTPROBE_PLANE")
        count = len(item.data.polygons)
        split.label(text=f"{count}, {format_value(figures['mean'])} {result.unit}"
                    if figures else f"{count} sensor{'' if count == 1 else 's'}")

    def filter_items(self, context, data, propname):
        objects = getattr(data, propname)
        flags = [self.bitflag_filter_item if is_sensor_grid(o) else 0 for o in objects]
        return flags, []


def _select_grid(settings, context):
    """The list's active grid becomes the active, selected object."""
    objects = context.scene.objects
    if 0 <= settings.active_grid < len(objects):
        chosen = objects[settings.active_grid]
        for obj in context.view_layer.objects:
            obj.select_set(obj == chosen)
        context.view_layer.objects.active = chosen


class SkylightSensorListState(bpy.types.PropertyGroup):
    """``Scene.skylight_sensor_list``: the sensor list's active row."""

    active_grid: bpy.props.IntProperty(name="Active Grid", default=-1, update=_select_grid)


class SKYLIGHT_PT_sensors(DaylightPanel, bpy.types.Panel):
    bl_label = "Sensors"
    bl_idname = "SKYLIGHT_PT_sensors"
    bl_order = order_of("SKYLIGHT_PT_sensors")

    def draw(self, context):
        layout = self.layout
        scene = context.scene
        layout.template_list("SKYLIGHT_UL_sensor_grids", "", scene, "objects",
                             scene.skylight_sensor_list, "active_grid", rows=2)
        grids = sensor_grids(scene)
        if not grids:
            layout.label(text="No sensor grids yet", icon="INFO")
        # The figures of the active grid (the active object's, else the list's, else the first
        # grid with results).
        index = scene.skylight_sensor_list.active_grid
        listed = scene.objects[index] if 0 <= index < len(scene.objects) else None
        chosen = next((g for g in (context.active_object, listed, *grids)
                       if g in grids and grid_result(g) is not None), None)
        result = grid_result(chosen)
        if result is not None:
            wrapped_labels(layout, f"{chosen.name}: {stats_line(result)}", region_width(context),
                           icon="COLOR")
        row = layout.row(align=True)
        row.operator(SKYLIGHT_OT_add_sensor_grid.bl_idname, icon="MESH_GRID")
        row.operator(SKYLIGHT_OT_sensor_grid_from_csv.bl_idname, text="", icon="FILE")
        row.operator(SKYLIGHT_OT_mark_sensor_grid.bl_idname, text="", icon="CHECKMARK")


classes = (SKYLIGHT_OT_add_sensor_grid, SKYLIGHT_OT_sensor_grid_from_csv,
           SKYLIGHT_OT_mark_sensor_grid, SKYLIGHT_UL_sensor_grids, SkylightSensorListState,
           SKYLIGHT_PT_sensors)


def register_extra():
    bpy.types.Scene.skylight_sensor_list = bpy.props.PointerProperty(
        type=SkylightSensorListState)


def unregister_extra():
    del bpy.types.Scene.skylight_sensor_list
