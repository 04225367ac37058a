"""Weather skies a modeller can match: the precipitable water fixed as Radiance fixes it, the sun
at a record's middle or stamp, and the check of which convention a file's irradiances close with.

Peers: Radiance's gendaylit (pyradiance wheel; ``-W DNI DHI`` without ``-d``, its own 2 cm of
precipitable water) for the efficacies and the sky's coefficients of a humid Chicago hour;
pvlib's SPA for the sun at the stamps and middles (and for an EPW whose global irradiance was
made at the stamps); the real Chicago O'Hare TMY3 file, whose irradiances close at the middles.
"""

import datetime as dt
import json
import math

import numpy as np
import pytest

from skylight_addon.cli import main as cli_main
from skylight_addon.core.annual.sky_matrix import sky_matrix
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.lighting import world_from_spec
from skylight_addon.core.weather import read_weather, record_sky, site_and_time
from skylight_addon.core.weather.sky_options import closure_check, with_options

from scripts.validation.radiance import gendaylit, gendaylit_values
from test_weather_sky import EPW

pytestmark = pytest.mark.skipif(not EPW.is_file(), reason=f"{EPW} (shared data) is absent")
#: A humid hour: June 19, 17:00-18:00 (EPW line 4082), dew point 20.6 deg C (4.1 cm).
HUMID_HOUR = 4074


def _pvlib_zenith(instants, site):
    import pandas as pd
    import pvlib

    times = pd.DatetimeIndex([pd.Timestamp(t) for t in instants])
    return pvlib.solarposition.get_solarposition(
        times, site.latitude, site.longitude, site.elevation, method="nrel_numpy"
    )["apparent_zenith"].to_numpy()


def test_water_2_matches_gendaylit_and_dew_point_is_the_stated_default():
    """The humid hour with water=2: precipitable water, eps, Delta, the five coefficients and
    the diffuse and direct efficacies of gendaylit (-O 1 and -O 2, its default 2 cm) within
    its printed digits and 0.15 %; from the dew point (the default) the diffuse efficacy is
    higher, by what Perez's b W term gives (4.1 cm against 2), and the output says where W
    came from."""
    data = read_weather(EPW)
    i = HUMID_HOUR - 1
    start, end = data.interval(i)
    dni = float(data.values["direct_normal_irradiance_w_m2"][i])
    dhi = float(data.values["diffuse_horizontal_irradiance_w_m2"][i])
    args = [start.month, start.day, start.hour + 0.5, "-a", 41.98, "-o", 87.92, "-m", 90,
            "-W", dni, dhi]
    printed = gendaylit_values(gendaylit(args))
    watts = gendaylit_values(gendaylit([*args, "-O", 1]))
    lumens = gendaylit_values(gendaylit([*args, "-O", 2]))
    sun = printed["sun_direction"]
    zenith = math.degrees(math.acos(sun[2]))
    azimuth = math.degrees(math.atan2(sun[0], sun[1]))
    middle = data.sun_instant(i)
    fixed = record_sky(data, i, middle, zenith, azimuth, water_cm=2.0)
    assert fixed.precipitable_water_cm == pytest.approx(printed["water_cm"], abs=6e-4)
    assert fixed.epsilon == pytest.approx(printed["epsilon"], abs=6e-5)
    assert fixed.delta == pytest.approx(printed["delta"], abs=6e-5)
    np.testing.assert_allclose(fixed.coefficients, printed["skyfunc"][2:7], atol=3e-5)
    assert fixed.diffuse_efficacy == pytest.approx(
        lumens["skyfunc"][0] / watts["skyfunc"][0], rel=1.5e-3)
    assert fixed.direct_efficacy == pytest.approx(
        lumens["solar_radiance"] / watts["solar_radiance"], rel=1.5e-3)
    assert "as Radiance's gendaylit" in fixed.metadata["weather"]["precipitable_water"]
    humid = record_sky(data, i, middle, zenith, azimuth)
    dew = float(data.values["dew_point_c"][i])
    assert humid.precipitable_water_cm == pytest.approx(math.exp(0.07 * dew - 0.075))
    assert humid.diffuse_efficacy > fixed.diffuse_efficacy
    assert "from the record's dew point" in humid.metadata["weather"]["precipitable_water"]
    print(f"diffuse efficacy: dew point {humid.diffuse_efficacy:.1f} lm/W "
          f"({humid.precipitable_water_cm:.2f} cm), water=2 {fixed.diffuse_efficacy:.1f}, "
          f"gendaylit {lumens['skyfunc'][0] / watts['skyfunc'][0]:.1f}")


def test_sun_at_stamp_or_middle_follows_pvlib():
    """--hour N with sun_at=stamp puts the sun at the end of the hour, sun_at=middle (and no
    option) at its middle: the sun's zenith that of pvlib's SPA at that instant (0.01 deg), the
    record the same, and the spec with its options recorded in the sky's metadata."""
    for option, minutes in ((None, 30), ("middle", 30), ("stamp", 60)):
        spec = with_options(f"epw:{EPW}", None, option)
        site, when = site_and_time(spec, None, None, HUMID_HOUR)
        lighting = world_from_spec(spec, site, when, width=32)
        weather = lighting.metadata["weather"]
        instant = dt.datetime.fromisoformat(weather["sun_instant"])
        assert instant == dt.datetime.fromisoformat(weather["interval_start"]) + dt.timedelta(
            minutes=minutes)
        assert weather["record"] == HUMID_HOUR and weather["sun_at"] == (option or
                                                                          "the time asked for")
        assert lighting.metadata["sun_zenith_deg"] == pytest.approx(
            _pvlib_zenith([instant], site)[0], abs=0.01)
        assert lighting.metadata["spec"] == spec


def _stamp_made_epw(folder):
    """The Chicago file with its global horizontal irradiance made anew at each record's stamp:
    DNI cos Z + DHI, Z from pvlib's SPA at the end of the hour."""
    data = read_weather(EPW)
    lines = EPW.read_text().splitlines()
    stamps = [data.interval(i)[1] for i in range(len(data))]
    zenith = _pvlib_zenith(stamps, data.site)
    for i in range(len(data)):
        n = int(data.lines[i]) - 1
        cells = lines[n].split(",")
        up = max(0.0, math.cos(math.radians(zenith[i])))
        cells[13] = f"{float(cells[14]) * up + float(cells[15]):.0f}"
        lines[n] = ",".join(cells)
    path = folder / "stamp_made.epw"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_closure_check_tells_the_file_s_convention(tmp_path):
    """The real TMY3 file closes at the middles (a few W/m2 RMS against tens at the stamps); a
    copy whose GHI was made at the stamps (pvlib) closes there (rounding only); the note a
    stamp-made file's sky carries names --sun-at stamp."""
    real = closure_check(read_weather(EPW))
    assert real["closes_with"] == "middle"
    assert real["rms_w_m2"]["middle"] < 5.0 < 15.0 < real["rms_w_m2"]["stamp"]
    made = _stamp_made_epw(tmp_path)
    check = closure_check(read_weather(made))
    assert check["closes_with"] == "stamp"
    assert check["rms_w_m2"]["stamp"] < 1.0 and check["rms_w_m2"]["middle"] > 10.0
    site, when = site_and_time(f"epw:{made}", None, None, HUMID_HOUR)
    notes = world_from_spec(f"epw:{made}", site, when, width=32).metadata["weather"]["notes"]
    assert any("--sun-at stamp" in note for note in notes)
    print("TMY3:", real["text"], "| stamp-made:", check["text"])


def test_annual_skies_take_the_water_and_the_sun_time():
    """The annual sky matrix: sun_at=stamp puts every record's sun where pvlib's SPA has it at
    the stamp (0.02 deg); water None takes each record's dew point, so a humid record's Dv is
    its DHI times the efficacy with that water (Perez 1990's b W term: the ratio of the two
    efficacies)."""
    data = read_weather(EPW)
    stamp = sky_matrix(data, 1, sun_at="stamp")
    i = HUMID_HOUR - 1
    zenith = math.degrees(math.acos(stamp.sun_direction[i][2]))
    assert zenith == pytest.approx(_pvlib_zenith([data.interval(i)[1]], data.site)[0], abs=0.02)
    gendaymtx_like = sky_matrix(data, 1)
    from_dew = sky_matrix(data, 1, water_cm=None)
    sky = record_sky(data, i, data.sun_instant(i), 90.0 - np.degrees(np.arcsin(
        gendaymtx_like.sun_direction[i][2])), 0.0)
    dry = record_sky(data, i, data.sun_instant(i), 90.0 - np.degrees(np.arcsin(
        gendaymtx_like.sun_direction[i][2])), 0.0, water_cm=2.00393)
    ratio = from_dew.diffuse_horizontal_lux[i] / gendaymtx_like.diffuse_horizontal_lux[i]
    assert ratio == pytest.approx(sky.diffuse_efficacy / dry.diffuse_efficacy, rel=2e-3)
    assert ratio > 1.01


def test_command_line_options_and_their_errors(capsys):
    """skylight sky --water 2 --sun-at stamp: the summary says both; --water on a CIE sky, a
    water outside 0.01..10 cm and --sun-at on a perez: sky are one-line errors (exit 2)."""
    assert cli_main(["sky", "--sky", f"epw:{EPW}", "--hour", str(HUMID_HOUR), "--water", "2",
                     "--sun-at", "stamp", "--width", "32"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["weather"]["sun_at"] == "stamp"
    assert summary["weather"]["precipitable_water"].startswith("fixed at 2 cm")
    assert summary["weather"]["closes_with"] == "middle"
    for argv, text in ((["--sky", "cie:12", "--water", "2"], "perez:, epw: or wea:"),
                       (["--sky", f"epw:{EPW}", "--hour", "4000", "--water", "40"], "0.01 to 10"),
                       (["--sky", "perez:dni=500,dhi=100", "--sun-at", "stamp"], "epw: or wea:")):
        assert cli_main(["sky", *argv, "--site", "41.9,-87.9", "--time",
                         "2026-06-19T17:30-06:00"]) == 2
        err = capsys.readouterr().err
        assert text in err and len(err.strip().splitlines()) == 1
    with pytest.raises(SkylightError, match="middle or stamp"):
        with_options(f"epw:{EPW}", None, "noon")


@pytest.mark.blender
def test_sky_panel_properties_reach_the_sky(blank_blender):
    """The Sky panel's Precipitable Water (Fixed, 2 cm) and Sun At (Stamp) on a weather sky:
    Generate Sky makes the sky the command line makes with --water 2 --sun-at stamp (the same
    sun zenith, pvlib's at the stamp, and the same Dv); the panel then says which sun time the
    file's irradiances close with."""
    from skylight_addon.blender import register_modules, site_props, sky_ops, unregister_modules

    bpy = blank_blender
    register_modules([site_props, sky_ops])
    try:
        settings = bpy.context.scene.skylight_site
        settings.sky_kind = "WEATHER"
        settings.weather_file = str(EPW)
        settings.weather_hour = HUMID_HOUR
        settings.weather_water_mode = "FIXED"
        settings.weather_water = 2.0
        settings.weather_sun_at = "STAMP"
        assert bpy.ops.skylight.generate_sky() == {"FINISHED"}
        meta = sky_ops.lighting_from_settings(settings).metadata
        assert "close with the sun at the middle" in sky_ops.weather_closure_line(settings)
    finally:
        unregister_modules([site_props, sky_ops])
    spec = with_options(f"epw:{EPW}", "2", "stamp")
    site, when = site_and_time(spec, None, None, HUMID_HOUR)
    cli = world_from_spec(spec, site, when, width=32).metadata
    assert meta["precipitable_water_cm"] == 2.0 and meta["weather"]["sun_at"] == "stamp"
    # the panel keeps the site in single precision
    assert meta["sun_zenith_deg"] == pytest.approx(cli["sun_zenith_deg"], abs=1e-4)
    assert meta["diffuse_horizontal_lux"] == pytest.approx(cli["diffuse_horizontal_lux"],
                                                           rel=1e-5)


def test_render_and_annual_take_the_options(capsys):
    """``skylight render`` and ``skylight annual`` parse --water and --sun-at; render refuses
    --water on a CIE sky before it opens anything (exit 2, one line)."""
    from skylight_addon.cli import build_parser

    args = build_parser().parse_args(["annual", "--blend", "x.blend", "--epw", str(EPW), "--out",
                                      "o", "--water", "dew", "--sun-at", "stamp"])
    assert (args.water, args.sun_at) == ("dew", "stamp")
    assert cli_main(["render", "--blend", "x.blend", "--out", "o", "--sky", "cie:12",
                     "--water", "2", "--site", "41.9,-87.9",
                     "--time", "2026-06-19T17:30-06:00"]) == 2
    err = capsys.readouterr().err
    assert "perez:, epw: or wea:" in err and len(err.strip().splitlines()) == 1


@pytest.mark.blender
@pytest.mark.slow
def test_render_records_the_water_and_the_sun_time(blank_blender, tmp_path):
    """A render job (sensors only) under the humid hour's sky with sun_at=stamp: summary.json
    records the spec, the sun's instant at the stamp (pvlib's zenith there), the water's source,
    and the closure check; the dew-point note is one of the render's notes."""
    from skylight_addon.blender import render_job

    from test_window_portals import _room_scene

    scene = _room_scene(blank_blender)
    spec = with_options(f"epw:{EPW}", None, "stamp")
    site, when = site_and_time(spec, None, None, HUMID_HOUR)
    points = tmp_path / "points.csv"
    points.write_text("2,2,0,0,0,1\n")
    render_job.render_scene(scene, tmp_path / "out", images=False, sensor_objects=[],
                            sensor_points_csv=str(points), samples=1, sensor_samples=16,
                            sky=spec, site=site, when=when, texture_width=64)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    weather = summary["lighting"]["weather"]
    assert summary["sky"] == spec and weather["sun_at"] == "stamp"
    assert dt.datetime.fromisoformat(weather["sun_instant"]).hour == 18
    assert "from the record's dew point" in weather["precipitable_water"]
    assert weather["irradiance_closure"]["closes_with"] == "middle"
    assert any("precipitable water" in note for note in summary["notes"])
