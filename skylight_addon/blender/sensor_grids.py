"""Illuminance sensors: grids of faces that read lux (measured by ``blender.sensor_bake``).

A sensor grid is a mesh object with the custom property ``skylight_sensor = True``. Each face is
one sensor at the face's centre facing along the face's normal (any direction: workplanes face
up, an eye-point sensor faces horizontally). Grids are made by "Add sensor grid" (over the
selected faces of a mesh, at a height and spacing) or from a CSV of ``x,y,z,nx,ny,nz``.

Blender's UI reads the values back: after a measurement each grid face holds its lux in the face
attribute ``skylight_lux`` and its standard error in ``skylight_lux_stderr``; the grid's
material writes the lux to the ``Illuminance`` AOV while letting camera rays through unchanged,
so the render result's Illuminance pass shows lux on the sensor surfaces.
"""

import bpy
import numpy as np
from mathutils import Vector

from ..core.errors import SkylightError
from ..core.sensor_points import grid_in_polygon
from .shader_nodes import WHITE, one_shader


#: Custom property that marks a mesh object as a sensor grid.
SENSOR_KEY = "skylight_sensor"


#: Face attribute holding each sensor's last measured illuminance [lx].
LUX_ATTRIBUTE = "skylight_lux"


#: Face attribute holding the standard error of that reading [lx] (NaN: fewer than 2 batches).
LUX_STDERR_ATTRIBUTE = "skylight_lux_stderr"


#: Names of the calibrated render passes (AOVs).
ILLUMINANCE_AOV = "Illuminance"


#: Material of sensor grids (transparent, writes the Illuminance AOV).
GRID_MATERIAL = "skylight sensor"


RAY_FLAGS = ("visible_diffuse", "visible_glossy", "visible_transmission",
              "visible_volume_scatter", "visible_shadow")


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
    material.diffuse_color = (1.0, 0.4, 0.0, 0.5)
    _, output = one_shader(material, "ShaderNodeBsdfTransparent", "ShaderNodeOutputMaterial",
                           {"Color": WHITE})
    output.target = "CYCLES"
    nodes, links = material.node_tree.nodes, material.node_tree.links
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
    for flag in RAY_FLAGS:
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


def patch_mesh(name, points, normals, size):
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
    mesh = patch_mesh(name, points, normals, cell_size_m)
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
