"""File > Import > Radiance Scene (.rad): Radiance models as meshes, materials and sensor grids.

``import_radiance`` is the one code path (the operator, the file drop and ``skylight
import-rad`` call it): ``core.radiance`` reads the scene files (``!xform`` evaluated, no other
command run), tessellates the curved surfaces to the chord tolerance and reads the materials;
here each material becomes a Cycles material around its Radiance node group
(``blender.materials``) and one mesh object per material holds its surfaces, in a new
collection named after the first file. Sensor files (``.pts``) become sensor grids
(``blender.sensor_grids``).

Axes and units: Radiance's +Y is north by convention, as in Blender; a model drawn with north
elsewhere is rotated by ``north_deg`` (the compass direction of the model's north, measured
clockwise from its +Y) so that north is +Y. Coordinates are taken as metres times ``scale``.
"""

import math
from pathlib import Path

import bpy
import numpy as np
from bpy.props import CollectionProperty, EnumProperty, FloatProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from ..core.errors import SkylightError
from ..core.limits import require_number, require_positive
from ..core.radiance import DEFAULT_TOLERANCE_M, material_spec, read_points, read_scene
from ..core.radiance.geometry import meshes_by_material
from .materials import radiance_material
from .reporting import reports_errors
from .sensor_grids import create_sensor_grid

#: Scene and sensor file extensions the importer takes.
SCENE_EXTENSIONS = (".rad",)
SENSOR_EXTENSIONS = (".pts",)
EMITTER_CHOICES = ("refuse", "emit", "skip")
PATTERN_CHOICES = ("ignore", "refuse")


def _placement(scale, north_deg):
    """The 3 x 3 matrix from the model's coordinates to Blender's [m]."""
    a = math.radians(north_deg)
    rotation = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0],
                         [0.0, 0.0, 1.0]])
    return scale * rotation


def _cell_size(points_m):
    """A sensor face's side: 0.9 of the nearest other sensor's distance, from 1 cm to 0.5 m."""
    if len(points_m) < 2:
        return 0.1
    sample = points_m[:2000]
    d = np.linalg.norm(sample[:, None, :] - sample[None, :, :], axis=-1)
    d[d == 0.0] = np.inf
    nearest = float(np.median(d.min(axis=1)))
    return float(np.clip(0.9 * nearest, 0.01, 0.5)) if np.isfinite(nearest) else 0.1


def import_radiance(scene, scene_paths, sensor_paths=(), tolerance_m=DEFAULT_TOLERANCE_M,
                    scale=1.0, north_deg=0.0, emitters="refuse", patterns="ignore"):
    """Import Radiance scene files and sensor files into ``scene``.

    Parameters
    ----------
    scene : bpy.types.Scene
    scene_paths : sequence of str
        ``.rad`` files, read in order (the first one's folder is the scene's folder).
    sensor_paths : sequence of str
        ``.pts`` files (``x y z dx dy dz`` a line), each a sensor grid.
    tolerance_m : float
        Chord tolerance of curved surfaces [m] (after ``scale``).
    scale : float
        Metres per scene unit.
    north_deg : float
        Compass direction of the model's north, clockwise from its +Y [degrees].
    emitters, patterns : str
        ``core.radiance.material_spec``'s choices for light sources and patterns.

    Returns
    -------
    dict
        What was made: ``collection``, ``objects``, ``faces``, ``materials`` (name: kind),
        ``sensor_grids`` (name: count), ``files`` and ``notes``.
    """
    scale = require_positive(scale, "scale", 1e6)
    tolerance_m = require_positive(tolerance_m, "tolerance", 10.0, "m")
    north_deg = require_number(north_deg, "north", -360.0, 360.0, "degrees")
    if emitters not in EMITTER_CHOICES or patterns not in PATTERN_CHOICES:
        raise SkylightError(f"emitters must be one of {', '.join(EMITTER_CHOICES)} and patterns "
                            f"one of {', '.join(PATTERN_CHOICES)}")
    if not scene_paths:
        raise SkylightError("no .rad scene file given; name one")
    read = read_scene(scene_paths)
    sensors = [(Path(p), *read_points(p)) for p in sensor_paths]  # all read before any change
    notes = list(read.notes)
    specs = {}
    for surface in read.surfaces:
        name = surface.material.name
        if name not in specs:
            spec = material_spec(surface.material, surface.patterns, emitters, patterns)
            specs[name] = spec
            if spec is not None:
                notes.extend(spec.notes)
            else:
                notes.append(f"{surface.material.where}: {surface.material.type} {name} is a "
                             "light source and its surfaces are left out")
    kept = [s for s in read.surfaces if specs[s.material.name] is not None]
    meshes = meshes_by_material(kept, tolerance_m / scale)
    placement = _placement(scale, north_deg)

    collection = bpy.data.collections.new(Path(scene_paths[0]).stem)
    scene.collection.children.link(collection)
    made_materials = {}
    objects, faces_total = [], 0
    for name, (vertices, faces) in meshes.items():
        material = radiance_material(specs[name])
        made_materials[name] = specs[name].kind
        mesh = bpy.data.meshes.new(name)
        mesh.from_pydata((vertices @ placement.T).tolist(), [], faces)
        mesh.validate()
        mesh.materials.append(material)
        obj = bpy.data.objects.new(name, mesh)
        obj["skylight_radiance_material"] = specs[name].kind
        collection.objects.link(obj)
        objects.append(obj.name)
        faces_total += len(faces)
    grids = {}
    for path, points, normals in sensors:
        points_m = points @ placement.T
        grid = create_sensor_grid(scene, path.stem, points_m, normals @ placement.T / scale,
                                  cell_size_m=_cell_size(points_m), collection=collection)
        grids[grid.name] = len(points)
    return {"collection": collection.name, "objects": objects, "faces": faces_total,
            "materials": made_materials, "sensor_grids": grids,
            "files": [str(p) for p in read.files], "notes": notes}


class SKYLIGHT_OT_import_radiance(bpy.types.Operator, ImportHelper):
    """Import a Radiance scene (.rad, with its !xform files) and sensor files (.pts)"""

    bl_idname = "skylight.import_radiance"
    bl_label = "Import Radiance Scene"
    bl_options = {"REGISTER", "UNDO", "PRESET"}

    filename_ext = ".rad"
    filter_glob: StringProperty(default="*.rad;*.pts", options={"HIDDEN"})
    files: CollectionProperty(type=bpy.types.OperatorFileListElement,
                              options={"HIDDEN", "SKIP_SAVE"})
    directory: StringProperty(subtype="DIR_PATH", options={"HIDDEN", "SKIP_SAVE"})
    tolerance: FloatProperty(
        name="Tolerance", description="Largest distance of a facet from a curved surface "
        "(spheres, cones, cylinders, rings)", default=DEFAULT_TOLERANCE_M, min=1e-5, max=10.0,
        subtype="DISTANCE", unit="LENGTH")
    scale: FloatProperty(name="Scale", description="Metres per unit of the model (0.001 for a "
                         "model in millimetres)", default=1.0, min=1e-6, max=1e6)
    north: FloatProperty(
        name="North", description="Compass direction of the model's north, clockwise from its "
        "+Y (0: +Y is north, Radiance's convention)", default=0.0, min=-2 * math.pi,
        max=2 * math.pi, subtype="ANGLE", unit="ROTATION")
    emitters: EnumProperty(
        name="Light Sources", default="refuse",
        items=[("refuse", "Refuse", "A daylight model has no light sources: stop with a message"),
               ("emit", "Emit", "glow, light and illum become Cycles emitters"),
               ("skip", "Skip", "Leave out the surfaces of light sources")])
    patterns: EnumProperty(
        name="Patterns", default="ignore",
        items=[("ignore", "Ignore", "Use the plain material, with a note"),
               ("refuse", "Refuse", "Stop at the first pattern or texture")])

    @classmethod
    def poll(cls, context):
        if context.scene is None:
            cls.poll_message_set("Needs a scene to import into")
            return False
        return True

    def _paths(self):
        folder = Path(self.directory) if self.directory else Path(self.filepath).parent
        names = [f.name for f in self.files if f.name] or [Path(self.filepath).name]
        paths = [str(folder / n) for n in names]
        scenes = [p for p in paths if p.lower().endswith(SCENE_EXTENSIONS)]
        sensors = [p for p in paths if p.lower().endswith(SENSOR_EXTENSIONS)]
        return scenes, sensors

    def invoke(self, context, event):
        if self.filepath or len(self.files):  # a dropped file: options only
            return self.invoke_popup(context) if hasattr(self, "invoke_popup") else \
                self.execute(context)
        return ImportHelper.invoke(self, context, event)

    @reports_errors
    def execute(self, context):
        scenes, sensors = self._paths()
        if not scenes:
            raise SkylightError("no .rad file chosen; pick the scene's .rad file (sensor .pts "
                                "files may be picked with it)")
        result = import_radiance(context.scene, scenes, sensors, self.tolerance, self.scale,
                                 math.degrees(self.north), self.emitters, self.patterns)
        for note in result["notes"][:10]:
            self.report({"WARNING"}, note)
        if len(result["notes"]) > 10:
            self.report({"WARNING"}, f"and {len(result['notes']) - 10} more notes")
        grids = sum(result["sensor_grids"].values())
        self.report({"INFO"}, f"Imported {result['faces']:,} faces in {len(result['objects'])} "
                    f"objects, {len(result['materials'])} materials, {grids} sensors")
        return {"FINISHED"}


class SKYLIGHT_FH_radiance(bpy.types.FileHandler):
    """Dropping a .rad scene on the 3D View offers Import Radiance Scene."""

    bl_idname = "SKYLIGHT_FH_radiance"
    bl_label = "Radiance Scene"
    bl_import_operator = SKYLIGHT_OT_import_radiance.bl_idname
    bl_file_extensions = ";".join(SCENE_EXTENSIONS + SENSOR_EXTENSIONS)

    @classmethod
    def poll_drop(cls, context):
        return context.area is not None and context.area.type == "VIEW_3D"


def _menu_import(self, context):
    self.layout.operator(SKYLIGHT_OT_import_radiance.bl_idname, text="Radiance Scene (.rad)")


classes = (SKYLIGHT_OT_import_radiance, SKYLIGHT_FH_radiance)


def register_extra():
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def unregister_extra():
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
