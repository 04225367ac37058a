"""The Perez all-weather sky: luminance distribution (Perez 1993) at the level of the Perez 1990
luminous efficacy model, from direct and diffuse irradiance or illuminance.

Parameters of an hour (Perez et al. 1990 [1]), from the direct normal irradiance I [W/m2], the
diffuse horizontal irradiance D [W/m2] and the sun's zenith angle Z [rad]:

* sky clearness eps = ((D + I) / D + kappa Z^3) / (1 + kappa Z^3), kappa = 1.041;
* sky brightness Delta = D m / E_on, with the relative air mass m of Kasten (1966) [4],
  m = 1 / (cos Z + 0.15 (93.885 - Z[deg])^-1.253), and the extraterrestrial normal irradiance
  E_on = 1367 W/m2 times Spencer's eccentricity correction [5] for the day of the year;
* eps picks one of eight clearness bins, edges 1.065, 1.230, 1.500, 1.950, 2.800, 4.500 and 6.200
  (bin 1 the most overcast, bin 8 the clearest);
* precipitable water W = exp(0.07 Td - 0.075) [cm] from the dew point Td [deg C] ([1], eq. 3),
  or 2 cm when no dew point is known, or W given as it is (``water=CM``, as Radiance's gendaylit
  fixes it at 2 cm: ``core.weather.sky_options``).

Levels: the diffuse horizontal illuminance Dv = D (a + b W + c cos Z + d ln Delta) and the direct
normal illuminance Ev = I max(0, a + b W + c exp(5.73 Z - 5) + d Delta), with the bin's
coefficients from table 4 of [1] (lm/W). Given illuminances instead, the irradiances that the
efficacies turn into them are found by fixed-point iteration (as Radiance's gendaylit -L does);
they set eps and Delta, and the given illuminances set the levels.

Distribution (Perez, Seals and Michalsky 1993 [2, 3]): the luminance of a sky element at zenith
angle zeta and angle gamma from the sun is proportional to

    (1 + a exp(b / cos zeta)) (1 + c exp(d gamma) + e cos^2 gamma),

each of a..e being x1 + x2 Z + Delta (x3 + x4 Z) with the bin's four figures of table 1 of [2],
except c and d in bin 1: c = exp((Delta (c1 + c2 Z))^c3) - c4, d = -exp(Delta (d1 + d2 Z)) + d3 +
Delta d4. The figures are those Radiance's gendaylit carries [6]. The distribution is scaled so
that its exact integral of L cos(zeta) over the sky hemisphere is Dv (``integrate.py``), so a
texture's diffuse horizontal illuminance is the model's. The ground below the horizon is
uniform, rho_g (Dv + Ev cos Z) / pi (rho_g = 0.2 by default), as for the CIE skies, and the sun is
a Sun lamp of normal illuminance Ev.

Clearness and brightness are computed as gendaylit computes them, with its limits and bins: eps
is held within 1..12.01 (above, 12.009) and Delta within 0.01..0.6 before anything else uses
them, and for 1.065 < eps < 2.8 the distribution's coefficients take Delta at least 0.2.

Domain, and the rule outside it (``PerezSky`` raises a one-line SkylightError in each case):

* the sun at or below the horizon: the model describes daylight (gendaylit prints a black
  "error sky");
* no diffuse light (D or Dv zero) with the sun up: eps is undefined (gendaylit: a black sky);
* a direct normal irradiance above the extraterrestrial one, E_on;
* coefficients with b >= 0 (a luminance without bound towards the horizon; gendaylit: a black
  sky) or with a negative luminance somewhere in the sky.

A tiny but positive D is inside the domain: Delta and eps take the limits above, which sets the
pattern, while the level stays the one measured. Unlike gendaylit, which lowers a sun above 87
degrees altitude to 87 degrees and normalises with a 145-point sum, the sun stays where it is
and the normalisation is exact (gendaylit's sum makes its skies 0.2 to 3 % darker than its own
Dv; tests/test_sky_perez.py).

References
----------
.. [1] R. Perez, P. Ineichen, R. Seals, J. Michalsky, R. Stewart, "Modeling daylight
   availability and irradiance components from direct and global irradiance", Solar Energy
   44(5), 271-289, 1990.
.. [2] R. Perez, R. Seals, J. Michalsky, "All-weather model for sky luminance distribution -
   preliminary configuration and validation", Solar Energy 50(3), 235-245, 1993.
.. [3] R. Perez, R. Seals, J. Michalsky, "Erratum to: All-weather model for sky luminance
   distribution", Solar Energy 51(5), 423, 1993.
.. [4] F. Kasten, "A new table and approximation formula for the relative optical air mass",
   Archiv fuer Meteorologie, Geophysik und Bioklimatologie B 14, 206-223, 1966.
.. [5] J. W. Spencer, "Fourier series representation of the position of the sun", Search 2(5),
   172, 1971.
.. [6] J. J. Delaunay, J. Wienold et al., gendaylit(1), Radiance (src/gen/gendaylit.c,
   lib/perezlum.cal); checked against the gendaylit of the pyradiance 1.3.1 wheel.
"""

import math
from pathlib import Path

import numpy as np

from ..errors import SkylightError
from ..image_limits import MAX_ILLUMINANCE_LUX
from ..limits import DEW_POINT_RANGE_C, MAX_IRRADIANCE_W_M2, require_number
from .integrate import hemisphere_illuminance
from .model import SkyModel

#: The solar constant of the model [W/m2] (Perez et al. 1990, as gendaylit).
SOLAR_CONSTANT_W_M2 = 1367.0
#: Upper edges of clearness bins 1..7 (bin 8 reaches the upper limit) [-].
CLEARNESS_BIN_EDGES = (1.065, 1.230, 1.500, 1.950, 2.800, 4.500, 6.200)
#: gendaylit's limits of the clearness eps and the brightness Delta [-].
CLEARNESS_LIMITS = (1.0, 12.01)
BRIGHTNESS_LIMITS = (0.01, 0.6)
#: eps over the upper limit becomes this (gendaylit: the limit minus 0.001).
_CLEARNESS_TOP = 12.009
#: Range of eps where the distribution's coefficients take Delta >= 0.2 (gendaylit).
_DELTA_FLOOR_RANGE = (1.065, 2.8)
_DELTA_FLOOR = 0.2
_KAPPA = 1.041
#: Precipitable water without a dew point [cm] (gendaylit's default dew point, 10.97 deg C).
DEFAULT_PRECIPITABLE_WATER_CM = 2.0

#: Perez et al. 1990, table 4: diffuse horizontal efficacy a, b, c, d per clearness bin [lm/W].
DIFFUSE_EFFICACY = (
    (97.24, -0.46, 12.00, -8.91), (107.22, 1.15, 0.59, -3.95), (104.97, 2.96, -5.53, -8.77),
    (102.39, 5.59, -13.95, -13.90), (100.71, 5.94, -22.75, -23.74),
    (106.42, 3.83, -36.15, -28.83), (141.88, 1.90, -53.24, -14.03),
    (152.23, 0.35, -45.27, -7.98))
#: Perez et al. 1990, table 4: direct normal efficacy a, b, c, d per clearness bin [lm/W].
DIRECT_EFFICACY = (
    (57.20, -4.55, -2.98, 117.12), (98.99, -3.46, -1.21, 12.38), (109.83, -4.90, -1.71, -8.81),
    (110.34, -5.84, -1.99, -4.56), (106.36, -3.97, -1.75, -6.16), (107.19, -1.25, -1.51, -26.73),
    (105.75, 0.77, -1.26, -34.44), (101.18, 1.58, -1.10, -8.29))
#: Perez et al. 1993, table 1: per clearness bin, (x1, x2, x3, x4) of a, b, c, d and e.
DISTRIBUTION = (
    ((1.3525, -0.2576, -0.269, -1.4366), (-0.767, 0.0007, 1.2734, -0.1233),
     (2.8, 0.6004, 1.2375, 1.0), (1.8734, 0.6297, 0.9738, 0.2809),
     (0.0356, -0.1246, -0.5718, 0.9938)),
    ((-1.2219, -0.773, 1.4148, 1.1016), (-0.2054, 0.0367, -3.9128, 0.9156),
     (6.975, 0.1774, 6.4477, -0.1239), (-1.5798, -0.5081, -1.7812, 0.108),
     (0.2624, 0.0672, -0.219, -0.4285)),
    ((-1.1, -0.2515, 0.8952, 0.0156), (0.2782, -0.1812, -4.5, 1.1766),
     (24.7219, -13.0812, -37.7, 34.8438), (-5.0, 1.5218, 3.9229, -2.6204),
     (-0.0156, 0.1597, 0.4199, -0.5562)),
    ((-0.5484, -0.6654, -0.2672, 0.7117), (0.7234, -0.6219, -5.6812, 2.6297),
     (33.3389, -18.3, -62.25, 52.0781), (-3.5, 0.0016, 1.1477, 0.1062),
     (0.4659, -0.3296, -0.0876, -0.0329)),
    ((-0.6, -0.3566, -2.5, 2.325), (0.2937, 0.0496, -5.6812, 1.8415),
     (21.0, -4.7656, -21.5906, 7.2492), (-3.5, -0.1554, 1.4062, 0.3988),
     (0.0032, 0.0766, -0.0656, -0.1294)),
    ((-1.0156, -0.367, 1.0078, 1.4051), (0.2875, -0.5328, -3.85, 3.375),
     (14.0, -0.9999, -7.1406, 7.5469), (-3.4, -0.1078, -1.075, 1.5702),
     (-0.0672, 0.4016, 0.3017, -0.4844)),
    ((-1.0, 0.0211, 0.5025, -0.5119), (-0.3, 0.1922, 0.7023, -1.6317),
     (19.0, -5.0, 1.2438, -1.9094), (-4.0, 0.025, 0.3844, 0.2656),
     (1.0468, -0.3788, -2.4517, 1.4656)),
    ((-1.05, 0.0289, 0.426, 0.359), (-0.325, 0.1156, 0.7781, 0.0025),
     (31.0625, -14.5, -46.1148, 55.375), (-7.2312, 0.405, 13.35, 0.6234),
     (1.5, -0.6426, 1.8564, 0.5636)),
)
#: Fixed-point iterations of the illuminance-to-irradiance inversion, and its tolerance [W/m2].
_INVERSION_STEPS = 50
_INVERSION_TOLERANCE_W_M2 = 1e-9


def relative_air_mass(sun_zenith_deg):
    """Relative optical air mass of Kasten (1966) [-], the one the Perez model was fitted with.

    (``levels.relative_air_mass`` is Kasten and Young's 1989 formula, for the CIE skies' sun.)

    Parameters
    ----------
    sun_zenith_deg : float
        The sun's zenith angle [deg]; above 90 it is taken as 90.

    Returns
    -------
    float
        m = 1 / (cos Z + 0.15 (93.885 - Z)^-1.253) [-].

    References
    ----------
    .. [1] F. Kasten, "A new table and approximation formula for the relative optical air mass",
       Archiv fuer Meteorologie, Geophysik und Bioklimatologie B 14, 206-223, 1966.
    """
    z = min(float(sun_zenith_deg), 90.0)
    return 1.0 / (np.cos(np.radians(z)) + 0.15 * (93.885 - z) ** -1.253)


def eccentricity_correction(day_of_year):
    """(r0 / r)^2, the Earth-sun distance factor of Spencer [1]_ [-].

    Parameters
    ----------
    day_of_year : int or float
        Day 1..366.

    Returns
    -------
    float
        The factor [-] by which the mean extraterrestrial irradiance is multiplied.

    References
    ----------
    .. [1] J. W. Spencer, "Fourier series representation of the position of the sun", Search 2(5),
       172, 1971.

    Examples
    --------
    Near perihelion on 1 January the Earth receives 3.5 % more than at the mean distance:

    >>> round(float(eccentricity_correction(1)), 5)
    1.03505
    """
    g = 2.0 * np.pi * (float(day_of_year) - 1.0) / 365.0
    return (1.00011 + 0.034221 * np.cos(g) + 0.00128 * np.sin(g) + 0.000719 * np.cos(2.0 * g)
            + 0.000077 * np.sin(2.0 * g))


#: The range of a precipitable water given as it is [cm].
WATER_RANGE_CM = (0.01, 10.0)
#: A spec's ``water=`` that takes the precipitable water from the dew point.
WATER_FROM_DEW = "dew"


def parse_water(value, name="water"):
    """Precipitable water of a spec's ``water=`` value.

    Parameters
    ----------
    value : str or float
        ``dew`` (the precipitable water from the dew point), or a number [cm] within
        ``WATER_RANGE_CM``.
    name : str
        What the value is called in an error message.

    Returns
    -------
    float or None
        The precipitable water [cm], or None for ``dew``.

    Raises
    ------
    SkylightError
        For a value that is neither ``dew`` nor a number in range (``core.limits``).

    Examples
    --------
    >>> parse_water("dew") is None, parse_water("1.5")
    (True, 1.5)
    """
    text = str(value).strip().lower()
    if text == WATER_FROM_DEW:
        return None
    return require_number(text, name, *WATER_RANGE_CM, "cm")


def precipitable_water_cm(dew_point_c=None):
    """Atmospheric precipitable water [cm] from the dew point, by Perez et al. 1990, eq. 3 [1]_.

    Parameters
    ----------
    dew_point_c : None or float
        Dew point temperature Td [deg C]; None gives the default 2 cm.

    Returns
    -------
    float
        W = exp(0.07 Td - 0.075) [cm].

    References
    ----------
    .. [1] R. Perez et al., "Modeling daylight availability and irradiance components from direct
       and global irradiance", Solar Energy 44(5), 271-289, 1990.

    Examples
    --------
    >>> round(precipitable_water_cm(10.0), 4), precipitable_water_cm()
    (1.8682, 2.0)
    """
    if dew_point_c is None:
        return DEFAULT_PRECIPITABLE_WATER_CM
    return float(np.exp(0.07 * float(dew_point_c) - 0.075))


#: The function above, by a name PerezSky's keyword of the same name leaves visible.
_dew_point_water = precipitable_water_cm


def sky_clearness(direct_normal_w_m2, diffuse_horizontal_w_m2, sun_zenith_deg):
    """Perez's sky clearness eps [-], unlimited (`limited_parameters` applies the limits).

    Parameters
    ----------
    direct_normal_w_m2 : float
        Direct normal irradiance I [W/m2].
    diffuse_horizontal_w_m2 : float
        Diffuse horizontal irradiance D [W/m2], positive.
    sun_zenith_deg : float
        The sun's zenith angle Z [deg].

    Returns
    -------
    float
        eps = ((D + I) / D + kappa Z^3) / (1 + kappa Z^3), kappa = 1.041, Z in radians [1]_.

    References
    ----------
    .. [1] R. Perez et al., Solar Energy 44(5), 271-289, 1990.

    Examples
    --------
    Without direct light the sky is the most overcast, eps = 1:

    >>> round(float(sky_clearness(0.0, 120.0, 40.0)), 6)
    1.0
    """
    k = _KAPPA * np.radians(float(sun_zenith_deg)) ** 3
    d = float(diffuse_horizontal_w_m2)
    return ((d + float(direct_normal_w_m2)) / d + k) / (1.0 + k)


def sky_brightness(diffuse_horizontal_w_m2, sun_zenith_deg, day_of_year):
    """Perez's sky brightness Delta = D m / E_on [-], unlimited.

    Parameters
    ----------
    diffuse_horizontal_w_m2 : float
        Diffuse horizontal irradiance D [W/m2].
    sun_zenith_deg : float
        The sun's zenith angle [deg] (for the air mass m, `relative_air_mass`).
    day_of_year : int or float
        Day 1..366 (for the extraterrestrial irradiance E_on, `eccentricity_correction`).

    Returns
    -------
    float
        Delta [-].

    References
    ----------
    .. [1] R. Perez et al., Solar Energy 44(5), 271-289, 1990.
    """
    return (float(diffuse_horizontal_w_m2) * relative_air_mass(sun_zenith_deg)
            / (SOLAR_CONSTANT_W_M2 * eccentricity_correction(day_of_year)))


def clearness_bin(epsilon):
    """The clearness bin of eps: 1 (overcast) .. 8 (clear).

    Parameters
    ----------
    epsilon : float
        Sky clearness eps [-].

    Returns
    -------
    int
        1..8, by the bin edges 1.065, 1.23, 1.5, 1.95, 2.8, 4.5 and 6.2 of Perez et al. 1990 [1]_.

    References
    ----------
    .. [1] R. Perez et al., Solar Energy 44(5), 271-289, 1990, table 1.

    Examples
    --------
    >>> clearness_bin(1.0), clearness_bin(1.1), clearness_bin(3.0), clearness_bin(7.0)
    (1, 2, 6, 8)
    """
    return int(np.searchsorted(CLEARNESS_BIN_EDGES, float(epsilon), side="right")) + 1


def limited_parameters(epsilon, delta):
    """eps and Delta within gendaylit's limits, and a note for each one moved (module docstring).

    Parameters
    ----------
    epsilon : float
        Sky clearness [-].
    delta : float
        Sky brightness [-].

    Returns
    -------
    epsilon : float
        eps within 1..12.01 (above, 12.009) [-].
    delta : float
        Delta within 0.01..0.6 [-].
    notes : list of str
        One readable line for each value moved.

    References
    ----------
    .. [1] Radiance's gendaylit, src/gen/gendaylit.c (the limits).

    Examples
    --------
    >>> limited_parameters(3.0, 0.9)[:2]
    (3.0, 0.6)
    """
    notes = []
    if epsilon > CLEARNESS_LIMITS[1]:
        notes.append(f"sky clearness {epsilon:.4g} lowered to {_CLEARNESS_TOP} (the model's top)")
        epsilon = _CLEARNESS_TOP
    elif epsilon < CLEARNESS_LIMITS[0]:
        notes.append(f"sky clearness {epsilon:.4g} raised to {CLEARNESS_LIMITS[0]}")
        epsilon = CLEARNESS_LIMITS[0]
    low, high = BRIGHTNESS_LIMITS
    if not low <= delta <= high:
        moved = min(max(delta, low), high)
        notes.append(f"sky brightness {delta:.4g} {'raised' if moved > delta else 'lowered'} "
                     f"to {moved} (the model's range {low}..{high})")
        delta = moved
    return float(epsilon), float(delta), notes


def luminous_efficacies(epsilon, delta, sun_zenith_deg, water_cm):
    """The diffuse horizontal and direct normal luminous efficacies of Perez et al. 1990, table 4.

    Parameters
    ----------
    epsilon : float
        Sky clearness [-] (picks the bin's coefficients).
    delta : float
        Sky brightness [-], positive.
    sun_zenith_deg : float
        The sun's zenith angle [deg].
    water_cm : float
        Precipitable water [cm].

    Returns
    -------
    diffuse : float
        Diffuse horizontal efficacy [lm/W].
    direct : float
        Direct normal efficacy [lm/W], at least 0.

    References
    ----------
    .. [1] R. Perez et al., Solar Energy 44(5), 271-289, 1990, table 4.
    """
    k = clearness_bin(epsilon) - 1
    z = np.radians(float(sun_zenith_deg))
    a, b, c, d = DIFFUSE_EFFICACY[k]
    diffuse = a + b * water_cm + c * np.cos(z) + d * np.log(delta)
    a, b, c, d = DIRECT_EFFICACY[k]
    direct = max(0.0, a + b * water_cm + c * np.exp(5.73 * z - 5.0) + d * delta)
    return float(diffuse), float(direct)


def distribution_coefficients(epsilon, delta, sun_zenith_deg):
    """The coefficients (a, b, c, d, e) of the Perez 1993 distribution (module docstring).

    Parameters
    ----------
    epsilon : float
        Sky clearness [-], within the limits (`limited_parameters`).
    delta : float
        Sky brightness [-], within the limits; at least 0.2 is used for 1.065 < eps < 2.8.
    sun_zenith_deg : float
        The sun's zenith angle [deg].

    Returns
    -------
    tuple of float
        (a, b, c, d, e) [-] of (1 + a exp(b / cos zeta)) (1 + c exp(d gamma) + e cos^2 gamma).

    References
    ----------
    .. [1] R. Perez, R. Seals, J. Michalsky, "All-weather model for sky luminance distribution -
       preliminary configuration and validation", Solar Energy 50(3), 235-245, 1993, table 1.

    Examples
    --------
    In bin 1 with the sun at the zenith, table 1 gives a = 1.3525 - 0.2690 Delta and
    b = -0.7670 + 1.2734 Delta:

    >>> a, b, c, d, e = distribution_coefficients(1.0, 0.2, 0.0)
    >>> round(a, 4), round(b, 5)
    (1.2987, -0.51232)
    """
    k = clearness_bin(epsilon) - 1
    z = np.radians(float(sun_zenith_deg))
    if _DELTA_FLOOR_RANGE[0] < epsilon < _DELTA_FLOOR_RANGE[1]:
        delta = max(delta, _DELTA_FLOOR)
    x = np.asarray(DISTRIBUTION[k])
    coefficients = x[:, 0] + x[:, 1] * z + delta * (x[:, 2] + x[:, 3] * z)
    if k == 0:
        c, d = x[2], x[3]
        coefficients[2] = np.exp((delta * (c[0] + c[1] * z)) ** c[2]) - c[3]
        coefficients[3] = -np.exp(delta * (d[0] + d[1] * z)) + d[2] + delta * d[3]
    return tuple(float(v) for v in coefficients)


def irradiance_from_illuminance(direct_normal_lux, diffuse_horizontal_lux, sun_zenith_deg,
                                day_of_year, water_cm):
    """Irradiances whose Perez efficacies give the measured illuminances, by fixed-point iteration.

    The iteration starts from the solar constants' ratio (127.5 klx per 1367 W/m2), with eps and
    Delta limited at every step, as Radiance's gendaylit -L does.

    Parameters
    ----------
    direct_normal_lux : float
        Direct normal illuminance Ev [lx].
    diffuse_horizontal_lux : float
        Diffuse horizontal illuminance Dv [lx], positive.
    sun_zenith_deg : float
        The sun's zenith angle [deg].
    day_of_year : int or float
        Day 1..366.
    water_cm : float
        Precipitable water [cm].

    Returns
    -------
    direct : float
        Direct normal irradiance [W/m2].
    diffuse : float
        Diffuse horizontal irradiance [W/m2].

    References
    ----------
    .. [1] R. Perez et al., Solar Energy 44(5), 271-289, 1990.
    """
    dv, ev = float(diffuse_horizontal_lux), float(direct_normal_lux)
    diffuse = dv * SOLAR_CONSTANT_W_M2 / 127500.0
    direct = ev * SOLAR_CONSTANT_W_M2 / 127500.0
    for _ in range(_INVERSION_STEPS):
        eps, delta, _ = limited_parameters(sky_clearness(direct, diffuse, sun_zenith_deg),
                                           sky_brightness(diffuse, sun_zenith_deg, day_of_year))
        eff_diffuse, eff_direct = luminous_efficacies(eps, delta, sun_zenith_deg, water_cm)
        new = (ev / eff_direct if eff_direct > 0.0 else 0.0, dv / eff_diffuse)
        done = (abs(new[0] - direct) < _INVERSION_TOLERANCE_W_M2
                and abs(new[1] - diffuse) < _INVERSION_TOLERANCE_W_M2)
        direct, diffuse = new
        if done:
            break
    return direct, diffuse


#: ``perez:`` spec keys -> PerezSky keywords.
SPEC_KEYS = {"dni": "direct_normal_irradiance_w_m2", "dhi": "diffuse_horizontal_irradiance_w_m2",
             "en": "direct_normal_lux", "dv": "diffuse_horizontal_lux", "dew": "dew_point_c",
             "ground": "ground_reflectance", "water": "precipitable_water_cm"}
VALID_OPTIONS = ("dni=W_M2,dhi=W_M2 (direct normal and diffuse horizontal irradiance) or "
                 "en=LUX,dv=LUX (the illuminances), optionally dew=DEG_C (dew point), "
                 "water=CM (precipitable water, or dew) and ground=RHO")


#: ``perez:`` spec keys -> (lowest, highest, unit): each value is checked in its range
#: (``core.limits``; the illuminances as ``--dv`` is, NaN and infinity never; a key without a
#: range here is checked finite).
SPEC_RANGES = {"dni": (0.0, MAX_IRRADIANCE_W_M2, "W/m2"), "dhi": (0.0, MAX_IRRADIANCE_W_M2, "W/m2"),
               "en": (0.0, MAX_ILLUMINANCE_LUX, "lx"), "dv": (0.0, MAX_ILLUMINANCE_LUX, "lx"),
               "dew": (*DEW_POINT_RANGE_C, "deg C"), "ground": (0.0, 1.0, "")}


def parse_perez_options(text):
    """PerezSky keywords from a ``perez:`` spec such as ``dni=600,dhi=120,dew=10``.

    Parameters
    ----------
    text : str
        Comma-separated ``key=value`` items: ``dni`` and ``dhi`` [W/m2], or ``en`` and ``dv`` [lx],
        optionally ``dew`` [deg C], ``water`` [cm or ``dew``] and ``ground`` [-].

    Returns
    -------
    dict
        ``PerezSky`` keywords (``SPEC_KEYS``), each value in its ``SPEC_RANGES`` range.

    Raises
    ------
    SkylightError
        For an unknown key, an item without ``=``, or a value out of its range.

    Examples
    --------
    >>> parse_perez_options("dni=600, dhi=120")
    {'direct_normal_irradiance_w_m2': 600.0, 'diffuse_horizontal_irradiance_w_m2': 120.0}
    """
    options = {}
    for item in filter(None, (p.strip() for p in str(text).split(","))):
        key, sep, value = item.partition("=")
        key = key.strip().lower()
        if not sep or key not in SPEC_KEYS:
            raise SkylightError(f"Perez sky option {item!r} is not one of {VALID_OPTIONS}")
        if key == "water":
            options[SPEC_KEYS[key]] = parse_water(value, "Perez sky option water")
            continue
        low, high, unit = SPEC_RANGES.get(key, (-np.inf, np.inf, ""))  # finite at least
        options[SPEC_KEYS[key]] = require_number(value.strip(), f"Perez sky option {key}",
                                                 low, high, unit)
    return options


class PerezSky(SkyModel):
    """The Perez all-weather sky of one hour (module docstring).

    Parameters
    ----------
    sun_zenith_deg, sun_azimuth_deg : float
        The sun's position [degrees; azimuth clockwise from north]; the sun must be up.
    day_of_year : int
        1..366, for the extraterrestrial irradiance in the brightness Delta.
    direct_normal_irradiance_w_m2, diffuse_horizontal_irradiance_w_m2 : float, optional
        I and D [W/m2] (gendaylit -W).
    direct_normal_lux, diffuse_horizontal_lux : float, optional
        Ev and Dv [lx] instead (gendaylit -L); give one pair or the other.
    dew_point_c : float, optional
        Dew point [deg C] for the precipitable water; None: 2 cm.
    precipitable_water_cm : float, optional
        The precipitable water [cm] as it is, in place of the dew point's (None: from it).
    ground_reflectance : float
        rho_g [-] of the uniform ground (default 0.2).
    weather : dict, optional
        Where the values come from (a weather file's record, ``core/weather``): recorded in the
        metadata as ``weather`` and named in the description.
    """

    ground_is_uniform = True

    def __init__(self, sun_zenith_deg, sun_azimuth_deg, *, day_of_year,
                 direct_normal_irradiance_w_m2=None, diffuse_horizontal_irradiance_w_m2=None,
                 direct_normal_lux=None, diffuse_horizontal_lux=None, dew_point_c=None,
                 ground_reflectance=0.2, weather=None, precipitable_water_cm=None):
        self.sun_zenith_deg = float(sun_zenith_deg)
        self.sun_azimuth_deg = float(np.mod(sun_azimuth_deg, 360.0))
        if not self.sun_zenith_deg < 90.0:
            raise SkylightError(
                f"the sun is {self.sun_zenith_deg - 90.0:.2f} deg below the horizon; the Perez "
                "all-weather sky describes daylight: choose a time with the sun up")
        self.ground_reflectance = require_number(ground_reflectance, "the ground reflectance",
                                                 0.0, 1.0)
        self.day_of_year = int(day_of_year)
        self.weather = weather
        self.dew_point_c = None if dew_point_c is None else float(dew_point_c)
        self.water_given = precipitable_water_cm is not None
        self.precipitable_water_cm = (
            parse_water(precipitable_water_cm, "the precipitable water") if self.water_given
            else _dew_point_water(self.dew_point_c))
        irradiance = (direct_normal_irradiance_w_m2, diffuse_horizontal_irradiance_w_m2)
        illuminance = (direct_normal_lux, diffuse_horizontal_lux)
        given = (sum(v is not None for v in irradiance), sum(v is not None for v in illuminance))
        if given not in ((2, 0), (0, 2)):
            raise SkylightError("a Perez sky needs the direct normal and the diffuse horizontal "
                                "irradiance [W/m2], or both illuminances [lx] instead")
        if None not in irradiance:
            self.input = "irradiance"
            direct = require_number(irradiance[0], "the direct normal irradiance",
                                    0.0, math.inf, "W/m2")
            diffuse = require_number(irradiance[1], "the diffuse horizontal irradiance",
                                     0.0, math.inf, "W/m2")
        else:
            self.input = "illuminance"
            ev = require_number(illuminance[0], "the direct normal illuminance",
                                0.0, math.inf, "lx")
            dv = require_number(illuminance[1], "the diffuse horizontal illuminance",
                                0.0, math.inf, "lx")
            if dv == 0.0:
                self._no_diffuse()
            direct, diffuse = irradiance_from_illuminance(
                ev, dv, self.sun_zenith_deg, self.day_of_year, self.precipitable_water_cm)
        if diffuse == 0.0:
            self._no_diffuse()
        extraterrestrial = SOLAR_CONSTANT_W_M2 * eccentricity_correction(self.day_of_year)
        if direct > extraterrestrial:
            raise SkylightError(f"the direct normal irradiance {direct:.0f} W/m2 exceeds the "
                                f"extraterrestrial {extraterrestrial:.0f} W/m2; check the data")
        self.direct_normal_irradiance_w_m2 = direct
        self.diffuse_horizontal_irradiance_w_m2 = diffuse
        self.epsilon, self.delta, self.notes = limited_parameters(
            sky_clearness(direct, diffuse, self.sun_zenith_deg),
            sky_brightness(diffuse, self.sun_zenith_deg, self.day_of_year))
        self.clearness_bin = clearness_bin(self.epsilon)
        self.diffuse_efficacy, self.direct_efficacy = luminous_efficacies(
            self.epsilon, self.delta, self.sun_zenith_deg, self.precipitable_water_cm)
        if self.input == "irradiance":
            dv, ev = diffuse * self.diffuse_efficacy, direct * self.direct_efficacy
        self.coefficients = distribution_coefficients(self.epsilon, self.delta,
                                                      self.sun_zenith_deg)
        self._check_distribution()
        self._cos_sun = float(np.cos(np.radians(self.sun_zenith_deg)))
        self._scale, self._ground = 1.0, 0.0
        self._dv = float(dv)
        self._scale = self._dv / hemisphere_illuminance(self.luminance_from_cosines,
                                                        self._cos_sun)
        self._sun_normal_lux = float(ev)
        self._ground = (self.ground_reflectance / np.pi
                        * (self._dv + self._sun_normal_lux * self._cos_sun))

    def _no_diffuse(self):
        raise SkylightError("no diffuse light (diffuse horizontal irradiance or illuminance 0) "
                            "with the sun up: the Perez sky's clearness is undefined there; "
                            "check the data or choose another hour")

    def _check_distribution(self):
        """b < 0 and a luminance >= 0 over the sky (module docstring, domain)."""
        a, b, c, d, e = self.coefficients
        text = (f"sky clearness {self.epsilon:.4g} and brightness {self.delta:.4g} with the sun "
                f"at zenith {self.sun_zenith_deg:.1f} deg")
        if b >= 0.0:
            raise SkylightError(f"{text} give the Perez gradation b = {b:.4g} >= 0, a sky "
                                "without bound at the horizon, outside the model; check the "
                                "data or choose another hour")
        gamma = np.linspace(0.0, min(np.pi, np.radians(self.sun_zenith_deg) + np.pi / 2), 2001)
        gradation_min = min(1.0 + a * np.exp(b), 1.0)
        indicatrix_min = float(np.min(1.0 + c * np.exp(d * gamma) + e * np.cos(gamma) ** 2))
        if min(gradation_min, indicatrix_min) < 0.0:
            raise SkylightError(f"{text} give a negative luminance in part of the sky, outside "
                                "the Perez model; check the data or choose another hour")

    def luminance_from_cosines(self, cos_zenith, cos_to_sun):
        """Luminance [cd/m2]; the factors of cos(zenith) alone are computed on its own shape,
        the rest in place in ``cos_to_sun``'s floating type (float32 stays)."""
        a, b, c, d, e = self.coefficients
        mu = np.asarray(cos_zenith, dtype=np.float64)
        cos_gamma = np.asarray(cos_to_sun)
        dtype = np.result_type(cos_gamma.dtype, np.float32)
        shape = np.broadcast_shapes(mu.shape, cos_gamma.shape)
        up = mu > 0.0
        with np.errstate(divide="ignore", over="ignore"):
            gradation = np.where(up, 1.0 + a * np.exp(b / np.where(up, mu, 1.0)), 0.0)
        gradation *= self._scale
        cg = np.asarray(np.clip(np.broadcast_to(cos_gamma, shape), -1.0, 1.0), dtype=dtype)
        out = np.arccos(cg, out=np.empty_like(cg))
        out *= d
        np.exp(out, out=out)
        out *= c
        cg *= cg
        cg *= e
        out += cg
        out += 1.0
        out *= gradation.astype(dtype, copy=False)
        below = mu < 0.0
        if np.any(below):
            out = np.where(below, self._ground, out).astype(dtype, copy=False)
        return out

    @property
    def diffuse_horizontal_lux(self):
        return self._dv

    @property
    def description(self):
        sun = self.sun_phrase()
        source = ""
        if self.weather:
            source = (f"; {Path(self.weather['file']).name} record {self.weather['record']} "
                      f"({self.weather['interval_start']} to {self.weather['interval_end']})")
        return (f"Perez all-weather sky: clearness {self.epsilon:.3f} (bin "
                f"{self.clearness_bin} of 8), brightness {self.delta:.3f}; sun zenith "
                f"{self.sun_zenith_deg:.2f} deg, azimuth {self.sun_azimuth_deg:.2f} deg; "
                f"DNI {self.direct_normal_irradiance_w_m2:.0f} W/m2, DHI "
                f"{self.diffuse_horizontal_irradiance_w_m2:.0f} W/m2; Dv "
                f"{self.diffuse_horizontal_lux:.0f} lx{sun}{source}")

    @property
    def metadata(self):
        a, b, c, d, e = self.coefficients
        meta = {"sky": "perez" if not self.weather else (f"{self.weather['format'].lower()}:"
                                                         f"{self.weather['file']}"),
                "model": "Perez et al. 1993 all-weather sky, Perez et al. 1990 "
                "luminous efficacy", "input": self.input,
                "direct_normal_irradiance_w_m2": self.direct_normal_irradiance_w_m2,
                "diffuse_horizontal_irradiance_w_m2": self.diffuse_horizontal_irradiance_w_m2,
                "dew_point_c": self.dew_point_c,
                "precipitable_water_cm": self.precipitable_water_cm,
                "precipitable_water_from": ("given" if self.water_given else "dew point"
                                            if self.dew_point_c is not None else "default"),
                "day_of_year": self.day_of_year,
                "sky_clearness": self.epsilon, "sky_brightness": self.delta,
                "clearness_bin": self.clearness_bin,
                "diffuse_efficacy_lm_per_W": self.diffuse_efficacy,
                "direct_efficacy_lm_per_W": self.direct_efficacy,
                "parameters": {"a": a, "b": b, "c": c, "d": d, "e": e},
                "ground_reflectance": self.ground_reflectance,
                "notes": list(self.notes)}
        if self.weather:
            meta["weather"] = dict(self.weather)
        meta.update(self._common_metadata())
        return meta
