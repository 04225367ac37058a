"""Perez skies of weather-file hours: the ``epw:FILE`` and ``wea:FILE`` sky specs, the hours a
file offers, and the site and time a file supplies to the command line.

``epw:FILE[,ground=RHO][,levels=illuminance][,water=CM|dew][,sun_at=middle|stamp]`` (likewise
``wea:FILE``): the record whose interval holds the instant (``data.py``) gives the direct normal
and diffuse horizontal irradiance (or, with ``levels=illuminance``, the file's illuminance
columns, as gendaylit -L takes them) and the dew point, whose precipitable water sets the
efficacies unless ``water=CM`` fixes it (``sky_options.py``: gendaylit's 2 cm); the sun is at
skylight's SPA position for the site and the instant (core/solar.py), or with ``sun_at`` at the
record's middle or stamp. The
ground reflectance is RHO, else the record's albedo where the file has one, else 0.2. A record
that lacks a value the sky needs, or whose sun is down, is a one-line SkylightError naming the
file, the line and the hour.
"""

import functools
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import SkylightError
from ..limits import require_number
from ..sky.perez import PerezSky, parse_water
from ..solar import sun_position
from .data import format_offset
from .epw import read_epw
from .sky_options import SUN_AT, closure_check, parse_sun_at, sun_at_instant, water_statement
from .wea import read_wea

#: Sky spec prefix -> reader.
READERS = {"epw": read_epw, "wea": read_wea}
_DEFAULT_GROUND = 0.2
_LEVELS = ("irradiance", "illuminance")


def read_weather(path):
    """An EPW or WEA file, chosen by its suffix (.epw, .wea), as ``WeatherData``.

    Parameters
    ----------
    path : str or path-like
        The weather file.

    Returns
    -------
    WeatherData
        The file's records (`load_weather`, cached per file version).

    Raises
    ------
    SkylightError
        For another suffix, or a file that cannot be read or does not parse.
    """
    kind = Path(path).suffix.lower().lstrip(".")
    if kind not in READERS:
        raise SkylightError(f"weather file {path}: name an EnergyPlus .epw or a Radiance .wea")
    return load_weather(path, kind)


def load_weather(path, kind):
    """``READERS[kind](path)``, read once per file version (path, size, modification time).

    Parameters
    ----------
    path : str or path-like
        The weather file.
    kind : str
        ``"epw"`` or ``"wea"``.

    Returns
    -------
    WeatherData
        The file's records; the same object while the file is unchanged.

    Raises
    ------
    SkylightError
        For a file that cannot be read or does not parse.
    """
    try:
        stat = os.stat(path)
    except OSError as err:
        raise SkylightError(f"weather file {path} cannot be read: {err.strerror}") from None
    return _cached(str(Path(path).resolve()), stat.st_size, stat.st_mtime_ns, kind)


@functools.lru_cache(maxsize=4)
def _cached(path, size, mtime_ns, kind):
    return READERS[kind](path)


def is_weather_spec(spec):
    """True for an ``epw:`` or ``wea:`` sky spec.

    Parameters
    ----------
    spec : str
        A sky spec.

    Returns
    -------
    bool
        Whether its prefix (any case) names a weather-file reader.

    Examples
    --------
    >>> is_weather_spec("epw:chicago.epw,ground=0.3"), is_weather_spec("cie:12")
    (True, False)
    """
    prefix, sep, _ = str(spec).strip().partition(":")
    return bool(sep) and prefix.strip().lower() in READERS


def parse_weather_spec(kind, argument):
    """The file, ground reflectance and level source of a weather sky spec's argument.

    The sky's own options (``water=``, ``sun_at=``) are checked too (module docstring).

    Parameters
    ----------
    kind : str
        ``"epw"`` or ``"wea"``, for the messages.
    argument : str
        ``FILE[,ground=RHO][,levels=irradiance|illuminance][,water=CM|dew][,sun_at=middle|stamp]``.

    Returns
    -------
    path : str
        The weather file.
    ground : float or None
        The ground reflectance [-], 0..1, or None for the record's albedo or 0.2.
    levels : str
        ``"irradiance"`` or ``"illuminance"``.

    Raises
    ------
    SkylightError
        For a missing file name, an unknown option or a value out of its range.

    Examples
    --------
    >>> parse_weather_spec("epw", "chicago.epw, ground=0.3, levels=illuminance")
    ('chicago.epw', 0.3, 'illuminance')
    """
    path, ground, levels, _ = _parse_weather_spec(kind, argument)
    return path, ground, levels


def _parse_weather_spec(kind, argument):
    """(path, ground, levels, {"water": cm or None, "sun_at": str} of those given)."""
    path, *options = [p.strip() for p in str(argument).split(",")]
    if not path:
        raise SkylightError(f"{kind}: sky spec needs a file, e.g. {kind}:chicago.{kind}")
    ground, levels, extra = None, "irradiance", {}
    for item in options:
        key, sep, value = item.partition("=")
        key = key.strip().lower()
        if key == "water" and sep:
            extra["water"] = parse_water(value, f"{kind}: water")
        elif key == "sun_at" and sep:
            extra["sun_at"] = parse_sun_at(value, f"{kind}: sun_at")
        elif key == "ground" and sep:
            ground = require_number(value.strip(), f"{kind}: ground=", 0.0, 1.0)
        elif key == "levels" and value.strip().lower() in _LEVELS:
            levels = value.strip().lower()
        else:
            raise SkylightError(f"{kind}: option {item!r} is not ground=RHO, "
                                "levels=irradiance|illuminance, water=CM|dew or "
                                "sun_at=middle|stamp")
    return path, ground, levels, extra


def _hour_text(data, i):
    start, end = data.interval(i)
    return (f"record {i + 1} (line {data.lines[i]}: {start.strftime('%m-%d %H:%M')}-"
            f"{end.strftime('%H:%M')} local standard time {format_offset(data.utc_offset_hours)})")


def _value(data, i, name, label):
    value = data.values.get(name)
    if value is None or np.isnan(value[i]):
        raise SkylightError(f"{data.path} {_hour_text(data, i)}: the {label} is missing; choose "
                            "another hour")
    return float(value[i])


def _used_columns(levels):
    if levels == "illuminance":
        return ("direct_normal_lux", "diffuse_horizontal_lux", "dew_point_c")
    return ("direct_normal_irradiance_w_m2", "direct_horizontal_irradiance_w_m2",
            "diffuse_horizontal_irradiance_w_m2", "dew_point_c")


def record_sky(data, i, sun_instant, sun_zenith_deg, sun_azimuth_deg, ground=None,
               levels="irradiance", water_cm=None, sun_at=None):
    """The ``PerezSky`` of record ``i`` with the sun at a given position (module docstring).

    Its metadata's ``weather`` records the file's hour, the water's source, the sun's time and which
    sun time the file's irradiances close with.

    Parameters
    ----------
    data : WeatherData
        The weather file's records.
    i : int
        0-based record index.
    sun_instant : datetime
        The aware instant of the sky's sun (its day sets the eccentricity correction).
    sun_zenith_deg, sun_azimuth_deg : float
        The sun's position [deg, azimuth clockwise from north].
    ground : None or float
        Ground reflectance [-]; None takes the record's albedo where it is 0..1, else 0.2.
    levels : str
        ``"irradiance"`` (the irradiance columns) or ``"illuminance"`` (the illuminance columns, as
        gendaylit -L takes them).
    water_cm : None or float
        Precipitable water [cm]; None derives it from the record's dew point.
    sun_at : None or str
        Where ``sun_instant`` lies in the record (``"middle"``, ``"stamp"``); None: the instant
        asked for.

    Returns
    -------
    PerezSky
        The record's sky.

    Raises
    ------
    SkylightError
        With the sun at or below the horizon, a value the sky needs missing, or a record outside the
        Perez model's domain; the message names the file, the line and the hour.

    References
    ----------
    .. [1] R. Perez, R. Seals, J. Michalsky, Solar Energy 50(3), 235-245, 1993.
    """
    if not sun_zenith_deg < 90.0:
        raise SkylightError(f"{data.path} {_hour_text(data, i)}: the sun is "
                            f"{sun_zenith_deg - 90.0:.2f} deg below the horizon; a Perez sky "
                            "needs daylight: choose a daylight hour")
    dew = data.values.get("dew_point_c")
    dew = None if dew is None or np.isnan(dew[i]) else float(dew[i])
    if ground is None:
        albedo = data.values.get("albedo")
        ground = (float(albedo[i]) if albedo is not None and 0.0 <= albedo[i] <= 1.0
                  else _DEFAULT_GROUND)
    kwargs = {}
    if levels == "illuminance":
        kwargs["direct_normal_lux"] = _value(data, i, "direct_normal_lux",
                                             "direct normal illuminance")
        kwargs["diffuse_horizontal_lux"] = _value(data, i, "diffuse_horizontal_lux",
                                                  "diffuse horizontal illuminance")
    else:
        if "direct_normal_irradiance_w_m2" in data.values:
            direct = _value(data, i, "direct_normal_irradiance_w_m2", "direct normal irradiance")
        else:  # WEA units 2: direct horizontal
            direct = (_value(data, i, "direct_horizontal_irradiance_w_m2",
                             "direct horizontal irradiance")
                      / np.cos(np.radians(sun_zenith_deg)))
        kwargs["direct_normal_irradiance_w_m2"] = direct
        kwargs["diffuse_horizontal_irradiance_w_m2"] = _value(
            data, i, "diffuse_horizontal_irradiance_w_m2", "diffuse horizontal irradiance")
    weather = data.record_metadata(i, sun_instant)
    weather["levels_from"] = levels
    weather["notes"] = [data.notes[c] for c in _used_columns(levels) if c in data.notes]
    weather["precipitable_water"] = water_statement(water_cm, dew)
    weather["sun_at"] = sun_at or "the time asked for"
    closure = closure_check(data)
    weather["irradiance_closure"] = closure
    if water_cm is None and dew is not None:
        weather["notes"].append(f"precipitable water {weather['precipitable_water']}")
    if closure["closes_with"] in SUN_AT and closure["closes_with"] != (sun_at or "middle"):
        weather["notes"].append(closure["text"])
    try:
        return PerezSky(sun_zenith_deg, sun_azimuth_deg,
                        day_of_year=sun_instant.timetuple().tm_yday, dew_point_c=dew,
                        ground_reflectance=ground, weather=weather,
                        precipitable_water_cm=water_cm, **kwargs)
    except SkylightError as err:
        raise SkylightError(f"{data.path} {_hour_text(data, i)}: {err}") from None


def weather_model(kind, argument, site, when):
    """The ``PerezSky`` of an ``epw:`` or ``wea:`` spec at a site and an instant.

    Parameters
    ----------
    kind : str
        ``"epw"`` or ``"wea"``.
    argument : str
        The spec after its prefix (`parse_weather_spec`).
    site : Site or None
        Where the sun is computed; None takes the file's site.
    when : datetime
        An aware instant; the record whose interval holds it gives the sky.

    Returns
    -------
    PerezSky
        The sky, the sun at its SPA position (core.solar) for the site and the instant (or the
        record's middle or stamp with ``sun_at``).

    Raises
    ------
    SkylightError
        Without a time, or for anything `record_sky` and `parse_weather_spec` refuse.
    """
    path, ground, levels, extra = _parse_weather_spec(kind, argument)
    data = load_weather(path, kind)
    if when is None:
        raise SkylightError(f"the {kind}: sky needs a time: --time ISO8601 or --hour N")
    index = data.record_at(when)
    site = site or data.site
    sun_at = extra.get("sun_at")
    instant = sun_at_instant(data, index, when, sun_at)
    pos = sun_position(instant, site.latitude, site.longitude, site.elevation)
    return record_sky(data, index, instant, float(pos.zenith), float(pos.azimuth), ground,
                      levels, extra.get("water"), sun_at)


def site_and_time(spec, site, when, hour):
    """The site and instant for a sky spec, from a weather file where it is one.

    For ``epw:``/``wea:`` the file supplies the site when none is given and ``hour`` the instant;
    other skies take neither a file nor ``hour``.

    Parameters
    ----------
    spec : str
        The sky spec.
    site : Site or None
        The site given, if any.
    when : datetime or None
        The aware instant given, if any.
    hour : int or None
        Hour of the year, 1-based (1 is 00:00-01:00 on January 1, local standard time).

    Returns
    -------
    site : Site or None
        The site given, else the file's.
    when : datetime or None
        The instant given, else the middle of ``hour``.

    Raises
    ------
    SkylightError
        For ``hour`` without a weather sky, both ``when`` and ``hour``, or a weather sky without
        either.
    """
    if not is_weather_spec(spec):
        if hour is not None:
            raise SkylightError("--hour N picks an hour of a weather file: use it with an "
                                "epw:FILE or wea:FILE sky, or give --time")
        return site, when
    kind, _, argument = str(spec).strip().partition(":")
    path, _, _ = parse_weather_spec(kind.lower(), argument.strip().strip('"').strip("'"))
    data = load_weather(path, kind.strip().lower())
    if hour is not None and when is not None:
        raise SkylightError("give --time or --hour, not both")
    if hour is not None:
        when = data.hour_instant(hour)
    if when is None:
        raise SkylightError(f"the {kind.strip().lower()}: sky needs a time: --time ISO8601 (the "
                            "record that holds it) or --hour N (1..8760, hour 1 is 00:00-01:00 "
                            "on January 1, local standard time)")
    return site or data.site, when


@dataclass(frozen=True)
class WeatherHour:
    """One record of a weather file as a time picker lists it."""

    #: 1-based record number, and the hour of the year that selects it (``--hour``).
    record: int
    hour_of_year: int
    #: Its interval (start, end) and the instant of its sky, local standard time.
    start: object
    end: object
    sun_instant: object
    #: The sun's altitude at that instant [deg] (SPA, apparent).
    sun_altitude_deg: float
    #: True when a Perez sky exists for it (sun up, diffuse light, the values present).
    has_sky: bool

    @property
    def label(self):
        """``06-16 07:00-08:00`` (month-day, interval in local standard time)."""
        return f"{self.start.strftime('%m-%d %H:%M')}-{self.end.strftime('%H:%M')}"


def weather_hours(data, site=None):
    """Every record of a weather file as a ``WeatherHour``, for a time picker.

    Parameters
    ----------
    data : WeatherData
        The weather file's records.
    site : Site or None
        Where the sun is computed (SPA, all records at once); None takes the file's site.

    Returns
    -------
    list of WeatherHour
        One per record, in file order, with its hour of the year, interval, sun altitude [deg] and
        whether a Perez sky exists for it.
    """
    site = site or data.site
    instants = [data.sun_instant(i) for i in range(len(data))]
    altitude = 90.0 - np.atleast_1d(sun_position(instants, site.latitude, site.longitude,
                                                 site.elevation).zenith)
    diffuse = data.values.get("diffuse_horizontal_irradiance_w_m2",
                              data.values.get("diffuse_horizontal_lux"))
    direct = next(data.values[c] for c in ("direct_normal_irradiance_w_m2",
                                           "direct_horizontal_irradiance_w_m2",
                                           "direct_normal_lux") if c in data.values)
    year_start = data.hour_instant(1) - (data.hour_instant(2) - data.hour_instant(1)) / 2
    hours = []
    for i, instant in enumerate(instants):
        start, end = data.interval(i)
        hours.append(WeatherHour(
            record=i + 1, hour_of_year=int((instant - year_start).total_seconds() // 3600) + 1,
            start=start, end=end, sun_instant=instant, sun_altitude_deg=float(altitude[i]),
            has_sky=bool(altitude[i] > 0.0 and diffuse[i] > 0.0 and np.isfinite(direct[i]))))
    return hours
