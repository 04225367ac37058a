"""The sky patterns a photographed sky is compared with: relative luminance L / Lz [-].

Candidates, by label:

* ``cie:1`` .. ``cie:15``: the CIE general skies (CIE S 011/E:2003, ISO 15469:2004 [1]),
  ``core.sky.cie``;
* ``cie:overcast``: the traditional CIE overcast sky (Moon and Spencer), (1 + 2 cos Z) / 3;
* ``intermediate``: the intermediate sky of Radiance's gensky ``+i``/``-i`` (skybright.cal [2],
  after Matsuura [3]), which is none of the fifteen: without it a gensky intermediate sky would
  have no type of its own to be recognised as.

Each pattern is a function of cos Z (zenith angle of the element), cos chi (angle to the sun) and
the sun's zenith angle, normalised to 1 at the zenith; the level (Lz) is fitted separately.

References
----------
.. [1] CIE S 011/E:2003 (ISO 15469:2004), "Spatial distribution of daylight - CIE standard
   general sky", CIE, Vienna, 2003.
.. [2] G. J. Ward, Radiance ``lib/skybright.cal`` and ``src/gen/gensky.c``.
.. [3] K. Matsuura, "Luminance distributions of various reference skies", CIE Technical Report
   of TC 3-09, 1987.
"""

from dataclasses import dataclass

import numpy as np

from ..sky.cie import SKY_TYPES, relative_luminance_cos


@dataclass(frozen=True)
class Candidate:
    """One sky pattern: its label, name, whether it depends on the sun, and the CIE type."""

    label: str
    name: str
    depends_on_sun: bool
    cie_type: object = None

    def relative(self, cos_zenith, cos_to_sun, sun_zenith_deg):
        """L / Lz [-] at the given cosines (broadcasting), the sun at ``sun_zenith_deg``."""
        mu_s = float(np.cos(np.radians(sun_zenith_deg)))
        cos_zenith = np.clip(np.asarray(cos_zenith, dtype=np.float64), 0.0, 1.0)
        cos_to_sun = np.asarray(cos_to_sun, dtype=np.float64)
        if self.cie_type is not None:
            return np.asarray(relative_luminance_cos(self.cie_type, cos_zenith, cos_to_sun, mu_s),
                              dtype=np.float64)
        return intermediate_relative(cos_zenith, cos_to_sun, sun_zenith_deg)


def _intermediate(eta, gamma, zt):
    """gensky's intermediate sky function (skybright.cal) of the zenith angle eta, the angle to
    the sun gamma and the sun's zenith angle zt [rad], up to a constant factor."""
    grad = (1.35 * np.sin(5.631 - 3.59 * eta) + 3.12) * np.sin(4.396 - 2.6 * zt) + 6.37 - eta
    return grad * np.exp(-0.563 * gamma * ((2.629 - eta) * (1.562 - zt) + 0.812))


def intermediate_relative(cos_zenith, cos_to_sun, sun_zenith_deg):
    """L / Lz [-] of gensky's intermediate sky (module docstring).

    The sun's zenith angle is held at 3 degrees or more, as gensky holds the sun at 87 degrees
    altitude at most.

    Parameters
    ----------
    cos_zenith : float or array_like
        Cosine of the element's zenith angle [-].
    cos_to_sun : float or array_like
        Cosine of the element's angle to the sun [-].
    sun_zenith_deg : float
        The sun's zenith angle [deg].

    Returns
    -------
    ndarray
        L / Lz [-], 1 at the zenith.

    References
    ----------
    .. [1] G. J. Ward, Radiance ``lib/skybright.cal`` (the intermediate sky function).
    .. [2] K. Matsuura, "Luminance distributions of various reference skies", CIE TC 3-09, 1987.
    """
    zt = np.radians(max(float(sun_zenith_deg), 3.0))
    eta = np.arccos(np.clip(cos_zenith, -1.0, 1.0))
    gamma = np.arccos(np.clip(cos_to_sun, -1.0, 1.0))
    return _intermediate(eta, gamma, zt) / _intermediate(0.0, zt, zt)


def _cie(key):
    kind = SKY_TYPES[key]
    return Candidate(kind.label, kind.name, kind.depends_on_sun, kind)


#: Every candidate, CIE types 1..15 first, then the traditional overcast and the intermediate.
CANDIDATES = tuple([_cie(n) for n in range(1, 16)] + [_cie("overcast")] + [
    Candidate("intermediate", "Intermediate sky of Radiance gensky +i (Matsuura), not a CIE "
              "general sky", True)])


def candidate(label):
    """The candidate pattern of a label, or None.

    Parameters
    ----------
    label : str
        ``cie:1`` .. ``cie:15``, ``cie:overcast`` or ``intermediate``.

    Returns
    -------
    Candidate or None
        The pattern, or None for an unknown label.

    Examples
    --------
    >>> candidate("cie:12").name
    'CIE standard clear sky, low luminance turbidity'
    >>> candidate("cie:16") is None
    True
    """
    for c in CANDIDATES:
        if c.label == str(label):
            return c
    return None
