"""``Scene.skylight_site``: the site, the instant and the sky of a scene.

The settings translate into the arguments of ``core.lighting.world_from_spec`` with
``site_from_settings``, ``time_from_settings``, ``spec_from_settings`` and ``level_from_settings``,
the same values the ``sky`` command takes on its command line.
"""

import datetime as _dt

import bpy
from bpy.props import (BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty,
                       StringProperty)

from ..core.errors import SkylightError
from ..core.site import Site
from ..core.sky.cie import SKY_TYPES

#: gensky's sky kinds: enum identifier -> (gensky option, description).
GENSKY_KINDS = {
    "GENSKY_SUNNY": ("+s", "Sunny sky with a sun"),
    "GENSKY_SUNNY_NOSUN": ("-s", "Sunny sky without a sun"),
    "GENSKY_INTERMEDIATE": ("+i", "Intermediate sky with a sun"),
    "GENSKY_INTERMEDIATE_NOSUN": ("-i", "Intermediate sky without a sun"),
    "GENSKY_CLOUDY": ("-c", "Cloudy sky (CIE overcast)"),
    "GENSKY_UNIFORM": ("-u", "Uniform cloudy sky"),
}


def _sky_items():
    items = [(f"CIE{n}", f"CIE {n}: {SKY_TYPES[n].name}",
              f"CIE general sky {n} (CIE S 011/E:2003): {SKY_TYPES[n].name}", n)
             for n in range(1, 16)]
    items.append(("CIE_OVERCAST", "CIE traditional overcast",
                  "Moon and Spencer overcast sky, L = Lz (1 + 2 cos Z) / 3", 16))
    for number, (ident, (option, text)) in enumerate(GENSKY_KINDS.items(), start=17):
        items.append((ident, f"gensky {option}", f"Radiance gensky {option}: {text}", number))
    return items


class SkylightSiteSettings(bpy.types.PropertyGroup):
    """Site, date and time, and sky of a scene (Seattle on 2026-03-21 15:00 UTC-8 by default)."""

    latitude: FloatProperty(
        name="Latitude (degrees N)", description="Site latitude, degrees north of the equator",
        default=47.6, min=-90.0, max=90.0, precision=4)
    longitude: FloatProperty(
        name="Longitude (degrees E)",
        description="Site longitude, degrees east of Greenwich (west is negative)",
        default=-122.3, min=-180.0, max=180.0, precision=4)
    elevation: FloatProperty(
        name="Elevation (m)", description="Site elevation above sea level, metres",
        default=0.0, min=-500.0, max=9000.0)
    utc_offset_hours: FloatProperty(
        name="UTC offset (hours)",
        description="Local clock time minus UTC, hours (Pacific standard time is -8); used "
        "when no time zone is given",
        default=-8.0, min=-14.0, max=14.0, step=50)
    time_zone: StringProperty(
        name="Time zone",
        description="IANA time zone such as America/Los_Angeles (follows daylight saving "
        "time); empty to use the UTC offset",
        default="")
    year: IntProperty(name="Year", default=2026, min=1, max=9999)
    month: IntProperty(name="Month", default=3, min=1, max=12)
    day: IntProperty(name="Day", default=21, min=1, max=31)
    hour: IntProperty(name="Hour", description="Local clock hour", default=15, min=0, max=23)
    minute: IntProperty(name="Minute", default=0, min=0, max=59)
    north_offset_deg: FloatProperty(
        name="North offset (degrees)",
        description="Angle from the scene's +Y axis to true north, counter-clockwise seen from "
        "above, degrees (90: true north along -X)",
        default=0.0, min=-360.0, max=360.0)
    sky_kind: EnumProperty(
        name="Sky", description="Sky luminance distribution", items=_sky_items(), default="CIE12")
    level_mode: EnumProperty(
        name="Absolute level",
        description="What sets the sky's brightness",
        items=(
            ("DEFAULT", "Default", "The sky model's own level for the site and time"),
            ("DV", "Dv (lx)", "Horizontal diffuse illuminance from the sky, lx"),
            ("LZ", "Lz (cd/m2)", "Zenith luminance, cd/m2"),
        ),
        default="DEFAULT")
    level_value: FloatProperty(
        name="Level", description="Dv in lx or Lz in cd/m2, as the level mode says",
        default=10000.0, min=0.0, soft_max=200000.0)
    given_sun: BoolProperty(
        name="Given sun (CIE skies)",
        description="Set the sun's direct normal illuminance instead of the luminous turbidity "
        "model (CIE skies with a sun)",
        default=False)
    sun_normal_illuminance: FloatProperty(
        name="Sun normal illuminance (lx)",
        description="Direct normal illuminance of the sun, lx (0 removes the sun)",
        default=80000.0, min=0.0, soft_max=140000.0)
    turbidity: FloatProperty(
        name="Turbidity",
        description="Luminous turbidity of the default sky level and sun (CIE skies) and of "
        "gensky's sunny skies (gensky -t)",
        default=2.45, min=1.0, max=10.0)
    ground_reflectance: FloatProperty(
        name="Ground reflectance", description="Reflectance of the ground below the horizon, 0-1",
        default=0.2, min=0.0, max=1.0)
    texture_width: IntProperty(
        name="Texture width (pixels)",
        description="Width of the equirectangular sky texture (height is half of it)",
        default=2048, min=64, max=16384, step=2)


def site_from_settings(settings):
    """The ``core.site.Site`` of the settings (rounded below their float32 precision)."""
    return Site(round(float(settings.latitude), 6), round(float(settings.longitude), 6),
                round(float(settings.elevation), 3))


def time_from_settings(settings):
    """The settings' local date and time as an aware datetime (time zone, else UTC offset)."""
    if settings.time_zone.strip():
        tzinfo = _zone(settings.time_zone.strip())
    else:
        tzinfo = _dt.timezone(_dt.timedelta(hours=float(settings.utc_offset_hours)))
    try:
        return _dt.datetime(settings.year, settings.month, settings.day, settings.hour,
                            settings.minute, tzinfo=tzinfo)
    except ValueError as err:
        raise SkylightError(
            f"date {settings.year:04d}-{settings.month:02d}-{settings.day:02d} is not valid "
            f"({err}); correct the day or month") from None


def _zone(name):
    import zoneinfo

    try:
        return zoneinfo.ZoneInfo(name)
    except (zoneinfo.ZoneInfoNotFoundError, ValueError, OSError):  # OSError: "America", a folder
        raise SkylightError(
            f"time zone {name!r} is unknown here; give an IANA name such as America/Los_Angeles "
            "or clear it and set the UTC offset") from None


def spec_from_settings(settings):
    """The sky spec (``cie:12,turbidity=2.45,ground=0.2``, ``gensky:+s -t 2.45 -g 0.2``)."""
    kind = settings.sky_kind
    if kind.startswith("GENSKY_"):
        option = GENSKY_KINDS[kind][0]
        return f"gensky:{option} -t {settings.turbidity:g} -g {settings.ground_reflectance:g}"
    number = "overcast" if kind == "CIE_OVERCAST" else int(kind[3:])
    spec = f"cie:{number},turbidity={settings.turbidity:g},ground={settings.ground_reflectance:g}"
    if settings.given_sun:
        spec += f",en={settings.sun_normal_illuminance:g}"
    return spec


def level_from_settings(settings):
    """Keyword arguments of the absolute level: diffuse_horizontal_lux or zenith_luminance."""
    if settings.level_mode == "DV":
        return {"diffuse_horizontal_lux": float(settings.level_value)}
    if settings.level_mode == "LZ":
        return {"zenith_luminance": float(settings.level_value)}
    return {}


classes = (SkylightSiteSettings,)


def register_extra():
    bpy.types.Scene.skylight_site = PointerProperty(type=SkylightSiteSettings)


def unregister_extra():
    del bpy.types.Scene.skylight_site
