"""Which sky was it: every candidate pattern and the Perez all-weather sky fitted to a photograph's
Tregenza patches (``core.skyfit.observation``).

For a pattern r (L / Lz of ``core.skyfit.candidates``, the sun where the photograph has it) the
model's patch means are taken over exactly the pixels the photograph's were (the same solid-angle
weights), so that a picture of the model itself fits exactly whatever the masks. With L_i the
photograph's and r_i the pattern's mean over patch i, the level that minimises the squared log
ratios, every patch weighted alike (Tregenza's patches are of nearly equal solid angle), is

    ln Lz = mean_i (ln L_i - ln r_i),

and the residuals are

* ``rms_log``: RMS over the patches of ln(L_i / (Lz r_i)) [-] (the ranking's, by default);
* ``rms_relative_luminance``: RMS of L_i / Lz - r_i [-], the difference in relative luminance
  (L / Lz, the quantity sky-scanner classifications compare [2]);
* ``rms_relative_error``: RMS of L_i / (Lz r_i) - 1 [-].

The horizontal diffuse illuminance of the fitted sky is Dv = Lz times the pattern's hemisphere
integral (``core.sky.levels``). The Perez all-weather sky [1] is fitted over its clearness eps and
brightness Delta (its five coefficients from the model's table for the sun's zenith angle), by a
grid refined twice about its best point (the coefficients depend on eps only through its
clearness bin, so eps is known to its bin: ``epsilon_range``), and then over the five
coefficients themselves (a least-squares fit of the log ratios from the best (eps, Delta)
point, when scipy is at hand).

References
----------
.. [1] R. Perez, R. Seals, J. Michalsky, "All-weather model for sky luminance distribution -
   preliminary configuration and validation", Solar Energy 50(3), 235-245, 1993.
.. [2] S. Darula, R. Kittler, "CIE general sky standard defining luminance distributions",
   Proc. eSim 2002, Montreal; P. R. Tregenza, "Standard skies for maritime climates",
   Lighting Research and Technology 31(3), 97-106, 1999.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import SkylightError
from ..sky.integrate import hemisphere_illuminance
from ..sky.levels import diffuse_to_zenith_ratio_sr
from ..sky.perez import (BRIGHTNESS_LIMITS, CLEARNESS_BIN_EDGES, CLEARNESS_LIMITS,
                         clearness_bin, distribution_coefficients)
from .candidates import CANDIDATES, intermediate_relative
from .observation import PATCHES, observe

#: What the ranking can be by.
RANK_BY = ("rms_log", "rms_relative_luminance")


@dataclass
class PatternFit:
    """One pattern fitted: its label and name, the level and the residuals (module docstring).

    ``zenith_luminance_cd_m2`` Lz [cd/m2], ``diffuse_horizontal_lux`` Dv [lx]; ``fitted`` False
    (with ``reason``) for a sun-dependent pattern where the picture gives no sun.
    """

    label: str
    name: str
    fitted: bool = True
    zenith_luminance_cd_m2: float = None
    diffuse_horizontal_lux: float = None
    rms_log: float = None
    rms_relative_luminance: float = None
    rms_relative_error: float = None
    reason: str = None
    patch_model: np.ndarray = None
    parameters: dict = field(default_factory=dict)

    def as_dict(self):
        out = {"sky": self.label, "name": self.name, "fitted": self.fitted}
        if self.fitted:
            out.update({"zenith_luminance_cd_m2": self.zenith_luminance_cd_m2,
                        "diffuse_horizontal_lux": self.diffuse_horizontal_lux,
                        "rms_log": self.rms_log,
                        "rms_relative_luminance": self.rms_relative_luminance,
                        "rms_relative_error": self.rms_relative_error})
        else:
            out["reason"] = self.reason
        if self.parameters:
            out["parameters"] = self.parameters
        return out


def patch_means(obs, values):
    """Solid-angle-weighted mean of per-pixel values over each Tregenza patch's pixels.

    The pixels are those the photograph's patch means were taken over, so that a picture of the
    model itself fits exactly whatever the masks.

    Parameters
    ----------
    obs : Observation
        The photograph's patches (`core.skyfit.observation.observe`).
    values : ndarray
        One value per observed pixel, shape (P,), in any unit.

    Returns
    -------
    ndarray
        (145,) means [the unit of ``values``]; NaN for an invalid patch.
    """
    omega = np.bincount(obs.pixel_patch, weights=obs.pixel_omega, minlength=PATCHES)
    total = np.bincount(obs.pixel_patch, weights=obs.pixel_omega * values, minlength=PATCHES)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(obs.valid, total / np.where(omega > 0, omega, 1.0), np.nan)


def level_and_residuals(photo, model_rel):
    """The least-squares level of a pattern against a photograph's patches, and the residuals.

    Parameters
    ----------
    photo : ndarray
        The photograph's patch luminances (145,) [cd/m2]; NaN for a masked patch.
    model_rel : ndarray
        The pattern's patch means L / Lz (145,) [-].

    Returns
    -------
    tuple of float or None
        (Lz [cd/m2], rms_log [-], rms_relative_luminance [-], rms_relative_error [-]) over the
        patches finite and positive in both (module docstring); None with fewer than 3 of them.

    Examples
    --------
    A photograph that is the pattern times 5000 cd/m2 fits with Lz = 5000 and no residual:

    >>> import numpy as np
    >>> rel = np.linspace(0.5, 2.0, 145)
    >>> lz, rms_log, rms_rel, rms_err = level_and_residuals(5000.0 * rel, rel)
    >>> round(lz, 6), round(rms_log, 9), round(rms_rel, 9), round(rms_err, 9)
    (5000.0, 0.0, 0.0, 0.0)
    """
    ok = np.isfinite(photo) & np.isfinite(model_rel) & (model_rel > 0) & (photo > 0)
    if ok.sum() < 3:
        return None
    log_ratio = np.log(photo[ok]) - np.log(model_rel[ok])
    ln_lz = float(np.mean(log_ratio))
    lz = math.exp(ln_lz)
    res = log_ratio - ln_lz
    rel = photo[ok] / lz - model_rel[ok]
    err = photo[ok] / (lz * model_rel[ok]) - 1.0
    return lz, float(np.sqrt(np.mean(res ** 2))), float(np.sqrt(np.mean(rel ** 2))), \
        float(np.sqrt(np.mean(err ** 2)))


def _pixel_cosines(obs):
    cos_z = np.clip(obs.pixel_dir[:, 2], 0.0, 1.0)
    if obs.sun.direction is None:
        return cos_z, np.ones_like(cos_z), 0.0
    zen, _ = obs.sun.zenith_azimuth_deg
    return cos_z, obs.pixel_dir @ obs.sun.direction, zen


def fit_candidates(obs):
    """Every candidate pattern fitted to the photograph's patches.

    Parameters
    ----------
    obs : Observation
        The photograph's patches and sun (`core.skyfit.observation.observe`).

    Returns
    -------
    list of PatternFit
        One per ``CANDIDATES`` entry, in that order; a sun-dependent pattern is not fitted (with
        its reason) when the picture's sun is unknown.
    """
    cos_z, cos_chi, sun_zenith = _pixel_cosines(obs)
    have_sun = obs.sun.direction is not None and sun_zenith <= 90.0
    fits = []
    for cand in CANDIDATES:
        if cand.depends_on_sun and not have_sun:
            fits.append(PatternFit(cand.label, cand.name, fitted=False,
                                   reason="depends on the sun's position, which the picture does "
                                   "not show: give --sun ALT,AZ or --site and --time"))
            continue
        rel = patch_means(obs, cand.relative(cos_z, cos_chi, sun_zenith))
        found = level_and_residuals(obs.patch_lum, rel)
        if found is None:
            fits.append(PatternFit(cand.label, cand.name, fitted=False,
                                   reason="too few patches with light in both"))
            continue
        lz, rms_log, rms_rel, rms_err = found
        if cand.cie_type is not None:
            ratio = diffuse_to_zenith_ratio_sr(cand.cie_type, sun_zenith)
        else:
            mu_s = math.cos(math.radians(sun_zenith))
            ratio = hemisphere_illuminance(
                lambda cz, cc: intermediate_relative(cz, cc, sun_zenith), mu_s)
        fits.append(PatternFit(cand.label, cand.name, True, lz, lz * ratio, rms_log, rms_rel,
                               rms_err, patch_model=lz * rel))
    return fits


def rank(fits, by="rms_log"):
    """The fitted patterns, best first.

    Parameters
    ----------
    fits : iterable of PatternFit
        Fits (`fit_candidates`); those not fitted are left out.
    by : str
        One of ``RANK_BY``: ``"rms_log"`` or ``"rms_relative_luminance"``.

    Returns
    -------
    list of PatternFit
        Ascending in ``by``.

    Raises
    ------
    SkylightError
        For another ``by``.
    """
    if by not in RANK_BY:
        raise SkylightError(f"rank by {by!r}: use one of {', '.join(RANK_BY)}")
    return sorted((f for f in fits if f.fitted), key=lambda f: getattr(f, by))


def perez_relative(coefficients, cos_z, cos_chi, sun_zenith_deg):
    """L / Lz [-] of the Perez distribution with coefficients (a, b, c, d, e) [1]_.

    Parameters
    ----------
    coefficients : sequence of float
        (a, b, c, d, e) [-].
    cos_z : ndarray
        Cosine of each element's zenith angle [-] (held at 0.001 or more).
    cos_chi : ndarray
        Cosine of each element's angle to the sun [-].
    sun_zenith_deg : float
        The sun's zenith angle [deg].

    Returns
    -------
    ndarray
        (1 + a exp(b / cos Z)) (1 + c exp(d chi) + e cos^2 chi) over its value at the zenith.

    References
    ----------
    .. [1] R. Perez, R. Seals, J. Michalsky, Solar Energy 50(3), 235-245, 1993.
    """
    return _perez_from_terms(coefficients, _perez_terms(cos_z, cos_chi), sun_zenith_deg)


def _perez_terms(cos_z, cos_chi):
    """What the Perez distribution needs of each direction, computed once for a whole fit:
    1 / cos Z (held at 1000 near the horizon), the angle to the sun [rad] and its cos^2."""
    gamma = np.arccos(np.clip(cos_chi, -1.0, 1.0))
    return 1.0 / np.maximum(cos_z, 1e-3), gamma, np.cos(gamma) ** 2


def _perez_from_terms(coefficients, terms, sun_zenith_deg):
    a, b, c, d, e = coefficients
    inv_cos_z, gamma, cos2 = terms
    zs = math.radians(sun_zenith_deg)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        zenith = (1.0 + a * math.exp(b)) * (1.0 + c * math.exp(d * zs) + e * math.cos(zs) ** 2)
        return (1.0 + a * np.exp(b * inv_cos_z)) * (1.0 + c * np.exp(d * gamma) + e * cos2) \
            / zenith


def _perez_score(obs, coefficients, terms, sun_zenith):
    rel = patch_means(obs, _perez_from_terms(coefficients, terms, sun_zenith))
    if not np.all(np.isfinite(rel[obs.valid])) or np.any(rel[obs.valid] <= 0):
        return None, rel
    return level_and_residuals(obs.patch_lum, rel), rel


def fit_perez(obs):
    """The Perez all-weather sky fitted over its clearness and brightness (module docstring).

    Parameters
    ----------
    obs : Observation
        The photograph's patches and sun (`core.skyfit.observation.observe`).

    Returns
    -------
    PatternFit
        Its ``parameters`` hold eps, its bin and range, Delta, the coefficients (a..e) of that
        point and the freely fitted ones (None without scipy); not fitted (with its reason)
        without the sun's position.

    References
    ----------
    .. [1] R. Perez, R. Seals, J. Michalsky, Solar Energy 50(3), 235-245, 1993.
    """
    cos_z, cos_chi, sun_zenith = _pixel_cosines(obs)
    if obs.sun.direction is None or sun_zenith > 90.0:
        return PatternFit("perez", "Perez all-weather sky", fitted=False,
                          reason="needs the sun's position: give --sun ALT,AZ or --site and "
                          "--time")
    terms = _perez_terms(cos_z, cos_chi)
    lo_e, hi_e = math.log(CLEARNESS_LIMITS[0]), math.log(CLEARNESS_LIMITS[1] - 0.01)
    lo_d, hi_d = BRIGHTNESS_LIMITS
    best = None
    le_grid, d_grid = np.linspace(lo_e, hi_e, 15), np.linspace(lo_d, hi_d, 15)
    for _ in range(3):
        for le in le_grid:
            for delta in d_grid:
                eps = math.exp(le)
                coeffs = distribution_coefficients(eps, delta, sun_zenith)
                found, _ = _perez_score(obs, coeffs, terms, sun_zenith)
                if found is not None and (best is None or found[1] < best[0][1]):
                    best = (found, le, delta, coeffs)
        if best is None:
            break
        step_e = (le_grid[1] - le_grid[0]) * 2
        step_d = (d_grid[1] - d_grid[0]) * 2
        le_grid = np.linspace(max(lo_e, best[1] - step_e), min(hi_e, best[1] + step_e), 9)
        d_grid = np.linspace(max(lo_d, best[2] - step_d), min(hi_d, best[2] + step_d), 9)
    if best is None:
        return PatternFit("perez", "Perez all-weather sky", fitted=False,
                          reason="no clearness and brightness give a finite sky here")
    (lz, rms_log, rms_rel, rms_err), le, delta, coeffs = best
    free = _free_coefficients(obs, coeffs, terms, sun_zenith)
    mu_s = math.cos(math.radians(sun_zenith))
    dv = lz * hemisphere_illuminance(
        lambda cz, cc: perez_relative(coeffs, np.clip(cz, 0, 1), cc, sun_zenith), mu_s)
    _, rel = _perez_score(obs, coeffs, terms, sun_zenith)
    edges = (CLEARNESS_LIMITS[0], *CLEARNESS_BIN_EDGES, CLEARNESS_LIMITS[1])
    k = clearness_bin(math.exp(le))
    params = {"epsilon": math.exp(le), "clearness_bin": k,
              "epsilon_range": [edges[k - 1], edges[k]], "delta": delta,
              "coefficients": dict(zip("abcde", coeffs)), "free_fit": free}
    return PatternFit("perez", "Perez all-weather sky (eps, Delta fitted)", True, lz, dv,
                      rms_log, rms_rel, rms_err, patch_model=lz * rel, parameters=params)


def _free_coefficients(obs, start, terms, sun_zenith):
    """The five Perez coefficients fitted freely from ``start`` (scipy's least_squares on the
    log ratios); None without scipy."""
    try:  # scipy is optional: the (eps, Delta) fit stands without it
        from scipy.optimize import least_squares  # optional wheel (core.optional)
    except ImportError:
        return None
    photo = obs.patch_lum[obs.valid]

    def residuals(x):
        rel = patch_means(obs, _perez_from_terms(x, terms, sun_zenith))[obs.valid]
        if not np.all(np.isfinite(rel)) or np.any(rel <= 0):
            return np.full(photo.size, 1e3)
        r = np.log(photo) - np.log(rel)
        return r - r.mean()

    lower = [-5.0, -5.0, -20.0, -10.0, -5.0]
    upper = [5.0, 0.0, 50.0, 0.0, 5.0]
    x0 = np.clip(start, np.array(lower) + 1e-6, np.array(upper) - 1e-6)
    result = least_squares(residuals, x0, bounds=(lower, upper), max_nfev=200)
    res = residuals(result.x)
    rel = patch_means(obs, _perez_from_terms(result.x, terms, sun_zenith))[obs.valid]
    lz = float(np.exp(np.mean(np.log(photo) - np.log(rel))))
    return {"coefficients": dict(zip("abcde", (float(v) for v in result.x))),
            "zenith_luminance_cd_m2": lz, "rms_log": float(np.sqrt(np.mean(res ** 2)))}


@dataclass
class SkyFit:
    """A whole fit: the observation, every pattern's fit ranked, the Perez fit."""

    observation: object
    ranking: list
    unfitted: list
    perez: PatternFit
    rank_by: str = "rms_log"

    @property
    def best(self):
        return self.ranking[0]

    def rank_of(self, label):
        """1-based rank of a label, None when not fitted."""
        for i, f in enumerate(self.ranking):
            if f.label == label:
                return i + 1
        return None

    def as_dict(self):
        obs = self.observation
        return {"image": obs.image, "best": self.best.label, "best_name": self.best.name,
                "rank_by": self.rank_by,
                "zenith_luminance_cd_m2": self.best.zenith_luminance_cd_m2,
                "diffuse_horizontal_lux": self.best.diffuse_horizontal_lux,
                "sun": obs.sun.as_dict(),
                "ranking": [dict(rank=i + 1, **f.as_dict()) for i, f in enumerate(self.ranking)],
                "not_fitted": [f.as_dict() for f in self.unfitted],
                "perez": self.perez.as_dict(),
                "patches": {"used": int(obs.valid.sum()), "of": PATCHES,
                            "luminance_cd_m2": [None if not np.isfinite(v) else float(v)
                                                for v in obs.patch_lum],
                            "best_model_cd_m2": [None if not np.isfinite(v) else float(v)
                                                 for v in self.best.patch_model]},
                "pixels": obs.counts, "calibration_factor": obs.calibration_factor,
                "image_horizontal_illuminance_lux": obs.horizontal_illuminance_lux,
                "geometry": obs.picture_model.describe(), "notes": list(obs.notes)}


def fit_sky(image, options=None, rank_by="rms_log", perez=True):
    """Which sky was it: fit a fisheye sky picture (module docstring).

    Parameters
    ----------
    image : str, path-like or HdrImage
        A calibrated fisheye picture of the sky [cd/m2 through its calibration].
    options : FitOptions or None
        The sun, masks, calibration and lens where the header gives none; None: the defaults.
    rank_by : str
        One of ``RANK_BY``.
    perez : bool
        False leaves the Perez fit out (its grid search is most of the time).

    Returns
    -------
    SkyFit
        The observation, the ranked fits, those not fitted and the Perez fit.

    Raises
    ------
    SkylightError
        For an unknown ``rank_by``, a picture `observe` refuses, or no pattern fitted.
    """
    if rank_by not in RANK_BY:
        raise SkylightError(f"rank by {rank_by!r}: use one of {', '.join(RANK_BY)}")
    obs = observe(image, options)
    fits = fit_candidates(obs)
    ranking = rank(fits, rank_by)
    if not ranking:
        raise SkylightError("no sky pattern could be fitted to the picture's patches")
    perez_fit = fit_perez(obs) if perez else PatternFit(
        "perez", "Perez all-weather sky", fitted=False, reason="not asked for")
    return SkyFit(obs, ranking, [f for f in fits if not f.fitted], perez_fit, rank_by)
