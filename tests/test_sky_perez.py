"""Perez all-weather skies against Radiance's gendaylit and rtrace (pyradiance wheel).

Sixteen hours of the Chicago O'Hare TMY3 file (two per clearness bin, a low and a high sun) go
to gendaylit (``month day hour -a -o -m -W DNI DHI -d DEWPOINT``) and to ``PerezSky`` with the
sun where gendaylit puts it. Compared: the clearness and brightness gendaylit prints, the five
distribution coefficients it passes to perezlum.cal, its diffuse and direct efficacies (the
ratio of its -O 2 and -O 1 outputs), its sun's normal illuminance (rtrace -I), and the texels
against what rtrace sees of gendaylit's sky above 10 degrees altitude.

gendaylit makes two approximations that the model here does not, and the texel comparison takes
both out with gendaylit's own numbers: it normalises its sky with a 145-point sum, so the sky it
renders has a horizontal illuminance 0.2 to 3 % below its own Dv (the test rescales it by its Dv
over the illuminance rtrace integrates from it); and perezlum.cal's ``skybright`` blends the sky
into the ground brightness near the horizon (up to 3 % at 10 degrees), so the texels are
compared with its ``intersky``, the Perez sky itself, and with ``skybright`` above 25 degrees.
Also: the normalisation against scipy's adaptive quadrature, the domain rules, the illuminance
input against gendaylit -L.
"""

import math

import numpy as np
import pytest

from skylight_addon.core.constants import K_LM_PER_W
from skylight_addon.core.equirect import texel_directions
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.sky import PerezSky, sky_texture
from skylight_addon.core.sky.perez import parse_perez_options

from scripts.validation.radiance import (gendaylit, gendaylit_values, sky_function, sun_irradiance,
                                         traced_horizontal_illuminance, trace_sky)

CHICAGO = ["-a", 41.98, "-o", 87.92, "-m", 90]
#: (EPW line, month, day, hour ending, DNI [W/m2], DHI [W/m2], dew point [deg C]) of the Chicago
#: O'Hare TMY3 file, two hours per clearness bin 1..8.
HOURS = [
    (283, 1, 12, 11, 5, 119, -4.4), (5637, 8, 23, 13, 0, 382, 17.8),
    (258, 1, 11, 10, 75, 136, -3.9), (5279, 8, 8, 15, 112, 366, 12.2),
    (4082, 6, 19, 18, 148, 126, 20.6), (4556, 7, 9, 12, 128, 409, 16.7),
    (5680, 8, 25, 8, 214, 161, 15.0), (3839, 6, 9, 15, 361, 305, 18.3),
    (8489, 12, 20, 9, 325, 54, -18.9), (2471, 4, 13, 15, 541, 256, 9.4),
    (1697, 3, 12, 9, 697, 83, -3.9), (3596, 5, 30, 12, 779, 234, 16.7),
    (7121, 10, 24, 9, 724, 66, 2.2), (3647, 6, 1, 15, 798, 141, 8.3),
    (167, 1, 7, 15, 788, 42, -23.9), (1774, 3, 15, 14, 926, 84, -4.4),
]
IDS = [f"line{h[0]}" for h in HOURS]


def _day_of_year(month, day):
    import datetime as dt

    return dt.date(2026, month, day).timetuple().tm_yday


def _gendaylit(hour, output=0, option="-W", values=None):
    _, month, day, ending, dni, dhi, dew = hour
    values = (dni, dhi) if values is None else values
    return gendaylit([month, day, ending - 0.5, *CHICAGO, option, *values, "-d", dew,
                      "-O", output])


def _model(hour, sun_direction, **levels):
    _, month, day, _, dni, dhi, dew = hour
    zenith = math.degrees(math.acos(sun_direction[2]))
    azimuth = math.degrees(math.atan2(sun_direction[0], sun_direction[1]))
    if not levels:
        levels = {"direct_normal_irradiance_w_m2": dni, "diffuse_horizontal_irradiance_w_m2": dhi}
    return PerezSky(zenith, azimuth, day_of_year=_day_of_year(month, day), dew_point_c=dew,
                    **levels)


@pytest.mark.parametrize("hour", HOURS, ids=IDS)
def test_parameters_efficacies_and_sun_match_gendaylit(hour):
    """eps and Delta as printed (4 decimals), a..e as passed to perezlum.cal, the diffuse and
    direct efficacies (gendaylit's -O 2 over -O 1), E_n (K x rtrace -I of its sun)."""
    text = _gendaylit(hour)
    printed = gendaylit_values(text)
    watts, lumens = gendaylit_values(_gendaylit(hour, 1)), gendaylit_values(_gendaylit(hour, 2))
    model = _model(hour, printed["sun_direction"])
    assert model.epsilon == pytest.approx(printed["epsilon"], abs=6e-5)
    assert model.delta == pytest.approx(printed["delta"], abs=6e-5)
    assert model.precipitable_water_cm == pytest.approx(printed["water_cm"], abs=6e-5)
    np.testing.assert_allclose(model.coefficients, printed["skyfunc"][2:7], rtol=0, atol=2e-5)
    assert model.diffuse_efficacy == pytest.approx(
        lumens["skyfunc"][0] / watts["skyfunc"][0], rel=1.5e-3)
    if watts["solar_radiance"] > 0.0:
        assert model.direct_efficacy == pytest.approx(
            lumens["solar_radiance"] / watts["solar_radiance"], rel=1.5e-3)
        assert model.sun.normal_illuminance_lux == pytest.approx(
            K_LM_PER_W * sun_irradiance(text, printed["sun_direction"]), rel=1.5e-3)
    else:
        assert model.sun is None and hour[4] == 0


def _texel_sample(model, width=256, count=600, min_altitude_deg=10.0, seed=0):
    texture = sky_texture(model, width)
    dirs = texel_directions(width, width // 2)
    altitude = np.degrees(np.arcsin(dirs[..., 2]))
    keep = ((altitude > min_altitude_deg) & (altitude < 85.0)
            & (dirs @ model.sun_direction < math.cos(math.radians(3.0))))
    rows, cols = np.nonzero(keep)
    pick = np.random.default_rng(seed).choice(rows.size, count, replace=False)
    rows, cols = rows[pick], cols[pick]
    return texture[rows, cols, 0], dirs[rows, cols], altitude[rows, cols]


@pytest.mark.parametrize("hour", HOURS, ids=IDS)
def test_texels_match_rtrace_of_gendaylit_above_10_degrees(hour):
    """Texels (L / K) = rtrace's radiance of gendaylit's Perez sky (perezlum.cal intersky),
    rescaled to gendaylit's own Dv, within 1 % above 10 degrees; and of its skybright (with the
    ground blend) within 1 % above 25 degrees."""
    text = _gendaylit(hour)
    printed = gendaylit_values(text)
    lumens, watts = gendaylit_values(_gendaylit(hour, 2)), gendaylit_values(_gendaylit(hour, 1))
    gendaylit_dv = hour[5] * lumens["skyfunc"][0] / watts["skyfunc"][0]
    sky = sky_function(text, blend=False)
    level = gendaylit_dv / traced_horizontal_illuminance(sky, printed["sun_direction"])
    assert 1.0 < level < 1.04  # gendaylit's 145-point sum: its sky a little darker than its Dv
    model = _model(hour, printed["sun_direction"])
    texels, dirs, altitude = _texel_sample(model)
    ratio = texels / (level * trace_sky(sky, dirs))
    assert np.max(np.abs(ratio - 1.0)) < 0.01, (ratio.min(), ratio.max())
    high = altitude > 25.0
    blended = texels[high] / (level * trace_sky(sky_function(text), dirs[high]))
    assert np.max(np.abs(blended - 1.0)) < 0.01, (blended.min(), blended.max())


@pytest.mark.parametrize("hour", [HOURS[2], HOURS[9], HOURS[15]], ids=["bin2", "bin5", "bin8"])
def test_illuminance_input_matches_gendaylit_L(hour):
    """Given Ev and Dv [lx] (gendaylit -L): the same eps, Delta and coefficients as gendaylit's
    iteration finds, the sky's Dv and the sun's E_n being the given ones."""
    irradiance = _model(hour, gendaylit_values(_gendaylit(hour))["sun_direction"])
    values = (irradiance.direct_normal_lux, irradiance.diffuse_horizontal_lux)
    printed = gendaylit_values(_gendaylit(hour, option="-L", values=values))
    model = _model(hour, printed["sun_direction"], direct_normal_lux=values[0],
                   diffuse_horizontal_lux=values[1])
    assert model.epsilon == pytest.approx(printed["epsilon"], abs=2e-4)
    assert model.delta == pytest.approx(printed["delta"], abs=2e-4)
    np.testing.assert_allclose(model.coefficients, printed["skyfunc"][2:7], rtol=2e-3, atol=2e-4)
    assert model.diffuse_horizontal_lux == values[1]
    assert model.sun.normal_illuminance_lux == values[0]


def test_dv_is_the_integral_of_the_luminance_by_scipy():
    """The clearest bin, sun at 17 degrees (a strong circumsolar peak): scipy's adaptive
    quadrature of L cos(zenith) over the sky hemisphere (twice the half on one side of the sun's
    vertical plane) gives the model's Dv (1e-6)."""
    from scipy import integrate

    sun = np.array([0.5, -0.8, 0.29]) / np.linalg.norm([0.5, -0.8, 0.29])
    model = _model(HOURS[14], sun)
    assert model.clearness_bin == 8
    mu_s, sin_s = sun[2], math.hypot(sun[0], sun[1])

    def azimuthal(mu):
        sin_z = math.sqrt(1.0 - mu * mu)
        value, _ = integrate.quad(lambda phi: float(model.luminance_from_cosines(
            mu, mu * mu_s + sin_z * sin_s * math.cos(phi))), 0.0, math.pi, epsabs=0,
            epsrel=1e-9, limit=200)
        return 2.0 * value * mu
    value, _ = integrate.quad(azimuthal, 0.0, 1.0, points=[mu_s], epsabs=0, epsrel=1e-8,
                              limit=200)
    assert value == pytest.approx(model.diffuse_horizontal_lux, rel=1e-6)


def _row_cosine_solid_angles(width):
    edges = np.pi * np.arange(width // 2 + 1) / (width // 2)
    return (2 * np.pi / width) * 0.5 * (np.sin(edges[1:]) ** 2 - np.sin(edges[:-1]) ** 2)


@pytest.mark.parametrize("hour", [HOURS[0], HOURS[7], HOURS[14]], ids=["bin1", "bin4", "bin8"])
def test_texture_dv_and_ground(hour):
    """The texture's sum of texel L x exact cos-weighted texel solid angle over the sky half is
    the model's Dv (0.1 %); the ground rows are rho_g (Dv + E_n cos Zs) / pi."""
    model = _model(hour, gendaylit_values(_gendaylit(hour))["sun_direction"])
    width = 1024
    texture = sky_texture(model, width)
    w = _row_cosine_solid_angles(width)
    dv = float(np.sum(K_LM_PER_W * texture[..., 0][w > 0] * w[w > 0, None]))
    assert dv == pytest.approx(model.diffuse_horizontal_lux, rel=1e-3)
    ground = 0.2 * (model.diffuse_horizontal_lux + model.direct_horizontal_lux) / math.pi
    np.testing.assert_allclose(K_LM_PER_W * texture[width // 4 + 1:, :, 1], ground, rtol=1e-6)


def test_tiny_diffuse_takes_gendaylit_s_limits():
    """DHI 1 W/m2 under DNI 900 W/m2: eps and Delta take gendaylit's limits (12.009, 0.01), as
    gendaylit prints them; the level stays the measured DHI times the efficacy."""
    hour = (0, 6, 21, 13, 900, 1, 10.0)
    printed = gendaylit_values(_gendaylit(hour))
    model = _model(hour, printed["sun_direction"])
    assert (model.epsilon, model.delta) == (12.009, 0.01)
    assert (printed["epsilon"], printed["delta"]) == (12.009, 0.01)
    assert model.diffuse_horizontal_lux == pytest.approx(model.diffuse_efficacy * 1.0)
    assert len(model.notes) == 2 and "clearness" in model.notes[0]


def test_domain_rules_are_one_line_errors():
    """Sun down, no diffuse light, DNI above the extraterrestrial, b >= 0 (gendaylit: its
    error sky), a negative luminance (rtrace sees it in gendaylit's sky): SkylightErrors."""
    with pytest.raises(SkylightError, match="below the horizon"):
        PerezSky(91.0, 180.0, day_of_year=80, direct_normal_irradiance_w_m2=0,
                 diffuse_horizontal_irradiance_w_m2=10)
    for levels in ({"direct_normal_irradiance_w_m2": 500, "diffuse_horizontal_irradiance_w_m2": 0},
                   {"direct_normal_lux": 5e4, "diffuse_horizontal_lux": 0}):
        with pytest.raises(SkylightError, match="no diffuse light"):
            PerezSky(40.0, 180.0, day_of_year=80, **levels)
    with pytest.raises(SkylightError, match="extraterrestrial"):
        PerezSky(40.0, 180.0, day_of_year=80, direct_normal_irradiance_w_m2=1450,
                 diffuse_horizontal_irradiance_w_m2=50)
    for bad in ({"direct_normal_irradiance_w_m2": 500}, {"direct_normal_irradiance_w_m2": -1,
                                                         "diffuse_horizontal_irradiance_w_m2": 5}):
        with pytest.raises(SkylightError):
            PerezSky(40.0, 180.0, day_of_year=80, **bad)
    # bin 6 with the sun near the zenith and a dark sky: b > 0
    with pytest.raises(SkylightError, match="b = "):
        PerezSky(2.0, 180.0, day_of_year=172, direct_normal_irradiance_w_m2=100,
                 diffuse_horizontal_irradiance_w_m2=40)
    error_sky = gendaylit(["-ang", 88, 0, "-W", 100, 40])
    assert gendaylit_values_or_error(error_sky) == "error sky"
    # bin 4 with the brightest sky: c < -1 gives a negative luminance around the sun
    with pytest.raises(SkylightError, match="negative luminance"):
        PerezSky(5.0, 180.0, day_of_year=172, direct_normal_irradiance_w_m2=510,
                 diffuse_horizontal_irradiance_w_m2=850)
    text = gendaylit(["-ang", 85, 0, "-W", 510, 850])
    dirs = texel_directions(64, 32)[1:15].reshape(-1, 3)
    assert np.min(trace_sky(sky_function(text, blend=False), dirs)) < 0.0


def gendaylit_values_or_error(text):
    """'error sky' when gendaylit printed its all-zero sky, else its values."""
    args = [float(v) for v in text.splitlines()[-1].split()[1:]]
    return "error sky" if args[0] == 0.0 and args[2:7] == [0.0] * 5 else gendaylit_values(text)


def test_spec_options_description_and_metadata():
    """perez: options parse (and bad ones are errors); the description and metadata name the
    parameters, the bin and the levels."""
    assert parse_perez_options("dni=600, dhi=120,dew=5,ground=0.3") == {
        "direct_normal_irradiance_w_m2": 600.0, "diffuse_horizontal_irradiance_w_m2": 120.0,
        "dew_point_c": 5.0, "ground_reflectance": 0.3}
    for bad in ("dni", "dni=x", "sun=3"):
        with pytest.raises(SkylightError):
            parse_perez_options(bad)
    model = PerezSky(40.0, 180.0, day_of_year=80, direct_normal_irradiance_w_m2=600,
                     diffuse_horizontal_irradiance_w_m2=120)
    meta = model.metadata
    assert meta["clearness_bin"] == model.clearness_bin and "bin" in model.description
    assert meta["diffuse_horizontal_lux"] == model.diffuse_horizontal_lux
    assert set("abcde") == set(meta["parameters"]) and meta["K_lm_per_W"] == K_LM_PER_W


def test_perez_spec_through_world_from_spec():
    """perez:en=LUX,dv=LUX at Seattle: the sun at pvlib's SPA position, the given Dv and E_n as
    the sky's levels (the texture's Dv to 0.1 %), and Dv/Lz refused."""
    import pandas as pd
    import pvlib

    from skylight_addon.core.lighting import world_from_spec
    from skylight_addon.core.site import parse_site, parse_time

    site, when = parse_site("47.6,-122.3"), parse_time("2026-03-21T12:00-08:00")
    lighting = world_from_spec("perez:en=60000,dv=15000,dew=5", site, when, width=512)
    spa = pvlib.solarposition.spa_python(pd.DatetimeIndex([when]), 47.6, -122.3)
    meta = lighting.metadata
    assert meta["sun_zenith_deg"] == pytest.approx(spa["apparent_zenith"].iloc[0], abs=1e-3)
    assert meta["sun_azimuth_deg"] == pytest.approx(spa["azimuth"].iloc[0], abs=1e-3)
    assert (meta["diffuse_horizontal_lux"], meta["direct_normal_lux"]) == (15000.0, 60000.0)
    assert lighting.suns[0].normal_illuminance_lux == 60000.0
    w = _row_cosine_solid_angles(512)
    dv = float(np.sum(K_LM_PER_W * lighting.texture[..., 0][w > 0] * w[w > 0, None]))
    assert dv == pytest.approx(15000.0, rel=1e-3)
    with pytest.raises(SkylightError, match="drop Dv/Lz"):
        world_from_spec("perez:dni=600,dhi=100", site, when, zenith_luminance=3000)
