"""The "Render" panel: ``Scene.skylight_render`` settings and the calibrated render operator.

The render renders the world as it is by default (a generated sky, a weather hour or an
imported picture with its source lamps); "Generate First" makes the Sky panel's sky before the
render, and is refused over an imported picture (Generate Sky asks before replacing one). After
the render each sensor grid holds its readings (``results``) and the viewport's exposure is put
back (``viewport``): the render itself writes its outputs with the Standard view.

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

from ..core.deprecation import deprecation_note
from ..core.errors import SkylightError
from ..core.pictures.draw import check_range
from . import render_job
from .jobs import RUNNING, JobOperator, draw_progress, operator_key
from .results import show_render_results
from .sidebar import DaylightPanel, DaylightSubPanel, order_of, region_width, split
from .site_settings import (level_from_settings, site_from_settings, spec_from_settings,
                         time_from_settings)
from .sky_ops import sky_name
from .text import wrapped_labels
from .user_paths import absolute_path
from .viewport import apply_viewport_exposure
from .world_status import is_image_sky, world_line

#: The camera projections the render offers (``blender.cameras.PROJECTIONS``: a Blender
#: camera's, not a lens projection), or the camera's own.
_CAMERA_PROJECTIONS = [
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
        items=(("WORLD", "World as It Is", "Render the world and sun lamps as they are now (a "
                "generated sky, a weather hour or an imported picture)"),
               ("GENERATE", "Generate First", "Generate the Sky panel's sky for its site and "
                "time, then render it")),
        default="WORLD")
    samples: IntProperty(name="Image Samples", default=256, min=1, description="Camera "
                         "samples per pixel")
    sensor_samples: IntProperty(name="Bake Samples", default=4096, min=1,
                                description="Samples per illuminance sensor when Sensor Error is "
                                "0 (in 16 batches, rounded up to a multiple of 16)")
    sensor_precision: FloatProperty(
        name="Sensor Error", subtype="PERCENTAGE", default=1.0, min=0.0, max=50.0, precision=1,
        description="Sample the sensors until their relative standard error is at most this "
        "(for the Sensor Share of them); 0: a fixed number of sensor samples")
    precision_quantile: FloatProperty(
        name="Sensor Share", subtype="FACTOR", default=1.0, min=0.01, max=1.0,
        description="Fraction of the sensors that must reach the precision (1: every sensor, "
        "0.5: the median)")
    sensor_time_limit: FloatProperty(
        name="Sensor Time", default=600.0, min=1.0, subtype="TIME_ABSOLUTE",
        unit="TIME_ABSOLUTE", description="Sampling to a precision starts no batch that would "
        "end after this long")
    seed: IntProperty(name="Seed", default=0, min=0, description="Cycles noise seed")
    adaptive_threshold: FloatProperty(name="Noise Limit", default=0.0, min=0.0, precision=4,
                                      description="Adaptive sampling noise threshold of the "
                                      "camera; 0 = off")
    images: BoolProperty(name="Camera Images", default=True,
                         description="Render the camera (off: sensors only)")
    camera_projection: EnumProperty(name="Camera Projection", items=_CAMERA_PROJECTIONS,
                                    default="CAMERA", description="The camera projection the "
                                    "images are rendered with (fisheyes become square)")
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
    falsecolor_min: FloatProperty(name="Min (cd/m\u00b2)", default=10.0, min=0.0,
                                  description="Bottom of the false-colour scale [cd/m2]")
    falsecolor_max: FloatProperty(name="Max (cd/m\u00b2)", default=10000.0, min=0.0,
                                  description="Top of the false-colour scale [cd/m2]")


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


def camera_projection_of(props, notes=None):
    """The camera projection the Render settings ask for (None: the camera's own). A .blend of
    an earlier release holds it as ``projection`` (its enum index): that value is moved to
    ``camera_projection`` once, with a deprecation note appended to ``notes``."""
    if "projection" in props:
        props.camera_projection = _CAMERA_PROJECTIONS[int(props["projection"])][0]
        del props["projection"]
        if notes is not None:
            notes.append(deprecation_note("the Render setting projection",
                                          "camera_projection (Camera Projection)"))
    return None if props.camera_projection == "CAMERA" else props.camera_projection


def job_options(context, notes=None):
    """Keyword arguments of ``render_steps`` from the scene's settings (deprecation notes of
    settings saved under old names appended to ``notes``)."""
    scene = context.scene
    props = scene.skylight_render
    out_dir = absolute_path(props.out_dir)
    if not out_dir.strip():
        raise SkylightError("set an output folder in the Render panel")
    options = dict(samples=props.samples, **_sensor_sampling(props), seed=props.seed,
                   images=props.images, device=props.device, overwrite=props.overwrite,
                   adaptive_threshold=props.adaptive_threshold or None,
                   camera_projection=camera_projection_of(props, notes),
                   command="Render panel", **_falsecolor_options(props))
    if props.sky_source == "GENERATE":
        if not hasattr(scene, "skylight_site"):
            raise SkylightError("the site and sky settings are missing; enable the sky panel")
        if is_image_sky(scene.world):
            raise SkylightError(f"the world is the picture {world_line(scene.world)}: render "
                                "it with Sky 'World as It Is', or replace it with Generate Sky")

        settings = scene.skylight_site
        options.update(sky=spec_from_settings(settings), site=site_from_settings(settings),
                       when=time_from_settings(settings), sky_level=level_from_settings(settings))
    return out_dir, options


def _render_job(scene, out_dir, options):
    """``render_job.render_steps`` as a job that returns its result dict; the viewport's
    exposure is put back afterwards, however the job ends."""
    result = {}
    try:
        yield from render_job.render_steps(scene, out_dir, result=result, **options)
    finally:
        apply_viewport_exposure(scene)
    return result


def render_sky_line(context):
    """What the render will be lit by, in one line."""
    props = context.scene.skylight_render
    if props.sky_source == "GENERATE" and hasattr(context.scene, "skylight_site"):
        return f"Lit by {sky_name(context.scene.skylight_site)}, generated first"
    return f"Lit by {world_line(context.scene.world)}"


class SKYLIGHT_OT_render(JobOperator, bpy.types.Operator):
    """Calibrated render: luminance images in cd/m2 and sensor illuminance in lux"""

    bl_idname = "skylight.render"
    bl_label = "Render Calibrated"
    bl_options = {"REGISTER", "UNDO"}  # the grids' results: an undo step of their own

    job_cancelled_message = "skylight render cancelled; no outputs were written"

    def job_steps(self, context):
        notes = []
        out_dir, options = job_options(context, notes)
        for note in notes:
            self.report({"WARNING"}, note)
        return _render_job(context.scene, out_dir, options)

    @classmethod
    def poll(cls, context):
        if operator_key(cls.bl_idname) in RUNNING:
            cls.poll_message_set("A render is running (Esc cancels it)")
            return False
        return context.scene is not None

    def job_finish(self, context, result):
        summary = result.get("summary", {})
        state = bpy.context.window_manager.skylight_render_state
        state.out_dir = result.get("out_dir", "")
        shown = show_render_results(context.scene, state.out_dir, summary)
        illuminance = summary.get("illuminance", {})
        state.mean_lux = illuminance.get("mean_lux", -1.0)
        state.uniformity = illuminance.get("uniformity_min_mean") or -1.0
        state.glare = json.dumps({k: v for k, v in summary.get("glare", {}).items()
                                  if not isinstance(v, (list, dict))})
        self.report({"INFO"}, f"{len(result.get('files', []))} files in "
                    f"{result.get('out_dir')}" + (f"; {', '.join(shown)} coloured by "
                                                  "illuminance" if shown else ""))
        return {"FINISHED"}


class SKYLIGHT_PT_render(DaylightPanel, bpy.types.Panel):
    bl_label = "Render"
    bl_idname = "SKYLIGHT_PT_render"
    bl_order = order_of("SKYLIGHT_PT_render")

    def draw(self, context):
        props = context.scene.skylight_render
        layout = split(self.layout)
        width = region_width(context)
        layout.prop(props, "out_dir")
        row = layout.row(align=True)
        row.use_property_split = False
        row.prop_enum(props, "sky_source", "WORLD", text="World as It Is")
        name = sky_name(context.scene.skylight_site).split(",")[0] if hasattr(
            context.scene, "skylight_site") else "Sky"
        row.prop_enum(props, "sky_source", "GENERATE", text=f"Make {name}")
        if props.sky_source == "GENERATE":
            wrapped_labels(layout, render_sky_line(context), width, icon="WORLD")
        if not draw_progress(layout, SKYLIGHT_OT_render.bl_idname, width):
            layout.operator(SKYLIGHT_OT_render.bl_idname, icon="RENDER_STILL")


class _RenderSubPanel(DaylightSubPanel):
    bl_parent_id = "SKYLIGHT_PT_render"


class SKYLIGHT_PT_render_sampling(_RenderSubPanel, bpy.types.Panel):
    bl_label = "Sampling"
    bl_idname = "SKYLIGHT_PT_render_sampling"
    bl_order = 0

    def draw(self, context):
        props = context.scene.skylight_render
        layout = split(self.layout)
        layout.prop(props, "samples")
        column = layout.column(align=True)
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
    bl_order = 1

    def draw_header(self, context):
        self.layout.prop(context.scene.skylight_render, "images", text="")

    def draw(self, context):
        props = context.scene.skylight_render
        layout = split(self.layout)
        layout.active = props.images
        layout.prop(props, "camera_projection", text="Camera")
        layout.operator("skylight.match_photograph", text="Match Photograph...",
                        icon="IMAGE_REFERENCE")
        layout.prop(props, "falsecolor_scale", text="False Colour")
        layout.prop(props, "falsecolor_auto_range")
        column = layout.column(align=True)
        column.active = not props.falsecolor_auto_range
        column.prop(props, "falsecolor_min")
        column.prop(props, "falsecolor_max")


class SKYLIGHT_PT_render_advanced(_RenderSubPanel, bpy.types.Panel):
    bl_label = "Advanced"
    bl_idname = "SKYLIGHT_PT_render_advanced"
    bl_order = 2

    def draw(self, context):
        props = context.scene.skylight_render
        layout = split(self.layout)
        layout.prop(props, "adaptive_threshold")
        layout.prop(props, "device")
        layout.prop(props, "overwrite")
        layout.operator("skylight.calibrated_passes", icon="NODE_COMPOSITING")


classes = (SkylightRenderSettings, SkylightRenderState, SKYLIGHT_OT_render, SKYLIGHT_PT_render,
           SKYLIGHT_PT_render_sampling, SKYLIGHT_PT_render_images, SKYLIGHT_PT_render_advanced)


def register_extra():
    bpy.types.Scene.skylight_render = PointerProperty(type=SkylightRenderSettings)
    bpy.types.WindowManager.skylight_render_state = PointerProperty(type=SkylightRenderState)


def unregister_extra():
    del bpy.types.WindowManager.skylight_render_state
    del bpy.types.Scene.skylight_render
