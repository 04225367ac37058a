"""Relative luminance of the 15 CIE general skies and of the traditional CIE overcast sky.

The CIE general sky (CIE S 011/E:2003, ISO 15469:2004) gives the luminance of a sky element at
zenith angle Z and angular distance chi from the sun, relative to the zenith luminance Lz, as

    L / Lz = f(chi) phi(Z) / (f(Zs) phi(0)),

with the gradation function phi(Z) = 1 + a exp(b / cos Z) (phi(pi/2) = 1) and the scattering
indicatrix f(chi) = 1 + c (exp(d chi) - exp(d pi / 2)) + e cos^2 chi. Six gradation groups (a, b)
and six indicatrix groups (c, d, e) combine into the 15 standard types. The traditional CIE
overcast sky (Moon and Spencer 1942, adopted by the CIE in 1955) is
L / Lz = (1 + 2 cos Z) / 3.

Domain: zenith angles 0..90 degrees (the sky hemisphere); below the horizon the relative
luminance is NaN (the ground is handled by the sky models). Sun-dependent types need the sun above
the horizon (sun zenith <= 90 degrees); types 1, 3, 5 and the overcast sky do not depend on it.

References
----------
.. [1] CIE S 011/E:2003 (ISO 15469:2004), "Spatial distribution of daylight - CIE standard general
   sky", Commission Internationale de l'Eclairage, Vienna, 2003.
.. [2] R. Kittler, S. Darula, R. Perez, "A set of standard skies characterizing daylight conditions
   for computer and energy conscious design", US-Slovak grant project report, 1998.
.. [3] P. Moon, D. E. Spencer, "Illumination from a non-uniform sky", Illuminating Engineering 37,
   707-726, 1942.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import SkylightError


@dataclass(frozen=True)
class SkyType:
    """One standard sky: its number, parameters and name (CIE S 011/E:2003, table 1)."""

    #: 1..15, or "overcast" for the traditional CIE overcast sky.
    number: object
    #: Gradation group (I..VI) and indicatrix group (1..6) as the standard numbers them.
    gradation_group: str
    indicatrix_group: int
    a: float
    b: float
    c: float
    d: float
    e: float
    name: str

    @property
    def depends_on_sun(self):
        """True when the luminance pattern depends on the sun's position (c or e non-zero)."""
        return self.c != 0.0 or self.e != 0.0

    @property
    def label(self):
        """The spec that names this sky, e.g. ``cie:12`` or ``cie:overcast``."""
        return f"cie:{self.number}"


_GRADATION = {"I": (4.0, -0.70), "II": (1.1, -0.8), "III": (0.0, -1.0),
              "IV": (-1.0, -0.55), "V": (-1.0, -0.32), "VI": (-1.0, -0.15)}
_INDICATRIX = {1: (0.0, -1.0, 0.0), 2: (2.0, -1.5, 0.15), 3: (5.0, -2.5, 0.30),
               4: (10.0, -3.0, 0.45), 5: (16.0, -3.0, 0.30), 6: (24.0, -2.8, 0.15)}
_TABLE = (
    (1, "I", 1, "CIE standard overcast sky, steep luminance gradation towards the zenith, "
                "azimuthal uniformity"),
    (2, "I", 2, "Overcast, with steep luminance gradation and slight brightening towards the sun"),
    (3, "II", 1, "Overcast, moderately graded with azimuthal uniformity"),
    (4, "II", 2, "Overcast, moderately graded and slight brightening towards the sun"),
    (5, "III", 1, "Sky of uniform luminance"),
    (6, "III", 2, "Partly cloudy sky, no gradation towards the zenith, slight brightening "
                  "towards the sun"),
    (7, "III", 3, "Partly cloudy sky, no gradation towards the zenith, brighter circumsolar "
                  "region"),
    (8, "III", 4, "Partly cloudy sky, no gradation towards the zenith, distinct solar corona"),
    (9, "IV", 2, "Partly cloudy, with the obscured sun"),
    (10, "IV", 3, "Partly cloudy, with brighter circumsolar region"),
    (11, "IV", 4, "White-blue sky with distinct solar corona"),
    (12, "V", 4, "CIE standard clear sky, low luminance turbidity"),
    (13, "V", 5, "CIE standard clear sky, polluted atmosphere"),
    (14, "VI", 5, "Cloudless turbid sky with broad solar corona"),
    (15, "VI", 6, "White-blue turbid sky with broad solar corona"),
)

#: The 15 CIE general skies by number, and the traditional overcast sky under "overcast".
SKY_TYPES = {
    number: SkyType(number, grad, ind, *_GRADATION[grad], *_INDICATRIX[ind], name)
    for number, grad, ind, name in _TABLE
}
SKY_TYPES["overcast"] = SkyType(
    "overcast", "-", 0, np.nan, np.nan, 0.0, np.nan, 0.0,
    "Traditional CIE overcast sky (Moon and Spencer), L/Lz = (1 + 2 cos Z) / 3")


def sky_type(key):
    """The standard sky of a number 1..15 or of "overcast".

    Parameters
    ----------
    key : int, str or SkyType
        1..15 (an int or a digit string), "overcast" (any case), or a ``SkyType`` (returned as is).

    Returns
    -------
    SkyType
        The sky's gradation and indicatrix parameters (CIE S 011/E:2003, table 1 [1]_).

    Raises
    ------
    SkylightError
        For any other key.

    References
    ----------
    .. [1] CIE S 011/E:2003 (ISO 15469:2004), "Spatial distribution of daylight - CIE standard
       general sky".

    Examples
    --------
    The CIE standard clear sky is type 12, gradation group V and indicatrix group 4:

    >>> kind = sky_type("12")
    >>> kind.gradation_group, kind.indicatrix_group, kind.a, kind.b
    ('V', 4, -1.0, -0.32)
    """
    if isinstance(key, SkyType):
        return key
    text = str(key).strip().lower()
    if text == "overcast":
        return SKY_TYPES["overcast"]
    try:
        number = int(text)
    except ValueError:
        number = None
    if number not in SKY_TYPES:
        raise SkylightError(
            f"unknown CIE sky type {key!r}; use 1..15 (CIE S 011/E:2003 general skies) "
            "or 'overcast' (traditional CIE overcast sky)")
    return SKY_TYPES[number]


def gradation(cos_zenith, a, b):
    """Gradation function phi(Z) = 1 + a exp(b / cos Z) of the CIE general sky [-].

    Parameters
    ----------
    cos_zenith : float or array_like
        Cosine of the sky element's zenith angle Z [-], 0..1 (0 at the horizon).
    a, b : float
        The gradation group's parameters (CIE S 011/E:2003, table 1 [1]_).

    Returns
    -------
    ndarray
        phi(Z) [-]; 1 at the horizon (cos Z = 0), where exp(b / cos Z) tends to 0 for b < 0.

    References
    ----------
    .. [1] CIE S 011/E:2003 (ISO 15469:2004), "Spatial distribution of daylight - CIE standard
       general sky".

    Examples
    --------
    Group I (a = 4, b = -0.7) at the zenith is 1 + 4 exp(-0.7):

    >>> round(float(gradation(1.0, 4.0, -0.7)), 4)
    2.9863
    """
    cos_zenith = np.asarray(cos_zenith, dtype=np.float64)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        term = np.where(cos_zenith > 0.0, np.exp(b / np.where(cos_zenith > 0.0, cos_zenith, 1.0)),
                        0.0)
    return 1.0 + a * term


def indicatrix(chi_rad, c, d, e):
    """Scattering indicatrix f(chi) = 1 + c (exp(d chi) - exp(d pi/2)) + e cos^2 chi [-].

    Parameters
    ----------
    chi_rad : float or array_like
        Angular distance of the sky element from the sun [rad], 0..pi.
    c, d, e : float
        The indicatrix group's parameters (CIE S 011/E:2003, table 1 [1]_).

    Returns
    -------
    ndarray
        f(chi) [-]; 1 at chi = pi/2 whatever c and d (the cos^2 term vanishes there too).

    References
    ----------
    .. [1] CIE S 011/E:2003 (ISO 15469:2004), "Spatial distribution of daylight - CIE standard
       general sky".

    Examples
    --------
    >>> import math
    >>> round(float(indicatrix(math.pi / 2, 10.0, -3.0, 0.45)), 6)
    1.0
    """
    chi_rad = np.asarray(chi_rad, dtype=np.float64)
    cos_chi = np.cos(chi_rad)
    return 1.0 + c * (np.exp(d * chi_rad) - np.exp(d * np.pi / 2.0)) + e * cos_chi * cos_chi


def _indicatrix_from_cos(cos_chi, c, d, e):
    """f(chi) from cos chi, in place on a new array of cos_chi's floating type (the texture's
    inner loop: no cosine of the arc cosine, no temporaries)."""
    cc = np.clip(cos_chi, -1.0, 1.0)
    out = np.arccos(cc, out=np.empty_like(cc))
    out *= d
    np.exp(out, out=out)
    out *= c
    out += 1.0 - c * np.exp(d * np.pi / 2.0)
    cc *= cc
    cc *= e
    out += cc
    return out


def relative_luminance_cos(kind, cos_zenith, cos_to_sun, cos_sun_zenith):
    """L / Lz of a CIE sky from the cosines of the zenith, sun-distance and sun-zenith angles.

    The fast core used by the models and the texture generator: the inputs broadcast, the factors
    of the zenith angle alone are computed on ``cos_zenith``'s shape, the sun is not checked (see
    `check_sun`).

    Parameters
    ----------
    kind : SkyType
        The sky (`sky_type`).
    cos_zenith : float or array_like
        Cosine of the sky element's zenith angle [-]; negative below the horizon.
    cos_to_sun : float or array_like
        Cosine of the angle between the sky element and the sun [-].
    cos_sun_zenith : float or array_like
        Cosine of the sun's zenith angle [-].

    Returns
    -------
    ndarray
        L / Lz [-] of the broadcast shape, with the floating type of ``cos_to_sun`` (float32 kept);
        NaN below the horizon.

    References
    ----------
    .. [1] CIE S 011/E:2003 (ISO 15469:2004), "Spatial distribution of daylight - CIE standard
       general sky".
    """
    cos_zenith = np.asarray(cos_zenith, dtype=np.float64)
    cos_to_sun = np.asarray(cos_to_sun)
    dtype = np.result_type(cos_to_sun.dtype, np.float32)
    shape = np.broadcast_shapes(cos_zenith.shape, cos_to_sun.shape)
    if kind.number == "overcast":
        row = (1.0 + 2.0 * cos_zenith) / 3.0
    else:
        row = gradation(cos_zenith, kind.a, kind.b) / gradation(1.0, kind.a, kind.b)
    if kind.depends_on_sun:
        sun_chi = np.arccos(np.clip(cos_sun_zenith, -1.0, 1.0))
        rel = _indicatrix_from_cos(np.broadcast_to(cos_to_sun, shape).astype(dtype, copy=False),
                                   kind.c, kind.d, kind.e)
        rel *= row / indicatrix(sun_chi, kind.c, kind.d, kind.e)
    else:
        rel = np.broadcast_to(row, shape).astype(dtype)
    below = cos_zenith < 0.0
    if np.any(below):
        rel = np.where(below, np.nan, rel).astype(dtype, copy=False)
    return rel


def check_sun(kind, sun_zenith_deg):
    """Refuse a sun-dependent CIE sky with the sun below the horizon.

    Parameters
    ----------
    kind : SkyType
        The sky (`sky_type`); types 1, 3, 5 and "overcast" do not depend on the sun.
    sun_zenith_deg : float or array_like
        The sun's zenith angle(s) [deg].

    Raises
    ------
    SkylightError
        When ``kind`` depends on the sun and any zenith angle exceeds 90 deg.
    """
    if kind.depends_on_sun and np.any(np.asarray(sun_zenith_deg) > 90.0):
        raise SkylightError(
            f"CIE sky {kind.number} depends on the sun's position and is undefined with the sun "
            f"below the horizon (sun zenith {np.max(sun_zenith_deg):.2f} deg > 90); choose a time "
            "with the sun up, or a sky that does not depend on the sun (cie:1, cie:3, cie:5, "
            "cie:overcast)")


def relative_luminance(sky_type_key, zenith, azimuth, sun_zenith, sun_azimuth):
    """Luminance relative to the zenith, L / Lz [-], of a CIE sky (numpy-vectorised, broadcasting).

    Parameters
    ----------
    sky_type_key : int or str
        1..15 (CIE S 011/E:2003 general skies) or "overcast" (the traditional CIE overcast sky).
    zenith, azimuth : array_like
        The sky element's zenith angle and azimuth (clockwise from north) [degrees].
    sun_zenith, sun_azimuth : array_like
        The sun's zenith angle and azimuth [degrees].

    Returns
    -------
    numpy.ndarray
        L / Lz, 1 at the zenith; NaN for elements below the horizon (zenith > 90 degrees).

    Raises
    ------
    SkylightError
        For an unknown type, or a sun-dependent type with the sun below the horizon.

    References
    ----------
    .. [1] CIE S 011/E:2003 (ISO 15469:2004), "Spatial distribution of daylight - CIE standard
       general sky".
    .. [2] P. Moon, D. E. Spencer, "Illumination from a non-uniform sky", Illuminating
       Engineering 37, 707-726, 1942.

    Examples
    --------
    The traditional overcast sky at the horizon is a third of its zenith, (1 + 2 cos 90) / 3 [2]_;
    the CIE standard overcast sky (type 1) is 1 / (1 + 4 exp(-0.7)) there [1]_:

    >>> round(float(relative_luminance("overcast", 90.0, 0.0, 30.0, 180.0)), 4)
    0.3333
    >>> round(float(relative_luminance(1, 90.0, 0.0, 30.0, 180.0)), 4)
    0.3349
    """
    kind = sky_type(sky_type_key)
    check_sun(kind, sun_zenith)
    z = np.radians(np.asarray(zenith, dtype=np.float64))
    zs = np.radians(np.asarray(sun_zenith, dtype=np.float64))
    daz = np.radians(np.asarray(azimuth, dtype=np.float64)
                     - np.asarray(sun_azimuth, dtype=np.float64))
    cos_z, cos_zs = np.cos(z), np.cos(zs)
    cos_to_sun = cos_z * cos_zs + np.sin(z) * np.sin(zs) * np.cos(daz)
    cos_z = np.where(np.abs(z - np.pi / 2.0) < 1e-12, 0.0, cos_z)
    return relative_luminance_cos(kind, cos_z, cos_to_sun, cos_zs)
