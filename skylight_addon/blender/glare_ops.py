"""The Glare panel: the eye camera's view rendered and evaluated, its DGP class in the scene.

**Evaluate Glare** renders the eye camera (the scene camera when it is a fisheye, else the
newest camera Add Eye Camera made) with the calibrated render job (``render_job``, images only,
no sensors) into the panel's folder and evaluates the picture as ``skylight glare`` does (DGP,
DGPs, DGI, UGR, VCP, CGI, Ev). It runs as a job (``jobs``: modal with its progress in the panel
and the status bar, Esc cancels; blocking in background mode). The DGP and its class (Wienold
2009: imperceptible < 0.35 <= perceptible < 0.40 <= disturbing < 0.45 <= intolerable) are shown
in the panel and at the camera in the 3D View (``results``).
"""

import json

import bpy
from bpy.props import IntProperty, PointerProperty, StringProperty

from ..core.errors import SkylightError
from . import render_job
from .cameras import panorama_settings
from .jobs import RUNNING, JobOperator, draw_progress, operator_key
from .results import glare_record, set_glare
from .sidebar import DaylightPanel, order_of, region_width, split
from .text import wrapped_labels
from .user_paths import absolute_path
from .viewport import apply_viewport_exposure

#: The name Add Eye Camera gives its cameras (``eye_camera``).
EYE_PREFIX = "skylight eye"


def eye_camera(scene):
    """The camera glare is evaluated for: the scene camera if it is a fisheye, else the newest
    eye camera; None when there is none."""
    camera = scene.camera
    if camera is not None and camera.type == "CAMERA" and _is_fisheye(camera):
        return camera
    eyes = [o for o in scene.objects if o.type == "CAMERA" and o.name.startswith(EYE_PREFIX)]
    return eyes[-1] if eyes else None


def _is_fisheye(camera):
    data = camera.data
    return data.type == "PANO" and panorama_settings(data).panorama_type.startswith("FISHEYE")


class SkylightGlareSettings(bpy.types.PropertyGroup):
    """``Scene.skylight_glare``: where and how the eye camera's view is rendered."""

    out_dir: StringProperty(name="Output", subtype="DIR_PATH", default="//skylight_glare/",
                            description="Folder for the eye camera's luminance.exr/.hdr, "
                            "falsecolor.png and summary.json (its glare indices)")
    samples: IntProperty(name="Samples", default=64, min=1, description="Camera samples per "
                         "pixel of the eye camera's picture")
    resolution: IntProperty(name="Resolution", default=400, min=64, max=4096, subtype="PIXEL",
                            description="Width and height of the eye camera's picture [px]")


def _glare_job(scene, camera, out_dir, options):
    result = {}
    try:
        yield from render_job.render_steps(scene, out_dir, result=result, **options)
    finally:
        apply_viewport_exposure(scene)
    return camera.name, result


class SKYLIGHT_OT_evaluate_glare(JobOperator, bpy.types.Operator):
    """Render the eye camera's fisheye view and evaluate its glare (DGP and its class)"""

    bl_idname = "skylight.evaluate_glare"
    bl_label = "Evaluate Glare"
    bl_options = {"REGISTER"}

    job_cancelled_message = "glare cancelled; no outputs were written"

    @classmethod
    def poll(cls, context):
        if operator_key(cls.bl_idname) in RUNNING:
            cls.poll_message_set("Glare is being evaluated (Esc cancels)")
            return False
        if context.scene is None or eye_camera(context.scene) is None:
            cls.poll_message_set("No eye camera: press Add Eye Camera first")
            return False
        return True

    def job_steps(self, context):
        scene = context.scene
        settings = scene.skylight_glare
        camera = eye_camera(scene)
        if camera is None:
            raise SkylightError("add an eye camera first (Glare > Add Eye Camera)")
        out_dir = absolute_path(settings.out_dir)
        if not out_dir.strip():
            raise SkylightError("set an output folder in the Glare panel")
        size = int(settings.resolution)
        options = dict(samples=int(settings.samples), images=True, sensor_objects=[],
                       camera_name=camera.name, resolution=(size, size), glare=True,
                       overwrite=True, command="Glare panel")
        return _glare_job(scene, camera, out_dir, options)

    def job_finish(self, context, result):
        camera_name, outcome = result
        glare = outcome.get("summary", {}).get("glare", {})
        if "dgp" not in glare:
            self.report({"ERROR"}, "the render gave no glare indices; check the eye camera")
            return {"CANCELLED"}
        set_glare(context.scene, camera_name, glare, outcome.get("out_dir", ""))
        state = context.window_manager.skylight_render_state
        state.glare = json.dumps({k: v for k, v in glare.items()
                                  if not isinstance(v, (list, dict))})
        record = glare_record(context.scene)
        self.report({"INFO"}, f"{camera_name}: DGP {glare['dgp']:.2f}, {record['dgp_class']}")
        return {"FINISHED"}


class SKYLIGHT_PT_glare(DaylightPanel, bpy.types.Panel):
    bl_label = "Glare"
    bl_idname = "SKYLIGHT_PT_glare"
    bl_order = order_of("SKYLIGHT_PT_glare")
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        scene = context.scene
        layout = split(self.layout)
        settings = scene.skylight_glare
        width = region_width(context)
        camera = eye_camera(scene)
        layout.operator("skylight.add_eye_camera", icon="HIDE_OFF")
        layout.label(text=f"Eye: {camera.name}" if camera else "No eye camera yet",
                     icon="CAMERA_DATA" if camera else "INFO")
        layout.prop(settings, "out_dir")
        column = layout.column(align=True)
        column.prop(settings, "samples")
        column.prop(settings, "resolution")
        if not draw_progress(layout, SKYLIGHT_OT_evaluate_glare.bl_idname, width):
            layout.operator(SKYLIGHT_OT_evaluate_glare.bl_idname, icon="LIGHT_SUN")
        record = glare_record(scene)
        if record:
            column = layout.column(align=True)
            column.label(text=f"DGP {record['dgp']:.2f}, {record['dgp_class']}",
                         icon="HIDE_OFF")
            wrapped_labels(column, f"DGI {record['dgi']:.1f}, UGR {record['ugr']:.1f}, "
                           f"VCP {record['vcp']:.0f}, CGI {record['cgi']:.1f}", width)
            column.label(text=f"Ev {record['ev_lux']:.0f} lx, {record['source_count']} sources")


classes = (SkylightGlareSettings, SKYLIGHT_OT_evaluate_glare, SKYLIGHT_PT_glare)


def register_extra():
    bpy.types.Scene.skylight_glare = PointerProperty(type=SkylightGlareSettings)


def unregister_extra():
    del bpy.types.Scene.skylight_glare
