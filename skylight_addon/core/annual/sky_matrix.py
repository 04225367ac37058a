"""The sky of every hour of a weather file as Reinhart patch values, as Radiance's gendaymtx
makes it from the Perez all-weather model [1, 2, 3].

For each record with diffuse light (diffuse horizontal irradiance above 1e-4 W/m2; the others
are dark):

1. the sun at skylight's SPA position (``core.solar``) for the middle of the record's interval
   (``WeatherData.sun_instant``, where epw2wea puts a record's time), or at its stamp
   (``sun_at="stamp"``, for a file whose irradiances close there:
   ``core.weather.sky_options``); for the sky's pattern its zenith angle is held within
   3..90 degrees, as gendaymtx holds it;
2. Perez's clearness eps and brightness Delta of the direct normal and diffuse horizontal
   irradiance (``core.sky.perez``), within gendaymtx's limits (eps at most 11.9, Delta at
   least 0.01), the bin of eps, and the luminous efficacies with gendaymtx's precipitable water
   (a dew point of 11 deg C: 2 cm; ``water_cm`` another, or None for each record's own from its
   dew point) giving the diffuse horizontal illuminance Dv and the direct normal illuminance
   Ev;
3. the Perez 1993 relative luminance at the centre of every sky patch (negative values 0),
   scaled so that the patches' sum of L cos(zenith) Omega is Dv;
4. the ground (patch 0): rho_g (Dv + Ev sin(altitude)) / pi, rho_g = 0.2 by default;
5. the sun apart: its direction and Ev. The 2-phase method smears it into the four patches
   nearest to it, weighted 1 / (1.002 - cos(angle to the patch centre)), each getting its
   share of Ev over its solid angle as radiance (``smeared_sun``: gendaymtx -d).

Values are radiance divided by nothing more than K: L / K [W/(sr m2)], the unit of a sky
texel (DESIGN.md), so a daylight coefficient in lux per unit texel value times a patch value is
lux. gendaymtx writes the same numbers times its sky colour (0.96, 1.004, 1.118), whose
Radiance luminance is 0.99975; skylight's sky is grey.

References
----------
.. [1] G. Ward, gendaymtx(1), Radiance 5 (src/gen/gendaymtx.c, after I. Ashdown's
   re-implementation of gendaylit): checked against the gendaymtx of the pyradiance 1.3.1
   wheel, tests/test_annual_sky_matrix.py.
.. [2] R. Perez, R. Seals, J. Michalsky, "All-weather model for sky luminance distribution -
   preliminary configuration and validation", Solar Energy 50(3), 235-245, 1993.
.. [3] R. Perez, P. Ineichen, R. Seals, J. Michalsky, R. Stewart, "Modeling daylight
   availability and irradiance components from direct and global irradiance", Solar Energy
   44(5), 271-289, 1990.
"""

from dataclasses import dataclass, field

import numpy as np

from ..constants import K_LM_PER_W
from ..errors import SkylightError
from ..sky import perez
from ..weather.sky_options import parse_sun_at, record_sun_instant
from . import reinhart
from ..solar import sun_position

#: gendaymtx's dew point [deg C] (its precipitable water, exp(0.07 Td - 0.075) = 2.0 cm).
DEW_POINT_C = 11.0
GENDAYMTX_WATER_CM = perez.precipitable_water_cm(DEW_POINT_C)
#: gendaymtx's limits: clearness at most, brightness at least [-].
MAX_CLEARNESS = 11.9
MIN_BRIGHTNESS = 0.01
#: Smallest diffuse horizontal irradiance of a lit record [W/m2], and the sun's pattern limits.
MIN_DIFFUSE_W_M2 = 1e-4
MIN_PATTERN_ZENITH_DEG = 3.0
#: Patches the 2-phase sun is smeared into, and the offset of their weights.
SUN_PATCHES = 4
SUN_WEIGHT_OFFSET = 1.002


@dataclass
class SkyMatrix:
    """Every record's sky (module docstring); arrays have one row per record.

    Attributes
    ----------
    mf : int
        Reinhart subdivision.
    sky : ndarray (records, patches)
        L / K of the ground (column 0) and sky patches without the sun [W/(sr m2)].
    sun_direction : ndarray (records, 3)
        Unit vector to the sun (site axes), also where it is down.
    sun_normal_lux : ndarray (records,)
        The sun's direct normal illuminance Ev [lx]; 0 where the sun is down or dark.
    diffuse_horizontal_lux : ndarray (records,)
        Dv [lx].
    sun_patches, sun_weights : ndarray (records, 4)
        The four patches the 2-phase sun is smeared into and their shares of Ev (summing to 1
        where Ev > 0).
    notes : list of str
    """
    mf: int
    sky: np.ndarray
    sun_direction: np.ndarray
    sun_normal_lux: np.ndarray
    diffuse_horizontal_lux: np.ndarray
    sun_patches: np.ndarray
    sun_weights: np.ndarray
    notes: list = field(default_factory=list)

    @property
    def sun_altitude_deg(self):
        """The sun's altitude for every record [deg]."""
        return np.degrees(np.arcsin(np.clip(self.sun_direction[:, 2], -1.0, 1.0)))

    def smeared_sun(self):
        """The sun smeared into patches as gendaymtx -d writes it: L / K per patch [W/(sr m2)],
        shape (records, patches)."""
        omega = reinhart.patch_solid_angles_sr(self.mf)
        out = np.zeros_like(self.sky)
        rows = np.repeat(np.arange(len(out)), SUN_PATCHES)
        np.add.at(out, (rows, self.sun_patches.ravel()),
                  (self.sun_weights * self.sun_normal_lux[:, None]).ravel()
                  / (K_LM_PER_W * omega[self.sun_patches.ravel()]))
        return out


def _irradiances(data, altitude_deg):
    """(direct normal, diffuse horizontal) irradiance [W/m2] of every record; NaN -> 0."""
    values = data.values
    diffuse = np.nan_to_num(values["diffuse_horizontal_irradiance_w_m2"].astype(np.float64))
    if "direct_normal_irradiance_w_m2" in values:
        direct = values["direct_normal_irradiance_w_m2"].astype(np.float64)
    else:  # WEA units 2: direct horizontal
        sine = np.sin(np.radians(altitude_deg))
        direct = np.where(sine > 0.0, values["direct_horizontal_irradiance_w_m2"]
                          / np.where(sine > 0.0, sine, 1.0), 0.0)
    return np.nan_to_num(direct), diffuse


def _relative_luminance(coefficients, cos_zenith, cos_gamma):
    a, b, c, d, e = coefficients
    gamma = np.arccos(np.clip(cos_gamma, -1.0, 1.0))
    return (1.0 + a * np.exp(b / cos_zenith)) * (1.0 + c * np.exp(d * gamma)
                                                 + e * cos_gamma ** 2)


def sky_matrix(data, mf=1, ground_reflectance=0.2, site=None, progress=None,
               water_cm=GENDAYMTX_WATER_CM, sun_at="middle"):
    """The ``SkyMatrix`` of a ``core.weather.WeatherData`` (module docstring).

    Parameters
    ----------
    data : core.weather.WeatherData
        The year's records (irradiances and dew points).
    mf : int
        Reinhart subdivision (1, 2 or 4).
    ground_reflectance : float
        rho_g of the ground patch [-] (gendaymtx's default 0.2).
    site : core.site.Site, optional
        Where the sun is computed; the file's site by default.
    progress : callable, optional
        ``progress(fraction, message)``.
    water_cm : float or None
        Precipitable water [cm] (gendaymtx's, 2.004, by default); None: each record's from its dew
        point (2 cm where it has none).
    sun_at : str
        ``"middle"`` (default) or ``"stamp"``: where in a record's interval its sun is.

    Returns
    -------
    SkyMatrix
        Each record's sky vector over the Reinhart patches, its sun's direct normal
        illuminance [lx] and the patches it is smeared into, with their weights.

    Raises
    ------
    SkylightError
        For a file without diffuse horizontal irradiance, or a ground reflectance or sun time
        out of range.

    References
    ----------
    .. [1] G. Ward, gendaymtx(1), Radiance 5; R. Perez, R. Seals, J. Michalsky, Solar Energy
       50(3), 235-245, 1993.
    """
    if "diffuse_horizontal_irradiance_w_m2" not in data.values:
        raise SkylightError(f"{data.path} has no diffuse horizontal irradiance; the annual sky "
                            "needs irradiances (an EPW, or a WEA of units 1 or 2)")
    if not 0.0 <= float(ground_reflectance) <= 1.0:
        raise SkylightError(f"ground reflectance {ground_reflectance} must be within 0..1")
    site = site or data.site
    instants = [record_sun_instant(data, i, parse_sun_at(sun_at)) for i in range(len(data))]
    position = sun_position(instants, site.latitude, site.longitude, site.elevation)
    sun = np.atleast_2d(position.direction)
    altitude = np.atleast_1d(90.0 - np.asarray(position.zenith, dtype=np.float64))
    direct_w, diffuse_w = _irradiances(data, altitude)
    days = np.array([t.timetuple().tm_yday for t in instants])

    patch_dirs = reinhart.patch_directions(mf)
    omega = reinhart.patch_solid_angles_sr(mf)
    cos_patch = patch_dirs[1:, 2]
    count = len(data)
    sky = np.zeros((count, len(omega)))
    sun_lux = np.zeros(count)
    dv = np.zeros(count)
    sun_patches = np.zeros((count, SUN_PATCHES), dtype=int)
    sun_weights = np.zeros((count, SUN_PATCHES))
    water = _water_per_record(data, water_cm)
    lit = np.flatnonzero(diffuse_w > MIN_DIFFUSE_W_M2)
    for n, i in enumerate(lit):
        zenith = min(max(90.0 - altitude[i], MIN_PATTERN_ZENITH_DEG), 90.0)
        epsilon = min(perez.sky_clearness(direct_w[i], diffuse_w[i], zenith), MAX_CLEARNESS)
        delta = max(perez.sky_brightness(diffuse_w[i], zenith, days[i]), MIN_BRIGHTNESS)
        eff_diffuse, eff_direct = perez.luminous_efficacies(epsilon, delta, zenith, water[i])
        dv[i] = diffuse_w[i] * eff_diffuse
        ev = direct_w[i] * eff_direct
        pattern_sun = _pattern_sun(sun[i], zenith)
        relative = np.maximum(_relative_luminance(
            perez.distribution_coefficients(epsilon, delta, zenith), cos_patch,
            patch_dirs[1:] @ pattern_sun), 0.0)
        norm = float(np.sum(relative * cos_patch * omega[1:]))
        if norm <= 1e-6:
            relative, norm = np.ones_like(relative), np.pi
        sky[i, 1:] = relative * dv[i] / (norm * K_LM_PER_W)
        sky[i, 0] = (ground_reflectance * (dv[i] + (ev * np.sin(np.radians(altitude[i]))
                                                    if altitude[i] > 0.0 else 0.0))
                     / (np.pi * K_LM_PER_W))
        if ev > 1e-4:
            sun_lux[i] = ev
            sun_patches[i], sun_weights[i] = _smeared_sun(sun[i], patch_dirs)
        if progress is not None and n % 500 == 0:
            progress(n / max(len(lit), 1), f"sky of record {i + 1} of {count}")
    return SkyMatrix(int(mf), sky, sun, sun_lux, dv, sun_patches, sun_weights)


def _water_per_record(data, water_cm):
    """Each record's precipitable water [cm]: ``water_cm`` for all, or from the dew point."""
    if water_cm is not None:
        water = perez.parse_water(water_cm, "the precipitable water")
        return np.full(len(data), water)
    dew = data.values.get("dew_point_c")
    if dew is None:
        return np.full(len(data), perez.DEFAULT_PRECIPITABLE_WATER_CM)
    dew = np.asarray(dew, dtype=np.float64)
    return np.where(np.isfinite(dew), np.exp(0.07 * np.nan_to_num(dew) - 0.075),
                    perez.DEFAULT_PRECIPITABLE_WATER_CM)


def _pattern_sun(direction, zenith_deg):
    """The sun's direction for the sky's pattern: its azimuth at the held zenith angle."""
    horizontal = np.hypot(direction[0], direction[1])
    z = np.radians(zenith_deg)
    if horizontal == 0.0:
        return np.array([0.0, np.sin(z), np.cos(z)])
    return np.array([direction[0] / horizontal * np.sin(z), direction[1] / horizontal * np.sin(z),
                     np.cos(z)])


def _smeared_sun(direction, patch_dirs):
    """The four sky patches nearest to the sun and their normalised weights (module doc)."""
    cosine = patch_dirs[1:] @ direction
    nearest = np.argsort(-cosine, kind="stable")[:SUN_PATCHES]
    weights = 1.0 / (SUN_WEIGHT_OFFSET - cosine[nearest])
    return nearest + 1, weights / weights.sum()
