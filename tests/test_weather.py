"""Weather files: the EPW and WEA readers against Radiance's epw2wea and pvlib's read_epw on the
real Chicago O'Hare TMY3 file, their time conventions, malformed files and missing values.

The file is ../shared/data/weather/USA_IL_Chicago-OHare.725300_TMY3.epw (the tests skip when
the shared data folder is absent). Peers: epw2wea (pyradiance's binary) writes the file as a WEA
with the middle of each EPW hour; pvlib.iotools.read_epw reads its columns and dates each record
at its hour's end.
"""

import datetime as dt
import subprocess
from pathlib import Path

import numpy as np
import pytest

from skylight_addon.core.errors import SkylightError
from skylight_addon.core.weather import (TYPICAL_YEAR, read_epw, read_wea, read_weather,
                                         weather_hours)

from scripts.validation.radiance import radiance_env, radiance_tool

EPW = (Path(__file__).resolve().parent.parent.parent / "shared" / "data" / "weather"
       / "USA_IL_Chicago-OHare.725300_TMY3.epw")
pytestmark = pytest.mark.skipif(not EPW.is_file(), reason=f"{EPW} (shared data) is absent")
CST = dt.timezone(dt.timedelta(hours=-6))


@pytest.fixture(scope="module")
def chicago():
    return read_epw(EPW)


@pytest.fixture(scope="module")
def wea_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("wea") / "chicago.wea"
    subprocess.run([radiance_tool("epw2wea"), str(EPW), str(out)], check=True,
                   capture_output=True, env=radiance_env())
    return out


def test_epw_reader_matches_epw2wea(chicago, wea_file):
    """Site, time zone, every record's month, day, mid-hour time, DNI and DHI as epw2wea writes
    them; our WEA reader reads epw2wea's file back to the same site, instants and values."""
    lines = wea_file.read_text().splitlines()
    header = dict(line.split(" ", 1) for line in lines[:6])
    rows = np.array([line.split() for line in lines[6:]], dtype=float)
    assert len(chicago) == len(rows) == 8760
    assert chicago.site.latitude == float(header["latitude"])
    assert chicago.site.longitude == -float(header["longitude"])
    assert chicago.utc_offset_hours == -float(header["time_zone"]) / 15.0
    assert chicago.site.elevation == float(header["site_elevation"])
    instants = [chicago.sun_instant(i) for i in range(len(chicago))]
    np.testing.assert_array_equal([t.month for t in instants], rows[:, 0])
    np.testing.assert_array_equal([t.day for t in instants], rows[:, 1])
    np.testing.assert_allclose([t.hour + t.minute / 60 for t in instants], rows[:, 2])
    np.testing.assert_array_equal(chicago.values["direct_normal_irradiance_w_m2"], rows[:, 3])
    np.testing.assert_array_equal(chicago.values["diffuse_horizontal_irradiance_w_m2"],
                                  rows[:, 4])
    wea = read_wea(wea_file)
    assert (wea.site.latitude, wea.site.longitude) == (41.98, -87.92)
    assert wea.utc_offset_hours == -6.0 and wea.interval_hours == 1.0 and not wea.hour_ending
    assert [wea.sun_instant(i) for i in (0, 4000, 8759)] == [instants[i] for i in (0, 4000, 8759)]
    np.testing.assert_array_equal(wea.values["direct_normal_irradiance_w_m2"], rows[:, 3])


def test_epw_columns_and_hour_ends_match_pvlib(chicago):
    """pvlib's read_epw (coerced to the file's dating year): every record's hour start (pvlib's
    index) and the columns GHI, DNI, DHI, dew point, the three illuminances and the albedo
    (missing, 999, as NaN here: all but April, which comes from 2002)."""
    from pvlib.iotools import read_epw as pvlib_read_epw

    data, meta = pvlib_read_epw(str(EPW), coerce_year=TYPICAL_YEAR)
    assert (meta["latitude"], meta["longitude"], meta["TZ"], meta["altitude"]) == (
        chicago.site.latitude, chicago.site.longitude, chicago.utc_offset_hours,
        chicago.site.elevation)
    starts = [chicago.interval(i)[0] for i in range(len(chicago))]
    assert starts == [t.to_pydatetime() for t in data.index]
    for ours, theirs in (("global_horizontal_irradiance_w_m2", "ghi"),
                         ("direct_normal_irradiance_w_m2", "dni"),
                         ("diffuse_horizontal_irradiance_w_m2", "dhi"),
                         ("dew_point_c", "temp_dew"), ("global_horizontal_lux", "global_hor_illum"),
                         ("direct_normal_lux", "direct_normal_illum"),
                         ("diffuse_horizontal_lux", "diffuse_horizontal_illum")):
        np.testing.assert_array_equal(chicago.values[ours], data[theirs].to_numpy(float), ours)
    albedo = data["albedo"].to_numpy(float)
    np.testing.assert_array_equal(chicago.values["albedo"], np.where(albedo >= 999, np.nan,
                                                                     albedo))
    assert "8040 records" in chicago.notes["albedo"]


def test_time_convention_hours_and_times(chicago):
    """Hour N is the hour starting N - 1 h after Jan 1 00:00 LST, its sky at the middle; a time
    selects the record whose hour ends at or after it (converted to standard time); the year
    column of the typical year is not used; Feb 29 and times outside the file are errors."""
    assert chicago.typical_year and chicago.year == TYPICAL_YEAR
    assert chicago.hour_instant(1) == dt.datetime(2026, 1, 1, 0, 30, tzinfo=CST)
    for hour in (1, 24, 25, 4000, 8760):
        assert chicago.record_at(chicago.hour_instant(hour)) == hour - 1
    noon = dt.datetime(2026, 3, 21, 12, 0, tzinfo=CST)
    i = chicago.record_at(noon)
    assert (chicago.month[i], chicago.day[i], chicago.stamp_hours[i]) == (3, 21, 12)
    assert chicago.record_at(noon + dt.timedelta(seconds=1)) == i + 1
    daylight_saving = dt.datetime(2026, 6, 16, 16, 30, tzinfo=dt.timezone(dt.timedelta(hours=-5)))
    assert chicago.record_at(daylight_saving) == 3999  # 15:00-16:00 CST, EPW hour 16
    assert chicago.record_at(dt.datetime(2031, 1, 1, 0, 0, tzinfo=CST)) == 8759  # Dec 31 hour 24
    assert chicago.years[3999] == 1979 and chicago.interval(3999)[0].year == 2026
    assert "typical-year" in chicago.time_convention and "ending" in chicago.time_convention
    with pytest.raises(SkylightError, match="no record for 02-29"):
        chicago.record_at(dt.datetime(2028, 2, 29, 12, 0, tzinfo=CST))
    with pytest.raises(SkylightError, match="--hour 8761"):
        chicago.hour_instant(8761)


def test_weather_hours_list_for_a_time_picker(chicago):
    """Each record's interval, hour of the year, and sun altitude at its middle against pvlib's
    SPA; a sky exists exactly where the sun is up and DHI > 0."""
    import pandas as pd
    import pvlib

    hours = weather_hours(chicago)
    assert [h.hour_of_year for h in hours] == list(range(1, 8761))
    assert hours[3999].label == "06-16 15:00-16:00"
    pick = [10, 2000, 3999, 4006, 6000, 8000]
    times = pd.DatetimeIndex([hours[i].sun_instant for i in pick])
    spa = pvlib.solarposition.spa_python(times, 41.98, -87.92, altitude=201.0)
    np.testing.assert_allclose([hours[i].sun_altitude_deg for i in pick],
                               spa["apparent_elevation"].to_numpy(), atol=1e-3)
    altitude = np.array([h.sun_altitude_deg for h in hours])
    dhi = chicago.values["diffuse_horizontal_irradiance_w_m2"]
    np.testing.assert_array_equal([h.has_sky for h in hours], (altitude > 0) & (dhi > 0))


def _write_epw(path, lines):
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def epw_lines():
    return EPW.read_text().splitlines()


@pytest.mark.parametrize("edit, message", [
    (lambda L: L[:3], r"stops at line 4 \(the end of the file\) without GROUND TEMPERATURES"),
    (lambda L: L[:8], "no data lines"),
    (lambda L: ["LOCATION,Chicago,IL,USA"] + L[1:], "line 1: LOCATION has 3 fields"),
    (lambda L: [L[0].replace("41.98", "north")] + L[1:], "line 1: latitude 'north'"),
    (lambda L: L[:20] + [L[20].rsplit(",", 1)[0]] + L[21:], "line 21: 34 fields"),
    (lambda L: L[:30] + [L[30] + ",7"] + L[31:], "line 31: 36 fields"),
    (lambda L: L[:40] + [_field(L[40], 14, "n/a")] + L[41:],
     "line 41: direct normal radiation 'n/a' is not a number"),
    (lambda L: L[:50] + [_field(L[50], 1, "13")] + L[51:], "line 51: month 13"),
    (lambda L: L[:60] + [_field(L[60], 3, "25")] + L[61:], "line 61: hour 25"),
    (lambda L: L[:70] + [L[69]] + L[71:], "line 71: its time is not after that of line 70"),
])
def test_malformed_epw_is_one_error_naming_file_and_line(tmp_path, epw_lines, edit, message):
    """Truncated headers, bad LOCATION, wrong field counts, non-numbers, dates out of range and
    records out of order: one SkylightError line naming the file and the line."""
    path = _write_epw(tmp_path / "bad.epw", edit(list(epw_lines)))
    with pytest.raises(SkylightError, match=message) as err:
        read_epw(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def _field(line, index, value):
    fields = line.split(",")
    fields[index] = value
    return ",".join(fields)


def test_missing_values_are_notes_and_nan(tmp_path, epw_lines):
    """DNI 9999, a blank DHI, dew point 99.9 and an illuminance of 999900 are missing (NaN)
    with one note per column naming the count and the lines; the file still reads, a sky of a
    missing hour is an error naming it, and the hour next to it has its sky."""
    from skylight_addon.core.weather import weather_model

    lines = list(epw_lines)
    for n in (4007, 4008, 4009):  # 1-based file lines: records 3999..4001 (06-16 15..17 h)
        lines[n - 1] = _field(lines[n - 1], 14, "9999")
    lines[4010 - 1] = _field(lines[4010 - 1], 15, "")
    lines[4011 - 1] = _field(lines[4011 - 1], 7, "99.9")
    lines[4012 - 1] = _field(lines[4012 - 1], 18, "999900")
    path = _write_epw(tmp_path / "gaps.epw", lines)
    data = read_epw(path)
    dni = data.values["direct_normal_irradiance_w_m2"]
    assert np.isnan(dni[3998:4001]).all() and np.isfinite(dni[4001])
    assert np.isnan(data.values["diffuse_horizontal_irradiance_w_m2"][4001])
    assert np.isnan(data.values["dew_point_c"][4002])
    assert np.isnan(data.values["diffuse_horizontal_lux"][4003])
    assert "3 records (lines 4007, 4008, 4009)" in data.notes["direct_normal_irradiance_w_m2"]
    assert "1 record (line 4011)" in data.notes["dew_point_c"]
    with pytest.raises(SkylightError, match="line 4008.*direct normal irradiance is missing"):
        weather_model("epw", str(path), None, data.hour_instant(4000))
    sky = weather_model("epw", str(path), None, data.hour_instant(4003))
    assert sky.dew_point_c is None and sky.precipitable_water_cm == 2.0
    assert any("dew point" in note for note in sky.metadata["weather"]["notes"])


@pytest.mark.parametrize("text, message", [
    ("place X\nlatitude 41\n", "line 3: expected 'longitude ...', found the end"),
    ("place X\nlatitude north\nlongitude 87\ntime_zone 90\nsite_elevation 0\n"
     "weather_data_file_units 1\n1 1 0.5 0 0\n", "line 2: latitude 'north'"),
    ("place X\nlatitude 41\nlongitude 87\ntime_zone 90\nsite_elevation 0\n"
     "weather_data_file_units 4\n1 1 0.5 0 0\n", "weather_data_file_units 4"),
    ("place X\nlatitude 41\nlongitude 87\ntime_zone 90\nsite_elevation 0\n"
     "weather_data_file_units 1\n1 1 0.5 0 0\n1 1 1.5 0\n", "line 8: 4 columns"),
    ("place X\nlatitude 41\nlongitude 87\ntime_zone 90\nsite_elevation 0\n"
     "weather_data_file_units 1\n1 1 0.5 0 0\n1 1 1.5 x 0\n", "line 8: direct normal .* 'x'"),
    ("place X\nlatitude 41\nlongitude 87\ntime_zone 90\nsite_elevation 0\n"
     "weather_data_file_units 1\n2 30 0.5 0 0\n", "line 7: 2 30 0.5 is not"),
])
def test_malformed_wea_is_one_error_naming_file_and_line(tmp_path, text, message):
    """Truncated or wrong header lines, unknown units, wrong column counts, non-numbers and bad
    dates: one SkylightError line naming the file and the line."""
    path = tmp_path / "bad.wea"
    path.write_text(text)
    with pytest.raises(SkylightError, match=message) as err:
        read_wea(path)
    assert str(path) in str(err.value)


def test_wea_negative_values_are_missing_and_the_file_kinds(tmp_path):
    """A negative WEA value is a note and NaN; read_weather picks the reader by suffix, and a
    missing file or another suffix is a one-line error."""
    path = tmp_path / "short.wea"
    path.write_text("place X\nlatitude 41\nlongitude 87\ntime_zone 90\nsite_elevation 3\n"
                    "weather_data_file_units 3\n6 21 11.5 60000 -1\n6 21 12.5 61000 20000\n")
    data = read_weather(path)
    assert data.format == "WEA" and np.isnan(data.values["diffuse_horizontal_lux"][0])
    assert "negative" in data.notes["diffuse_horizontal_lux"]
    assert data.site.longitude == -87.0 and data.utc_offset_hours == -6.0
    for bad in (tmp_path / "none.epw", tmp_path / "sky.csv"):
        with pytest.raises(SkylightError, match=str(bad.name)):
            read_weather(bad)
