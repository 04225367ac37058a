"""Absolute levels of the CIE skies: zenith luminance, diffuse horizontal illuminance, the sun.

A CIE sky is scaled by whichever the user has: its zenith luminance Lz [cd/m2], or its horizontal
diffuse illuminance Dv [lx], related by the exact (numerical) integral Dv = Lz * I, with
I = integral of (L / Lz) cos Z d omega over the sky hemisphere [sr] (``integrate.py``).

When the user gives neither, skylight uses Radiance gensky's zenith luminance formulas [1, 2]
(the formula's lux, as published; no 179/203 factor) for the sky's category:

* overcast category (CIE types 1-5 and the traditional overcast sky):
  Lz = 8.6 sin(h) + 0.123 [kcd/m2], h the sun's altitude;
* clear category (types 11-15): Lz = (1.376 T - 1.81) tan(h) + 0.38 [kcd/m2] (Karayel et al. [3]),
  T the luminous turbidity (default 2.45, gensky's default); tan(h) is held at its value for
  70 degrees above that altitude, where the formula grows without bound;
* intermediate category (types 6-10): the mean of the two, as gensky's intermediate sky.

The skies with a visible sun, and so a Sun lamp, are the types whose standard name has a
circumsolar region or a corona and the clear skies: 7, 8, 10, 11, 12, 13, 14, 15 (types 1-6 and 9
are overcast, "slightly brightened towards the sun" or "with the obscured sun"). A given direct
normal illuminance overrides this choice (0 removes the sun). Its default, for every sunny type,
follows the
luminous turbidity model [3, 4]: E_n = E_0 eps exp(-a_v T m) [lx], with the luminous solar constant
E_0 = 133 800 lx [5], the orbital eccentricity correction eps = 1 + 0.033 cos(2 pi J / 365) [6]
(J the day of the year), the relative optical air mass m of Kasten and Young [7] and the luminous
extinction coefficient a_v = 1 / (9.9 + 0.043 m) [4].

References
----------
.. [1] G. Ward Larson, R. Shakespeare, "Rendering with Radiance", Morgan Kaufmann, 1998 (gensky).
.. [2] Radiance source, src/gen/gensky.c (zenith brightness formulas).
.. [3] M. Karayel, M. Navvab, E. Ne'eman, S. Selkowitz, "Zenith luminance and sky luminance
   distributions for daylighting calculations", Energy and Buildings 6, 283-291, 1984.
.. [4] M. Navvab, M. Karayel, E. Ne'eman, S. Selkowitz, "Analysis of atmospheric turbidity for
   daylight calculations", Energy and Buildings 6, 293-303, 1984; CIE S 017 (International
   Lighting Vocabulary), 17-21-106 "luminous extinction coefficient" and 17-29-108 "luminous
   turbidity factor".
.. [5] S. Darula, R. Kittler, C. A. Gueymard, "Reference luminous solar constant and solar
   luminance for illuminance calculations", Solar Energy 79, 559-565, 2005.
.. [6] J. A. Duffie, W. A. Beckman, "Solar Engineering of Thermal Processes", Wiley, eq. 1.4.1.
.. [7] F. Kasten, A. T. Young, "Revised optical air mass tables and approximation formula",
   Applied Optics 28, 4735-4738, 1989.
"""

import numpy as np

from ..errors import SkylightError
from ..limits import require_turbidity
from .cie import relative_luminance_cos, sky_type
from .integrate import hemisphere_illuminance

#: Luminous solar constant [lx] (Darula, Kittler and Gueymard 2005).
LUMINOUS_SOLAR_CONSTANT_LUX = 133800.0
#: gensky's default luminous turbidity [-].
DEFAULT_TURBIDITY = 2.45
#: Sun altitude above which the clear-sky zenith formula's tan(h) is held constant [degrees].
CLEAR_ZENITH_ALTITUDE_CAP_DEG = 70.0

#: Which default zenith-luminance formula each CIE type uses.
CATEGORY = {**{n: "overcast" for n in (1, 2, 3, 4, 5)},
            **{n: "intermediate" for n in (6, 7, 8, 9, 10)},
            **{n: "clear" for n in (11, 12, 13, 14, 15)},
            "overcast": "overcast"}

#: CIE types with a visible sun (a Sun lamp): those whose standard name has a circumsolar region
#: or a corona, and the clear skies. Types 1-6 and 9 (overcast, "slight brightening", "obscured
#: sun") have none.
SUNNY_TYPES = frozenset((7, 8, 10, 11, 12, 13, 14, 15))


def diffuse_to_zenith_ratio_sr(sky_type_key, sun_zenith_deg):
    """Dv / Lz [sr]: the integral of L/Lz cos Z over the sky hemisphere.

    Parameters
    ----------
    sky_type_key : int or str
        CIE type 1..15 or "overcast" (`sky_type`).
    sun_zenith_deg : float
        The sun's zenith angle [deg].

    Returns
    -------
    float
        Dv / Lz [sr]: pi for the uniform sky (type 5), 7 pi / 9 for the traditional overcast sky.

    Raises
    ------
    SkylightError
        For an unknown sky type.

    Examples
    --------
    >>> import math
    >>> round(diffuse_to_zenith_ratio_sr(5, 30.0) / math.pi, 6)
    1.0
    >>> round(diffuse_to_zenith_ratio_sr("overcast", 30.0) / (7 * math.pi / 9), 6)
    1.0
    """
    kind = sky_type(sky_type_key)
    mu_s = float(np.cos(np.radians(sun_zenith_deg)))
    return hemisphere_illuminance(
        lambda cos_z, cos_chi: relative_luminance_cos(kind, cos_z, cos_chi, mu_s), mu_s)


def default_zenith_luminance(sky_type_key, sun_zenith_deg, turbidity=DEFAULT_TURBIDITY):
    """Default zenith luminance [cd/m2] of a CIE sky by gensky's formulas (module docstring).

    Parameters
    ----------
    sky_type_key : int or str
        CIE type 1..15 or "overcast"; its category (overcast, intermediate, clear) picks a formula.
    sun_zenith_deg : float
        The sun's zenith angle [deg].
    turbidity : float
        Luminous turbidity T [-] of the clear-sky formula.

    Returns
    -------
    float
        Lz [cd/m2].

    Raises
    ------
    SkylightError
        With the sun at or below the horizon, where the formulas give no daylight, and where the
        clear-sky formula gives none (turbidity under 1.32 with a high sun): the user then gives Dv
        or Lz explicitly.

    References
    ----------
    .. [1] Radiance source, src/gen/gensky.c (zenith brightness formulas).
    .. [2] M. Karayel et al., Energy and Buildings 6, 283-291, 1984.

    Examples
    --------
    An overcast sky with the sun 30 deg up: 8.6 sin(30 deg) + 0.123 = 4.423 kcd/m2.

    >>> round(float(default_zenith_luminance(1, 60.0)))
    4423
    """
    kind = sky_type(sky_type_key)
    altitude = np.radians(90.0 - float(sun_zenith_deg))
    if altitude <= 0.0:
        raise SkylightError(
            f"the sun is {np.degrees(-altitude):.2f} deg below the horizon, where skylight has no "
            f"default level for {kind.label}; give the diffuse horizontal illuminance (--dv LUX) "
            "or the zenith luminance (--lz CD_M2)")
    overcast_kcd = 8.6 * np.sin(altitude) + 0.123
    capped = min(altitude, np.radians(CLEAR_ZENITH_ALTITUDE_CAP_DEG))
    clear_kcd = (1.376 * turbidity - 1.81) * np.tan(capped) + 0.38
    category = CATEGORY[kind.number]
    kcd = {"overcast": overcast_kcd, "clear": clear_kcd,
           "intermediate": 0.5 * (overcast_kcd + clear_kcd)}[category]
    if not kcd > 0.0:
        raise SkylightError(
            f"the default zenith luminance of {kind.label} is {1000.0 * kcd:.0f} cd/m2 at "
            f"turbidity {turbidity:g} and sun altitude {np.degrees(altitude):.1f} deg (the "
            "formula needs a turbidity above 1.32 there); give a larger turbidity, the diffuse "
            "horizontal illuminance (--dv LUX) or the zenith luminance (--lz CD_M2)")
    return 1000.0 * kcd


def relative_air_mass(sun_zenith_deg):
    """Relative optical air mass [-] by Kasten and Young's formula [1]_.

    Parameters
    ----------
    sun_zenith_deg : float
        The sun's zenith angle [deg], under 90.

    Returns
    -------
    float
        m [-], 1 / (cos z + 0.50572 (96.07995 - z)^-1.6364).

    References
    ----------
    .. [1] F. Kasten, A. T. Young, "Revised optical air mass tables and approximation formula",
       Applied Optics 28, 4735-4738, 1989.

    Examples
    --------
    At 60 deg the formula gives 1.9943, just under the plane atmosphere's sec 60 deg = 2:

    >>> round(float(relative_air_mass(60.0)), 4)
    1.9943
    """
    z = float(sun_zenith_deg)
    return 1.0 / (np.cos(np.radians(z)) + 0.50572 * (96.07995 - z) ** -1.6364)


def direct_normal_illuminance(sun_zenith_deg, turbidity=DEFAULT_TURBIDITY, day_of_year=None):
    """Direct normal illuminance of the sun [lx] by the luminous turbidity model (module docstring).

    Parameters
    ----------
    sun_zenith_deg : float
        The sun's zenith angle [deg]; at or above 90 the result is 0.
    turbidity : float
        Luminous turbidity T [-], positive (clear skies are about 2-6).
    day_of_year : None or int
        1..366 adds the orbital eccentricity correction; None uses the mean distance.

    Returns
    -------
    float
        E_n = E_0 eps exp(-a_v T m) [lx].

    Raises
    ------
    SkylightError
        For a turbidity that is not positive (with the sun up).

    References
    ----------
    .. [1] M. Navvab et al., "Analysis of atmospheric turbidity for daylight calculations", Energy
       and Buildings 6, 293-303, 1984.
    .. [2] S. Darula, R. Kittler, C. A. Gueymard, Solar Energy 79, 559-565, 2005 (E_0 = 133 800 lx).
    """
    if float(sun_zenith_deg) >= 90.0:
        return 0.0
    turbidity = require_turbidity(turbidity)
    m = relative_air_mass(sun_zenith_deg)
    extinction = 1.0 / (9.9 + 0.043 * m)
    eccentricity = (1.0 if day_of_year is None
                    else 1.0 + 0.033 * np.cos(2.0 * np.pi * day_of_year / 365.0))
    return float(LUMINOUS_SOLAR_CONSTANT_LUX * eccentricity * np.exp(-extinction * turbidity * m))
