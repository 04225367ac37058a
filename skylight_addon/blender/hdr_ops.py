"""HDR assembly in Blender: ``Scene.skylight_hdr`` settings, the "Assemble HDR" operator, a panel.

The operator calls ``core.hdr.pipeline.assemble_hdr``, the same code path as ``skylight merge``,
in a worker thread as a ``blender.jobs`` job: modal in the UI (progress in the status bar, Esc
cancels between frames, before anything is written), blocking in background mode.
Frames are the files picked in the file browser, or every frame in the capture folder of the
settings. After writing, the picture can be imported as the sky through the image-based-sky
importer (``blender/ibl_ops.py``) when that operator is registered.
"""

from dataclasses import replace
from pathlib import Path

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntVectorProperty,
    PointerProperty,
    StringProperty,
)

from ..core.calibration import CalibrationRequest
from ..core.deprecation import deprecation_note
from ..core.errors import SkylightError
from ..core.hdr.pipeline import AssembleOptions, assemble_hdr, parse_numbers
from .jobs import JobOperator, Worker
from .lens import SkylightLensGeometry, draw_lens, lens_of_settings, saved_under_old_name
from .reporting import reports_errors
from .sidebar import DaylightPanel, DaylightSubPanel, order_of, split
from .user_paths import absolute_path

#: Operator of the image-based-sky importer (blender/ibl_ops.py), used when registered.
SKY_IMPORTERS = ("skylight.import_fisheye_hdr",)


def sky_importer():
    """The registered importer operator's idname, or None."""
    for idname in SKY_IMPORTERS:
        module, name = idname.split(".")
        if name in dir(getattr(bpy.ops, module)):
            return idname
    return None


def import_sky(path):
    """Run the image-based-sky importer on ``path``; returns None, or the importer's error message
    (it fails, for instance, when the picture's image circle cannot be found)."""
    module, name = sky_importer().split(".")
    try:
        getattr(getattr(bpy.ops, module), name)(filepath=path)
    except RuntimeError as err:  # bpy turns the importer's ERROR report into RuntimeError
        text = str(err).strip().splitlines()[0] if str(err).strip() else "unknown error"
        return text.removeprefix("Error: ")
    return None


class SkylightHdrSettings(bpy.types.PropertyGroup):
    """HDR assembly settings of a scene: the camera, lens, filter and meter a project works with
    (units in the descriptions)."""

    frames_folder: StringProperty(name="Frames", subtype="DIR_PATH",
                                  description="Folder of bracket frames (JPEG, TIFF, PNG or RAW)")
    exposure_list: StringProperty(name="Exposures", subtype="FILE_PATH",
                                  description="List file of exposures for frames without EXIF")
    response: EnumProperty(name="Response", default="DEBEVEC", items=(
        ("DEBEVEC", "Debevec-Malik", "Recover the camera response from the bracket (Debevec "
         "and Malik 1997)"),
        ("ROBERTSON", "Robertson", "Recover the camera response from the bracket (Robertson "
         "et al. 2003)"),
        ("PROFILE", "Camera Profile", "A camera profile JSON or an hdrgen .rsp file"),
    ), description="Where the camera response comes from")
    profile_path: StringProperty(name="Profile", subtype="FILE_PATH",
                                 description="Camera profile JSON or hdrgen .rsp response file")
    save_profile_path: StringProperty(name="Save As", subtype="FILE_PATH",
                                      description="Save the recovered response as a camera profile")
    vignetting_path: StringProperty(name="Vignetting", subtype="FILE_PATH",
                                    description="Per-aperture vignetting measurements (JSON or CSV)")
    lens_geometry: PointerProperty(type=SkylightLensGeometry, name="Lens",
                                   description="The fisheye's projection, image circle and "
                                   "view")
    nd_transmittance: FloatProperty(name="Transmittance", default=1.0, min=1e-7, max=1.0,
                                    precision=4, subtype="FACTOR",
                                    description="ND filter transmittance [0..1]")
    nd_all_frames: BoolProperty(name="Every Frame", default=True,
                                description="Every frame went through the filter (off: only "
                                "the frames at the f-number below)")
    nd_f_number: FloatProperty(name="At f-Number", default=16.0, min=0.5, precision=1,
                               description="Only frames at this f-number went through the filter "
                                           "(0: all frames)")
    nd_colour: EnumProperty(name="Colour", default="NONE", items=(
        ("NONE", "No Correction", "No correction of the ND filter's colour shift"),
        ("PATCHES", "Patch Values", "The 24 ColorChecker patch values through the filter"),
        ("CHART", "Chart Picture", "An HDR picture of a ColorChecker, with its corners"),
    ), description="3x3 correction of the ND filter's colour shift from a ColorChecker "
                   "photographed under the prevailing light")
    nd_colour_patches: StringProperty(
        name="Patches", subtype="FILE_PATH",
        description="The 24 ColorChecker patch values (linear r,g,b [-]) through the ND filter, "
                    "as CSV (24 lines r,g,b) or JSON, patch 1 (dark skin) to 24 (black)")
    nd_chart_image: StringProperty(
        name="Chart", subtype="FILE_PATH",
        description="HDR picture (.hdr or .exr) of a ColorChecker shot through the ND filter")
    chart_corners_px: StringProperty(
        name="Corners",
        description="The chart grid's corners in the chart picture, four X,Y pixel pairs "
                    "x1,y1,x2,y2,x3,y3,x4,y4: top-left (patch 1), top-right (patch 6), "
                    "bottom-right (patch 24), bottom-left (patch 19)")
    white_balance: EnumProperty(name="White Balance", default="camera", items=(
        ("camera", "Camera", "The white balance the camera recorded"),
        ("daylight", "Daylight", "LibRaw's daylight multipliers"),
        ("auto", "Auto", "Estimated from the picture"),
        ("CUSTOM", "Multipliers", "The four channel multipliers below"),
    ), description="White balance of camera RAW frames (ignored for JPEG, TIFF and PNG)")
    white_balance_multipliers: FloatVectorProperty(
        name="Multipliers", size=4, default=(1.0, 1.0, 1.0, 1.0), min=0.0,
        precision=4, description="RAW white-balance multipliers of the red, green, blue and "
                                 "second green channels [-] (all above 0)")
    calibration: EnumProperty(name="Calibration", default="NONE", items=(
        ("NONE", "None", "Relative radiance"),
        ("LUX", "Illuminance", "Illuminance measured at the lens [lx]"),
        ("LUMINANCE", "Gray Target", "Luminance of a gray target in a region [cd/m2]"),
    ))
    calibrate_lux: FloatProperty(name="Illuminance", default=10000.0, min=0.0,
                                 description="Illuminance measured at the lens [lx]")
    meter_orientation: EnumProperty(name="Meter", default="horizontal", items=(
        ("horizontal", "Horizontal", "Sky dome"), ("vertical", "Vertical", "Window view")),
        description="How the meter's receptor faced")
    calibrate_luminance: FloatProperty(name="Luminance", default=100.0, min=0.0,
                                       description="Measured luminance of the gray target "
                                       "[cd/m2]")
    region: IntVectorProperty(name="Region", size=4, default=(0, 0, 10, 10), min=0,
                              description="Gray target: left, top, width and height [px]")
    reading_time: StringProperty(name="Reading Time", description="When the meter reading was "
                                 "taken (ISO 8601, e.g. 2026-06-21T12:00-07:00)")
    deghost: BoolProperty(name="Deghost", default=True,
                          description="Fall back to the best-exposed frame where frames disagree "
                                      "(moving clouds)")
    align: BoolProperty(name="Align", default=False, description="Align hand-held frames")
    output_path: StringProperty(name="Output", subtype="FILE_PATH", default="//sky.hdr",
                                description="Output picture (.hdr or .exr)")
    overwrite: BoolProperty(name="Overwrite", default=False,
                            description="Replace an existing output picture")
    import_as_sky: BoolProperty(name="Import as Sky", default=False,
                                description="Import the picture as the sky after assembly")


class SkylightHdrState(bpy.types.PropertyGroup):
    """``WindowManager.skylight_hdr_state``: what the last assembly wrote (run-time state, never
    saved in a .blend)."""

    last_output: StringProperty(name="Last Output", subtype="FILE_PATH")


def hdr_state():
    """The window manager's HDR assembly state."""
    return bpy.context.window_manager.skylight_hdr_state


def white_balance_from_settings(settings):
    """The RAW white balance as ``skylight merge --white-balance`` takes it: camera, daylight,
    auto, or the multipliers 'r,g,b,g2' [-]."""
    if settings.white_balance != "CUSTOM":
        return settings.white_balance
    return ",".join(f"{v:.6g}" for v in settings.white_balance_multipliers)


def nd_colour_from_settings(settings):
    """(patch file, chart picture, chart corners [px]) of the ND colour correction, each None
    where unused; the corners parsed as ``skylight merge --chart-corners`` parses them."""
    if settings.nd_colour == "PATCHES":
        patches = absolute_path(settings.nd_colour_patches)
        if not patches:
            raise SkylightError("ND colour correction from patch values: pick the file of the "
                                "24 patch values, or set the correction to None")
        return patches, None, None
    if settings.nd_colour == "CHART":
        chart = absolute_path(settings.nd_chart_image)
        if not chart:
            raise SkylightError("ND colour correction from a chart picture: pick the "
                                "ColorChecker's HDR picture, or set the correction to None")
        corners = settings.chart_corners_px.strip()
        if not corners:
            raise SkylightError("ND colour correction from a chart picture: give the chart "
                                "grid's corners as x1,y1,x2,y2,x3,y3,x4,y4 [px] (top-left, "
                                "top-right, bottom-right, bottom-left)")
        return None, chart, parse_numbers(corners, 8, "Chart corners")
    return None, None, None


def lens_from_settings(settings, notes=None):
    """The ``core.fisheye.LensGeometry`` of the settings (``blender.lens``): the image circle
    only with a radius above 0. A .blend of an earlier release holds the circle as
    circle_radius_px and circle_centre_px: those are used, with a deprecation note appended to
    ``notes``."""
    lens = lens_of_settings(settings, "HDR", "lens", notes)
    old_radius = saved_under_old_name(settings, "circle_radius_px")
    if old_radius:
        centre = tuple(saved_under_old_name(settings, "circle_centre_px") or (0.0, 0.0))
        lens = replace(lens, centre_px=centre, radius_px=old_radius)
        if notes is not None:
            notes.append(deprecation_note("the HDR settings circle_radius_px and "
                                          "circle_centre_px", "radius_px and centre_px"))
    return lens


def options_from_settings(settings, frames, notes=None):
    """``AssembleOptions`` for the scene settings and a list of frame paths or folders
    (deprecation notes of settings saved under old names appended to ``notes``)."""
    path = lambda p: absolute_path(p) or None  # noqa: E731
    calibration = settings.calibration
    nd_patches, nd_chart, chart_corners = nd_colour_from_settings(settings)
    lens = lens_from_settings(settings, notes)
    # the lens where something needs it: vignetting, the illuminance integral, a given circle
    if not (settings.vignetting_path or calibration == "LUX" or lens.radius_px):
        lens = replace(lens, projection=None, fov_deg=None)
    return AssembleOptions(
        frames=frames, out=path(settings.output_path), exposure_list=path(settings.exposure_list),
        profile=path(settings.profile_path) if settings.response == "PROFILE" else None,
        recover={"DEBEVEC": "debevec", "ROBERTSON": "robertson"}.get(settings.response),
        save_profile=path(settings.save_profile_path) if settings.response != "PROFILE" else None,
        vignetting=path(settings.vignetting_path), lens=lens,
        nd_transmittance=settings.nd_transmittance,
        nd_f_number=None if settings.nd_all_frames else settings.nd_f_number,
        nd_colour_patches=nd_patches, nd_chart_image=nd_chart, chart_corners=chart_corners,
        calibration=CalibrationRequest(
            lux=settings.calibrate_lux if calibration == "LUX" else None,
            meter_orientation=settings.meter_orientation,
            luminance_cd_m2=(settings.calibrate_luminance if calibration == "LUMINANCE"
                             else None),
            region=tuple(settings.region) if calibration == "LUMINANCE" else None,
            reading_time=settings.reading_time),
        deghost=settings.deghost, align=settings.align,
        white_balance=white_balance_from_settings(settings),
        overwrite=settings.overwrite, command="Blender: Assemble HDR")


class SKYLIGHT_OT_assemble_hdr(JobOperator, bpy.types.Operator):
    """Merge an exposure bracket into a calibrated HDR picture (pick frames or use the capture folder)"""

    bl_idname = "skylight.assemble_hdr"
    bl_label = "Assemble HDR"
    bl_options = {"REGISTER"}

    files: CollectionProperty(type=bpy.types.OperatorFileListElement, options={"HIDDEN", "SKIP_SAVE"})
    directory: StringProperty(subtype="DIR_PATH", options={"HIDDEN", "SKIP_SAVE"})
    filter_image: BoolProperty(default=True, options={"HIDDEN", "SKIP_SAVE"})
    use_folder: BoolProperty(name="Use capture folder", default=False, options={"SKIP_SAVE"},
                             description="Assemble every frame of the settings' capture folder")
    run_modal: BoolProperty(default=False, options={"HIDDEN", "SKIP_SAVE"},
                            description="Run as a modal job (set when picked in the file browser)")

    job_cancelled_message = "HDR assembly cancelled; nothing was written"

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def invoke(self, context, event):
        if self.use_folder:
            return self.job_invoke(context)
        self.run_modal = True
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        return self.job_invoke(context) if self.run_modal else self.job_run(context)

    def _frames(self, settings):
        picked = [str(Path(bpy.path.abspath(self.directory)) / f.name) for f in self.files if f.name]
        if picked and not self.use_folder:
            return picked
        if settings.frames_folder:
            return [bpy.path.abspath(settings.frames_folder)]
        raise SkylightError("pick the bracket's frames, or set the capture folder")

    def job_steps(self, context):
        """``assemble_hdr`` in a worker thread (it reads and writes files only); Esc stops it
        between frames, before anything is written."""
        notes = []
        options = options_from_settings(context.scene.skylight_hdr,
                                        self._frames(context.scene.skylight_hdr), notes)
        for note in notes:
            self.report({"WARNING"}, note)
        worker = Worker(lambda w: assemble_hdr(options, progress=w.progress),
                        message="merging the bracket", name="skylight hdr assembly")
        return worker.steps(threaded=not self.job_blocking)

    def job_finish(self, context, result):
        settings, state = context.scene.skylight_hdr, hdr_state()
        state.last_output = str(result.written[0])
        merge = result.record["merge"]
        message = (f"wrote {Path(state.last_output).name}: {merge['saturated_fraction']:.2%} "
                   f"saturated, response {result.record['response']}")
        if result.record.get("calibration"):
            message += f", calibration factor {result.record['calibration']['factor']:.4g}"
        for note in result.warnings:
            self.report({"WARNING"}, note)
        self.report({"INFO"}, message)
        if settings.import_as_sky:
            importer = sky_importer()
            if importer is None:
                self.report({"WARNING"}, "no image-based-sky importer is registered; import the "
                                         f"picture {state.last_output} by hand")
            else:
                error = import_sky(state.last_output)
                if error:  # the picture is written: the assembly succeeded, the import did not
                    self.report({"WARNING"}, f"importing {Path(state.last_output).name} as "
                                             f"the sky failed: {error}; import it from the "
                                             "image-based sky panel")
        return {"FINISHED"}


class SKYLIGHT_OT_import_assembled_sky(bpy.types.Operator):
    """Import the last assembled HDR picture as the sky (image-based-sky importer)"""

    bl_idname = "skylight.import_assembled_sky"
    bl_label = "Import as Sky"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return bool(hdr_state().last_output) and sky_importer() is not None

    @reports_errors
    def execute(self, context):
        path = hdr_state().last_output
        if not Path(path).is_file():
            raise SkylightError(f"{path} no longer exists; assemble the HDR again")
        error = import_sky(path)
        if error:
            raise SkylightError(f"importing {Path(path).name} as the sky failed: {error}")
        return {"FINISHED"}


class SKYLIGHT_PT_hdr(DaylightPanel, bpy.types.Panel):
    """HDR assembly in the 3D View's Daylight tab: the buttons, then a sub-panel per stage."""

    bl_label = "HDR Assembly"
    bl_order = order_of("SKYLIGHT_PT_hdr")
    bl_idname = "SKYLIGHT_PT_hdr"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        s = context.scene.skylight_hdr
        layout = split(self.layout)
        layout.prop(s, "frames_folder")
        layout.prop(s, "output_path")
        column = layout.column()
        column.prop(s, "overwrite")
        column.prop(s, "import_as_sky")
        column = layout.column(align=True)
        column.operator(SKYLIGHT_OT_assemble_hdr.bl_idname, text="Pick Frames...",
                        icon="FILEBROWSER")
        op = column.operator(SKYLIGHT_OT_assemble_hdr.bl_idname, text="Assemble Folder",
                             icon="RENDER_STILL")
        op.use_folder = True
        last = hdr_state().last_output
        if last:
            layout.label(text=bpy.path.basename(last), icon="IMAGE_DATA")
            layout.operator(SKYLIGHT_OT_import_assembled_sky.bl_idname, icon="WORLD")


class _HdrSubPanel(DaylightSubPanel):
    bl_parent_id = "SKYLIGHT_PT_hdr"


class SKYLIGHT_PT_hdr_response(_HdrSubPanel, bpy.types.Panel):
    bl_label = "Camera Response"
    bl_idname = "SKYLIGHT_PT_hdr_response"

    def draw(self, context):
        s = context.scene.skylight_hdr
        layout = split(self.layout)
        layout.prop(s, "response")
        layout.prop(s, "profile_path" if s.response == "PROFILE" else "save_profile_path")
        layout.prop(s, "exposure_list")
        column = layout.column(heading="RAW")
        column.prop(s, "white_balance")
        if s.white_balance == "CUSTOM":
            column.prop(s, "white_balance_multipliers")


class SKYLIGHT_PT_hdr_lens(_HdrSubPanel, bpy.types.Panel):
    bl_label = "Lens"
    bl_idname = "SKYLIGHT_PT_hdr_lens"

    def draw(self, context):
        s = context.scene.skylight_hdr
        layout = split(self.layout)
        draw_lens(layout, s.lens_geometry, orientation=False)
        layout.prop(s, "vignetting_path")
        draw_lens(layout, s.lens_geometry, projection=False, circle=False)


class SKYLIGHT_PT_hdr_nd(_HdrSubPanel, bpy.types.Panel):
    bl_label = "ND Filter"
    bl_idname = "SKYLIGHT_PT_hdr_nd"

    def draw(self, context):
        s = context.scene.skylight_hdr
        layout = split(self.layout)
        layout.prop(s, "nd_transmittance")
        layout.prop(s, "nd_all_frames")
        if not s.nd_all_frames:
            layout.prop(s, "nd_f_number")
        layout.prop(s, "nd_colour")
        if s.nd_colour == "PATCHES":
            layout.prop(s, "nd_colour_patches")
        elif s.nd_colour == "CHART":
            layout.prop(s, "nd_chart_image")
            layout.prop(s, "chart_corners_px")


class SKYLIGHT_PT_hdr_calibration(_HdrSubPanel, bpy.types.Panel):
    bl_label = "Calibration"
    bl_idname = "SKYLIGHT_PT_hdr_calibration"

    def draw(self, context):
        s = context.scene.skylight_hdr
        layout = split(self.layout)
        layout.prop(s, "calibration")
        if s.calibration == "LUX":
            layout.prop(s, "calibrate_lux")
            layout.prop(s, "meter_orientation")
        elif s.calibration == "LUMINANCE":
            layout.prop(s, "calibrate_luminance")
            layout.prop(s, "region")
        if s.calibration != "NONE":
            layout.prop(s, "reading_time")
        column = layout.column(heading="Merge")
        column.prop(s, "deghost")
        column.prop(s, "align")


classes = (SkylightLensGeometry, SkylightHdrSettings, SkylightHdrState, SKYLIGHT_OT_assemble_hdr,
           SKYLIGHT_OT_import_assembled_sky, SKYLIGHT_PT_hdr, SKYLIGHT_PT_hdr_response,
           SKYLIGHT_PT_hdr_lens, SKYLIGHT_PT_hdr_nd, SKYLIGHT_PT_hdr_calibration)


def register_extra():
    bpy.types.Scene.skylight_hdr = PointerProperty(type=SkylightHdrSettings)
    bpy.types.WindowManager.skylight_hdr_state = PointerProperty(type=SkylightHdrState)


def unregister_extra():
    del bpy.types.WindowManager.skylight_hdr_state
    del bpy.types.Scene.skylight_hdr
