"""The Results panel: what the viewport shows after a render or an annual job, the active
sensor's reading, and the render's images in an Image Editor.

**Open Images** loads the last render's ``falsecolor.png`` and ``illuminance.png`` and shows them
side by side in a new window's Image Editors (in background mode it only loads them).
"""

from pathlib import Path

import bpy

from . import results
from .results import active_sensor, grid_result, sensor_under
from .sensor_grids import sensor_grids
from .sidebar import DaylightPanel, order_of, region_width
from .text import wrapped_labels
from .view_handlers import redraw_views

#: The render's pictures the button opens, in order.
RESULT_IMAGES = ("falsecolor.png", "illuminance.png")


def _result_images(out_dir):
    return [Path(out_dir) / name for name in RESULT_IMAGES if (Path(out_dir) / name).is_file()]


def _load(path):
    """The image of ``path``, loaded once and reloaded when it is there already."""
    image = bpy.data.images.load(str(path), check_existing=True)
    image.reload()
    return image


class SKYLIGHT_OT_open_result_images(bpy.types.Operator):
    """Open the last render's false colour picture and illuminance heat map in an Image
    Editor window"""

    bl_idname = "skylight.open_result_images"
    bl_label = "Open Images"

    @classmethod
    def poll(cls, context):
        out_dir = context.window_manager.skylight_render_state.out_dir
        if not out_dir or not _result_images(out_dir):
            cls.poll_message_set("No render yet: the false colour and heat map come with "
                                 "Render Calibrated")
            return False
        return True

    def execute(self, context):
        images = [_load(p) for p in _result_images(context.window_manager.skylight_render_state
                                                   .out_dir)]
        if context.window is None or bpy.app.background:
            self.report({"INFO"}, f"loaded {', '.join(i.name for i in images)}")
            return {"FINISHED"}
        windows = set(context.window_manager.windows[:])
        bpy.ops.wm.window_new()
        window = next(w for w in context.window_manager.windows if w not in windows)
        area = window.screen.areas[0]
        area.type = "IMAGE_EDITOR"
        area.spaces.active.image = images[0]
        if len(images) > 1:
            with context.temp_override(window=window, area=area, screen=window.screen):
                bpy.ops.screen.area_split(direction="VERTICAL", factor=0.5)
            other = next(a for a in window.screen.areas if a != area)
            other.type = "IMAGE_EDITOR"
            other.spaces.active.image = images[1]
        self.report({"INFO"}, f"opened {', '.join(i.name for i in images)}")
        return {"FINISHED"}


class SKYLIGHT_OT_probe_sensors(bpy.types.Operator):
    """Show the reading of the sensor under the mouse in the 3D View (Esc or right-click
    ends)"""

    bl_idname = "skylight.probe_sensors"
    bl_label = "Probe Sensors"

    @classmethod
    def poll(cls, context):
        if context.area is None or context.area.type != "VIEW_3D":
            cls.poll_message_set("Probe from the 3D View's sidebar")
            return False
        if not any(grid_result(g) for g in sensor_grids(context.scene)):
            cls.poll_message_set("No results on the sensor grids yet: Render Calibrated")
            return False
        return True

    def invoke(self, context, event):
        self._area = context.area
        context.window_manager.modal_handler_add(self)
        context.workspace.status_text_set("Probe Sensors: move over a grid; Esc or "
                                          "right-click ends")
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type in {"ESC", "RIGHTMOUSE"} and event.value == "PRESS":
            results.HOVER.clear()
            context.workspace.status_text_set(None)
            redraw_views()
            return {"FINISHED"}
        if event.type == "MOUSEMOVE":
            region = next((r for r in self._area.regions if r.type == "WINDOW"), None)
            view = self._area.spaces.active.region_3d
            if region is not None:
                xy = (event.mouse_x - region.x, event.mouse_y - region.y)
                grids = [g for g in sensor_grids(context.scene) if grid_result(g)]
                scale = context.preferences.system.ui_scale
                found = sensor_under(region, view, grids, xy, results.HOVER_PX * scale)
                results.HOVER.clear()
                if found is not None:
                    results.HOVER.update(grid=found[0].name, index=found[1])
                self._area.tag_redraw()
        return {"PASS_THROUGH"}


class SKYLIGHT_PT_results(DaylightPanel, bpy.types.Panel):
    bl_label = "Results"
    bl_idname = "SKYLIGHT_PT_results"
    bl_order = order_of("SKYLIGHT_PT_results")

    def draw_header(self, context):
        self.layout.prop(context.scene.skylight_results, "show", text="")

    def draw(self, context):
        layout = self.layout
        width = region_width(context)
        shown = [(g, r) for g in sensor_grids(context.scene) for r in (grid_result(g),) if r]
        if not shown:
            wrapped_labels(layout, "Nothing yet: Render Calibrated colours the sensor grids "
                           "by their illuminance", width, icon="INFO")
        else:
            quantities = sorted({f"{r.quantity} [{r.unit}]" for _, r in shown})
            wrapped_labels(layout, f"Shown: {', '.join(quantities)} (Sensors lists the "
                           "figures)", width, icon="COLOR")
        sensor = active_sensor(context)
        if sensor is not None:
            wrapped_labels(layout, sensor[0].sensor_line(sensor[1]), width, icon="DOT")
        row = layout.row(align=True)
        row.operator(SKYLIGHT_OT_probe_sensors.bl_idname, icon="EYEDROPPER")
        row.operator(SKYLIGHT_OT_open_result_images.bl_idname, icon="IMAGE")


classes = (SKYLIGHT_OT_open_result_images, SKYLIGHT_OT_probe_sensors, SKYLIGHT_PT_results)
