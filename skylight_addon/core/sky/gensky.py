"""Skies that reproduce Radiance's gensky (``-c``, ``-u``, ``+s``, ``-s``, ``+i``, ``-i``).

The model matches what gensky prints and what Radiance then renders, not only gensky's formulas:

* gensky's parameters: the zenith brightness formulas (clear: (1.376 T - 1.81) tan(h) + 0.38,
  overcast and uniform: 8.6 sin(h) + 0.123, intermediate: their mean, in kcd/m2, divided by gensky's
  sky efficacy of 203 lm/W to give W/(sr m2)), or ``-b``/``-B`` (zenith radiance [W/(sr m2)] /
  horizontal diffuse irradiance [W/m2]); the normalisation factors (0.777778, 1, and the
  polynomial fits of the clear and intermediate skies' horizontal integrals); the ground
  brightness (the sky's horizontal radiance plus 6e-5 / pi of the sun's radiance times sin(h),
  times the ground reflectance ``-g``); the sun's radiance (1.5e9 / 208 (1.147 - 0.147 / max(sin h,
  0.16)) W/(sr m2), 0.15 of it for ``+i``, or ``-r``/``-R``: radiance, or horizontal direct
  irradiance divided by 5.98e-5 sr and sin(h)); the sun held at 87 degrees
  altitude for the clear and intermediate skies when it is higher; every value rounded as gensky
  prints it (``%.3e``, directions ``%f``).
* Radiance's ``skybright.cal``: the sky functions of the four types and their blend with the
  ground brightness, wmean((Dz + 1.01)^10, sky, (Dz + 1.01)^-10, ground), over the whole sphere.

Radiance reads radiance back with 179 lm/W (K), so a luminance here is K times gensky's radiance
and a texel (L / K) equals gensky's radiance value. The sun of ``+s``/``+i`` is a disk of 0.5 degree
whose normal illuminance is K times its radiance times the disk's solid angle
2 pi (1 - cos 0.25 deg).

gensky's azimuths are measured from south towards west; skylight's clockwise from north:
azimuth_skylight = azimuth_gensky + 180 degrees.

References
----------
.. [1] G. J. Ward, "The RADIANCE lighting simulation and rendering system", SIGGRAPH 1994;
   Radiance's gensky(1) manual page, src/gen/gensky.c and lib/skybright.cal; the values here
   were checked against the gensky binary of the pyradiance 1.3.1 wheel (tests/test_sky_gensky.py).
"""

import shlex
from dataclasses import dataclass

import numpy as np

from ..constants import K_LM_PER_W
from ..errors import SkylightError
from ..limits import require_turbidity
from .model import SkyModel

S_CLEAR, S_OVER, S_UNIF, S_INTER = 1, 2, 3, 4
#: gensky's efficacies: of its zenith formulas' conversion and of its sun's radiance [lm/W].
SKY_EFFICACY = 203.0
SUN_EFFICACY = 208.0
#: Solid angle of the 0.5 degree sun disk [sr] (what Radiance renders).
SUN_SOLID_ANGLE_SR = 2.0 * np.pi * (1.0 - np.cos(np.radians(0.25)))
#: gensky's own rounded solid angles [sr]: in the ``-R`` conversion, and in the ground term.
_R_SUN_SOLID_ANGLE_SR = 5.98e-5
_GROUND_SUN_SOLID_ANGLE_SR = 6e-5
_NORMSC = {S_CLEAR: (2.766521, 0.547665, -0.369832, 0.009237, 0.059229),
           S_INTER: (3.5556, -2.7152, -1.3081, 1.0660, 0.60227)}
_KINDS = {"+s": (S_CLEAR, True), "-s": (S_CLEAR, False), "+i": (S_INTER, True),
          "-i": (S_INTER, False), "-c": (S_OVER, False), "+c": (S_OVER, False),
          "-u": (S_UNIF, False), "+u": (S_UNIF, False)}
_KIND_NAMES = {S_CLEAR: "CIE clear sky", S_OVER: "CIE overcast sky", S_UNIF: "uniform sky",
               S_INTER: "CIE intermediate sky"}
VALID_OPTIONS = ("+s | -s | +i | -i | -c | -u, -t TURBIDITY, -b ZENITH_RADIANCE | "
                 "-B DIFFUSE_HORIZONTAL_IRRADIANCE, -r SOLAR_RADIANCE | "
                 "-R DIRECT_HORIZONTAL_IRRADIANCE, "
                 "-g GROUND_REFLECTANCE, -ang ALTITUDE AZIMUTH (degrees; azimuth from south "
                 "towards west; otherwise the sun comes from the site and time)")


def _printed(value):
    """A value as gensky prints it (``%.3e``) and Radiance reads it back."""
    return float(f"{value:.3e}")


@dataclass
class GenskyOptions:
    """Parsed gensky options (units as gensky's: W/(sr m2), W/m2, degrees)."""

    skytype: int = S_CLEAR
    dosun: bool = True
    turbidity: float = 2.45
    ground_reflectance: float = 0.2
    zenith: float = 0.0
    zenith_unit: int = 0  # 1 radiance (-b), -1 horizontal diffuse irradiance (-B)
    solar: float = 0.0
    solar_unit: int = 0  # 1 radiance (-r), -1 horizontal direct irradiance (-R)
    angles: tuple = None  # (altitude, azimuth from south towards west) [degrees] from -ang
    text: str = ""


def parse_gensky_options(text):
    """Parse a gensky option string such as ``"+s -t 2.45"``.

    The date and site are not options here: they come from the scene's site and time, or from
    ``-ang ALT AZ``.

    Parameters
    ----------
    text : str
        gensky's options [1]_: one sky kind (``+s -s +i -i -c -u``), ``-t`` turbidity [-], ``-b``
        zenith radiance [W/(sr m2)] or ``-B`` horizontal diffuse irradiance [W/m2], ``-r`` solar
        radiance [W/(sr m2)] or ``-R`` horizontal direct irradiance [W/m2], ``-g`` ground
        reflectance [-] and ``-ang`` altitude and azimuth [deg, azimuth from south towards west].

    Returns
    -------
    GenskyOptions
        The options in gensky's units, defaults where not given (clear sky with sun, turbidity
        2.45, ground reflectance 0.2).

    Raises
    ------
    SkylightError
        For a string that does not split, an unknown option, a date or site option, a missing or
        non-finite number, or a value out of its range.

    References
    ----------
    .. [1] Radiance's gensky(1) manual page and src/gen/gensky.c.

    Examples
    --------
    >>> opts = parse_gensky_options("-i -t 3 -g 0.1")
    >>> opts.skytype == S_INTER, opts.dosun, opts.turbidity, opts.ground_reflectance
    (True, False, 3.0, 0.1)
    """
    try:
        tokens = shlex.split(str(text))
    except ValueError as err:
        raise SkylightError(f"gensky options {text!r} do not parse ({err}); valid: {VALID_OPTIONS}")
    opts = GenskyOptions(text=" ".join(tokens))
    values = {"-t": "turbidity", "-g": "ground_reflectance"}
    i = 0

    def number(k):
        try:
            value = float(tokens[k])
        except (IndexError, ValueError):
            value = np.nan
        if not np.isfinite(value):
            raise SkylightError(f"gensky option {tokens[k - 1]} needs a finite number after "
                                f"it; valid: {VALID_OPTIONS}")
        return value

    while i < len(tokens):
        tok = tokens[i]
        if tok in _KINDS:
            opts.skytype, dosun = _KINDS[tok]
            if opts.skytype in (S_CLEAR, S_INTER):
                opts.dosun = dosun
        elif tok in values:
            setattr(opts, values[tok], number(i + 1))
            i += 1
        elif tok in ("-b", "-B"):
            opts.zenith, opts.zenith_unit = number(i + 1), (1 if tok == "-b" else -1)
            i += 1
        elif tok in ("-r", "-R"):
            opts.solar, opts.solar_unit = number(i + 1), (1 if tok == "-r" else -1)
            i += 1
        elif tok == "-ang":
            opts.angles = (number(i + 1), number(i + 2))
            i += 2
        elif tok in ("-a", "-o", "-m") or tok.replace(".", "").replace(":", "").isdigit():
            raise SkylightError(
                f"gensky option {tok!r}: the date, time and site come from the site and time "
                "settings (--site, --time); drop it, or fix the sun with -ang ALT AZ")
        else:
            raise SkylightError(f"unknown gensky option {tok!r}; valid: {VALID_OPTIONS}")
        i += 1
    if not 0.0 <= opts.ground_reflectance <= 1.0:
        raise SkylightError(f"gensky -g {opts.ground_reflectance}: ground reflectance must be 0..1")
    opts.turbidity = require_turbidity(opts.turbidity, "gensky -t: the turbidity")
    if opts.zenith < 0.0 or opts.solar < 0.0:
        raise SkylightError("gensky -b/-B/-r/-R values must be non-negative")
    if opts.angles is not None and not -90.0 <= opts.angles[0] <= 90.0:
        raise SkylightError(f"gensky -ang {opts.angles[0]:g} {opts.angles[1]:g}: the sun's "
                            "altitude must be within -90..90 degrees")
    return opts


class GenskySky(SkyModel):
    """A sky as gensky prints it and Radiance renders it (module docstring).

    Parameters
    ----------
    options : str or GenskyOptions
        gensky's options, e.g. ``"+s -t 2.45"``.
    sun_altitude_deg, sun_azimuth_deg : float, optional
        The sun's altitude and azimuth clockwise from north [degrees]; required unless the
        options hold ``-ang``.
    """

    ground_is_uniform = False
    _sun_diameter_deg = 0.5

    def __init__(self, options, sun_altitude_deg=None, sun_azimuth_deg=None):
        opts = options if isinstance(options, GenskyOptions) else parse_gensky_options(options)
        self.options = opts
        if opts.angles is not None:
            altitude, azimuth = opts.angles[0], opts.angles[1] + 180.0
        elif sun_altitude_deg is None or sun_azimuth_deg is None:
            raise SkylightError("a gensky sky needs the sun's position: give a site and time, "
                                "or -ang ALT AZ in the options")
        else:
            altitude, azimuth = float(sun_altitude_deg), float(sun_azimuth_deg)
        overcast = opts.skytype in (S_OVER, S_UNIF)
        if not overcast and altitude <= 0.0:
            raise SkylightError(
                f"gensky's {_KIND_NAMES[opts.skytype]} depends on the sun and is undefined with "
                f"the sun {-altitude:.2f} deg below the horizon; choose a time with the sun up, "
                "or gensky -c / -u")
        self.warnings = []
        if not overcast and altitude > 87.0:
            self.warnings.append("sun too close to zenith, reducing altitude to 87 degrees")
            altitude = 87.0
        self._compute(opts, np.radians(altitude), np.radians(azimuth - 180.0))

    def _compute(self, opts, alt, az_south):
        """gensky's computesky(): the parameters it prints (rounded as printed)."""
        sundir = np.array([-np.sin(az_south) * np.cos(alt), -np.cos(az_south) * np.cos(alt),
                           np.sin(alt)])
        skytype = opts.skytype
        overcast = skytype in (S_OVER, S_UNIF)
        f2 = 0.0
        if skytype == S_UNIF:
            norm = 1.0
        elif skytype == S_OVER:
            norm = 0.777778
        else:
            if skytype == S_CLEAR:
                f2 = 0.274 * (0.91 + 10.0 * np.exp(-3.0 * (np.pi / 2.0 - alt))
                              + 0.45 * sundir[2] ** 2)
            else:
                f2 = ((2.739 + 0.9891 * np.sin(0.3119 + 2.6 * alt))
                      * np.exp(-(np.pi / 2.0 - alt) * (0.4441 + 1.48 * alt)))
            x = (alt - np.pi / 4.0) / (np.pi / 4.0)
            norm = np.polynomial.polynomial.polyval(x, _NORMSC[skytype]) / f2 / np.pi
        if opts.zenith_unit == -1:
            zenith = opts.zenith / (norm * np.pi)
        elif opts.zenith_unit == 1:
            zenith = opts.zenith
        else:
            if overcast:
                zenith = 8.6 * sundir[2] + 0.123
            else:
                zenith = (1.376 * opts.turbidity - 1.81) * np.tan(alt) + 0.38
            if skytype == S_INTER:
                zenith = (zenith + 8.6 * sundir[2] + 0.123) / 2.0
            zenith = max(zenith, 0.0) * 1000.0 / SKY_EFFICACY
        ground = zenith * norm
        self.ground_ambient_level = float(ground)
        solar, dosun = 0.0, opts.dosun
        if not overcast and sundir[2] > 0.0 and (opts.solar_unit == 0 or opts.solar > 0.0):
            if opts.solar_unit == -1:
                solar = opts.solar / (_R_SUN_SOLID_ANGLE_SR * sundir[2])
            elif opts.solar_unit == 1:
                solar = opts.solar
            else:
                solar = 1.5e9 / SUN_EFFICACY * (1.147 - 0.147 / max(sundir[2], 0.16))
                if skytype == S_INTER:
                    solar *= 0.15
            ground += _GROUND_SUN_SOLID_ANGLE_SR / np.pi * solar * sundir[2]
        else:
            dosun = False
        ground *= opts.ground_reflectance
        self.skytype = skytype
        self.zenith_radiance = _printed(zenith)
        self.ground_radiance = _printed(ground)
        self.normalisation = _printed(f2) if not overcast else None
        self.solar_radiance = _printed(solar) if dosun else 0.0
        self.sundir = np.array([float(f"{v:f}") for v in sundir])
        self.sun_zenith_deg = float(np.degrees(np.pi / 2.0 - alt))
        self.sun_azimuth_deg = float(np.mod(np.degrees(az_south) + 180.0, 360.0))
        self._sun_normal_lux = K_LM_PER_W * self.solar_radiance * SUN_SOLID_ANGLE_SR

    @property
    def sun_direction(self):
        return self.sundir / np.linalg.norm(self.sundir)

    def radiance_from_cosines(self, dz, cos_gamma):
        """skybright.cal's ``skybr`` [W/(sr m2)] for Dz = cos(zenith) and cos(angle to the sun).

        Broadcasting; the factors that depend on Dz alone are computed on Dz's own shape, the
        rest in place on the broadcast shape, in ``cos_gamma``'s floating type (float32 stays).
        """
        dz = np.asarray(dz, dtype=np.float64)
        cos_gamma = np.asarray(cos_gamma)
        dtype = np.result_type(cos_gamma.dtype, np.float32)
        shape = np.broadcast_shapes(dz.shape, cos_gamma.shape)
        a2, a3 = self.zenith_radiance, self.ground_radiance
        w_sky = (dz + 1.01) ** 10
        w_ground = (dz + 1.01) ** -10
        sky_share = w_sky / (w_sky + w_ground)
        ground_part = a3 * w_ground / (w_sky + w_ground)
        if self.skytype in (S_UNIF, S_OVER):
            sky = a2 if self.skytype == S_UNIF else a2 * (1.0 + 2.0 * dz) / 3.0
            return np.broadcast_to(sky * sky_share + ground_part, shape).astype(dtype)
        cg = np.clip(np.broadcast_to(cos_gamma, shape), -1.0, 1.0).astype(dtype, copy=False)
        out = np.arccos(cg, out=np.empty_like(cg))
        if self.skytype == S_CLEAR:
            with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
                horizon = np.where(dz > 0.01, 1.0 - np.exp(-0.32 / np.where(dz > 0.01, dz, 1.0)),
                                   1.0)
            out *= -3.0
            np.exp(out, out=out)
            out *= 10.0
            out += 0.91
            cg *= cg
            cg *= 0.45
            out += cg
            out *= a2 * horizon / self.normalisation * sky_share
        else:
            zt = np.arccos(np.clip(self.sundir[2], -1.0, 1.0))
            eta = np.arccos(np.clip(dz, -1.0, 1.0))
            gradation = ((1.35 * np.sin(5.631 - 3.59 * eta) + 3.12) * np.sin(4.396 - 2.6 * zt)
                         + 6.37 - eta) / 2.326
            out *= -0.563 * ((2.629 - eta) * (1.562 - zt) + 0.812)
            np.exp(out, out=out)
            out *= a2 * gradation / self.normalisation * sky_share
        out += ground_part
        return out

    def luminance_from_cosines(self, cos_zenith, cos_to_sun):
        out = self.radiance_from_cosines(cos_zenith, cos_to_sun)
        out *= K_LM_PER_W
        return out

    @property
    def ground_luminance_cd_m2(self):
        """The ground glow's brightness (skybright.cal's A3) times K [cd/m2]."""
        return K_LM_PER_W * self.ground_radiance

    @property
    def description(self):
        sun = (f", sun {self.solar_radiance:.3e} W/(sr m2) ({self.direct_normal_lux:.0f} lx normal)"
               if self.solar_radiance > 0.0 else ", no sun")
        return (f"gensky {self.options.text}: {_KIND_NAMES[self.skytype]}; sun altitude "
                f"{90.0 - self.sun_zenith_deg:.2f} deg, azimuth {self.sun_azimuth_deg:.2f} deg; "
                f"zenith {self.zenith_radiance:.3e} W/(sr m2), ground {self.ground_radiance:.3e} "
                f"W/(sr m2){sun}")

    @property
    def metadata(self):
        meta = {"sky": f"gensky:{self.options.text}", "model": "Radiance gensky + skybright.cal",
                "gensky_sky_type": self.skytype, "name": _KIND_NAMES[self.skytype],
                "turbidity": self.options.turbidity,
                "ground_reflectance": self.options.ground_reflectance,
                "parameters": {"zenith_radiance_w_sr_m2": self.zenith_radiance,
                               "ground_radiance_w_sr_m2": self.ground_radiance,
                               "normalisation_f2": self.normalisation,
                               "solar_radiance_w_sr_m2": self.solar_radiance,
                               "sun_direction": [float(v) for v in self.sundir]},
                "ground_ambient_level_w_sr_m2": self.ground_ambient_level,
                "warnings": list(self.warnings)}
        meta.update(self._common_metadata())
        return meta
