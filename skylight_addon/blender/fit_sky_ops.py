"""Fit Sky: the CIE (or Perez) sky that best fits a calibrated fisheye sky picture, set as the
world with the picture's sun (``core.skyfit``, the code path of ``skylight fit-sky`` and of
``--sky fit:SKY.hdr``), and its line in the Image-Based Sky panel.

The picture is the operator's ``filepath``, by default the one the current image sky was
imported from; the scene's site and time give the sun's position when ``use_site_time`` is on
(otherwise the brightest concentrated source of the picture does). The lens is the picture's
header's unless ``use_file_lens`` (projection, field of view, lens calibration) or
``use_file_view`` (north) is off: then the operator's lens settings, those every lens option
shares (``blender.lens.LensSettings``), give it, as ``--projection``, ``--fov``,
``--lens-calibration`` and ``--north`` do for ``skylight fit-sky``. The world's record then
holds the fitted sky, its residual and the ranking's top five, which the panel shows.
"""

import math

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, StringProperty

from ..core.errors import SkylightError
from ..core.fisheye import LensGeometry
from ..core.skyfit import FitOptions, fit_sky
from ..core.skyfit.world import fitted_lighting
from .ibl_ops import SKYLIGHT_PT_ibl
from .lens import LensSettings, draw_from_file, ignored_lens_settings, lens_geometry
from .reporting import report_error
from .site_settings import north_offset_deg, site_from_settings, time_from_settings
from .world import apply_world, world_metadata

WORLD_NAME = "skylight fitted sky"
_MODELS = (("best", "Best CIE Sky", "The best-ranked of the CIE general skies, the traditional "
            "overcast and gensky's intermediate sky"),
           ("perez", "Perez Sky", "The Perez all-weather sky fitted to the picture"))


def _imported_picture(scene):
    """The picture the current world was imported (or fitted) from; "" when none."""
    meta = world_metadata(scene.world) if scene.world is not None else {}
    return (meta.get("import") or meta.get("fit") or {}).get("image", "")


class SKYLIGHT_OT_fit_sky(LensSettings, bpy.types.Operator):
    """Fit the CIE sky (and its level) to a calibrated fisheye sky picture and make it the world"""

    bl_idname = "skylight.fit_sky"
    bl_label = "Fit Sky"
    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(name="Picture", description="Calibrated fisheye HDR sky picture "
                             "(empty: the current image sky's)", subtype="FILE_PATH")
    sun_mask: FloatProperty(name="Sun Mask", description="Leave out the sky within this angle "
                            "of the sun", default=math.radians(10.0), min=0.0,
                            max=math.radians(45.0), subtype="ANGLE", unit="ROTATION")
    min_altitude: FloatProperty(name="Min Altitude", description="Leave out the sky below this "
                                "altitude (obstructions at the horizon)", default=0.0, min=0.0,
                                max=math.radians(60.0), subtype="ANGLE", unit="ROTATION")
    use_site_time: BoolProperty(name="Sun from Site and Time", description="The sun's position "
                                "from the scene's site and time, not from the picture",
                                default=False)
    model: EnumProperty(name="World", items=_MODELS, default="best")
    use_file_lens: BoolProperty(
        name="Lens from File", default=True, description="Projection and field of view from "
        "the picture's VIEW= or FISHEYE= header (off: the lens below)")
    use_file_view: BoolProperty(
        name="North from File", default=True, description="North from the picture's header, "
        "else the compass azimuth at the top of the picture below")

    @classmethod
    def poll(cls, context):
        if context.scene is None:
            cls.poll_message_set("No scene to set the world of")
            return False
        return True

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        layout.prop(self, "filepath")
        layout.prop(self, "model")
        layout.prop(self, "sun_mask")
        layout.prop(self, "min_altitude")
        layout.prop(self, "use_site_time")
        draw_from_file(layout, self, "use_file_lens", circle=False, orientation=False,
                       calibration=True)
        draw_from_file(layout, self, "use_file_view", projection=False, circle=False,
                       view=False)

    def execute(self, context):
        for note in ignored_lens_settings(self):
            self.report({"WARNING"}, note)
        try:
            result, lighting = fit_scene_sky(
                context.scene, self.filepath, self.sun_mask, self.min_altitude,
                self.use_site_time, self.model,
                lens=lens_geometry(self, lens=not self.use_file_lens, circle=False,
                                   orientation=not self.use_file_view))
        except SkylightError as err:
            return report_error(self, err)
        best = result.best
        self.report({"INFO"}, f"{lighting.metadata['fitted_sky']} fitted (best {best.label}, "
                    f"RMS log ratio {best.rms_log:.3f}, Lz {best.zenith_luminance_cd_m2:.0f} "
                    "cd/m2)")
        return {"FINISHED"}


def fit_options(sun_mask=math.radians(10.0), min_altitude=0.0, lens=None):
    """``core.skyfit.FitOptions`` of the masks [rad] and a ``LensGeometry`` (None: all from the
    header): its projection, field of view, lens calibration and north, those ``skylight
    fit-sky`` takes; a lens
    that looks elsewhere than up, or a mirrored one, is refused (a fit is of an upward sky)."""
    lens = lens or LensGeometry()
    if lens.view not in (None, "up"):
        raise SkylightError("Fit Sky fits an upward fisheye picture of the sky: set the lens "
                            "View to Sky Dome (or use the view from the file)")
    if lens.mirrored:
        raise SkylightError("Fit Sky takes no mirrored picture: clear Mirrored (flip the "
                            "picture first)")
    return FitOptions(sun_mask_deg=math.degrees(sun_mask),
                      min_altitude_deg=math.degrees(min_altitude), lens=lens)


def fit_scene_sky(scene, filepath="", sun_mask=math.radians(10.0), min_altitude=0.0,
                  use_site_time=False, model="best", width=1024, lens=None):
    """Fit the picture (its lens ``lens``, a ``LensGeometry``: None, from its header) and set the
    scene's world from the fitted sky; (SkyFit, WorldLighting)."""
    path = bpy.path.abspath(filepath) if filepath else _imported_picture(scene)
    if not path:
        raise SkylightError("choose a calibrated fisheye sky picture (or import one first)")
    options = fit_options(sun_mask, min_altitude, lens)
    north = 0.0
    settings = getattr(scene, "skylight_site", None)
    if settings is not None:
        north = north_offset_deg(settings)
        if use_site_time:
            options.site = site_from_settings(settings)
            options.when = time_from_settings(settings)
    result = fit_sky(path, options, perez=model == "perez")
    lighting = fitted_lighting(result, model, width, north, spec=f"fit:{path}")
    lighting.metadata["fit"] = {"image": path, "best": result.best.label,
                                "rms_log": result.best.rms_log,
                                "ranking": [f.label for f in result.ranking[:5]]}
    apply_world(scene, lighting, name=WORLD_NAME)
    return result, lighting


def draw_fit(self, context):
    """The Image-Based Sky panel's Fit Sky line: the button and the fitted sky's record."""
    layout = self.layout
    layout.separator()
    op = layout.operator(SKYLIGHT_OT_fit_sky.bl_idname, text="Fit Sky", icon="LIGHT_SUN")
    op.filepath = _imported_picture(context.scene) if context.scene is not None else ""
    fit = world_metadata(context.scene.world).get("fit") if context.scene.world else None
    if fit:
        column = layout.column(align=True)
        column.label(text=f"Fitted {fit['best']}, RMS log ratio {fit['rms_log']:.3f}")
        column.label(text="Next: " + ", ".join(fit["ranking"][1:4]))


classes = (SKYLIGHT_OT_fit_sky,)


def register_extra():
    SKYLIGHT_PT_ibl.append(draw_fit)


def unregister_extra():
    SKYLIGHT_PT_ibl.remove(draw_fit)
