"""The interface every sky model offers (CIE general skies, gensky-compatible skies).

A model is a luminance distribution over the whole sphere of directions (the sky above the
horizon, the ground below it, no sun disk) that depends only on a direction's zenith angle and
its angle to the sun, plus an optional sun lamp. ``texture.py`` and ``lighting.py`` use only
this interface.
"""

import numpy as np

from ..constants import K_LM_PER_W, SUN_ANGULAR_DIAMETER_DEG
from ..equirect import direction_from_angles
from ..world import SunLamp
from .integrate import hemisphere_illuminance


#: Keys of every sky's metadata that sky outputs report (units in the names).
SUMMARY_KEYS = (
    "sun_zenith_deg",
    "sun_azimuth_deg",
    "zenith_luminance_cd_m2",
    "diffuse_horizontal_lux",
    "direct_normal_lux",
    "global_horizontal_lux",
    "ground_luminance_cd_m2",
)


def summary_levels(metadata):
    """The ``SUMMARY_KEYS`` of a sky's metadata as floats.

    Parameters
    ----------
    metadata : dict
        A sky's ``metadata`` (units in the keys' names).

    Returns
    -------
    dict
        Each of ``SUMMARY_KEYS`` with a float, or None where the sky has none (no sun position for
        a sky that does not need one).
    """
    return {key: None if metadata.get(key) is None else float(metadata[key])
            for key in SUMMARY_KEYS}


class SkyModel:
    """Base class: subclasses set the attributes below and implement ``luminance_from_cosines``.

    Attributes
    ----------
    sun_zenith_deg, sun_azimuth_deg : float
        The sun's position that shapes the pattern [degrees, azimuth clockwise from north].
    ground_is_uniform : bool
        True when the luminance below the horizon is the constant ``ground_luminance_cd_m2``
        (then the horizon is a step, which the texture generator integrates exactly).
    """

    sun_zenith_deg = 0.0
    sun_azimuth_deg = 0.0
    ground_is_uniform = True
    _sun_normal_lux = 0.0
    _sun_diameter_deg = SUN_ANGULAR_DIAMETER_DEG

    # -- to be provided by subclasses -------------------------------------------------------
    def luminance_from_cosines(self, cos_zenith, cos_to_sun):
        """Luminance [cd/m2] from cos(zenith angle) and cos(angle to the sun); broadcasting."""
        raise NotImplementedError

    @property
    def description(self):
        """One readable line naming the sky, its sun and its level."""
        raise NotImplementedError

    @property
    def metadata(self):
        """What made this sky (spec, parameters, levels, K) as a JSON-friendly dict."""
        raise NotImplementedError

    # -- shared ------------------------------------------------------------------------------
    @property
    def sun_direction(self):
        """Unit vector toward the sun in world axes (+X east, +Y north, +Z up), shape (3,)."""
        return direction_from_angles(self.sun_zenith_deg, self.sun_azimuth_deg)

    def luminance_cd_m2(self, directions):
        """Luminance [cd/m2] seen along world directions (..., 3), not necessarily unit: sky and
        ground, without the sun's disk."""
        d = np.asarray(directions, dtype=np.float64)
        d = d / np.linalg.norm(d, axis=-1, keepdims=True)
        return self.luminance_from_cosines(d[..., 2], d @ self.sun_direction)

    @property
    def sun(self):
        """The sun as a ``SunLamp`` (normal illuminance [lx]), or None for a sky without a sun."""
        if self._sun_normal_lux <= 0.0:
            return None
        return SunLamp("sun", self.sun_direction, float(self._sun_normal_lux),
                       angular_diameter_deg=self._sun_diameter_deg)

    @property
    def direct_normal_lux(self):
        """Direct normal illuminance of the sun [lx] (0 without a sun lamp)."""
        return float(self._sun_normal_lux)

    @property
    def direct_horizontal_lux(self):
        """Illuminance of the sun on a horizontal plane [lx]."""
        return self.direct_normal_lux * max(0.0, float(np.cos(np.radians(self.sun_zenith_deg))))

    @property
    def diffuse_horizontal_lux(self):
        """Horizontal illuminance from the sky hemisphere, sun excluded [lx] (exact integral)."""
        cached = getattr(self, "_dv_cache", None)
        if cached is None:
            cached = hemisphere_illuminance(self.luminance_from_cosines,
                                            float(np.cos(np.radians(self.sun_zenith_deg))))
            self._dv_cache = cached
        return cached

    @property
    def zenith_luminance_cd_m2(self):
        """Luminance at the zenith [cd/m2]."""
        return float(self.luminance_cd_m2(np.array([0.0, 0.0, 1.0])))

    @property
    def ground_luminance_cd_m2(self):
        """Luminance of the ground below the horizon [cd/m2] (nominal where not uniform): the
        ``_ground`` a subclass sets, unless it overrides this."""
        return float(self._ground)

    def sun_phrase(self):
        """The sun's part of ``description``.

        Returns
        -------
        str
            ``", sun N lx normal"`` with the direct normal illuminance [lx], or
            ``", no sun lamp"`` for a sky without a sun.
        """
        return (f", sun {self.direct_normal_lux:.0f} lx normal" if self.sun is not None
                else ", no sun lamp")

    def _common_metadata(self):
        return {
            "sun_zenith_deg": float(self.sun_zenith_deg),
            "sun_azimuth_deg": float(self.sun_azimuth_deg),
            "zenith_luminance_cd_m2": self.zenith_luminance_cd_m2,
            "diffuse_horizontal_lux": self.diffuse_horizontal_lux,
            "direct_normal_lux": self.direct_normal_lux,
            "global_horizontal_lux": self.diffuse_horizontal_lux + self.direct_horizontal_lux,
            "ground_luminance_cd_m2": float(self.ground_luminance_cd_m2),
            "K_lm_per_W": K_LM_PER_W,
        }
