"""Skies of weather-file hours (``epw:FILE``, ``wea:FILE``) through core.lighting and the command
line, on the real Chicago O'Hare TMY3 file.

Peers: pvlib's read_epw for the record's values and dates, pvlib's SPA for the sun, and
Radiance's gendaylit (``MONTH DAY HOUR -y YEAR -a -o -m -W -d``, whose sun is Michalsky's, within
0.04 degrees of skylight's SPA) for the clearness, brightness and levels of the same hour;
epw2wea for the WEA path.
"""

import datetime as dt
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from skylight_addon.core.errors import SkylightError
from skylight_addon.core.lighting import world_from_spec
from skylight_addon.core.weather import site_and_time

from scripts.validation.radiance import gendaylit, gendaylit_values, radiance_env, radiance_tool

ROOT = Path(__file__).resolve().parent.parent
EPW = ROOT.parent / "shared" / "data" / "weather" / "USA_IL_Chicago-OHare.725300_TMY3.epw"
pytestmark = pytest.mark.skipif(not EPW.is_file(), reason=f"{EPW} (shared data) is absent")
SPEC = f"epw:{EPW}"
CST = dt.timezone(dt.timedelta(hours=-6))


@pytest.fixture(scope="module")
def pvlib_epw():
    from pvlib.iotools import read_epw

    return read_epw(str(EPW), coerce_year=2026)


def _lighting(spec, hour=None, when=None, width=64):
    site, when = site_and_time(spec, None, when, hour)
    return world_from_spec(spec, site, when, width=width), site, when


@pytest.mark.parametrize("hour", [1768, 3736, 4000, 5629, 8481])
def test_epw_hour_is_gendaylit_s_sky_of_that_hour(hour, pvlib_epw):
    """Hour N: the record pvlib dates at N - 1 h (its hour's start), the sun at pvlib's SPA for
    the middle of the hour at the file's site, and gendaylit's clearness, brightness, Dv and E_n
    for that hour and the record's DNI, DHI and dew point (within what the sun's refraction,
    which skylight's SPA position has and gendaylit's lacks, changes: 0.09 degrees at 10
    degrees altitude, 1 % in Delta there)."""
    import pvlib

    data, meta = pvlib_epw
    row = data.iloc[hour - 1]
    lighting, site, when = _lighting(SPEC, hour)
    assert (site.latitude, site.longitude, site.elevation) == (
        meta["latitude"], meta["longitude"], meta["altitude"])
    assert when == data.index[hour - 1].to_pydatetime() + dt.timedelta(minutes=30)
    meta_sky = lighting.metadata
    assert meta_sky["weather"]["record"] == hour
    assert (meta_sky["direct_normal_irradiance_w_m2"],
            meta_sky["diffuse_horizontal_irradiance_w_m2"],
            meta_sky["dew_point_c"]) == (row["dni"], row["dhi"], row["temp_dew"])
    spa = pvlib.solarposition.spa_python(data.index[[hour - 1]] + dt.timedelta(minutes=30),
                                         meta["latitude"], meta["longitude"], meta["altitude"])
    assert meta_sky["sun_zenith_deg"] == pytest.approx(spa["apparent_zenith"].iloc[0], abs=1e-3)
    assert meta_sky["sun_azimuth_deg"] == pytest.approx(spa["azimuth"].iloc[0], abs=1e-3)
    args = [when.month, when.day, when.hour + 0.5, "-y", 2026, "-a", 41.98, "-o", 87.92,
            "-m", 90, "-W", row["dni"], row["dhi"], "-d", row["temp_dew"]]
    printed = gendaylit_values(gendaylit(args))
    watts, lumens = (gendaylit_values(gendaylit(args + ["-O", n])) for n in (1, 2))
    assert meta_sky["sky_clearness"] == pytest.approx(printed["epsilon"], rel=2e-3)
    assert meta_sky["sky_brightness"] == pytest.approx(printed["delta"], rel=1e-2)
    dv = row["dhi"] * lumens["skyfunc"][0] / watts["skyfunc"][0]
    assert meta_sky["diffuse_horizontal_lux"] == pytest.approx(dv, rel=5e-3)
    en = row["dni"] * lumens["solar_radiance"] / max(watts["solar_radiance"], 1e-30)
    assert meta_sky["direct_normal_lux"] == pytest.approx(en, rel=5e-3, abs=1.0)
    assert "ending at its stamp" in meta_sky["weather"]["time_convention"]


def test_time_selects_the_record_and_keeps_its_instant(pvlib_epw):
    """--time 16:40 daylight time (15:40 CST) uses the record of 15:00-16:00 CST with the sun at
    15:40 (pvlib's SPA), not at the middle of the hour."""
    import pvlib

    data, meta = pvlib_epw
    when = dt.datetime(2026, 6, 16, 16, 40, tzinfo=dt.timezone(dt.timedelta(hours=-5)))
    lighting, _, _ = _lighting(SPEC, when=when)
    weather = lighting.metadata["weather"]
    assert weather["record"] == 4000 and weather["interval_start"] == "2026-06-16T15:00:00-06:00"
    spa = pvlib.solarposition.spa_python([when], meta["latitude"], meta["longitude"],
                                         meta["altitude"])
    assert lighting.metadata["sun_zenith_deg"] == pytest.approx(spa["apparent_zenith"].iloc[0],
                                                               abs=1e-3)


def test_illuminance_levels_and_ground(pvlib_epw):
    """levels=illuminance takes the file's diffuse and direct illuminance columns as Dv and
    E_n; the ground is rho (Dv + E_n cos Zs) / pi with the file's April albedo (0.16), and
    ground=RHO overrides it."""
    data, _ = pvlib_epw
    hour = 2463  # April 13, 14:00-15:00
    row = data.iloc[hour - 1]
    lighting, _, _ = _lighting(SPEC + ",levels=illuminance", hour)
    meta = lighting.metadata
    assert meta["diffuse_horizontal_lux"] == row["diffuse_horizontal_illum"]
    assert meta["direct_normal_lux"] == row["direct_normal_illum"]
    assert meta["ground_reflectance"] == row["albedo"] == 0.16
    cos_z = np.cos(np.radians(meta["sun_zenith_deg"]))
    ground = 0.16 * (meta["diffuse_horizontal_lux"] + meta["direct_normal_lux"] * cos_z) / np.pi
    assert meta["ground_luminance_cd_m2"] == pytest.approx(ground, rel=1e-12)
    other, _, _ = _lighting(SPEC + ",ground=0.3", hour)
    assert other.metadata["ground_reflectance"] == 0.3


def test_hours_outside_the_model_are_one_line_errors(pvlib_epw):
    """A night hour names the file, record and line and says the sun is below the horizon; an
    hour with the sun up but DHI 0 says there is no diffuse light; Dv/Lz and bad options are
    refused."""
    data, _ = pvlib_epw
    with pytest.raises(SkylightError, match=r"record 1 \(line 9: 01-01 00:00-01:00.*below the "
                       r"horizon.*daylight hour"):
        _lighting(SPEC, 1)
    from skylight_addon.core.weather import read_epw, weather_hours

    hours = weather_hours(read_epw(EPW))
    dark = next(h for h in hours if h.sun_altitude_deg > 0 and not h.has_sky)
    assert data["dhi"].iloc[dark.record - 1] == 0
    with pytest.raises(SkylightError, match="no diffuse light"):
        _lighting(SPEC, dark.hour_of_year)
    site, when = site_and_time(SPEC, None, None, 4000)
    with pytest.raises(SkylightError, match="drop Dv/Lz"):
        world_from_spec(SPEC, site, when, diffuse_horizontal_lux=5000)
    for bad in (SPEC + ",glow=1", SPEC + ",levels=sun", "epw:"):
        with pytest.raises(SkylightError):
            _lighting(bad, 4000)
    with pytest.raises(SkylightError, match="--hour"):
        site_and_time("cie:12", None, None, 4000)
    with pytest.raises(SkylightError, match="not both"):
        site_and_time(SPEC, None, when, 4000)


def test_wea_hour_is_the_perez_sky_of_its_values(tmp_path):
    """epw2wea's file of the same EPW: wea:FILE at hour 4000 is perez:dni=..,dhi=.. (the WEA has
    no dew point: 2 cm of water) at the WEA's site and the same instant."""
    wea = tmp_path / "chicago.wea"
    subprocess.run([radiance_tool("epw2wea"), str(EPW), str(wea)], check=True,
                   capture_output=True, env=radiance_env())
    lighting, site, when = _lighting(f"wea:{wea}", 4000)
    meta = lighting.metadata
    assert when == dt.datetime(2026, 6, 16, 15, 30, tzinfo=CST) and site.longitude == -87.92
    direct = world_from_spec(f"perez:dni={meta['direct_normal_irradiance_w_m2']:g},"
                             f"dhi={meta['diffuse_horizontal_irradiance_w_m2']:g}", site, when,
                             width=64)
    for key in ("diffuse_horizontal_lux", "direct_normal_lux", "zenith_luminance_cd_m2",
                "sun_zenith_deg"):
        assert meta[key] == direct.metadata[key]
    np.testing.assert_array_equal(lighting.texture, direct.texture)


def _sky_cli(*args, cwd=None):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), "sky",
                           *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=300)


def test_cli_sky_of_an_epw_hour_records_the_hour(tmp_path, pvlib_epw):
    """``skylight sky --sky epw:FILE --hour N --out sky.exr``: the JSON line and the EXR header
    name the record, its interval and the time convention; the site is the file's (pvlib)."""
    import OpenImageIO as oiio

    _, meta = pvlib_epw
    out = tmp_path / "sky.exr"
    run = _sky_cli("--sky", SPEC, "--hour", 3736, "--width", 64, "--out", out)
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout.strip().splitlines()[-1])
    assert summary["site"] == f"{meta['latitude']:g},{meta['longitude']:g},{meta['altitude']:g}"
    assert summary["time"] == "2026-06-05T15:30:00-06:00"
    assert summary["weather"]["record"] == 3736
    assert summary["weather"]["interval_end"] == "2026-06-05T16:00:00-06:00"
    image = oiio.ImageInput.open(str(out))
    attributes = {a.name: a.value for a in image.spec().extra_attribs}
    image.close()
    weather = json.loads(attributes["skylight:weather"])
    assert weather["record"] == 3736 and "local standard time" in weather["time_convention"]
    assert attributes["skylight:time"] == summary["time"]


@pytest.mark.parametrize("args, words", [
    (["--sky", SPEC, "--hour", 1], "below the horizon"),
    (["--sky", SPEC], "--hour N"),
    (["--sky", SPEC, "--hour", 9000], "--hour 9000"),
    (["--sky", SPEC, "--hour", 4000, "--time", "2026-06-16T15:30-06:00"], "not both"),
    (["--sky", "cie:12", "--hour", 4000], "--hour"),
    (["--sky", SPEC, "--hour", 4000, "--dv", 3000], "Dv"),
    (["--sky", "epw:missing.epw", "--hour", 4000], "missing.epw"),
    (["--sky", "cie:12", "--time", "2026-06-16T15:30-06:00"], "--site"),
])
def test_cli_errors_are_one_line_exit_2(tmp_path, args, words):
    """Sun down, no time, an hour out of the year, --time with --hour, --hour without a weather
    sky, a level with a weather sky, a missing file, no site: exit 2, one line, no traceback."""
    run = _sky_cli(*args, "--width", 64, cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    errors = [line for line in run.stderr.splitlines() if "error" in line]
    assert len(errors) == 1 and words in errors[0], run.stderr
    assert "Traceback" not in run.stderr


@pytest.mark.blender
def test_cli_render_of_an_epw_hour(tmp_path, pvlib_epw):
    """``skylight render --sky epw:FILE --hour N``: summary.json records the file's site (pvlib),
    the middle of the hour and the weather record, and the sun lamp is at pvlib's SPA position
    for that instant."""
    pytest.importorskip("bpy")
    import pvlib

    data, meta = pvlib_epw
    out = tmp_path / "june5"
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), "render",
                          "--blend", str(ROOT / "sample_blends" / "office.blend"), "--sky", SPEC,
                          "--hour", "3736", "--no-images", "--sensors", "workplane",
                          "--sensor-samples", "16", "--width", "64", "--out", str(out)],
                         capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert run.returncode == 0, run.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["site"] == f"{meta['latitude']:g},{meta['longitude']:g},{meta['altitude']:g}"
    assert summary["time"] == "2026-06-05T15:30:00-06:00"
    assert summary["lighting"]["weather"]["record"] == 3736
    when = data.index[[3735]] + dt.timedelta(minutes=30)
    spa = pvlib.solarposition.spa_python(when, meta["latitude"], meta["longitude"],
                                         meta["altitude"])
    assert summary["sun"]["zenith_deg"] == pytest.approx(spa["apparent_zenith"].iloc[0], abs=0.01)
    assert summary["sun"]["azimuth_deg"] == pytest.approx(spa["azimuth"].iloc[0], abs=0.01)


def test_cli_prints_the_notes_on_missing_values_it_uses(tmp_path):
    """Dew points missing (99.9) in two records, one of them the hour's own, make one note on
    stderr naming both lines, not an error: the sky of hour 3736 is made (exit 0)."""
    lines = EPW.read_text().splitlines()
    for n in (3744, 5000):  # file lines of records 3736 and 4992
        fields = lines[n - 1].split(",")
        fields[7] = "99.9"
        lines[n - 1] = ",".join(fields)
    gaps = tmp_path / "gaps.epw"
    gaps.write_text("\n".join(lines) + "\n")
    run = _sky_cli("--sky", f"epw:{gaps}", "--hour", 3736, "--width", 64)
    assert run.returncode == 0, run.stderr
    notes = [line for line in run.stderr.splitlines() if "note:" in line]
    assert len(notes) == 1 and "dew point" in notes[0]
    assert "2 records (lines 3744, 5000)" in notes[0]
