"""Hourly weather records of one file (EPW or WEA) and their times.

A ``WeatherData`` holds the file's site, its time zone (local standard time, no daylight saving)
and one record per line: a date, a time and the values in columns named with their units
(missing values are NaN, each column's count of them is a note). The times follow the file:

* EPW: a record holds the means (totals per hour) over the interval that ends at its stamp, hour
  1 being 00:00-01:00 local standard time (EnergyPlus Auxiliary Programs, "EPW data dictionary");
  records per hour come from DATA PERIODS.
* WEA: a record holds the values at its stamp, a decimal hour in local standard time (Radiance's
  epw2wea writes the middle of each EPW hour).

The year column of a typical-year file (whose records come from several years, as TMY3's do) is
not meaningful: such a file, and a WEA (which has no year), is dated in ``TYPICAL_YEAR``
(``TYPICAL_LEAP_YEAR`` when it holds February 29). A file of one actual year keeps it.

Hour N of the year (``--hour N``, 1-based) is the hour that starts N - 1 hours after January 1
00:00 local standard time; its sky is at the middle of that hour, and its record is the one whose
interval holds that instant. A ``--time`` selects the record whose interval holds it (an instant
on an hour belongs to the hour ending then) and keeps its own instant for the sun.
"""

import calendar
import datetime as _dt
import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import SkylightError
from ..limits import MAX_WEATHER_FILE_BYTES, MAX_WEATHER_LINE_CHARS, MAX_WEATHER_RECORDS
from ..site import Site, require_aware

#: The year given to a typical-year file's records, and to those of one with February 29.
TYPICAL_YEAR = 2026
TYPICAL_LEAP_YEAR = 2028


@dataclass(frozen=True)
class WeatherData:
    """Records of a weather file (module docstring); arrays have one entry per record."""

    path: str
    format: str
    site: Site
    utc_offset_hours: float
    #: Month 1..12 and day 1..31 of each record's stamp.
    month: np.ndarray
    day: np.ndarray
    #: The stamp in hours after the day's midnight: the end of the interval (EPW, 0 < h <= 24)
    #: or the instant (WEA, 0 <= h < 24).
    stamp_hours: np.ndarray
    #: Length of each record's interval [h]: EPW 1 / records per hour, WEA the step between stamps.
    interval_hours: float
    #: True when the values are means over the interval ending at the stamp (EPW).
    hour_ending: bool
    #: 1-based line of each record in the file, for messages.
    lines: np.ndarray
    values: dict
    #: The year column (EPW) or None (WEA).
    years: np.ndarray = None
    #: Column name -> the note on its missing values (columns without any have none).
    notes: dict = field(default_factory=dict)
    source: str = ""
    _stamps: np.ndarray = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        tz, year = self.timezone, self.year
        if not calendar.isleap(year) and np.any((self.month == 2) & (self.day == 29)):
            k = int(np.flatnonzero((self.month == 2) & (self.day == 29))[0])
            raise SkylightError(f"{self.path} line {self.lines[k]}: February 29 in {year}, "
                                "which has none; check the year column")
        days = np.array([_dt.datetime(year, int(m), int(d), tzinfo=tz).timestamp()
                         for m, d in zip(self.month, self.day)], dtype=np.float64)
        stamps = days + 3600.0 * np.asarray(self.stamp_hours, dtype=np.float64)
        later = np.flatnonzero(np.diff(stamps) <= 0.0)
        if later.size:
            k = int(later[0])
            raise SkylightError(f"{self.path} line {self.lines[k + 1]}: its time is not after "
                                f"that of line {self.lines[k]}; the records must be in time "
                                "order, one per time")
        object.__setattr__(self, "_stamps", stamps)

    def __len__(self):
        return int(self.month.size)

    @property
    def typical_year(self):
        """True when the year column is not meaningful (several years, or none)."""
        return self.years is None or np.unique(self.years).size > 1

    @property
    def year(self):
        """The year the records are dated in (module docstring)."""
        if not self.typical_year:
            return int(self.years[0])
        leap = bool(np.any((self.month == 2) & (self.day == 29)))
        return TYPICAL_LEAP_YEAR if leap else TYPICAL_YEAR

    @property
    def timezone(self):
        """Local standard time of the file as a fixed-offset tzinfo."""
        return _dt.timezone(_dt.timedelta(hours=float(self.utc_offset_hours)))

    @property
    def time_convention(self):
        """One sentence stating what a record's time means, for outputs."""
        offset = format_offset(self.utc_offset_hours)
        if self.years is None:
            year = f"dated {self.year} (the file has no year)"
        elif self.typical_year:
            year = f"a typical-year file, dated {self.year} (its year column is not used)"
        else:
            year = f"the year {self.year}"
        if self.hour_ending:
            return (f"{self.format}: each record holds means over the "
                    f"{60 * self.interval_hours:g} minutes ending at its stamp (hour 1 is "
                    f"00:00-01:00) in local standard time {offset}, without daylight saving; "
                    f"{year}; the sky of --hour N is at the middle of that hour, that of --time "
                    "at the time given")
        return (f"{self.format}: each record holds values at its stamp in local standard time "
                f"{offset}, without daylight saving; {year}; a time selects the record within "
                f"half a step ({30 * self.interval_hours:g} minutes) of it")

    def interval(self, i):
        """(start, end) of record ``i``'s interval, aware datetimes in local standard time."""
        width = 3600.0 * self.interval_hours
        stamp = float(self._stamps[i])
        start, end = (stamp - width, stamp) if self.hour_ending else (stamp - width / 2,
                                                                      stamp + width / 2)
        return (_dt.datetime.fromtimestamp(start, self.timezone),
                _dt.datetime.fromtimestamp(end, self.timezone))

    def sun_instant(self, i):
        """The instant that stands for record ``i``: its interval's middle."""
        start, end = self.interval(i)
        return start + (end - start) / 2

    def hour_instant(self, hour):
        """The middle of hour ``hour`` (1-based) of the year, in local standard time."""
        hours_in_year = 24 * (366 if calendar.isleap(self.year) else 365)
        if int(hour) != hour or not 1 <= int(hour) <= hours_in_year:
            raise SkylightError(f"--hour {hour}: the hours of {self.year} are 1..{hours_in_year} "
                                "(hour 1 is 00:00-01:00 on January 1, local standard time)")
        return (_dt.datetime(self.year, 1, 1, tzinfo=self.timezone)
                + _dt.timedelta(hours=int(hour) - 0.5))

    def record_at(self, when):
        """Index of the record whose interval holds the instant ``when``, compared by month, day
        and time of day in local standard time (module docstring)."""
        local = require_aware(when).astimezone(self.timezone)
        width = 3600.0 * self.interval_hours
        for year in (self.year, self.year + 1, self.year - 1):
            try:
                t = local.replace(year=year).timestamp()
            except ValueError:  # February 29 in a year without one
                continue
            if self.hour_ending:  # (stamp - width, stamp]
                i = int(np.searchsorted(self._stamps, t, side="left"))
                if i < len(self) and self._stamps[i] - width < t:
                    return i
            else:  # [stamp - width / 2, stamp + width / 2)
                i = int(np.searchsorted(self._stamps, t + width / 2, side="right")) - 1
                if i >= 0 and t < self._stamps[i] + width / 2:
                    return i
        first, last = self.interval(0)[0], self.interval(len(self) - 1)[1]
        raise SkylightError(
            f"{self.path} has no record for {local.strftime('%m-%d %H:%M')} local standard time "
            f"({format_offset(self.utc_offset_hours)}); its {len(self)} records run from "
            f"{first.strftime('%m-%d %H:%M')} to {last.strftime('%m-%d %H:%M')}")

    def record_metadata(self, i, sun_instant):
        """What an output records of record ``i``: file, line, interval, values, conventions."""
        start, end = self.interval(i)
        values = {name: (None if np.isnan(column[i]) else float(column[i]))
                  for name, column in self.values.items()}
        return {"file": self.path, "format": self.format, "record": int(i) + 1,
                "line": int(self.lines[i]), "interval_start": start.isoformat(),
                "interval_end": end.isoformat(),
                "values_are": ("means over the interval" if self.hour_ending
                               else "values at the stamp"),
                "sun_instant": sun_instant.isoformat(), "time_convention": self.time_convention,
                "values": values}


def format_offset(hours):
    """A UTC offset in hours as ISO 8601 text.

    Parameters
    ----------
    hours : float
        Offset from UTC [h], east positive.

    Returns
    -------
    str
        ``UTC+HH:MM`` or ``UTC-HH:MM``, to the nearest minute.

    Examples
    --------
    >>> format_offset(-6.0), format_offset(5.5)
    ('UTC-06:00', 'UTC+05:30')
    """
    sign = "-" if hours < 0 else "+"
    minutes = int(round(abs(hours) * 60))
    return f"UTC{sign}{minutes // 60:02d}:{minutes % 60:02d}"


def missing_note(path, label, lines, rule):
    """The note for a column's missing values: how many, the first lines, and the rule.

    Parameters
    ----------
    path : str
        The weather file.
    label : str
        The column's readable name.
    lines : sequence of int
        1-based line numbers of the records that miss the value.
    rule : str
        What is done in their place.

    Returns
    -------
    str
        One line, the first five line numbers shown.
    """
    lines = [int(v) for v in lines]
    shown = ", ".join(map(str, lines[:5])) + (", ..." if len(lines) > 5 else "")
    return (f"{path}: {label} missing ({rule}) in {len(lines)} record"
            f"{'s' if len(lines) > 1 else ''} (line{'s' if len(lines) > 1 else ''} {shown})")


def weather_lines(path):
    """The lines of a weather file, read one at a time within core.limits' bounds.

    A file over ``MAX_WEATHER_FILE_BYTES``, a line over ``MAX_WEATHER_LINE_CHARS`` or more lines
    than a file of ``MAX_WEATHER_RECORDS`` records has are refused before they are read whole.

    Parameters
    ----------
    path : str or path-like
        The EPW or WEA file.

    Yields
    ------
    line_no : int
        1-based line number.
    text : str
        The line, decoded as UTF-8 (undecodable bytes replaced), without its line ending.

    Raises
    ------
    SkylightError
        For a file that cannot be read, or one over the bounds above.
    """
    try:
        size = os.stat(path).st_size
        handle = open(path, "rb")
    except OSError as err:
        raise SkylightError(f"cannot read weather file {path}: {err.strerror or err}") from None
    if size > MAX_WEATHER_FILE_BYTES:
        handle.close()
        raise SkylightError(f"weather file {path}: {size:,} bytes, more than a weather file "
                            f"holds ({MAX_WEATHER_FILE_BYTES:,}, above a leap year of "
                            "one-minute records); give the EPW or WEA file itself")
    with handle:
        number = 0
        while True:
            try:
                raw = handle.readline(MAX_WEATHER_LINE_CHARS + 1)
            except OSError as err:
                raise SkylightError(f"cannot read weather file {path}: "
                                    f"{err.strerror or err}") from None
            if not raw:
                return
            number += 1
            if len(raw) > MAX_WEATHER_LINE_CHARS:
                raise SkylightError(f"{path} line {number}: longer than "
                                    f"{MAX_WEATHER_LINE_CHARS} characters, not a line of a "
                                    "weather file; give the EPW or WEA file itself")
            if number > MAX_WEATHER_RECORDS + 16:
                raise SkylightError(f"{path}: more than {MAX_WEATHER_RECORDS:,} records (a leap "
                                    "year of one-minute records); give one year's file")
            yield number, raw.decode("utf-8", errors="replace").rstrip("\r\n")


class RecordOrder:
    """Checks, record by record as a file is read, that each record's time is after the one
    before (the order ``WeatherData`` needs), so a file out of order fails at its first bad
    line."""

    def __init__(self, path):
        self.path, self.last, self.last_line = path, None, None

    def check(self, line_no, month, day, hours):
        key = (month, day, hours)
        if self.last is not None and not key > self.last:
            raise SkylightError(f"{self.path} line {line_no}: its time is not after that of "
                                f"line {self.last_line}; the records must be in time order, "
                                "one per time")
        self.last, self.last_line = key, line_no
