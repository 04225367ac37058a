"""The Capture and Meter panels of the Daylight tab, with their sub-panels and the bracket-plan
presets."""

import json

import bpy
from bl_operators.presets import AddPresetBase

from ...core.errors import SkylightError
from ..jobs import draw_progress
from ..lens import draw_lens
from ..presets import BundledPresetPanel
from ..sidebar import DaylightPanel, DaylightSubPanel, order_of, region_width, split
from ..text import wrapped_labels
from .operators import plan_settings, shutter_labels
from .runtime import RUNTIME, capture_state

#: Where bracket-plan presets live, below Blender's presets folders.
PLAN_PRESETS = "skylight/bracket_plan"


class SKYLIGHT_OT_plan_preset_add(AddPresetBase, bpy.types.Operator):
    """Save the bracket plan as a preset, or remove one"""

    bl_idname = "skylight.plan_preset_add"
    bl_label = "Add Bracket Plan Preset"
    preset_menu = "SKYLIGHT_PT_plan_presets"
    preset_subdir = PLAN_PRESETS
    preset_defines = ["capture = bpy.context.scene.skylight_capture"]
    preset_values = [f"capture.{name}" for name in (
        "plan", "step_stops", "aperture", "longest", "shortest", "long_aperture", "long_longest",
        "long_shortest", "short_aperture", "short_longest", "short_shortest", "nd_density",
        "auto_range")]


class SKYLIGHT_PT_plan_presets(BundledPresetPanel, bpy.types.Panel):
    bl_label = "Bracket Plan Presets"
    preset_subdir = PLAN_PRESETS
    preset_add_operator = "skylight.plan_preset_add"
    bundled_folder = "bracket_plan"


class SKYLIGHT_PT_capture(DaylightPanel, bpy.types.Panel):
    """The camera's connection and the session: Capture, its progress and its frames."""

    bl_idname = "SKYLIGHT_PT_capture"
    bl_label = "Capture"
    bl_order = order_of("SKYLIGHT_PT_capture")
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        settings = context.scene.skylight_capture
        state = capture_state()
        available, message = RUNTIME.gphoto2_status()
        if not available:
            box = layout.box()
            box.label(text="No camera control here", icon="ERROR")
            wrapped_labels(box, message, region_width(context))
            box.label(text="The Meter panel still works.")
        row = layout.row(align=True)
        row.enabled = available and not state.running
        row.operator("skylight.camera_connect", icon="OUTLINER_OB_CAMERA")
        wrapped_labels(layout, f"Camera: {state.camera_status}", region_width(context))
        split(layout)
        layout.prop(settings, "session_dir")
        layout.prop(settings, "use_meter")
        if state.running:
            layout.operator("skylight.capture_cancel", icon="CANCEL")
        else:
            layout.operator("skylight.capture", icon="RENDER_STILL")
        if state.running or state.progress:
            layout.progress(factor=state.progress, type="BAR",
                            text=state.status_text or "capturing")
        elif state.status_text:
            wrapped_labels(layout, state.status_text, region_width(context))
        if state.prompt_text:
            box = layout.box()
            wrapped_labels(box, state.prompt_text, region_width(context), icon="INFO")
            box.operator("skylight.capture_continue", icon="CHECKMARK")
        frames = list(state.frames)[-8:]
        if frames:
            column = layout.column(align=True)
            for item in frames:
                icon = "CHECKMARK" if item.status == "ok" else "ERROR"
                column.label(text=f"{item.index}: {item.settings}", icon=icon)


class _CaptureSubPanel(DaylightSubPanel):
    bl_parent_id = "SKYLIGHT_PT_capture"
    bl_options = set()  # open: the capture's steps are read in order


class SKYLIGHT_PT_capture_plan(_CaptureSubPanel, bpy.types.Panel):
    """The bracket: plan, apertures, shutter ranges, and what it will take."""

    bl_idname = "SKYLIGHT_PT_capture_plan"
    bl_label = "Bracket Plan"

    def draw_header_preset(self, context):
        SKYLIGHT_PT_plan_presets.draw_panel_header(self.layout)

    def draw(self, context):
        settings = context.scene.skylight_capture
        layout = split(self.layout)
        layout.prop(settings, "plan")
        layout.prop(settings, "step_stops")
        if settings.plan == "SINGLE":
            column = layout.column(align=True)
            column.prop(settings, "aperture")
            column.prop(settings, "longest")
            column.prop(settings, "shortest")
        else:
            column = layout.column(align=True)
            column.prop(settings, "long_aperture")
            column.prop(settings, "long_longest")
            column.prop(settings, "long_shortest")
            column = layout.column(align=True)
            column.prop(settings, "short_aperture")
            column.prop(settings, "short_longest")
            column.prop(settings, "short_shortest")
            column.prop(settings, "nd_density")
        layout.prop(settings, "auto_range")
        labels, own = shutter_labels(capture_state())
        width = region_width(context)
        try:
            plan = plan_settings(settings).plan(labels)
        except SkylightError as err:
            wrapped_labels(layout, str(err), width, icon="ERROR")
            return
        column = layout.column(align=True)
        for line in plan.summary():
            wrapped_labels(column, line, width)
        wrapped_labels(column, f"{len(plan.frames)} frames, {plan.range_stops:.1f} stops"
                       + ("" if own else ", on standard speeds until the camera is connected"),
                       width)


class SKYLIGHT_PT_capture_camera(_CaptureSubPanel, bpy.types.Panel):
    """The camera's settings, each chosen from the camera's own list."""

    bl_idname = "SKYLIGHT_PT_capture_camera"
    bl_label = "Camera Settings"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        settings = context.scene.skylight_capture
        layout = split(self.layout)
        column = layout.column(align=True)
        column.prop(settings, "iso")
        column.prop(settings, "white_balance")
        column.prop(settings, "image_format")
        layout.row().prop(settings, "target", expand=True)
        if settings.target == "card":
            layout.prop(settings, "delete_from_card")
        layout.prop(settings, "busy_retries")
        column = layout.column(align=True, heading="Record")
        column.prop(settings, "lens")
        column.prop(settings, "camera_profile")


class SKYLIGHT_PT_capture_sky(_CaptureSubPanel, bpy.types.Panel):
    """Sky from Session: merge, calibrate with the session's reading, import as the world."""

    bl_idname = "SKYLIGHT_PT_capture_sky"
    bl_label = "Sky from Session"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        settings = context.scene.skylight_capture
        state = capture_state()
        layout = split(self.layout)
        draw_lens(layout, settings.lens_geometry, circle=False, orientation=False)
        layout.prop(settings, "sky_width")
        if not draw_progress(layout, "skylight.sky_from_session", region_width(context)):
            layout.operator("skylight.sky_from_session", icon="WORLD")
        if state.sky_steps:
            column = layout.column(align=True)
            for step in json.loads(state.sky_steps):
                wrapped_labels(column, f"{step['step'].capitalize()}: {step['result']}",
                               region_width(context))


class SKYLIGHT_PT_meter(DaylightPanel, bpy.types.Panel):
    bl_idname = "SKYLIGHT_PT_meter"
    bl_label = "Meter"
    bl_order = order_of("SKYLIGHT_PT_meter")
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        settings = context.scene.skylight_capture
        layout = split(self.layout)
        layout.prop(settings, "meter_model")
        row = layout.row(align=True)
        row.prop(settings, "meter_port")
        row.operator("skylight.meter_refresh_ports", text="", icon="FILE_REFRESH")
        if RUNTIME.ports and not settings.meter_port:
            layout.operator("skylight.meter_refresh_ports", icon="PLUGIN",
                            text=f"Use {RUNTIME.ports[0]['device']}")
        elif not RUNTIME.ports:
            layout.label(text="No serial port found yet", icon="INFO")
        if RUNTIME.meter is not None:
            layout.label(text=f"{RUNTIME.meter.message}, Esc cancels", icon="TIME")
        else:
            layout.operator("skylight.meter_read", icon="LIGHT_SUN")
        readings = list(capture_state().readings)[-8:]
        if readings:
            layout.separator()
            column = layout.column(align=True)
            for item in reversed(readings):
                value = f"{item.value:g} {item.unit}" if item.has_value else "no value"
                when = item.time[11:19] if len(item.time) >= 19 else item.time
                column.label(text=f"{when} UTC  {value}  {item.status}")


class SKYLIGHT_PT_meter_advanced(DaylightSubPanel, bpy.types.Panel):
    bl_idname = "SKYLIGHT_PT_meter_advanced"
    bl_label = "Advanced"
    bl_parent_id = "SKYLIGHT_PT_meter"

    def draw(self, context):
        settings = context.scene.skylight_capture
        column = split(self.layout).column(align=True)
        column.prop(settings, "meter_timeout")
        column.prop(settings, "meter_retries")
        column.prop(settings, "meter_pc_wait")


classes = (SKYLIGHT_OT_plan_preset_add, SKYLIGHT_PT_plan_presets, SKYLIGHT_PT_capture,
           SKYLIGHT_PT_capture_plan, SKYLIGHT_PT_capture_camera, SKYLIGHT_PT_capture_sky,
           SKYLIGHT_PT_meter, SKYLIGHT_PT_meter_advanced)
