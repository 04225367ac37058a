"""A scene's ``skylight_site`` settings read as the arguments of ``core.lighting.world_from_spec``:
the site, the instant, the sky spec and its level, the north offset and the weather file, the
same values the ``sky`` command takes on its command line. Reading only: the settings themselves
are ``blender.site_props``.
"""

import datetime as _dt
import math
import zoneinfo

import bpy

from ..core.errors import SkylightError
from ..core.site import Site
from ..core.weather import read_weather

#: gensky's sky kinds: enum identifier -> (gensky option, short name, description).
GENSKY_KINDS = {
    "GENSKY_SUNNY": ("+s", "Sunny", "Sunny sky with a sun"),
    "GENSKY_SUNNY_NOSUN": ("-s", "Sunny, No Sun", "Sunny sky without a sun"),
    "GENSKY_INTERMEDIATE": ("+i", "Intermediate", "Intermediate sky with a sun"),
    "GENSKY_INTERMEDIATE_NOSUN": ("-i", "Intermediate, No Sun", "Intermediate sky without a sun"),
    "GENSKY_CLOUDY": ("-c", "Cloudy", "Cloudy sky (CIE overcast)"),
    "GENSKY_UNIFORM": ("-u", "Uniform", "Uniform cloudy sky"),
}


def weather_data(settings):
    """The settings' weather file, read (and cached by ``core.weather``); SkylightError where
    there is none or it cannot be read."""
    path = bpy.path.abspath(settings.weather_file) if settings.weather_file else ""
    if not path:
        raise SkylightError("choose a weather file (EPW or WEA)")
    return read_weather(path)


def north_offset_deg(settings):
    """The north offset [degrees] of the settings."""
    return math.degrees(settings.north_offset)


def site_from_settings(settings):
    """The ``core.site.Site`` of the settings [degrees, m] (rounded below float32 precision)."""
    return Site(round(math.degrees(settings.latitude), 6),
                round(math.degrees(settings.longitude), 6), round(float(settings.elevation), 3))


def _tzinfo(settings):
    if settings.time_zone_mode == "ZONE":
        return _zone(settings.time_zone.strip())
    return _dt.timezone(_dt.timedelta(hours=float(settings.utc_offset_hours)))


def time_from_settings(settings):
    """The settings' local date and time as an aware datetime (to the second)."""
    seconds = int(round(float(settings.time_of_day)))
    hour, rest = divmod(min(seconds, 24 * 3600 - 1), 3600)
    try:
        return _dt.datetime(settings.year, settings.month, settings.day, hour, rest // 60,
                            rest % 60, tzinfo=_tzinfo(settings))
    except ValueError as err:
        raise SkylightError(
            f"date {settings.year:04d}-{settings.month:02d}-{settings.day:02d} is not valid "
            f"({err}); correct the day or month") from None


def _zone(name):
    try:
        return zoneinfo.ZoneInfo(name)
    except (zoneinfo.ZoneInfoNotFoundError, ValueError, OSError):  # OSError: "America", a folder
        raise SkylightError(
            f"time zone {name!r} is unknown here; give an IANA name such as America/Los_Angeles "
            "or choose a UTC offset") from None


def spec_from_settings(settings):
    """The sky spec (``cie:12,turbidity=2.45,ground=0.2``, ``gensky:+s -t 2.45 -g 0.2``)."""
    kind = settings.sky_kind
    if kind == "WEATHER":
        path = bpy.path.abspath(settings.weather_file)
        prefix = "wea" if path.lower().endswith(".wea") else "epw"
        water = ("dew" if settings.weather_water_mode == "DEW"
                 else f"{settings.weather_water:g}")
        return (f"{prefix}:{path},ground={settings.ground_reflectance:g},water={water},"
                f"sun_at={settings.weather_sun_at.lower()}")
    given = settings.sun_position_mode == "GIVEN"
    altitude, azimuth = math.degrees(settings.sun_altitude), math.degrees(settings.sun_azimuth)
    if kind.startswith("GENSKY_"):
        option = GENSKY_KINDS[kind][0]
        spec = f"gensky:{option} -t {settings.turbidity:g} -g {settings.ground_reflectance:g}"
        return spec + (f" -ang {altitude:.6g} {azimuth:.6g}" if given else "")
    number = "overcast" if kind == "CIE_OVERCAST" else int(kind[3:])
    spec = f"cie:{number},turbidity={settings.turbidity:g},ground={settings.ground_reflectance:g}"
    if settings.given_sun:
        spec += f",en={settings.sun_normal_illuminance:g}"
    if given:
        spec += f",sun={altitude:.6g},{azimuth:.6g}"
    return spec


def level_from_settings(settings):
    """Keyword arguments of the absolute level: diffuse_horizontal_lux or zenith_luminance
    (none for a weather sky, whose level is the file's)."""
    if settings.sky_kind == "WEATHER":
        return {}
    if settings.level_mode == "DV":
        return {"diffuse_horizontal_lux": float(settings.diffuse_illuminance)}
    if settings.level_mode == "LZ":
        return {"zenith_luminance": float(settings.zenith_luminance)}
    return {}
