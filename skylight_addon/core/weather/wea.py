"""Radiance weather files (WEA), as Radiance's epw2wea writes them and gendaymtx reads them.

Six header lines::

    place NAME
    latitude DEG            (north positive)
    longitude DEG           (west positive, Radiance's convention)
    time_zone DEG           (the standard meridian, west positive: 90 is UTC-06:00)
    site_elevation M
    weather_data_file_units N

then one line per record: month, day, the time as a decimal hour in local standard time (the
middle of the hour, 12.5, in epw2wea's files), and two values whose meaning the units give
(gendaymtx's three kinds): 1 direct normal and diffuse horizontal irradiance [W/m2], 2 direct
horizontal and diffuse horizontal irradiance [W/m2], 3 direct normal and diffuse horizontal
illuminance [lx]. ``epw2wea -a`` adds two columns (aerosol optical depth and cloud cover), which
are accepted and not used. The format has no missing-value code: a negative value is missing
(NaN, with a note).
"""

import numpy as np

from ..errors import SkylightError
from ..image_limits import MAX_ILLUMINANCE_LUX
from ..limits import MAX_IRRADIANCE_W_M2, WEA_MERIDIAN_RANGE_DEG, file_number, require_number
from ..site import Site
from .data import RecordOrder, WeatherData, missing_note, weather_lines

_HEADER = ("place", "latitude", "longitude", "time_zone", "site_elevation",
           "weather_data_file_units")
#: weather_data_file_units -> the two columns' names and labels.
_UNITS = {1: (("direct_normal_irradiance_w_m2", "direct normal irradiance"),
              ("diffuse_horizontal_irradiance_w_m2", "diffuse horizontal irradiance")),
          2: (("direct_horizontal_irradiance_w_m2", "direct horizontal irradiance"),
              ("diffuse_horizontal_irradiance_w_m2", "diffuse horizontal irradiance")),
          3: (("direct_normal_lux", "direct normal illuminance"),
              ("diffuse_horizontal_lux", "diffuse horizontal illuminance"))}
_DAYS_BEFORE_MONTH = np.cumsum([0, 31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31])


def read_wea(path):
    """Read a WEA file (module docstring) into a ``WeatherData``; the file is not modified.

    The file is read one line at a time and each record checked as it comes (its numbers, their
    ranges through ``core.limits``, its time after the one before).

    Parameters
    ----------
    path : str or path-like
        The Radiance weather file (the header of place, latitude, longitude, time zone, elevation
        and units, then ``month day hour value value`` lines).

    Returns
    -------
    WeatherData
        The site and time zone of the header, one record per data line (values at their stamps),
        the two columns named by ``weather_data_file_units``.

    Raises
    ------
    SkylightError
        For a header line that is missing or malformed, a value that is not a number or is out of
        its range, records out of time order, or a file over core.limits' bounds; the message names
        the line.

    References
    ----------
    .. [1] Radiance's epw2wea and gendaymtx(1) manual pages (the WEA format).
    """
    path = str(path)
    lines = weather_lines(path)
    header = _read_header(path, lines)
    units = int(header["weather_data_file_units"])
    try:
        site = Site(header["latitude"], -header["longitude"], header["site_elevation"],
                    name=header["place"])
    except SkylightError as err:
        raise SkylightError(f"{path} lines 2-5: {err}") from None
    records = _Records(path, units)
    for line_no, line in lines:
        records.add(line_no, line.split())
    if not records.line_numbers:
        raise SkylightError(f"{path}: no data lines after the six header lines")
    months = np.array(records.months, dtype=np.int64)
    days = np.array(records.days, dtype=np.int64)
    hours = np.array(records.hours, dtype=np.float64)
    columns = {name: np.array(v, dtype=np.float64) for name, v in records.columns.items()}
    labels = dict(_UNITS[units])
    notes = {name: missing_note(path, labels[name], where, "negative")
             for name, where in records.missing.items() if where}
    hour_of_year = 24.0 * (_DAYS_BEFORE_MONTH[months - 1] + days - 1) + hours
    steps = np.diff(hour_of_year)
    step = float(np.median(steps[steps > 0])) if np.any(steps > 0) else 1.0
    return WeatherData(path=path, format="WEA", site=site,
                       utc_offset_hours=-header["time_zone"] / 15.0, month=months, day=days,
                       stamp_hours=hours, interval_hours=step, hour_ending=False,
                       lines=np.array(records.line_numbers, dtype=np.int64), values=columns,
                       notes=notes, source=f"weather_data_file_units {units}")


def _read_header(path, lines):
    """The six header lines' values (place as text, the others numbers), the time zone and
    the units checked."""
    header = {}
    for k, key in enumerate(_HEADER):
        line = next(lines, (None, None))[1]
        word, _, rest = (line or "").strip().partition(" ")
        if word != key or (key != "place" and not rest.strip()):
            found = f"{line.strip()!r}" if line is not None else "the end of the file"
            raise SkylightError(f"{path} line {k + 1}: expected '{key} ...', found {found} (a "
                                f"WEA starts with the six lines {', '.join(_HEADER)})")
        header[key] = (rest.strip() if key == "place"
                       else file_number(rest, path, k + 1, key))
    require_number(header["time_zone"], f"{path} line 4: time_zone (the standard meridian, "
                   "deg west)", *WEA_MERIDIAN_RANGE_DEG)
    units = header["weather_data_file_units"]
    if units not in _UNITS:
        raise SkylightError(f"{path} line 6: weather_data_file_units {units:g} is not 1, 2 or 3 "
                            "(1 direct normal and diffuse horizontal W/m2, 2 direct and diffuse "
                            "horizontal W/m2, 3 direct normal and diffuse horizontal lx)")
    return header


class _Records:
    """The data lines of a WEA of ``units`` (1, 2 or 3), each checked as it is added: its
    numbers, the date and hour, its time after the one before, the values' ranges (a negative
    value is missing: NaN, its line kept in ``missing``)."""

    def __init__(self, path, units):
        self.path = path
        (self.first, self.first_label), (self.second, self.second_label) = _UNITS[units]
        self.high, self.unit = ((MAX_ILLUMINANCE_LUX, "lx") if units == 3
                                else (MAX_IRRADIANCE_W_M2, "W/m2"))
        self.order = RecordOrder(path)
        self.months, self.days, self.hours, self.line_numbers = [], [], [], []
        self.columns = {self.first: [], self.second: []}
        self.missing = {self.first: [], self.second: []}

    def add(self, line_no, fields):
        """Add the record of a line's ``fields`` (none: a blank line, skipped)."""
        if not fields:
            return
        path = self.path
        if len(fields) not in (5, 7):
            raise SkylightError(f"{path} line {line_no}: {len(fields)} columns; a WEA line has 5 "
                                "(month day hour value value), or 7 as epw2wea -a writes")
        month, day, hour, a, b = (file_number(fields[j], path, line_no, what)
                                  for j, what in
                                  enumerate(("month", "day", "hour", self.first_label,
                                             self.second_label)))
        if not (1 <= month <= 12 and month == int(month)) or not (
                1 <= day <= _DAYS_BEFORE_MONTH[int(month)] - _DAYS_BEFORE_MONTH[int(month) - 1]
                and day == int(day)) or not 0.0 <= hour < 24.0:
            raise SkylightError(f"{path} line {line_no}: {' '.join(fields[:3])} is not a month "
                                "1..12, a day of that month and an hour 0..24")
        self.order.check(line_no, int(month), int(day), hour)
        self.months.append(int(month))
        self.days.append(int(day))
        self.hours.append(hour)
        self.line_numbers.append(line_no)
        for name, label, value in ((self.first, self.first_label, a),
                                   (self.second, self.second_label, b)):
            if value < 0.0:
                self.missing[name].append(line_no)
                value = np.nan
            else:
                value = require_number(value, f"{path} line {line_no}: {label}", 0.0, self.high,
                                       self.unit)
            self.columns[name].append(value)
