"""The fitted sky as world lighting: ``fit:SKY.hdr[,options]`` sky specs (``core.lighting``).

The world is the best-ranked pattern (or the one named by ``model=``) at its fitted level, with
the sun of the photograph: a Sun lamp where the extracted source is, of its normal illuminance
(none when the picture shows no sun). A render under ``hdr:SKY.hdr`` and one under
``fit:SKY.hdr`` then compare the photographed sky with its best model sky (``skylight compare``).

Options after the path, ``key=value`` separated by commas: ``sun=ALT:AZ`` [deg], ``sun_mask=DEG``,
``min_altitude=DEG``, ``mask=PNG``, ``north=DEG``, ``lux=LUX`` (calibrate to a measured
horizontal illuminance), ``rank=rms_log|rms_relative_luminance``, ``model=best|perez|LABEL``
(``cie:12``, ``cie:overcast``, ``intermediate``), ``ground=RHO`` (ground reflectance, 0.2).
"""

import math

import numpy as np

from ..constants import K_LM_PER_W
from ..errors import SkylightError
from ..fisheye import LensGeometry
from ..limits import require_number
from ..sky import CIESky, sky_texture
from ..sky.gensky import GenskySky, parse_gensky_options
from ..sky.integrate import hemisphere_illuminance
from ..sky.model import SkyModel
from ..world import SunLamp, WorldLighting
from .fit import fit_sky, perez_relative
from .observation import FitOptions

#: Options of a ``fit:`` spec and the FitOptions field each sets (``sun``, ``north``, ``rank``,
#: ``model`` and ``ground`` are read on their own).
FIT_SPEC_KEYS = {"sun_mask": "sun_mask_deg", "min_altitude": "min_altitude_deg", "mask": "mask",
                 "lux": "calibrate_lux", "min_coverage": "min_coverage"}
_TEXT_KEYS = ("mask",)


class FittedPerezSky(SkyModel):
    """The Perez distribution of fitted coefficients (a..e) at a fitted zenith luminance."""

    def __init__(self, coefficients, zenith_luminance_cd_m2, sun_zenith_deg, sun_azimuth_deg,
                 ground_reflectance=0.2, epsilon=None, delta=None, direct_horizontal_lux=0.0):
        self.coefficients = tuple(float(v) for v in coefficients)
        self._lz = float(zenith_luminance_cd_m2)
        self.sun_zenith_deg = float(sun_zenith_deg)
        self.sun_azimuth_deg = float(sun_azimuth_deg)
        self.ground_reflectance = float(ground_reflectance)
        self.epsilon, self.delta = epsilon, delta
        self._ground = self.ground_reflectance * (self.diffuse_horizontal_lux
                                                  + float(direct_horizontal_lux)) / math.pi

    def luminance_from_cosines(self, cos_zenith, cos_to_sun):
        cos_zenith = np.asarray(cos_zenith, dtype=np.float64)
        lum = self._lz * perez_relative(self.coefficients, np.clip(cos_zenith, 0.0, 1.0),
                                        cos_to_sun, self.sun_zenith_deg)
        return np.where(cos_zenith < 0.0, self._ground, lum)

    @property
    def diffuse_horizontal_lux(self):
        cached = getattr(self, "_dv", None)
        if cached is None:
            mu_s = math.cos(math.radians(self.sun_zenith_deg))
            cached = self._lz * hemisphere_illuminance(
                lambda cz, cc: perez_relative(self.coefficients, np.clip(cz, 0, 1), cc,
                                              self.sun_zenith_deg), mu_s)
            self._dv = cached
        return cached

    @property
    def description(self):
        return (f"fitted Perez sky (eps {self.epsilon:.3g}, Delta {self.delta:.3g}); Lz "
                f"{self._lz:.0f} cd/m2, Dv {self.diffuse_horizontal_lux:.0f} lx")

    @property
    def metadata(self):
        meta = {"sky": "perez (fitted)", "coefficients": dict(zip("abcde", self.coefficients)),
                "epsilon": self.epsilon, "delta": self.delta,
                "ground_reflectance": self.ground_reflectance}
        meta.update(self._common_metadata())
        return meta


def parse_fit_spec(argument):
    """The picture and options of a ``fit:`` sky spec's argument.

    Parameters
    ----------
    argument : str
        ``IMAGE[,key=value,...]``: ``sun=ALT:AZ`` [deg], ``rank=``, ``model=``, ``ground=`` [-]
        and the keys of ``FIT_SPEC_KEYS``.

    Returns
    -------
    path : str
        The picture.
    options : FitOptions
        The options given.
    rank_by : str
        The ranking's residual (default ``rms_log``).
    model : str
        ``best``, ``perez`` or a candidate's label.
    ground : float
        Ground reflectance [-] (default 0.2).

    Raises
    ------
    SkylightError
        For a missing picture, an unknown key or a value out of its range.

    Examples
    --------
    >>> path, opts, rank_by, model, ground = parse_fit_spec("sky.hdr,sun=40:180,ground=0.3")
    >>> path, opts.sun, rank_by, model, ground
    ('sky.hdr', (40.0, 180.0), 'rms_log', 'best', 0.3)
    """
    parts = [p.strip() for p in str(argument).split(",")]
    path, given = parts[0], {}
    if not path:
        raise SkylightError("fit: sky spec needs a picture path, e.g. fit:sky.hdr")
    rank_by, model, ground = "rms_log", "best", 0.2
    for part in parts[1:]:
        key, _, value = (s.strip() for s in part.partition("="))
        key = key.lower().replace("-", "_")
        if key == "sun":
            alt, sep, az = value.partition(":")
            if not sep:
                raise SkylightError(f"fit: sun must be ALT:AZ [deg], got {value!r}")
            given["sun"] = (require_number(alt, "fit: sun altitude [deg]", 0.0, 90.0),
                            require_number(az, "fit: sun azimuth [deg]", -360.0, 720.0))
        elif key == "rank":
            rank_by = value
        elif key == "model":
            model = value
        elif key == "ground":
            ground = require_number(value, "fit: ground reflectance", 0.0, 1.0)
        elif key == "north":
            given["lens"] = LensGeometry(north_deg=require_number(value, "fit: north [deg]"))
        elif key in FIT_SPEC_KEYS:
            given[FIT_SPEC_KEYS[key]] = value if key in _TEXT_KEYS else \
                require_number(value, f"fit: {key}")
        else:
            raise SkylightError(f"fit: unknown option {key!r}; valid: sun, rank, model, ground, "
                                "north, " + ", ".join(FIT_SPEC_KEYS))
    return path, FitOptions(**given), rank_by, model, ground


def chosen_fit(result, model="best"):
    """The PatternFit a world is made of: the best, the Perez fit, or the one labelled.

    Parameters
    ----------
    result : SkyFit
        The fit.
    model : str
        ``best``, ``perez`` or a fitted candidate's label.

    Returns
    -------
    PatternFit
        The chosen fit.

    Raises
    ------
    SkylightError
        When the Perez sky or the labelled pattern was not fitted.
    """
    if model == "best":
        return result.best
    if model == "perez":
        if not result.perez.fitted:
            raise SkylightError(f"the Perez sky could not be fitted: {result.perez.reason}")
        return result.perez
    for f in result.ranking:
        if f.label == model:
            return f
    raise SkylightError(f"fit: model {model!r} was not fitted; use best, perez or one of "
                        + ", ".join(f.label for f in result.ranking))


def model_sky(result, model="best", ground_reflectance=0.2):
    """The core.sky model of a fit's chosen pattern at its fitted level.

    Its ground is lit by the fitted sky and the picture's sun (whose lamp `fitted_lighting`
    makes).

    Parameters
    ----------
    result : SkyFit
        The fit.
    model : str
        ``best``, ``perez`` or a fitted candidate's label.
    ground_reflectance : float
        Ground reflectance [-].

    Returns
    -------
    SkyModel
        A ``CIESky``, a ``GenskySky`` (the intermediate sky) or a fitted Perez sky.

    Raises
    ------
    SkylightError
        For a model not fitted (`chosen_fit`).
    """
    chosen = chosen_fit(result, model)
    sun = result.observation.sun
    zen, az = sun.zenith_azimuth_deg
    en = float(sun.direct_normal_lux or 0.0) if zen is not None else 0.0
    lz = chosen.zenith_luminance_cd_m2
    if chosen.label == "perez":
        p = chosen.parameters
        return FittedPerezSky(tuple(p["coefficients"][k] for k in "abcde"), lz, zen, az,
                              ground_reflectance, p["epsilon"], p["delta"],
                              en * max(0.0, math.cos(math.radians(zen))))
    if chosen.label == "intermediate":
        opts = parse_gensky_options(f"-i -b {lz / K_LM_PER_W:.6g} -g {ground_reflectance:g} "
                                    f"-ang {90.0 - zen:.6f} {az - 180.0:.6f}")
        return GenskySky(opts)
    return CIESky(chosen.label.split(":", 1)[1], zen, az, zenith_luminance_cd_m2=lz,
                  direct_normal_lux=en, ground_reflectance=ground_reflectance)


def fitted_lighting(result, model="best", width=2048, north_offset_deg=0.0,
                    ground_reflectance=0.2, spec=None):
    """The WorldLighting of a SkyFit (module docstring).

    Parameters
    ----------
    result : SkyFit
        The fit.
    model : str
        ``best``, ``perez`` or a fitted candidate's label.
    width : int
        Texture width [pixels].
    north_offset_deg : float
        The angle from the world's +Y to true north, counter-clockwise seen from above [deg].
    ground_reflectance : float
        Ground reflectance [-].
    spec : str or None
        The sky spec to record; None: ``fit:IMAGE``.

    Returns
    -------
    WorldLighting
        The model's texture, the picture's sun as a lamp (where found) and the metadata.

    Raises
    ------
    SkylightError
        For a model not fitted (`chosen_fit`).
    """
    sky = model_sky(result, model, ground_reflectance)
    sun = result.observation.sun
    suns = []
    if sun.direction is not None and sun.direct_normal_lux:
        suns.append(SunLamp("sun", np.asarray(sun.direction, dtype=np.float64),
                            float(sun.direct_normal_lux)))
    chosen = chosen_fit(result, model)
    metadata = dict(sky.metadata)
    metadata.update({"sky": spec or f"fit:{result.observation.image}",
                     "fitted_sky": chosen.label, "fitted_name": chosen.name,
                     "fit_rms_log": chosen.rms_log,
                     "zenith_luminance_cd_m2": chosen.zenith_luminance_cd_m2,
                     "diffuse_horizontal_lux": chosen.diffuse_horizontal_lux,
                     "direct_normal_lux": float(sun.direct_normal_lux or 0.0),
                     "global_horizontal_lux": chosen.diffuse_horizontal_lux + sum(
                         s.normal_illuminance_lux * max(0.0, float(s.direction[2]))
                         for s in suns),
                     "sun_found_by": sun.found_by,
                     "ranking": [f.label for f in result.ranking[:5]],
                     "description": f"{chosen.label} fitted to {result.observation.image}: "
                                    f"{sky.description}"})
    return WorldLighting(sky_texture(sky, width), suns, metadata, float(north_offset_deg))


def fit_lighting(argument, site, when, diffuse_horizontal_lux, zenith_luminance, width,
                 north_offset_deg):
    """The ``core.lighting`` builder of ``fit:IMAGE[,options]`` specs.

    Parameters
    ----------
    argument : str
        The spec after ``fit:`` (`parse_fit_spec`).
    site : Site or None
        Where the sun is computed when the spec gives none.
    when : datetime or None
        The picture's instant, for the sun.
    diffuse_horizontal_lux : None
        Must be None: the level comes from the photograph.
    zenith_luminance : None
        Must be None, likewise.
    width : int
        Texture width [pixels].
    north_offset_deg : float
        The angle from the world's +Y to true north, counter-clockwise seen from above [deg].

    Returns
    -------
    WorldLighting
        The fitted sky's world (`fitted_lighting`).

    Raises
    ------
    SkylightError
        For a level given, or anything `parse_fit_spec` and `fit_sky` refuse.
    """
    if diffuse_horizontal_lux is not None or zenith_luminance is not None:
        raise SkylightError("a fit: sky takes its level from the photograph; drop Dv/Lz "
                            "(--dv, --lz), or calibrate the picture with lux=E")
    path, opts, rank_by, model, ground = parse_fit_spec(argument)
    opts.site, opts.when = site, when
    result = fit_sky(path, opts, rank_by, perez=model == "perez")
    return fitted_lighting(result, model, width, north_offset_deg, ground, f"fit:{argument}")
