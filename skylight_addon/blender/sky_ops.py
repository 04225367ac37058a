"""The "Generate Sky" operator, site presets, and the sky panels (3D View "Daylight" tab and
World properties).

Both places show the same panel with the same sub-panels (Location, Date and Time, Sun,
Advanced), laid out by Blender's guidelines: property split, no decorators, advanced settings
closed by default, site presets in the Location header.
"""

import math

from bpy.types import Operator, Panel
from bl_operators.presets import AddPresetBase

from ..core.errors import SkylightError
from ..core.lighting import world_from_spec
from ..core.solar import sun_position
from ..core.weather.sky_options import known_closure
from .presets import BundledPresetPanel
from .reporting import reports_errors
from .sidebar import DaylightPanel, DaylightSubPanel, order_of, region_width, split
from .site_settings import (level_from_settings, north_offset_deg, site_from_settings,
                         spec_from_settings, time_from_settings, weather_data)
from .text import wrapped_labels
from .viewport import apply_viewport_exposure
from .world import apply_world
from .world_status import is_image_sky, world_line

#: Where site presets live, below Blender's presets folders (user presets are written there).
SITE_PRESETS = "skylight/site"


def lighting_from_settings(settings):
    """``core.lighting.world_from_spec`` for a scene's ``skylight_site`` settings."""
    return world_from_spec(
        spec_from_settings(settings),
        site_from_settings(settings),
        time_from_settings(settings),
        width=int(settings.texture_width),
        north_offset_deg=north_offset_deg(settings),
        **level_from_settings(settings),
    )


def sky_report(metadata):
    """One line with the sun's position and the sky's levels, from a WorldLighting's metadata."""
    return (
        f"{metadata.get('spec', 'sky')}: sun zenith {metadata['sun_zenith_deg']:.2f} deg, "
        f"azimuth {metadata['sun_azimuth_deg']:.2f} deg; "
        f"Dv {metadata['diffuse_horizontal_lux']:.0f} lx, "
        f"E_n {metadata['direct_normal_lux']:.0f} lx, "
        f"Lz {metadata['zenith_luminance_cd_m2']:.0f} cd/m2"
    )


#: Why the last automatic update of a weather sky made no sky ("" when it did).
_update_problem = {"text": ""}


def update_sky(scene):
    """Generate the scene's sky from its settings without an operator (the weather hour's
    slider); a problem (the sun down at that hour) is kept for the panel, not raised."""
    try:
        apply_world(scene, lighting_from_settings(scene.skylight_site))
        _update_problem["text"] = ""
    except SkylightError as err:
        _update_problem["text"] = str(err)


def weather_hour_line(settings):
    """What the chosen hour of the weather file holds: its interval, the sun's altitude and the
    direct and diffuse irradiance [W/m2], or why there is nothing to show."""
    try:
        data = weather_data(settings)
        when = data.hour_instant(settings.weather_hour)
        i = data.record_at(when)
    except SkylightError as err:
        return str(err)
    start, end = data.interval(i)
    site = data.site
    altitude = 90.0 - float(sun_position(when, site.latitude, site.longitude,
                                         site.elevation).zenith)
    values = data.values
    dni = values.get("direct_normal_irradiance_w_m2")
    dhi = values.get("diffuse_horizontal_irradiance_w_m2")
    levels = (f", DNI {dni[i]:.0f}, DHI {dhi[i]:.0f} W/m\u00b2" if dni is not None
              and dhi is not None else "")
    return (f"{start.strftime('%b %d %H:%M')}-{end.strftime('%H:%M')}, "
            f"sun {altitude:.1f}\u00b0{levels}")


def weather_closure_line(settings):
    """Which sun time the weather file's irradiances close with, once a sky of it was made
    (``core.weather.sky_options.known_closure``); "" before, or for a file that cannot say."""
    try:
        closure = known_closure(weather_data(settings))
    except SkylightError:
        return ""
    if not closure or closure["closes_with"] is None:
        return ""
    rms = closure["rms_w_m2"]
    return (f"Irradiances close with the sun at the {closure['closes_with']} "
            f"(RMS {rms['stamp']:.0f} W/m\u00b2 at stamps, {rms['middle']:.0f} at middles)"
            if closure["closes_with"] != "either" else
            f"Irradiances close either way (RMS {rms['stamp']:.0f} and {rms['middle']:.0f} "
            "W/m\u00b2)")


def sky_name(settings):
    """The name of the sky the Sky panel's settings make ("CIE 12, Clear", "Weather File")."""
    prop = settings.bl_rna.properties["sky_kind"]
    return next((item.name for item in prop.enum_items if item.identifier == settings.sky_kind),
                settings.sky_kind)


class SKYLIGHT_OT_generate_sky(Operator):
    """Build the world texture and sun lamps of the Sky panel's sky for the site and time
    (over an imported picture it asks first; Ctrl-Z brings the picture back)"""

    bl_idname = "skylight.generate_sky"
    bl_label = "Generate Sky"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if context.scene is None:
            cls.poll_message_set("No scene to make a sky for")
            return False
        return True

    def invoke(self, context, event):
        world = context.scene.world
        if is_image_sky(world):
            return context.window_manager.invoke_confirm(
                self, event, title="Replace the Image Sky?",
                message=f"{world_line(world)} will be replaced by "
                f"{sky_name(context.scene.skylight_site)} (Ctrl-Z brings it back)",
                confirm_text="Replace", icon="WARNING")
        return self.execute(context)

    @reports_errors
    def execute(self, context):
        lighting = lighting_from_settings(context.scene.skylight_site)
        apply_world(context.scene, lighting)
        apply_viewport_exposure(context.scene)
        self.report({"INFO"}, sky_report(lighting.metadata))
        return {"FINISHED"}


# -- site presets ---------------------------------------------------------------------------------
class SKYLIGHT_OT_site_preset_add(AddPresetBase, Operator):
    """Save the location and time zone as a site preset, or remove one"""

    bl_idname = "skylight.site_preset_add"
    bl_label = "Add Site Preset"
    preset_menu = "SKYLIGHT_PT_site_presets"
    preset_subdir = SITE_PRESETS
    preset_defines = ["site = bpy.context.scene.skylight_site"]
    preset_values = ["site.latitude", "site.longitude", "site.elevation", "site.time_zone_mode",
                     "site.utc_offset_hours", "site.time_zone"]


class SKYLIGHT_PT_site_presets(BundledPresetPanel, Panel):
    bl_label = "Site Presets"
    preset_subdir = SITE_PRESETS
    preset_add_operator = "skylight.site_preset_add"
    bundled_folder = "site"


# -- panels ---------------------------------------------------------------------------------------
def _sun_line(settings):
    """A short line with the sun's altitude and azimuth for the settings, or why there is none."""
    if settings.sun_position_mode == "GIVEN" and settings.sky_kind != "WEATHER":
        return (f"Sun {math.degrees(settings.sun_altitude):.1f}\u00b0 up, "
                f"{math.degrees(settings.sun_azimuth):.1f}\u00b0 from north")
    try:
        site, when = site_from_settings(settings), time_from_settings(settings)
    except SkylightError as err:
        return str(err)
    pos = sun_position(when, site.latitude, site.longitude, site.elevation)
    return f"Sun {float(pos.elevation):.1f}\u00b0 up, {float(pos.azimuth):.1f}\u00b0 from north"


def draw_world_line(layout, context):
    """The line that says what the world is now (``world_status.world_line``)."""
    world = context.scene.world
    icon = "IMAGE_DATA" if is_image_sky(world) else "WORLD"
    wrapped_labels(layout, f"Now: {world_line(world)}", region_width(context), icon=icon)


class _SkyPanel:
    """The parent panel: what the world is, the sky model, its level, and Generate."""

    bl_label = "Sky"

    def draw(self, context):
        settings = context.scene.skylight_site
        layout = split(self.layout)
        draw_world_line(layout, context)
        column = layout.column()
        column.prop(settings, "sky_kind")
        if settings.sky_kind == "WEATHER":
            column.prop(settings, "weather_file")
            column.prop(settings, "weather_hour", slider=True)
            column.prop(settings, "weather_update_sky")
            column.prop(settings, "weather_water_mode")
            if settings.weather_water_mode == "FIXED":
                column.prop(settings, "weather_water")
            column.prop(settings, "weather_sun_at", expand=True)
            closure = weather_closure_line(settings)
            if closure:
                wrapped_labels(layout, closure, region_width(context), icon="INFO")
            width = region_width(context)
            wrapped_labels(layout, weather_hour_line(settings), width, icon="TIME")
            if _update_problem["text"] and settings.weather_update_sky:
                wrapped_labels(layout, _update_problem["text"], width, icon="ERROR")
        else:
            column.prop(settings, "level_mode")
            if settings.level_mode == "DV":
                column.prop(settings, "diffuse_illuminance")
            elif settings.level_mode == "LZ":
                column.prop(settings, "zenith_luminance")
            layout.label(text=_sun_line(settings), icon="LIGHT_SUN")
        layout.operator(SKYLIGHT_OT_generate_sky.bl_idname, icon="WORLD",
                        text=f"Generate {sky_name(settings)}")
        row = layout.row(align=True)
        row.use_property_split = False
        row.prop(settings, "viewport_exposure", slider=False)
        row.prop(settings, "viewport_auto_exposure", text="", icon="LIGHT_SUN")


def _site_line(settings):
    """Latitude, longitude [degrees] and elevation [m] in one line."""
    return (f"{math.degrees(settings.latitude):.3f}\u00b0, "
            f"{math.degrees(settings.longitude):.3f}\u00b0, {settings.elevation:.0f} m")


def _time_line(settings):
    try:
        when = time_from_settings(settings)
    except SkylightError as err:
        return str(err), "ERROR"
    return when.strftime("%Y-%m-%d %H:%M ") + (when.tzname() or ""), "TIME"


class SKYLIGHT_PT_site(DaylightPanel, Panel):
    """Where and when, in two lines; the settings in its sub-panels."""

    bl_label = "Site and Time"
    bl_idname = "SKYLIGHT_PT_site"
    bl_order = order_of("SKYLIGHT_PT_site")

    def draw_header_preset(self, context):
        SKYLIGHT_PT_site_presets.draw_panel_header(self.layout)

    def draw(self, context):
        settings = context.scene.skylight_site
        column = self.layout.column(align=True)
        column.label(text=_site_line(settings), icon="WORLD_DATA")
        text, icon = _time_line(settings)
        wrapped_labels(column, text, region_width(context), icon=icon)


class _LocationPanel:
    bl_label = "Location"

    def draw(self, context):
        settings = context.scene.skylight_site
        column = split(self.layout).column(align=True)
        column.prop(settings, "latitude")
        column.prop(settings, "longitude")
        column.prop(settings, "elevation")
        self.layout.prop(settings, "north_offset")


class _DateTimePanel:
    bl_label = "Date and Time"

    def draw(self, context):
        settings = context.scene.skylight_site
        layout = split(self.layout)
        column = layout.column(align=True)
        column.prop(settings, "year")
        column.prop(settings, "month")
        column.prop(settings, "day")
        layout.prop(settings, "time_of_day")
        layout.prop(settings, "time_zone_mode")
        if settings.time_zone_mode == "ZONE":
            row = layout.row(align=True)
            row.prop(settings, "time_zone")
            row.operator("skylight.choose_time_zone", text="", icon="VIEWZOOM")
        else:
            layout.prop(settings, "utc_offset_hours")
        text, icon = _time_line(settings)
        wrapped_labels(layout, text, region_width(context), icon=icon)


class _SunPanel:
    bl_label = "Sun"

    def draw(self, context):
        settings = context.scene.skylight_site
        layout = split(self.layout)
        if settings.sky_kind == "WEATHER":
            layout.label(text="The sun of the weather file's hour")
            return
        layout.prop(settings, "sun_position_mode")
        if settings.sun_position_mode == "GIVEN":
            column = layout.column(align=True)
            column.prop(settings, "sun_altitude")
            column.prop(settings, "sun_azimuth")
        if settings.sky_kind.startswith("CIE"):
            column = layout.column(heading="Sun")
            column.prop(settings, "given_sun")
            row = column.row()
            row.active = settings.given_sun
            row.prop(settings, "sun_normal_illuminance")


class _AdvancedPanel:
    bl_label = "Advanced"

    def draw(self, context):
        settings = context.scene.skylight_site
        layout = split(self.layout)
        layout.prop(settings, "turbidity")
        layout.prop(settings, "ground_reflectance")
        layout.prop(settings, "texture_width")


class _InWorld:
    """Mix-in: a panel of World properties."""

    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "world"


def _panel_classes(space, prefix, parts):
    """The sky panel and its sub-panels ``parts`` ((mix-in, name) pairs) in ``space`` (a
    mix-in), as Panel classes whose ``bl_idname``s start with ``prefix``."""
    parent_id = f"{prefix}_sky"
    made = [type(parent_id, (space, _SkyPanel, Panel),
                 {"bl_idname": parent_id, "bl_order": order_of(parent_id)})]
    for number, (part, name) in enumerate(parts):
        idname = f"{prefix}_sky_{name}"
        made.append(type(idname, (space, part, Panel),
                         {"bl_idname": idname, "bl_parent_id": parent_id, "bl_order": number,
                          "bl_options": {"DEFAULT_CLOSED"}}))
    return made


def _site_parts():
    """The site panel's sub-panels in the 3D View."""
    made = []
    for number, (part, name) in enumerate(((_LocationPanel, "location"),
                                           (_DateTimePanel, "date_time"))):
        idname = f"SKYLIGHT_PT_site_{name}"
        made.append(type(idname, (DaylightSubPanel, part, Panel),
                         {"bl_idname": idname, "bl_parent_id": SKYLIGHT_PT_site.bl_idname,
                          "bl_order": number}))
    return made


VIEW3D_PANELS = [SKYLIGHT_PT_site, *_site_parts(),
                 *_panel_classes(DaylightPanel, "SKYLIGHT_PT_view3d",
                                 ((_SunPanel, "sun"), (_AdvancedPanel, "advanced")))]
WORLD_PANELS = _panel_classes(_InWorld, "SKYLIGHT_PT_world", (
    (_LocationPanel, "location"), (_DateTimePanel, "date_time"), (_SunPanel, "sun"),
    (_AdvancedPanel, "advanced")))
WORLD_PANELS[0].bl_label = "Skylight Sky"
#: The 3D View's sky panel, which other panels (the sun-path overlay) nest under.
SKY_PANEL_IDNAME = "SKYLIGHT_PT_view3d_sky"

classes = (SKYLIGHT_OT_generate_sky, SKYLIGHT_OT_site_preset_add, SKYLIGHT_PT_site_presets,
           *VIEW3D_PANELS, *WORLD_PANELS)
