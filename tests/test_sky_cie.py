"""CIE general skies and their absolute levels against published and independent values.

Compared with: the parameter table of CIE S 011/E:2003 (ISO 15469:2004) as published; hand
evaluations of the standard's gradation and indicatrix formulas at known points; the traditional
CIE clear-sky formula (CIE 1973, Kittler) as Radiance's skybright.cal evaluates it (rtrace); the
analytic diffuse illuminances of the uniform (pi Lz) and traditional overcast (7 pi Lz / 9)
skies; scipy's adaptive quadrature for Dv of the sun-dependent skies; Kasten and Young's
published air mass; Radiance gensky's printed zenith brightness for the default levels.
"""

import math

import numpy as np
import pytest
from scipy import integrate

from skylight_addon.core.equirect import direction_from_angles
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.sky import SKY_TYPES, CIESky, relative_luminance
from skylight_addon.core.sky import levels

from scripts.validation.radiance import gensky, printed_values, trace_sky

#: CIE S 011/E:2003 table 1: type: (a, b, c, d, e).
PUBLISHED = {
    1: (4.0, -0.70, 0, -1.0, 0.00), 2: (4.0, -0.70, 2, -1.5, 0.15), 3: (1.1, -0.8, 0, -1.0, 0.00),
    4: (1.1, -0.8, 2, -1.5, 0.15), 5: (0.0, -1.0, 0, -1.0, 0.00), 6: (0.0, -1.0, 2, -1.5, 0.15),
    7: (0.0, -1.0, 5, -2.5, 0.30), 8: (0.0, -1.0, 10, -3.0, 0.45), 9: (-1.0, -0.55, 2, -1.5, 0.15),
    10: (-1.0, -0.55, 5, -2.5, 0.30), 11: (-1.0, -0.55, 10, -3.0, 0.45),
    12: (-1.0, -0.32, 10, -3.0, 0.45), 13: (-1.0, -0.32, 16, -3.0, 0.30),
    14: (-1.0, -0.15, 16, -3.0, 0.30), 15: (-1.0, -0.15, 24, -2.8, 0.15),
}


def test_parameter_table_and_names():
    """a, b, c, d, e of all 15 types as published; sun dependence only where c or e is non-zero."""
    for number, params in PUBLISHED.items():
        kind = SKY_TYPES[number]
        assert (kind.a, kind.b, kind.c, kind.d, kind.e) == params
        assert kind.depends_on_sun == (number not in (1, 3, 5))
    assert "uniform" in SKY_TYPES[5].name.lower()
    assert "standard clear" in SKY_TYPES[12].name.lower()
    assert "overcast" in SKY_TYPES[1].name.lower()


def _by_hand(a, b, c, d, e, z_deg, chi_deg, zs_deg):
    """The standard's formulas written out with math (scalar): f(chi) phi(Z) / (f(Zs) phi(0))."""
    z, chi, zs = map(math.radians, (z_deg, chi_deg, zs_deg))
    phi = 1 + a * math.exp(b / math.cos(z)) if z_deg < 90 else 1.0
    f = lambda x: 1 + c * (math.exp(d * x) - math.exp(d * math.pi / 2)) + e * math.cos(x) ** 2
    return f(chi) * phi / (f(zs) * (1 + a * math.exp(b)))


@pytest.mark.parametrize("number", sorted(PUBLISHED))
def test_formulas_at_known_points(number):
    """1 at the zenith; at the horizon phi = 1; in the sun's vertical plane chi = |Z - Zs|."""
    a, b, c, d, e = PUBLISHED[number]
    zs, azs = 35.0, 120.0
    assert relative_luminance(number, 0.0, 17.0, zs, azs) == pytest.approx(1.0, rel=1e-12)
    points = ((20.0, azs), (60.0, azs), (60.0, azs + 180.0), (89.999, azs + 90.0), (90.0, 10.0))
    for z, az in points:
        direction = direction_from_angles(z, az) @ direction_from_angles(zs, azs)
        chi = math.degrees(math.acos(max(-1.0, min(1.0, direction))))
        expected = _by_hand(a, b, c, d, e, z, chi, zs)
        assert relative_luminance(number, z, az, zs, azs) == pytest.approx(expected, rel=1e-9)


def test_hand_values_of_the_clear_and_overcast_skies():
    """Type 12 opposite the sun at the horizon, sun at zenith 30: f(120 deg) phi(90) / f(30) phi(0)
    evaluated on paper: (1 + 10 (e^-2pi - e^-1.5pi) + 0.45/4) / ((1 + 10 (e^-pi/2 - e^-1.5pi)
    + 0.45 * 3/4) (1 - e^-0.32)); overcast (1 + 2 cos 60)/3 = 2/3."""
    f120 = 1 + 10 * (math.exp(-2 * math.pi) - math.exp(-1.5 * math.pi)) + 0.45 * 0.25
    f30 = 1 + 10 * (math.exp(-math.pi / 2) - math.exp(-1.5 * math.pi)) + 0.45 * 0.75
    expected = f120 / (f30 * (1 - math.exp(-0.32)))
    assert relative_luminance(12, 90.0, 0.0, 30.0, 180.0) == pytest.approx(expected, rel=1e-12)
    assert relative_luminance("overcast", 60.0, 33.0, 95.0, 0.0) == pytest.approx(2.0 / 3.0)
    assert relative_luminance(5, [10, 50, 89], [0, 90, 200], 40.0, 0.0) == pytest.approx(1.0)


def test_vectorised_broadcast_and_nan_below_horizon():
    z = np.linspace(0.0, 120.0, 13)[:, None]
    az = np.linspace(0.0, 350.0, 8)[None, :]
    rel = relative_luminance(13, z, az, 50.0, 90.0)
    assert rel.shape == (13, 8)
    assert np.all(np.isnan(rel[z[:, 0] > 90.0])) and np.all(np.isfinite(rel[z[:, 0] <= 90.0]))


def test_type_12_is_radiance_traditional_clear_sky():
    """CIE type 12 equals the traditional CIE clear sky (0.91 + 10 e^-3chi + 0.45 cos^2 chi)
    (1 - e^(-0.32/cos Z)) that Radiance's skybright.cal evaluates for gensky -s, to 0.1 % at zenith
    angles below 60 deg (type 12's 1 - 10 e^(-1.5 pi) = 0.9102 against 0.91; gensky's ground
    blend)."""
    text = gensky(["-ang", 40, 30, "-s"])  # sun altitude 40, azimuth 210 clockwise from north
    rng = np.random.default_rng(3)
    z = np.degrees(np.arccos(rng.uniform(0.5, 1.0, 200)))
    az = rng.uniform(0.0, 360.0, 200)
    traced = trace_sky(text, np.vstack([direction_from_angles(0.0, 0.0)[None],
                                        direction_from_angles(z, az)]))
    ours = relative_luminance(12, z, az, 50.0, 210.0)
    np.testing.assert_allclose(ours, traced[1:] / traced[0], rtol=1e-3)


def test_type_1_is_close_to_the_traditional_overcast_sky():
    """CIE type 1 is the standard's alternative form of (1 + 2 cos Z)/3: within 4 % up to Z = 60
    and its Dv / Lz within 0.3 % of the traditional sky's 7 pi / 9."""
    z = np.linspace(0.0, 60.0, 31)
    np.testing.assert_allclose(relative_luminance(1, z, 0.0, 50.0, 0.0),
                               (1 + 2 * np.cos(np.radians(z))) / 3, rtol=4e-2)
    assert levels.diffuse_to_zenith_ratio_sr(1, 30.0) == pytest.approx(7 * math.pi / 9, rel=3e-3)


def test_analytic_diffuse_illuminance_of_uniform_and_overcast_skies():
    """Dv = pi Lz (uniform, type 5) and 7 pi Lz / 9 (traditional overcast), to 1e-9."""
    for zs in (0.0, 45.0, 120.0):
        assert levels.diffuse_to_zenith_ratio_sr(5, zs) == pytest.approx(math.pi, rel=1e-9)
        assert levels.diffuse_to_zenith_ratio_sr("overcast", zs) == pytest.approx(
            7 * math.pi / 9, rel=1e-9)
    sky = CIESky("overcast", 60.0, 0.0, diffuse_horizontal_lux=10000.0)
    assert sky.zenith_luminance_cd_m2 == pytest.approx(9 * 10000.0 / (7 * math.pi), rel=1e-9)
    sky = CIESky(5, 60.0, 0.0, zenith_luminance_cd_m2=3000.0)
    assert sky.diffuse_horizontal_lux == pytest.approx(3000.0 * math.pi, rel=1e-9)


@pytest.mark.parametrize("number,zs", [(15, 5.0), (12, 30.0), (8, 60.0), (11, 85.0), (3, 40.0),
                                       (2, 70.0)])
def test_diffuse_illuminance_against_scipy_quadrature(number, zs):
    """Dv / Lz by our Gauss-Legendre rule against scipy's adaptive dblquad of the standard's
    formulas written out by hand (``_by_hand``), within 1e-4."""
    a, b, c, d, e = PUBLISHED[number]
    czs, szs = math.cos(math.radians(zs)), math.sin(math.radians(zs))

    def integrand(phi, z):
        cos_chi = math.cos(z) * czs + math.sin(z) * szs * math.cos(phi)
        chi = math.degrees(math.acos(max(-1.0, min(1.0, cos_chi))))
        return _by_hand(a, b, c, d, e, math.degrees(z), chi, zs) * math.cos(z) * math.sin(z)

    ref, _ = integrate.dblquad(integrand, 0.0, math.pi / 2, 0.0, math.pi, epsabs=1e-8, epsrel=1e-7)
    assert levels.diffuse_to_zenith_ratio_sr(number, zs) == pytest.approx(2.0 * ref, rel=1e-4)


def test_sun_below_horizon_rules():
    """Sun-dependent types raise with the sun down; types 1, 3, 5 and overcast work with a level."""
    for number in (2, 4, 6, 9, 12, 15):
        with pytest.raises(SkylightError, match="below the horizon"):
            CIESky(number, 95.0, 0.0, diffuse_horizontal_lux=100.0)
        with pytest.raises(SkylightError):
            relative_luminance(number, 30.0, 0.0, 100.0, 0.0)
    for number in (1, 3, 5, "overcast"):
        sky = CIESky(number, 95.0, 0.0, diffuse_horizontal_lux=100.0)
        assert sky.sun is None and sky.diffuse_horizontal_lux == pytest.approx(100.0)
        with pytest.raises(SkylightError, match="--dv"):
            CIESky(number, 95.0, 0.0)  # no default level at night


def test_ground_is_uniform_reflected_global_illuminance():
    """Below the horizon L = rho_g (Dv + E_n cos Zs) / pi, for given Dv and E_n."""
    sky = CIESky(12, 60.0, 90.0, diffuse_horizontal_lux=12000.0, direct_normal_lux=70000.0,
                 ground_reflectance=0.3)
    expected = 0.3 * (12000.0 + 70000.0 * 0.5) / math.pi
    down = direction_from_angles([100.0, 150.0, 180.0], [0.0, 90.0, 270.0])
    np.testing.assert_allclose(sky.luminance_cd_m2(down), expected, rtol=1e-12)
    assert sky.ground_luminance_cd_m2 == pytest.approx(expected)
    assert sky.sun.normal_illuminance_lux == 70000.0
    np.testing.assert_allclose(sky.sun.direction, direction_from_angles(60.0, 90.0))


def test_kasten_young_air_mass_and_sun_model():
    """Published air mass of Kasten and Young's formula: 37.92 at the horizon, 1 at the zenith
    (within 0.05 %); E_n = 133.8 klx exp(-T m / (9.9 + 0.043 m)) at the zenith (mean distance)."""
    assert levels.relative_air_mass(90.0) == pytest.approx(37.92, abs=0.01)
    assert levels.relative_air_mass(0.0) == pytest.approx(1.0, abs=5e-4)
    m0 = levels.relative_air_mass(0.0)
    assert levels.direct_normal_illuminance(0.0, 2.45) == pytest.approx(
        133800.0 * math.exp(-2.45 * m0 / (9.9 + 0.043 * m0)), rel=1e-12)
    assert levels.direct_normal_illuminance(91.0) == 0.0
    assert CIESky(12, 40.0, 0.0).sun is not None and CIESky(9, 40.0, 0.0).sun is None
    assert CIESky(12, 40.0, 0.0, direct_normal_lux=0.0).sun is None


@pytest.mark.parametrize("number,option", [(1, "-c"), (5, "-c"), (8, "+i"), (12, "+s"), (15, "+s")])
def test_default_zenith_luminance_is_gensky_formula(number, option):
    """Default Lz = gensky's zenith formula in lux: its printed radiance times its 203 lm/W."""
    for altitude in (10.0, 35.0, 60.0):
        _, sky_args, _ = printed_values(gensky(["-ang", altitude, 0, option]))
        sky = CIESky(number, 90.0 - altitude, 0.0)
        assert sky.zenith_luminance_cd_m2 == pytest.approx(203.0 * sky_args[0], rel=1e-3)


def test_level_errors():
    with pytest.raises(SkylightError, match="not both"):
        CIESky(12, 30.0, 0.0, diffuse_horizontal_lux=1.0, zenith_luminance_cd_m2=1.0)
    with pytest.raises(SkylightError):
        CIESky(12, 30.0, 0.0, diffuse_horizontal_lux=-5.0)
    with pytest.raises(SkylightError, match="1..15"):
        CIESky(16, 30.0, 0.0)
    # (1.376 T - 1.81) tan(h) + 0.38 [kcd/m2] is -0.13 at T = 1.1, h = 60 deg: no default level
    with pytest.raises(SkylightError, match="--dv"):
        CIESky(12, 30.0, 0.0, turbidity=1.1)
    assert CIESky(12, 30.0, 0.0, turbidity=1.1, diffuse_horizontal_lux=9000.0).sun is not None
    for turbidity in (float("nan"), float("inf"), 0.0, -2.0):
        # also with a given sun, where no sun model would look at it: the level model does
        with pytest.raises(SkylightError, match="turbidity"):
            CIESky(12, 30.0, 0.0, turbidity=turbidity, direct_normal_lux=1000.0)
