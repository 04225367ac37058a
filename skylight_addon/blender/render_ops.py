"""The "Render" panel: ``Scene.skylight_render`` settings and the calibrated render operator.

The operator runs :func:`render_job.render_steps` (the same job as ``skylight render``) as a
:mod:`jobs` job: in the UI a window timer advances it one step at a time (sky, sensors, camera,
outputs), the status bar shows the progress and Esc cancels between steps (the staging folder is
removed, no outputs are left); in background mode (``bpy.app.background``) it runs to the end
before returning.
"""

import json

import bpy
from bpy.props import (
    BoolProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from ..core.errors import SkylightError
from . import render_job
from .jobs import JobOperator, draw_progress
from .sidebar import DaylightPanel
from .text import wrapped_labels
from .user_paths import absolute_path

_PROJECTIONS = [
    ("CAMERA", "Camera's Own", "Render the camera as it is set up"),
    ("perspective", "Perspective", "Perspective camera (Radiance -vtv)"),
    ("fisheye-equidistant", "Fisheye Equidistant", "180-degree angular fisheye (Radiance -vta)"),
    ("fisheye-equisolid", "Fisheye Equisolid", "180-degree equal-area fisheye (no Radiance "
     "view type)"),
]


class SkylightRenderSettings(bpy.types.PropertyGroup):
    """Settings of a calibrated render (``skylight render`` options)."""

    out_dir: StringProperty(name="Output", subtype="DIR_PATH", default="//skylight_render/",
                            description="Folder for luminance.exr/.hdr, falsecolor.png, "
                            "illuminance.csv/.png and summary.json")
    sky_source: EnumProperty(
        name="Sky", description="What lights the render",
        items=(("PANEL", "Sky Panel", "Generate the Sky panel's sky for its site and time first"),
               ("WORLD", "Scene World", "Keep the scene's world and sun lamps as they are")),
        default="PANEL")
    samples: IntProperty(name="Samples", default=256, min=1, description="Camera samples per "
                         "pixel")
    sensor_samples: IntProperty(name="Sensors", default=4096, min=1,
                                description="Samples per illuminance sensor when Precision is "
                                "0 (in 16 batches, rounded up to a multiple of 16)")
    sensor_precision: FloatProperty(
        name="Precision", subtype="PERCENTAGE", default=2.0, min=0.0, max=50.0, precision=1,
        description="Sample the sensors until their relative standard error is at most this "
        "(for the Quantile of them); 0: a fixed number of sensor samples")
    precision_quantile: FloatProperty(
        name="Quantile", subtype="FACTOR", default=1.0, min=0.01, max=1.0,
        description="Fraction of the sensors that must reach the precision (1: every sensor, "
        "0.5: the median)")
    sensor_time_limit: FloatProperty(
        name="Time Limit", default=600.0, min=1.0, subtype="TIME_ABSOLUTE",
        unit="TIME_ABSOLUTE", description="Sampling to a precision starts no batch that would "
        "end after this long")
    seed: IntProperty(name="Seed", default=0, min=0, description="Cycles noise seed")
    adaptive_threshold: FloatProperty(name="Noise Limit", default=0.0, min=0.0, precision=4,
                                      description="Adaptive sampling noise threshold of the "
                                      "camera; 0 = off")
    images: BoolProperty(name="Camera Images", default=True,
                         description="Render the camera (off: sensors only)")
    projection: EnumProperty(name="Projection", items=_PROJECTIONS, default="CAMERA")
    device: EnumProperty(name="Device", items=[
        ("CPU", "CPU", "Render on the CPU"),
        ("GPU", "GPU", "Render on a GPU through Cycles' CUDA, OptiX, HIP, Metal or oneAPI"),
        ("AUTO", "Auto", "A GPU where Cycles has one, else the CPU")], default="CPU")
    overwrite: BoolProperty(name="Overwrite", default=False,
                            description="Replace earlier outputs in the folder")
    falsecolor_scale: EnumProperty(
        name="Scale", default="LOG", description="False-colour luminance scale",
        items=[("LOG", "Logarithmic", "Logarithmic luminance scale"),
               ("LINEAR", "Linear", "Linear luminance scale")])
    falsecolor_auto_range: BoolProperty(name="Automatic Range", default=True,
                                        description="Choose the scale's range from the image")
    falsecolor_min: FloatProperty(name="Minimum", default=10.0, min=0.0,
                                  description="Bottom of the false-colour scale [cd/m2]")
    falsecolor_max: FloatProperty(name="Maximum", default=10000.0, min=0.0,
                                  description="Top of the false-colour scale [cd/m2]")
    glare: BoolProperty(name="Glare Indices", default=False,
                        description="The fisheye camera picture's DGP, DGPs, DGI, UGR, VCP, CGI "
                        "and vertical illuminance (as skylight glare evaluates a picture)")


class SkylightRenderState(bpy.types.PropertyGroup):
    """``WindowManager.skylight_render_state``: the last render's results (run-time state,
    never saved in a .blend)."""

    out_dir: StringProperty(name="Last Output", subtype="DIR_PATH")
    mean_lux: FloatProperty(name="Workplane Mean", description="Mean illuminance of the first "
                            "sensor grid [lx]", default=-1.0)
    uniformity: FloatProperty(name="Uniformity", description="Minimum over mean illuminance "
                              "[-]", default=-1.0)
    glare: StringProperty(name="Glare", description="The last render's glare indices (JSON)")
    annual_metric: StringProperty(name="Annual Metric", description="The annual metric shown "
                                  "on the sensor grids")
    annual_summary: StringProperty(name="Annual Summary", description="sDA and ASE of the "
                                   "annual job shown")


def _falsecolor_options(props):
    """``falsecolor_log`` / ``falsecolor_range`` for the render job, checked as the CLI does."""
    from ..core.outputs._draw import check_range

    log = props.falsecolor_scale == "LOG"
    options = {"falsecolor_log": log}
    if not props.falsecolor_auto_range:
        value_range = (props.falsecolor_min, props.falsecolor_max)
        check_range(*value_range, log=log)
        options["falsecolor_range"] = value_range
    return options


def _sensor_sampling(props):
    """How the render job samples the sensors: to the precision, or a fixed number of samples."""
    if props.sensor_precision > 0.0:
        return {"precision": props.sensor_precision / 100.0,
                "precision_quantile": props.precision_quantile,
                "time_limit_s": props.sensor_time_limit}
    return {"sensor_samples": props.sensor_samples}


def job_options(context):
    """Keyword arguments of ``render_steps`` from the scene's settings."""
    scene = context.scene
    props = scene.skylight_render
    out_dir = absolute_path(props.out_dir)
    if not out_dir.strip():
        raise SkylightError("set an output folder in the Render panel")
    options = dict(samples=props.samples, **_sensor_sampling(props), seed=props.seed,
                   images=props.images, device=props.device, overwrite=props.overwrite,
                   glare=props.glare,
                   adaptive_threshold=props.adaptive_threshold or None,
                   projection=None if props.projection == "CAMERA" else props.projection,
                   command="Render panel", **_falsecolor_options(props))
    if props.sky_source == "PANEL":
        if not hasattr(scene, "skylight_site"):
            raise SkylightError("the site and sky settings are missing; enable the sky panel")
        from .site_props import (
            level_from_settings,
            site_from_settings,
            spec_from_settings,
            time_from_settings,
        )

        settings = scene.skylight_site
        options.update(sky=spec_from_settings(settings), site=site_from_settings(settings),
                       when=time_from_settings(settings), sky_level=level_from_settings(settings))
    return out_dir, options


def _render_job(scene, out_dir, options):
    """``render_job.render_steps`` as a job that returns its result dict."""
    result = {}
    yield from render_job.render_steps(scene, out_dir, result=result, **options)
    return result


class SKYLIGHT_OT_render(JobOperator, bpy.types.Operator):
    """Calibrated render: luminance images in cd/m2 and sensor illuminance in lux"""

    bl_idname = "skylight.render"
    bl_label = "Render Calibrated"
    bl_options = {"REGISTER"}

    job_cancelled_message = "skylight render cancelled; no outputs were written"

    def job_steps(self, context):
        out_dir, options = job_options(context)
        return _render_job(context.scene, out_dir, options)

    def job_finish(self, context, result):
        summary = result.get("summary", {})
        state = bpy.context.window_manager.skylight_render_state
        state.out_dir = result.get("out_dir", "")
        illuminance = summary.get("illuminance", {})
        state.mean_lux = illuminance.get("mean_lux", -1.0)
        state.uniformity = illuminance.get("uniformity_min_mean") or -1.0
        state.glare = json.dumps({k: v for k, v in summary.get("glare", {}).items()
                                  if not isinstance(v, (list, dict))})
        self.report({"INFO"}, f"skylight: {len(result.get('files', []))} files in "
                    f"{result.get('out_dir')}")
        return {"FINISHED"}


def _split(layout):
    layout.use_property_split = True
    layout.use_property_decorate = False
    return layout


class SKYLIGHT_PT_render(DaylightPanel, bpy.types.Panel):
    bl_label = "Render"
    bl_idname = "SKYLIGHT_PT_render"

    def draw(self, context):
        props = context.scene.skylight_render
        layout = _split(self.layout)
        layout.prop(props, "out_dir")
        layout.prop(props, "sky_source")
        width = context.region.width if context.region is not None else 300
        if not draw_progress(layout, SKYLIGHT_OT_render.bl_idname, width):
            layout.operator(SKYLIGHT_OT_render.bl_idname, icon="RENDER_STILL")
        layout.operator("skylight.calibrated_passes", icon="NODE_COMPOSITING")
        state = bpy.context.window_manager.skylight_render_state
        if state.out_dir:
            column = layout.column(align=True)
            column.label(text=bpy.path.basename(state.out_dir.rstrip("/\\")) or state.out_dir,
                         icon="FILE_FOLDER")
            if state.mean_lux >= 0.0:
                column.label(text=f"Workplane mean {state.mean_lux:.0f} lx"
                             + (f", uniformity {state.uniformity:.2f}"
                                if state.uniformity >= 0.0 else ""))


class _RenderSubPanel(DaylightPanel):
    bl_parent_id = "SKYLIGHT_PT_render"


class SKYLIGHT_PT_render_sampling(_RenderSubPanel, bpy.types.Panel):
    bl_label = "Sampling"
    bl_idname = "SKYLIGHT_PT_render_sampling"

    def draw(self, context):
        props = context.scene.skylight_render
        layout = _split(self.layout)
        layout.prop(props, "samples")
        column = layout.column(align=True, heading="Sensors")
        column.prop(props, "sensor_precision")
        if props.sensor_precision > 0.0:
            column.prop(props, "precision_quantile")
            column.prop(props, "sensor_time_limit")
        else:
            column.prop(props, "sensor_samples")
        layout.prop(props, "seed")


class SKYLIGHT_PT_render_images(_RenderSubPanel, bpy.types.Panel):
    bl_label = "Camera Images"
    bl_idname = "SKYLIGHT_PT_render_images"

    def draw_header(self, context):
        self.layout.prop(context.scene.skylight_render, "images", text="")

    def draw(self, context):
        props = context.scene.skylight_render
        layout = _split(self.layout)
        layout.active = props.images
        layout.prop(props, "projection")
        layout.operator("skylight.match_photograph", text="Match Photograph...",
                        icon="IMAGE_REFERENCE")
        layout.prop(props, "falsecolor_scale", text="False Colour")
        layout.prop(props, "falsecolor_auto_range")
        column = layout.column(align=True)
        column.active = not props.falsecolor_auto_range
        column.prop(props, "falsecolor_min")
        column.prop(props, "falsecolor_max")


class SKYLIGHT_PT_render_glare(_RenderSubPanel, bpy.types.Panel):
    bl_label = "Glare"
    bl_idname = "SKYLIGHT_PT_render_glare"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        from ..core.glare.indices import dgp_class

        layout = self.layout
        layout.prop(context.scene.skylight_render, "glare")
        layout.operator("skylight.add_eye_camera", icon="HIDE_OFF")
        state = context.window_manager.skylight_render_state
        glare = json.loads(state.glare) if state.glare else {}
        if glare:
            column = layout.column(align=True)
            column.label(text=f"DGP {glare['dgp']:.2f}, {dgp_class(glare['dgp'])}")
            column.label(text=f"DGI {glare['dgi']:.1f}, UGR {glare['ugr']:.1f}")
            column.label(text=f"VCP {glare['vcp']:.0f}, CGI {glare['cgi']:.1f}")
            column.label(text=f"Ev {glare['ev_lux']:.0f} lx, {glare['source_count']} sources")


class SKYLIGHT_PT_render_annual(_RenderSubPanel, bpy.types.Panel):
    bl_label = "Annual"
    bl_idname = "SKYLIGHT_PT_render_annual"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        layout.operator("skylight.show_annual_metric", text="Show Annual Metric...",
                        icon="MOD_VERTEX_WEIGHT")
        state = context.window_manager.skylight_render_state
        width = context.region.width if context.region is not None else 300
        for text in (state.annual_metric, state.annual_summary):
            if text:
                wrapped_labels(layout, text, width)


class SKYLIGHT_PT_render_advanced(_RenderSubPanel, bpy.types.Panel):
    bl_label = "Advanced"
    bl_idname = "SKYLIGHT_PT_render_advanced"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        props = context.scene.skylight_render
        layout = _split(self.layout)
        layout.prop(props, "adaptive_threshold")
        layout.prop(props, "device")
        layout.prop(props, "overwrite")


classes = (SkylightRenderSettings, SkylightRenderState, SKYLIGHT_OT_render, SKYLIGHT_PT_render,
           SKYLIGHT_PT_render_sampling, SKYLIGHT_PT_render_images, SKYLIGHT_PT_render_glare,
           SKYLIGHT_PT_render_annual, SKYLIGHT_PT_render_advanced)


def register_extra():
    bpy.types.Scene.skylight_render = PointerProperty(type=SkylightRenderSettings)
    bpy.types.WindowManager.skylight_render_state = PointerProperty(type=SkylightRenderState)


def unregister_extra():
    del bpy.types.WindowManager.skylight_render_state
    del bpy.types.Scene.skylight_render
