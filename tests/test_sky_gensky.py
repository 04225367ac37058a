"""gensky-compatible skies against Radiance's own gensky and rtrace (pyradiance wheel).

For every sky kind (+s -s +i -i -c -u), several sun positions, turbidities, ground reflectances
and explicit levels (-b -B -r -R), the same options go to Radiance's gensky binary and to
``GenskySky``. Compared: the luminance at 1000 directions over the whole sphere (sky and ground)
with what Radiance's rtrace sees of gensky's sky under the usual glows (within 0.5 %), the
printed "Ground ambient level", the printed skyfunc arguments and sun radiance, and the sun
lamp's normal illuminance with rtrace -I's direct irradiance of a surface facing the sun.
"""

import numpy as np
import pytest

from skylight_addon.core.constants import K_LM_PER_W
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.sky import GenskySky, parse_gensky_options

from scripts.validation.radiance import (fibonacci_directions, gensky, printed_values,
                                         sun_irradiance, trace_sky)

#: (altitude, gensky azimuth from south towards west) [degrees].
SUN_POSITIONS = ((8.0, -75.0), (35.0, 20.0), (62.0, 160.0))
KINDS = ("+s", "-s", "+i", "-i", "-c", "-u")

CASES = [[kind] for kind in KINDS] + [
    ["+s", "-t", "4.5"], ["+s", "-t", "1.8", "-g", "0.35"], ["+i", "-t", "6"],
    ["-c", "-B", "60"], ["+s", "-b", "12", "-r", "2e6"], ["+i", "-R", "400", "-g", "0.1"],
    ["-u", "-b", "20", "-g", "0.5"], ["-s", "-B", "45"],
]


def _far_from_sun(directions, sun, min_deg=1.0):
    return directions[directions @ sun < np.cos(np.radians(min_deg))]


@pytest.mark.parametrize("options", CASES, ids=" ".join)
@pytest.mark.parametrize("altitude,azimuth", SUN_POSITIONS)
def test_luminance_matches_radiance_at_1000_directions(options, altitude, azimuth):
    """K times rtrace's radiance of gensky's sky = our luminance, 1000 directions, within 0.5 %."""
    args = ["-ang", altitude, azimuth, *options]
    text = gensky(args)
    model = GenskySky(" ".join(map(str, args)))
    directions = _far_from_sun(fibonacci_directions(1000), model.sun_direction)
    radiance = trace_sky(text, directions)
    ours = model.luminance_cd_m2(directions)
    np.testing.assert_allclose(ours, K_LM_PER_W * radiance, rtol=5e-3,
                               atol=1e-6 * K_LM_PER_W * radiance.max())
    assert np.max(np.abs(ours / (K_LM_PER_W * radiance) - 1.0)) < 5e-3


@pytest.mark.parametrize("options", CASES, ids=" ".join)
def test_printed_parameters_ground_level_and_sun_radiance(options):
    """The printed ground ambient level, skyfunc arguments and sun radiance, digit for digit."""
    for altitude, azimuth in SUN_POSITIONS + ((89.0, 30.0), (3.0, 100.0)):
        args = ["-ang", altitude, azimuth, *options]
        ambient, sky_args, solar = printed_values(gensky(args))
        model = GenskySky(" ".join(map(str, args)))
        assert f"{model.ground_ambient_level:.1f}" == ambient
        assert model.zenith_radiance == sky_args[0]
        assert model.ground_radiance == sky_args[1]
        if model.normalisation is not None:
            assert model.normalisation == sky_args[2]
            np.testing.assert_array_equal(model.sundir, sky_args[3:6])
        assert model.solar_radiance == solar
        assert (model.sun is None) == (solar == 0.0)


@pytest.mark.parametrize("kind", ["+s", "+i"])
def test_sun_lamp_normal_illuminance_is_radiance_times_disk_solid_angle(kind):
    """E_n of the sun lamp = K x rtrace -I direct irradiance facing the sun (0.5 deg disk)."""
    for altitude, azimuth in SUN_POSITIONS:
        args = ["-ang", altitude, azimuth, kind]
        text = gensky(args)
        model = GenskySky(" ".join(map(str, args)))
        expected = K_LM_PER_W * sun_irradiance(text, model.sun_direction)
        assert model.sun.normal_illuminance_lux == pytest.approx(expected, rel=1e-4)
        assert model.sun.angular_diameter_deg == 0.5


def test_azimuth_convention_and_zenith_cap():
    """-ang azimuth is from south towards west (gensky), our azimuth clockwise from north; the
    sun of the clear sky is held at 87 degrees as gensky holds it."""
    model = GenskySky("-ang 30 90 +s")  # gensky: west
    assert model.sun_azimuth_deg == pytest.approx(270.0)
    np.testing.assert_allclose(model.sun_direction, [-np.cos(np.radians(30)), 0, 0.5], atol=1e-6)
    ambient, sky_args, _ = printed_values(gensky(["-ang", 89, 0, "+s"]))
    capped = GenskySky("-ang 89 0 +s")
    assert capped.sun_zenith_deg == pytest.approx(3.0)
    assert capped.warnings and sky_args[5] == capped.sundir[2]
    # the same sun from our own angles: altitude 35, azimuth 200 (= gensky 20)
    same = GenskySky("+s", sun_altitude_deg=35.0, sun_azimuth_deg=200.0)
    _, sky_args, _ = printed_values(gensky(["-ang", 35, 20, "+s"]))
    np.testing.assert_array_equal(same.sundir, sky_args[3:6])


def test_bad_options_and_sun_below_horizon_are_errors():
    """Unknown options, date or site options, missing or non-finite numbers, an altitude beyond
    90 degrees; sunny skies without a sun."""
    for bad in ("+q", "-t", "-t x", "3 21 12", "-a 47", "-g 1.5", "+s -t nan", "-b inf",
                "-ang 30 nan", "-ang 95 0"):
        with pytest.raises(SkylightError):
            parse_gensky_options(bad)
    with pytest.raises(SkylightError, match="below the horizon"):
        GenskySky("+s", sun_altitude_deg=-2.0, sun_azimuth_deg=180.0)
    with pytest.raises(SkylightError, match="sun's position"):
        GenskySky("-c")
    dark = GenskySky("-c", sun_altitude_deg=-5.0, sun_azimuth_deg=0.0)
    assert dark.zenith_luminance_cd_m2 == 0.0 and dark.sun is None
