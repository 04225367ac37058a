"""``Scene.skylight_site``: the site, the instant and the sky of a scene.

The settings translate into the arguments of ``core.lighting.world_from_spec`` through
``blender.site_settings`` (the same values the ``sky`` command takes on its command line). Angles are Blender angles
(radians inside, shown in the scene's rotation units), the elevation a Blender length (the
scene's length units), the time of day a Blender absolute time; photometric quantities, which
Blender's unit system lacks, give their unit in the tooltip.

Files saved by skylight 0.1 stored the angles in degrees and the time as hour and minute;
``migrate_settings`` (run when a file loads) converts them.
"""

import math
import zoneinfo

import bpy
from bpy.props import (BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty,
                       StringProperty)

from ..core.errors import SkylightError
from ..core.sky.cie import SKY_TYPES
from .site_settings import GENSKY_KINDS, weather_data
from .sky_ops import update_sky
from .viewport import on_exposure_setting

#: Version of these settings' layout, stored with them (0.1's files have none: see migrate).
SETTINGS_VERSION = 2

#: The CIE general skies' groups (CIE S 011/E:2003): types 1-5, 6-10, 11-15.
_CIE_GROUPS = ((5, "Overcast"), (10, "Partly Cloudy"), (15, "Clear"))


def _cie_group(number):
    return next(name for last, name in _CIE_GROUPS if number <= last)


def _sky_items():
    items = [(f"CIE{n}", f"CIE {n}, {_cie_group(n)}",
              f"CIE general sky {n} (CIE S 011/E:2003): {SKY_TYPES[n].name}", n)
             for n in range(1, 16)]
    items.append(("CIE_OVERCAST", "CIE Traditional Overcast",
                  "Moon and Spencer overcast sky, L = Lz (1 + 2 cos Z) / 3", 16))
    for number, (ident, (option, name, text)) in enumerate(GENSKY_KINDS.items(), start=17):
        items.append((ident, f"gensky {option}, {name}", f"Radiance gensky {option}: {text}",
                      number))
    items.append(("WEATHER", "Weather File", "The Perez all-weather sky of an hour of an EPW or "
                  "WEA weather file (Perez et al. 1993, levels by Perez et al. 1990)", 30))
    return items


def _on_weather_file(self, context):
    """A chosen weather file fills the site: its location and standard time zone."""
    try:
        data = weather_data(self)
    except SkylightError:  # the panel shows why
        return
    self.latitude = math.radians(data.site.latitude)
    self.longitude = math.radians(data.site.longitude)
    self.elevation = data.site.elevation
    self.time_zone_mode, self.utc_offset_hours = "OFFSET", data.utc_offset_hours
    _on_weather_hour(self, context)


def _on_weather_hour(self, context):
    """The hour of the year sets the date and time to the middle of that hour (the file's
    standard time), and regenerates the sky where asked."""
    try:
        instant = weather_data(self).hour_instant(self.weather_hour)
    except SkylightError:
        return
    self.year, self.month, self.day = instant.year, instant.month, instant.day
    self.time_of_day = instant.hour * 3600.0 + instant.minute * 60.0 + instant.second
    self.time_zone_mode = "OFFSET"
    self.utc_offset_hours = instant.utcoffset().total_seconds() / 3600.0
    if self.weather_update_sky and context is not None and context.scene is not None:
        update_sky(context.scene)


#: The IANA zones for the time-zone search, made once (Blender needs the items kept alive).
_ZONE_ITEMS = []


def _zone_items(self, context):
    if not _ZONE_ITEMS:
        _ZONE_ITEMS.extend((name, name, "") for name in sorted(zoneinfo.available_timezones()))
    return _ZONE_ITEMS


class SKYLIGHT_OT_choose_time_zone(bpy.types.Operator):
    """Search the IANA time zones for the site's"""

    bl_idname = "skylight.choose_time_zone"
    bl_label = "Choose Time Zone"
    bl_property = "zone"
    bl_options = {"REGISTER", "UNDO", "INTERNAL"}

    zone: EnumProperty(name="Time Zone", items=_zone_items)

    def invoke(self, context, event):
        context.window_manager.invoke_search_popup(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        settings = context.scene.skylight_site
        settings.time_zone_mode, settings.time_zone = "ZONE", self.zone
        return {"FINISHED"}


class SkylightSiteSettings(bpy.types.PropertyGroup):
    """Site, date and time, and sky of a scene (Seattle on 2026-03-21 15:00 UTC-8 by default)."""

    version: IntProperty(name="Settings Version", default=SETTINGS_VERSION, options={"HIDDEN"})
    latitude: FloatProperty(
        name="Latitude",
        description="Site latitude, north of the equator (negative: south) [degrees, shown in "
        "the scene's rotation units]",
        default=math.radians(47.6), min=-math.pi / 2, max=math.pi / 2, precision=4,
        subtype="ANGLE", unit="ROTATION")
    longitude: FloatProperty(
        name="Longitude",
        description="Site longitude, east of Greenwich (negative: west) [degrees, shown in the "
        "scene's rotation units]",
        default=math.radians(-122.3), min=-math.pi, max=math.pi, precision=4,
        subtype="ANGLE", unit="ROTATION")
    elevation: FloatProperty(
        name="Elevation", description="Site elevation above sea level [m, shown in the scene's "
        "length units]", default=0.0, min=-500.0, max=9000.0, subtype="DISTANCE", unit="LENGTH")
    north_offset: FloatProperty(
        name="North Offset",
        description="Angle from the scene's +Y axis to true north, counter-clockwise seen from "
        "above (90 degrees: true north along -X)",
        default=0.0, min=-2 * math.pi, max=2 * math.pi, subtype="ANGLE", unit="ROTATION")
    year: IntProperty(name="Year", default=2026, min=1, max=9999)
    month: IntProperty(name="Month", default=3, min=1, max=12)
    day: IntProperty(name="Day", default=21, min=1, max=31)
    time_of_day: FloatProperty(
        name="Time", description="Local clock time of day (in the time zone below)",
        default=15 * 3600.0, min=0.0, max=24 * 3600.0 - 1.0, step=6000,
        subtype="TIME_ABSOLUTE", unit="TIME_ABSOLUTE")
    time_zone_mode: EnumProperty(
        name="Time Zone", description="How the local clock time relates to UTC",
        items=(("OFFSET", "UTC Offset", "A fixed offset from UTC, as in weather files"),
               ("ZONE", "Named Zone", "An IANA time zone, such as America/Los_Angeles, that "
                "follows daylight saving time")),
        default="OFFSET")
    utc_offset_hours: FloatProperty(
        name="UTC Offset (h)", description="Local clock time minus UTC [hours] (Pacific standard "
        "time: -8)", default=-8.0, min=-14.0, max=14.0, step=50)
    time_zone: StringProperty(
        name="Zone", description="IANA time zone name, such as America/Los_Angeles",
        default="America/Los_Angeles")
    sky_kind: EnumProperty(
        name="Sky", description="Sky luminance distribution", items=_sky_items(), default="CIE12")
    level_mode: EnumProperty(
        name="Level", description="What sets the sky's brightness",
        items=(("DEFAULT", "Model Default", "The sky model's own level for the sun's altitude "
                "(gensky's zenith luminance formulas)"),
               ("DV", "Sky Illuminance", "The sky's diffuse horizontal illuminance Dv, sun "
                "excluded"),
               ("LZ", "Zenith Luminance", "The sky's zenith luminance Lz")),
        default="DEFAULT")
    diffuse_illuminance: FloatProperty(
        name="Illuminance (lx)", description="Diffuse horizontal illuminance Dv of the sky, sun "
        "excluded [lx]", default=10000.0, min=0.0, soft_max=200000.0)
    zenith_luminance: FloatProperty(
        name="Luminance (cd/m\u00b2)", description="Zenith luminance Lz of the sky [cd/m2]",
        default=5000.0, min=0.0, soft_max=100000.0)
    sun_position_mode: EnumProperty(
        name="Sun Position", description="Where the sun stands",
        items=(("SITE", "Site and Time", "Computed for the site and time (NREL SPA)"),
               ("GIVEN", "Given Angles", "The altitude and azimuth below, whatever the site and "
                "time")),
        default="SITE")
    sun_altitude: FloatProperty(
        name="Altitude", description="Sun altitude above the horizon", default=math.radians(45.0),
        min=-math.pi / 2, max=math.pi / 2, subtype="ANGLE", unit="ROTATION")
    sun_azimuth: FloatProperty(
        name="Azimuth", description="Sun azimuth, clockwise from true north",
        default=math.radians(180.0), min=-2 * math.pi, max=2 * math.pi, subtype="ANGLE",
        unit="ROTATION")
    given_sun: BoolProperty(
        name="Given Illuminance",
        description="Set the sun's direct normal illuminance instead of the luminous turbidity "
        "model (CIE skies with a sun)", default=False)
    sun_normal_illuminance: FloatProperty(
        name="Illuminance (lx)", description="Direct normal illuminance of the sun [lx] (0 removes "
        "the sun)", default=80000.0, min=0.0, soft_max=140000.0)
    weather_file: StringProperty(
        name="Weather File", description="EnergyPlus EPW or Radiance WEA file; choosing one "
        "sets the site and its standard time zone", subtype="FILE_PATH", update=_on_weather_file)
    weather_hour: IntProperty(
        name="Hour", description="Hour of the year of the weather file (1 is 00:00-01:00 on "
        "January 1, local standard time); sets the date and time to its middle",
        default=1 + 24 * 79 + 14, min=1, max=8784, update=_on_weather_hour)
    weather_update_sky: BoolProperty(
        name="Update Sky", description="Generate the sky again whenever the hour changes",
        default=False)
    weather_water_mode: EnumProperty(
        name="Water", description="Where the Perez sky's precipitable water, which "
        "sets its luminous efficacies, comes from",
        items=(("DEW", "From Dew Point", "The record's dew point (Perez 1990 eq. 3)"),
               ("FIXED", "Fixed", "A fixed value, as Radiance's gendaylit and gendaymtx use "
                "(2 cm)")), default="DEW")
    weather_water: FloatProperty(
        name="Amount", description="Fixed precipitable water [cm] (gendaylit, gendaymtx: 2)",
        default=2.0, min=0.01, max=10.0)
    weather_sun_at: EnumProperty(
        name="Sun At", description="Where in a record's interval its sun is",
        items=(("MIDDLE", "Middle", "The middle of the record's interval (epw2wea's)"),
               ("STAMP", "Stamp", "The record's time stamp (the end of an EPW hour), for a file "
                "whose irradiances were made there")), default="MIDDLE")
    turbidity: FloatProperty(
        name="Turbidity",
        description="Luminous turbidity of the default sky level and sun (CIE skies) and of "
        "gensky's sunny skies (gensky -t)", default=2.45, min=1.0, max=10.0)
    ground_reflectance: FloatProperty(
        name="Ground", description="Reflectance of the ground below the horizon [0-1]",
        default=0.2, min=0.0, max=1.0, subtype="FACTOR")
    texture_width: IntProperty(
        name="Texture Width", description="Width of the equirectangular sky texture [pixels]; "
        "its height is half of it", default=2048, min=64, max=16384, step=2, subtype="PIXEL")
    viewport_exposure: FloatProperty(
        name="Viewport Exposure (EV)", description="Exposure of the viewport and Material Preview "
        "added to the automatic one [EV, stops]; display only, the calibrated outputs never "
        "pass it", default=0.0, min=-20.0, max=20.0, step=50, precision=1,
        update=on_exposure_setting)
    viewport_auto_exposure: BoolProperty(
        name="Automatic Exposure", description="Expose the viewport (AgX) for the sky's "
        "horizontal illuminance: a 50 % grey surface at a 5 % daylight factor shows middle grey",
        default=True, update=on_exposure_setting)


def migrate_settings(settings):
    """Convert settings saved by skylight 0.1 (degrees, hour and minute, one level value) to
    this layout; a no-op for current ones. Returns True when it changed something."""
    if settings.is_property_set("version"):
        return False
    stored = {key: settings[key] for key in settings.keys()}
    for name, key in (("latitude", "latitude"), ("longitude", "longitude"),
                      ("north_offset", "north_offset_deg")):
        if key in stored:
            settings[name] = math.radians(float(stored[key]))
    if "hour" in stored or "minute" in stored:
        settings.time_of_day = 3600.0 * int(stored.get("hour", 15)) + 60.0 * int(
            stored.get("minute", 0))
    if str(stored.get("time_zone", "")).strip():
        settings.time_zone_mode, settings.time_zone = "ZONE", str(stored["time_zone"]).strip()
    if "level_value" in stored:
        settings.diffuse_illuminance = settings.zenith_luminance = float(stored["level_value"])
    settings.version = SETTINGS_VERSION
    return True


@bpy.app.handlers.persistent
def _migrate_on_load(_dummy):
    for scene in bpy.data.scenes:
        if "skylight_site" in scene.keys():
            migrate_settings(scene.skylight_site)


def _migrate_open_file():
    """Migrate the scenes of the file already open when skylight is enabled (Blender restricts
    ``bpy.data`` while it enables add-ons at start-up; load_post covers that file)."""
    try:
        _migrate_on_load(None)
    except AttributeError:  # bpy.data is restricted here
        pass


classes = (SkylightSiteSettings, SKYLIGHT_OT_choose_time_zone)


def register_extra():
    bpy.types.Scene.skylight_site = PointerProperty(type=SkylightSiteSettings)
    bpy.app.handlers.load_post.append(_migrate_on_load)
    _migrate_open_file()


def unregister_extra():
    if _migrate_on_load in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_migrate_on_load)
    del bpy.types.Scene.skylight_site
