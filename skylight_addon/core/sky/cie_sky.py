"""A CIE sky at an absolute level: the pattern of ``cie.py``, a level from ``levels.py``, a ground.

Below the horizon the ground is uniform with luminance rho_g * E_global / pi [cd/m2], E_global the
global horizontal illuminance (sky plus sun) and rho_g the ground reflectance (default 0.2), as
Radiance's gensky ground glow.
"""

import numpy as np

from ..errors import SkylightError
from ..limits import require_non_negative, require_number, require_turbidity
from .cie import check_sun, relative_luminance_cos, sky_type
from .levels import (DEFAULT_TURBIDITY, SUNNY_TYPES, default_zenith_luminance,
                     diffuse_to_zenith_ratio_sr, direct_normal_illuminance)
from .model import SkyModel


class CIESky(SkyModel):
    """One of the 15 CIE general skies (or the traditional overcast sky) at an absolute level.

    Parameters
    ----------
    sky_type_key : int or str
        1..15 or "overcast".
    sun_zenith_deg, sun_azimuth_deg : float or None
        The sun's position [degrees; azimuth clockwise from north]. None for a sky that does
        not depend on the sun (types 1, 3, 5 and the traditional overcast) given its level and
        no sun lamp: its outputs then record no sun position.
    zenith_luminance_cd_m2, diffuse_horizontal_lux : float, optional
        The absolute level: the zenith luminance Lz [cd/m2] or the horizontal diffuse illuminance
        Dv [lx] (not both). Neither: the default of ``levels.default_zenith_luminance``.
    direct_normal_lux : float, optional
        The sun's direct normal illuminance E_n [lx]; 0 removes the sun. None: for the types with
        a visible sun (``levels.SUNNY_TYPES``) the luminous turbidity model, otherwise no sun.
    turbidity : float
        Luminous turbidity T [-] of the default zenith luminance and sun models (default 2.45).
    ground_reflectance : float
        rho_g [-] of the uniform ground (default 0.2).
    day_of_year : int, optional
        For the sun's orbital eccentricity correction.
    """

    ground_is_uniform = True

    def __init__(self, sky_type_key, sun_zenith_deg, sun_azimuth_deg, *,
                 zenith_luminance_cd_m2=None, diffuse_horizontal_lux=None, direct_normal_lux=None,
                 turbidity=DEFAULT_TURBIDITY, ground_reflectance=0.2, day_of_year=None):
        self.kind = sky_type(sky_type_key)
        lz = require_non_negative(zenith_luminance_cd_m2, "the zenith luminance", unit="cd/m2")
        dv = require_non_negative(diffuse_horizontal_lux, "the diffuse horizontal illuminance",
                                  unit="lx")
        en = require_non_negative(direct_normal_lux, "the direct normal illuminance", unit="lx")
        self.has_sun_position = sun_zenith_deg is not None
        if not self.has_sun_position:
            _check_sunless(self.kind, lz, dv, en)
            sun_zenith_deg, sun_azimuth_deg = 0.0, 0.0  # shapes nothing in these skies
        self.sun_zenith_deg = float(sun_zenith_deg)
        self.sun_azimuth_deg = float(np.mod(sun_azimuth_deg, 360.0))
        check_sun(self.kind, self.sun_zenith_deg)
        self.turbidity = require_turbidity(turbidity)
        self.ground_reflectance = require_number(ground_reflectance, "the ground reflectance",
                                                 0.0, 1.0)
        if lz is not None and dv is not None:
            raise SkylightError("give either the zenith luminance or the diffuse horizontal "
                                "illuminance of a CIE sky, not both")
        self._ratio_sr = diffuse_to_zenith_ratio_sr(self.kind, self.sun_zenith_deg)
        if dv is not None:
            self.level_source = "diffuse horizontal illuminance"
            self._lz = dv / self._ratio_sr
        elif lz is not None:
            self.level_source = "zenith luminance"
            self._lz = lz
        else:
            self.level_source = "default zenith luminance (gensky formulas)"
            self._lz = default_zenith_luminance(self.kind, self.sun_zenith_deg, self.turbidity)
        sun_up = self.sun_zenith_deg < 90.0
        if en is not None:
            self._sun_normal_lux = en if sun_up else 0.0
            self.sun_source = "given"
        elif self.kind.number in SUNNY_TYPES and sun_up:
            self._sun_normal_lux = direct_normal_illuminance(
                self.sun_zenith_deg, self.turbidity, day_of_year)
            self.sun_source = "luminous turbidity model"
        else:
            self._sun_normal_lux = 0.0
            self.sun_source = "none"
        self._cos_sun = float(np.cos(np.radians(self.sun_zenith_deg)))
        self._ground = (self.ground_reflectance / np.pi
                        * (self.diffuse_horizontal_lux + self.direct_horizontal_lux))

    def luminance_from_cosines(self, cos_zenith, cos_to_sun):
        cos_zenith = np.asarray(cos_zenith, dtype=np.float64)
        lum = relative_luminance_cos(self.kind, cos_zenith, cos_to_sun, self._cos_sun)
        lum *= self._lz
        below = cos_zenith < 0.0
        if np.any(below):
            lum = np.where(below, self._ground, lum).astype(lum.dtype, copy=False)
        return lum

    @property
    def zenith_luminance_cd_m2(self):
        return float(self._lz)

    @property
    def diffuse_horizontal_lux(self):
        return float(self._lz * self._ratio_sr)

    @property
    def description(self):
        sun = self.sun_phrase()
        where = (f"sun zenith {self.sun_zenith_deg:.2f} deg, azimuth {self.sun_azimuth_deg:.2f} "
                 "deg" if self.has_sun_position else "no sun position (not needed)")
        return (f"{self.kind.label}: {self.kind.name}; {where}; "
                f"Lz {self.zenith_luminance_cd_m2:.0f} cd/m2, "
                f"Dv {self.diffuse_horizontal_lux:.0f} lx{sun}")

    @property
    def metadata(self):
        k = self.kind
        meta = {"sky": k.label, "model": "CIE S 011/E:2003 general sky" if k.number != "overcast"
                else "traditional CIE overcast sky (1 + 2 cos Z) / 3",
                "sky_type": k.number, "name": k.name, "level_source": self.level_source,
                "sun_source": self.sun_source, "turbidity": self.turbidity,
                "ground_reflectance": self.ground_reflectance}
        if k.number != "overcast":
            meta["parameters"] = {"a": k.a, "b": k.b, "c": k.c, "d": k.d, "e": k.e,
                                  "gradation_group": k.gradation_group,
                                  "indicatrix_group": k.indicatrix_group}
        meta.update(self._common_metadata())
        if not self.has_sun_position:
            meta["sun_zenith_deg"] = meta["sun_azimuth_deg"] = None
        return meta


def _check_sunless(kind, lz, dv, en):
    """A CIE sky without a sun position: one that does not depend on the sun, at a given level,
    without a sun lamp; else a SkylightError saying what is missing."""
    if kind.depends_on_sun:
        raise SkylightError(f"{kind.label} depends on the sun's position: give --site and --time, "
                            f"or the sun as {kind.label},sun=ALT,AZ")
    if lz is None and dv is None:
        raise SkylightError(f"{kind.label} without a site and time needs its level (--dv LUX or "
                            "--lz CD_M2): its default level depends on the sun's altitude")
    if en:
        raise SkylightError(f"a sun of {en:g} lx needs its position: add sun=ALT,AZ to the sky, "
                            "or give --site and --time")
