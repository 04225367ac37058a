"""Import Fisheye HDR: a calibrated fisheye picture of the sky (or of the view from a window) as
the world and Sun lamps, and the Image-Based Sky panel.

The operator is an ``ImportHelper`` whose options are its own properties, those of
``skylight import-hdr``: the lens settings every lens option shares
(``blender.lens.LensSettings``), taken from the picture's header unless ``use_file_lens`` or
``use_file_view`` is off (so ``bpy.ops.skylight.import_fisheye_hdr(filepath=...,
use_file_lens=False, projection="equisolid")`` does from a script what the command does, by the
same ``core.ibl.importer.import_fisheye``). It is in File > Import, in the panel, and offered when a .hdr/.exr is dropped on the 3D View (a
``FileHandler``). Picked in the file browser it runs as a modal job (a worker thread, Esc
cancels); from a script, from the redo panel or in background mode it runs to the end. Only a
successful import touches the scene: ``blender.world.apply_world`` then replaces the previous
image sky's world, lamps and preview. The panel shows the current image sky from the world's own
record (what was imported, the circle, the illuminance, the sources and the warnings) and the
picture with the image circle (green) and the sources (red).
"""

import math

import bpy
import numpy as np
from bpy.props import (BoolProperty, EnumProperty, FloatProperty, IntProperty, IntVectorProperty,
                       StringProperty)
from bpy_extras.io_utils import ImportHelper

from ..core.calibration import CalibrationRequest
from ..core.errors import SkylightError
from ..core.ibl.importer import ImportOptions, import_fisheye, preview_image
from ..core.ibl.sources import DEFAULT_MAX_DIAMETER_DEG, DEFAULT_PERCENTILE
from .jobs import JobCancelled, JobOperator, Worker
from .lens import (LensSettings, draw_from_file, draw_lens, ignored_lens_settings,
                   lens_geometry)
from .sidebar import DaylightPanel, order_of, region_width
from .site_settings import north_offset_deg, site_from_settings, time_from_settings
from .text import wrapped_labels
from .viewport import apply_viewport_exposure
from .world import apply_world, world_metadata
from .world_status import world_line

#: Name (and custom-property tag) of the preview image the panel shows.
PREVIEW_IMAGE = "skylight ibl preview"
PREVIEW_TAG = "skylight_ibl_preview"
WORLD_NAME = "skylight hdr sky"
#: The picture formats the import reads.
EXTENSIONS = (".hdr", ".pic", ".exr", ".tif", ".tiff")

_CALIBRATIONS = (("NONE", "None", "The picture's own values"),
                 ("ILLUMINANCE", "Illuminance", "Scale to an illuminance measured at the lens "
                  "(Eq. 1 of the seed paper, exact solid angles)"),
                 ("LUMINANCE", "Gray Target", "Scale to a gray target's measured luminance"))
_SELECTIONS = (("SHARE", "Brightest Share", "The brightest share of the sphere by solid angle "
                "(as Radiance's mksource)"),
               ("THRESHOLD", "Threshold", "Pixels above a luminance"))
_FILLS = (("auto", "Automatic", "Ground for a sky dome, black for a vertical view"),
          ("ground", "Ground", "Uniform ground of reflectance rho_g lit by the picture"),
          ("black", "Black", "Nothing outside the picture"))


def _degrees(radians):
    return math.degrees(float(radians))


class SKYLIGHT_OT_import_fisheye_hdr(JobOperator, LensSettings, bpy.types.Operator, ImportHelper):
    """Import a calibrated fisheye HDR of the sky (or a window view) as world and sun lamps"""

    bl_idname = "skylight.import_fisheye_hdr"
    bl_label = "Import Fisheye HDR"
    bl_options = {"REGISTER", "UNDO", "PRESET"}

    filename_ext = ".hdr"
    filter_glob: StringProperty(default=";".join(f"*{e}" for e in EXTENSIONS),
                                options={"HIDDEN"})
    use_file_lens: BoolProperty(
        name="Lens from File", default=True, description="Projection and field of view from "
        "the picture's VIEW= or FISHEYE= header, else equidistant 180 degrees")
    use_file_view: BoolProperty(
        name="View from File", default=True, description="View, north and mirroring from the "
        "picture's header, else a sky dome with north at the top")
    calibration: EnumProperty(name="Calibration", items=_CALIBRATIONS, default="NONE")
    measured_lux: FloatProperty(
        name="Illuminance", description="Illuminance measured at the lens [lx]",
        default=10000.0, min=0.0, soft_max=200000.0)
    measured_cd_m2: FloatProperty(
        name="Luminance", description="Measured luminance of the gray target [cd/m2]",
        default=100.0, min=0.0)
    region: IntVectorProperty(
        name="Region", description="Gray target: left, top, width and height [pixels]",
        size=4, default=(0, 0, 16, 16), min=0)
    use_site_time: BoolProperty(
        name="Check Sun", description="Check the extracted sun against the scene's site and "
        "time, and place a clipped sun there", default=True)
    extract: BoolProperty(name="Extract Sources", description="Concentrated sources become Sun "
                          "lamps (as Radiance's mksource)", default=True)
    selection: EnumProperty(name="Sources", items=_SELECTIONS, default="SHARE")
    share: FloatProperty(name="Share", description="Share of the sphere's solid angle taken as "
                         "sources", default=DEFAULT_PERCENTILE, min=0.0001, max=0.5,
                         subtype="FACTOR")
    threshold_cd_m2: FloatProperty(name="Threshold", description="Source luminance threshold "
                                   "[cd/m2]", default=1e5, min=0.0)
    max_diameter: FloatProperty(
        name="Max Diameter", description="Largest angular diameter of one source",
        default=math.radians(DEFAULT_MAX_DIAMETER_DEG), min=math.radians(0.1),
        max=math.radians(90.0), subtype="ANGLE", unit="ROTATION")
    fill: EnumProperty(name="Uncovered", description="What fills the directions the picture "
                       "does not see", items=_FILLS, default="auto")
    ground_reflectance: FloatProperty(name="Ground", description="Reflectance of the uniform "
                                      "ground [0-1]", default=0.2, min=0.0, max=1.0,
                                      subtype="FACTOR")
    texture_width: IntProperty(name="Texture Width", description="Width of the world texture "
                               "[pixels]; its height is half of it", default=2048, min=64,
                               max=16384, step=2, subtype="PIXEL")
    run_modal: BoolProperty(default=False, options={"HIDDEN", "SKIP_SAVE"},
                            description="Run as a modal job (set when picked in the file browser)")

    job_cancelled_message = "import cancelled; the scene is unchanged"

    @classmethod
    def poll(cls, context):
        if context.scene is None:
            cls.poll_message_set("No scene to set the world of")
            return False
        return True

    def invoke(self, context, event):
        self.run_modal = not bpy.app.background
        if self.filepath:  # dropped on the 3D View: the options, then the import
            return context.window_manager.invoke_props_dialog(self, width=340)
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def draw(self, context):
        draw_import_options(self.layout, self)

    def execute(self, context):
        return self.job_invoke(context) if self.run_modal else self.job_run(context)

    def job_steps(self, context):
        for note in ignored_lens_settings(self):
            self.report({"WARNING"}, note)
        return import_steps(context.scene, self.filepath, import_options(self, context.scene),
                            threaded=not self.job_blocking)

    def job_finish(self, context, result):
        for warning in result.warnings:
            self.report({"WARNING"}, warning)
        self.report({"INFO"}, f"imported {len(result.lighting.suns)} sources, "
                    f"{result.report['image_illuminance_lux']:.0f} lx")
        return {"FINISHED"}


def import_options(operator, scene=None):
    """``core.ibl.importer.ImportOptions`` of the operator's properties (and, to check the sun,
    the scene's site, time and north offset)."""
    op = operator
    calibration = CalibrationRequest(
        lux=op.measured_lux if op.calibration == "ILLUMINANCE" else None,
        luminance_cd_m2=op.measured_cd_m2 if op.calibration == "LUMINANCE" else None,
        region=tuple(int(v) for v in op.region) if op.calibration == "LUMINANCE" else None)
    opts = ImportOptions(
        lens=lens_geometry(op, lens=not op.use_file_lens, orientation=not op.use_file_view),
        calibration=calibration,
        extract=op.extract, threshold_cd_m2=op.threshold_cd_m2 if op.selection == "THRESHOLD"
        else None, percentile=op.share, max_diameter_deg=_degrees(op.max_diameter),
        fill=op.fill, ground_reflectance=op.ground_reflectance,
        texture_width=int(op.texture_width) // 2 * 2)
    site_settings = getattr(scene, "skylight_site", None) if scene is not None else None
    if site_settings is not None:
        opts.north_offset_deg = north_offset_deg(site_settings)
        if op.use_site_time:
            opts.site = site_from_settings(site_settings)
            opts.when = time_from_settings(site_settings)
    return opts


def import_steps(scene, filepath, options, threaded=True):
    """The import as a job (``blender.jobs``): the core import in a worker thread, then, unless
    it was cancelled, the scene's world, lamps and preview on the main thread. The job returns
    the core ImportResult; a failed or cancelled import leaves the scene untouched."""
    if not filepath:
        raise SkylightError("choose a fisheye HDR picture first")
    path = bpy.path.abspath(filepath)
    worker = Worker(lambda _: import_fisheye(path, options), name="skylight ibl import",
                    message=f"importing {bpy.path.basename(filepath)}")
    return _import_job(scene, filepath, worker, threaded)


def _import_job(scene, filepath, worker, threaded):
    result = yield from worker.steps(threaded)
    if worker.cancel.is_set():
        raise JobCancelled("cancelled before the scene was changed")
    result.lighting.metadata["import"] = import_summary(result, filepath)
    apply_world(scene, result.lighting, name=WORLD_NAME)
    apply_viewport_exposure(scene)
    _set_preview(preview_image(result, size=256))
    return result


def import_summary(result, filepath):
    """What the panel tells of an import, kept in the world's record: the picture, its lens
    geometry and where it came from, the image circle [px], the illuminance [lx], the sources
    and the warnings."""
    model = result.model
    return {"image": bpy.path.basename(filepath), "geometry": model.source,
            "projection": model.projection.name,
            "circle_px": [round(model.cx, 1), round(model.cy, 1), round(model.rx, 1)],
            "illuminance_lux": round(result.report["image_illuminance_lux"], 1),
            "sources": len(result.lighting.suns),
            "energy_balance": result.report["energy_balance"],
            "warnings": list(result.warnings)}


def _set_preview(rgb8):
    """Replace the pixels of the panel's preview image (created once, never duplicated)."""
    height, width = rgb8.shape[:2]
    image = bpy.data.images.get(PREVIEW_IMAGE)
    if image is not None and (image.size[0] != width or image.size[1] != height):
        bpy.data.images.remove(image)
        image = None
    if image is None:
        image = bpy.data.images.new(PREVIEW_IMAGE, width, height, alpha=True)
        image[PREVIEW_TAG] = True
    rgba = np.ones((height, width, 4), dtype=np.float32)
    rgba[..., :3] = rgb8[::-1].astype(np.float32) / 255.0
    image.pixels.foreach_set(rgba.ravel())
    image.update()
    if not bpy.app.background:
        image.preview_ensure()
    return image


def draw_import_options(layout, op):
    """The operator's options, grouped as Blender's importers group theirs."""
    layout.use_property_split = True
    layout.use_property_decorate = False
    header, body = layout.panel("SKYLIGHT_import_lens", default_closed=False)
    header.label(text="Lens")
    if body:
        draw_from_file(body, op, "use_file_lens", circle=False, orientation=False,
                       calibration=True)
        draw_lens(body, op, projection=False, orientation=False)
    header, body = layout.panel("SKYLIGHT_import_orientation", default_closed=False)
    header.label(text="Orientation")
    if body:
        draw_from_file(body, op, "use_file_view", projection=False, circle=False)
        body.prop(op, "use_site_time")
    header, body = layout.panel("SKYLIGHT_import_calibration", default_closed=True)
    header.label(text="Calibration")
    if body:
        body.prop(op, "calibration")
        if op.calibration == "ILLUMINANCE":
            body.prop(op, "measured_lux")
        elif op.calibration == "LUMINANCE":
            body.prop(op, "measured_cd_m2")
            body.prop(op, "region")
    header, body = layout.panel("SKYLIGHT_import_sources", default_closed=True)
    header.label(text="Sources and Texture")
    if body:
        body.prop(op, "extract")
        column = body.column()
        column.active = op.extract
        column.prop(op, "selection")
        column.prop(op, "share" if op.selection == "SHARE" else "threshold_cd_m2")
        column.prop(op, "max_diameter")
        body.prop(op, "fill")
        body.prop(op, "ground_reflectance")
        body.prop(op, "texture_width")


class SKYLIGHT_FH_fisheye_hdr(bpy.types.FileHandler):
    """Dropping a .hdr/.exr picture on the 3D View offers Import Fisheye HDR."""

    bl_idname = "SKYLIGHT_FH_fisheye_hdr"
    bl_label = "Fisheye HDR Sky"
    bl_import_operator = SKYLIGHT_OT_import_fisheye_hdr.bl_idname
    bl_file_extensions = ";".join(EXTENSIONS)

    @classmethod
    def poll_drop(cls, context):
        return context.area is not None and context.area.type == "VIEW_3D"


def _menu_import(self, context):
    self.layout.operator(SKYLIGHT_OT_import_fisheye_hdr.bl_idname,
                         text="Fisheye HDR Sky (.hdr, .exr)")


def short_warning(text):
    """A warning as the panel shows it: its first clause, as a sentence (the whole text is in
    the operator's report and the world's record)."""
    first = str(text).split("; ")[0].strip().rstrip(".")
    return first[:1].upper() + first[1:] + "."


class SKYLIGHT_PT_ibl(DaylightPanel, bpy.types.Panel):
    bl_label = "Image-Based Sky"
    bl_idname = "SKYLIGHT_PT_ibl"
    bl_order = order_of("SKYLIGHT_PT_ibl")
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        layout.operator(SKYLIGHT_OT_import_fisheye_hdr.bl_idname, text="Import Fisheye HDR...",
                        icon="WORLD")
        imported = world_metadata(context.scene.world).get("import")
        if not imported:
            wrapped_labels(layout, f"Now: {world_line(context.scene.world)}",
                           region_width(context), icon="WORLD")
            return
        image = bpy.data.images.get(PREVIEW_IMAGE)
        if image is not None and image.preview is not None:
            layout.template_icon(icon_value=image.preview.icon_id, scale=8.0)
        column = layout.column(align=True)
        column.label(text=imported["image"], icon="IMAGE_DATA")
        column.label(text=f"{imported['projection'].capitalize()} lens, "
                     f"from the {imported['geometry']}")
        x, y, r = imported["circle_px"]
        column.label(text=f"Circle at {x:.0f}, {y:.0f}, radius {r:.0f} px")
        count = imported["sources"]
        column.label(text=f"{imported['illuminance_lux']:.0f} lx, {count} "
                     f"source{'' if count == 1 else 's'}")
        width = context.region.width if context.region is not None else 300
        for warning in imported.get("warnings", [])[:3]:
            wrapped_labels(layout.box(), short_warning(warning), width, icon="ERROR")


classes = (SKYLIGHT_OT_import_fisheye_hdr, SKYLIGHT_FH_fisheye_hdr, SKYLIGHT_PT_ibl)


def register_extra():
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def unregister_extra():
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
