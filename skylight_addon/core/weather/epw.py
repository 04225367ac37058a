"""EnergyPlus weather files (EPW): the header's site and time zone, and the hourly columns of
irradiance, illuminance, dew point and albedo.

The format is that of the EnergyPlus Auxiliary Programs' "EnergyPlus Weather File (EPW) Data
Dictionary" [1]: eight header lines (LOCATION, DESIGN CONDITIONS, TYPICAL/EXTREME PERIODS, GROUND
TEMPERATURES, HOLIDAYS/DAYLIGHT SAVINGS, COMMENTS 1, COMMENTS 2, DATA PERIODS), then one line of
35 comma-separated fields per record: year, month, day, hour (1..24, the hour ending then),
minute, the source and uncertainty flags, and 29 values. LOCATION gives the latitude [deg north],
longitude [deg east], time zone [h from UTC, local standard time] and elevation [m].

A value at or above its field's "missing" code, blank, or below its field's minimum is missing:
it becomes NaN and its column gets one note (not an error). The codes of the fields read here
(field numbers of [1], 1-based):

=====  ====================================  ==========  =======
field  quantity                              unit        missing
=====  ====================================  ==========  =======
8      dew point temperature                 deg C       99.9
14     global horizontal radiation           Wh/m2       9999
15     direct normal radiation               Wh/m2       9999
16     diffuse horizontal radiation          Wh/m2       9999
17     global horizontal illuminance         lx          999900
18     direct normal illuminance             lx          999900
19     diffuse horizontal illuminance        lx          999900
20     zenith luminance                      cd/m2       9999
33     albedo                                -           999
=====  ====================================  ==========  =======

An hourly record's radiation in Wh/m2 is its mean irradiance over the hour in W/m2. A line that
cannot be read (a field count other than 35, a date or time out of range, a year outside
1..9999, a value that is not a finite number, a dew point from 70 deg C or a radiation from
2000 Wh/m2 up to its missing code: ``core.limits``) is a one-line SkylightError naming the file
and the line. The file is read one line at a time (``data.weather_lines``: its size, its lines'
length and its records' count limited) and a record out of time order stops the reading at once.

References
----------
.. [1] U.S. Department of Energy, EnergyPlus Auxiliary Programs, "Weather Converter Program:
   EnergyPlus Weather File (EPW) Data Dictionary" (fields, units, missing codes, "Hour 1 is
   00:01 to 01:00").
"""

import calendar

import numpy as np

from ..errors import SkylightError
from ..limits import (DEW_POINT_RANGE_C, MAX_IRRADIANCE_W_M2, UTC_OFFSET_RANGE_H, YEAR_RANGE,
                      file_number, require_number, require_whole)
from ..site import Site
from .data import RecordOrder, WeatherData, missing_note, weather_lines

_FIELDS = 35
_HEADER_KEYS = ("LOCATION", "DESIGN CONDITIONS", "TYPICAL/EXTREME PERIODS",
                "GROUND TEMPERATURES", "HOLIDAYS/DAYLIGHT SAVINGS", "COMMENTS 1", "COMMENTS 2",
                "DATA PERIODS")
#: Column name -> (0-based field, label, missing at or above, minimum).
_READ = {
    "dew_point_c": (7, "dew point temperature", 99.9, DEW_POINT_RANGE_C[0]),
    "global_horizontal_irradiance_w_m2": (13, "global horizontal radiation", 9999.0, 0.0),
    "direct_normal_irradiance_w_m2": (14, "direct normal radiation", 9999.0, 0.0),
    "diffuse_horizontal_irradiance_w_m2": (15, "diffuse horizontal radiation", 9999.0, 0.0),
    "global_horizontal_lux": (16, "global horizontal illuminance", 999900.0, 0.0),
    "direct_normal_lux": (17, "direct normal illuminance", 999900.0, 0.0),
    "diffuse_horizontal_lux": (18, "diffuse horizontal illuminance", 999900.0, 0.0),
    "zenith_luminance_cd_m2": (19, "zenith luminance", 9999.0, 0.0),
    "albedo": (32, "albedo", 999.0, 0.0),
}
#: Column name -> (highest value, unit) of the fields whose range ends below their missing code
#: (``core.limits``): a value between the two is a SkylightError naming the line.
_HIGHEST = {"dew_point_c": (DEW_POINT_RANGE_C[1], "deg C"),
            "global_horizontal_irradiance_w_m2": (MAX_IRRADIANCE_W_M2, "W/m2"),
            "direct_normal_irradiance_w_m2": (MAX_IRRADIANCE_W_M2, "W/m2"),
            "diffuse_horizontal_irradiance_w_m2": (MAX_IRRADIANCE_W_M2, "W/m2")}


def _header(path, lines):
    """(site, UTC offset [h], records per hour, source, index of the first data line)."""
    found = {}
    for i, line in enumerate(lines):
        key = next((k for k in _HEADER_KEYS if line.upper().startswith(k + ",")), None)
        if key is None:
            break
        found[key] = (i + 1, [f.strip() for f in line.split(",")])
        if key == "DATA PERIODS":
            break
    missing = [k for k in _HEADER_KEYS if k not in found]
    if missing:
        where = f"line {len(found) + 1}" + ("" if len(found) < len(lines) else
                                            " (the end of the file)")
        raise SkylightError(f"{path}: the EPW header stops at {where} without "
                            f"{', '.join(missing)} (an EPW starts with the eight lines "
                            f"{', '.join(_HEADER_KEYS)}); is it an EPW file?")
    line_no, fields = found["LOCATION"]
    if len(fields) < 10:
        raise SkylightError(f"{path} line {line_no}: LOCATION has {len(fields) - 1} fields, not "
                            "the 9 of city, region, country, source, WMO, latitude, longitude, "
                            "time zone, elevation")
    lat, lon, tz, elevation = (file_number(fields[k], path, line_no, name) for k, name in (
        (6, "latitude"), (7, "longitude"), (8, "time zone"), (9, "elevation")))
    tz = require_number(tz, f"{path} line {line_no}: LOCATION's time zone", *UTC_OFFSET_RANGE_H,
                        "h from UTC")
    name = ", ".join(f for f in fields[1:4] if f)
    try:
        site = Site(lat, lon, elevation, name=name)
    except SkylightError as err:
        raise SkylightError(f"{path} line {line_no}: {err}") from None
    line_no, fields = found["DATA PERIODS"]
    per_hour = file_number(fields[2] if len(fields) > 2 else "", path, line_no, "records per hour")
    if per_hour < 1 or per_hour != int(per_hour) or 60 % int(per_hour):
        raise SkylightError(f"{path} line {line_no}: DATA PERIODS gives {per_hour:g} records "
                            "per hour; it must divide 60 (1 for an hourly file)")
    return site, tz, int(per_hour), found["LOCATION"][1][4], line_no


def read_epw(path):
    """Read an EPW file (module docstring) into a ``WeatherData``; the file is not modified.

    The file is read one line at a time and each record checked as it comes (its fields, their
    ranges through ``core.limits``, its time after the one before), so a file too large, or one
    out of order, fails at its first bad line without being read whole.

    Parameters
    ----------
    path : str or path-like
        The EnergyPlus weather file.

    Returns
    -------
    WeatherData
        The site and time zone of the LOCATION line, one record per data line (hour-ending
        intervals), the columns in ``_READ`` with their units in their names (missing values NaN).

    Raises
    ------
    SkylightError
        For a header line that is missing or malformed, a field that is not a number or is out of
        its range, records out of time order, or a file over core.limits' bounds; the message names
        the line.

    References
    ----------
    .. [1] U.S. Department of Energy, EnergyPlus "Auxiliary Programs", Weather Converter Program,
       "EnergyPlus Weather File (EPW) Data Dictionary".
    """
    path = str(path)
    lines = weather_lines(path)
    head = []
    for _, line in lines:
        head.append(line)
        if len(head) == len(_HEADER_KEYS):
            break
    site, tz, per_hour, source, header_end = _header(path, head)
    records = _Records(path, per_hour)
    for line_no, line in lines:
        if line.strip():
            records.add(line_no, line.split(","))
    if not records.line_numbers:
        raise SkylightError(f"{path}: no data lines after DATA PERIODS (line {header_end})")
    notes = {name: missing_note(path, _READ[name][1], where,
                                f"blank, {_READ[name][2]:g} or more, or below {_READ[name][3]:g}")
             for name, where in records.missing.items() if where}
    return WeatherData(path=path, format="EPW", site=site, utc_offset_hours=tz,
                       month=np.array(records.months, dtype=np.int64),
                       day=np.array(records.days, dtype=np.int64),
                       stamp_hours=np.array(records.stamps, dtype=np.float64),
                       interval_hours=1.0 / per_hour, hour_ending=True,
                       lines=np.array(records.line_numbers, dtype=np.int64),
                       values={name: np.array(v, dtype=np.float64)
                               for name, v in records.columns.items()},
                       years=np.array(records.years, dtype=np.int64), notes=notes, source=source)


class _Records:
    """The data lines of an EPW of ``per_hour`` records an hour, each checked as it is added:
    its fields, the date and time, its time after the one before, each value in ``_READ``
    (missing: NaN, its line kept in ``missing``; else within its range)."""

    def __init__(self, path, per_hour):
        self.path, self.per_hour = path, per_hour
        self.order = RecordOrder(path)
        self.years, self.months, self.days, self.stamps, self.line_numbers = [], [], [], [], []
        self.columns = {name: [] for name in _READ}
        self.missing = {name: [] for name in _READ}

    def add(self, line_no, fields):
        """Add the record of a data line's comma-separated ``fields``."""
        path = self.path
        if len(fields) != _FIELDS:
            raise SkylightError(f"{path} line {line_no}: {len(fields)} fields; an EPW data "
                                f"line has {_FIELDS} (year, month, day, hour, minute, flags and "
                                "29 values)")
        year, month, day, hour, minute = (
            file_number(fields[j], path, line_no, name)
            for j, name in enumerate(("year", "month", "day", "hour", "minute")))
        year = require_whole(fields[0].strip(), f"{path} line {line_no}: year", *YEAR_RANGE)
        if not (1 <= month <= 12 and month == int(month)):
            raise SkylightError(f"{path} line {line_no}: month {fields[1].strip()} is not 1..12")
        last = calendar.monthrange(2028, int(month))[1]
        if not (1 <= day <= last and day == int(day)):
            raise SkylightError(f"{path} line {line_no}: day {fields[2].strip()} is not a day "
                                f"of month {int(month)} (1..{last})")
        if not (1 <= hour <= 24 and hour == int(hour)) or not 0 <= minute <= 60:
            raise SkylightError(f"{path} line {line_no}: hour {fields[3].strip()} minute "
                                f"{fields[4].strip()}: an EPW hour is 1..24 (hour 1 ends at "
                                "01:00) and a minute 0..60")
        stamp = hour if self.per_hour == 1 else hour - 1.0 + minute / 60.0
        self.order.check(line_no, int(month), int(day), stamp)
        self.years.append(year)
        self.months.append(int(month))
        self.days.append(int(day))
        self.stamps.append(stamp)
        self.line_numbers.append(line_no)
        for name, (j, label, code, minimum) in _READ.items():
            raw = fields[j].strip()
            value = np.nan if not raw else file_number(raw, path, line_no, label)
            if not minimum <= value < code:
                value = np.nan
                self.missing[name].append(line_no)
            elif name in _HIGHEST:
                high, unit = _HIGHEST[name]
                require_number(value, f"{path} line {line_no}: {label}", minimum, high, unit)
            self.columns[name].append(value)
