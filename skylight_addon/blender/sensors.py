"""The Sensors panel: sensor grids added over faces, read from a CSV or marked, listed, and their
last readings (the grids are ``blender.sensor_grids``, their measurement
``blender.sensor_bake``).
"""

import bpy
from bpy_extras.io_utils import ImportHelper

from ..core.pictures.draw import format_value
from ..core.sensor_points import read_sensor_points
from .reporting import reports_errors
from .results import grid_result, stats_line
from .sensor_grids import (create_sensor_grid, grid_over_faces, is_sensor_grid, mark_sensor_grid,
                           sensor_grids)
from .sidebar import DaylightPanel, order_of, region_width
from .text import wrapped_labels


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
