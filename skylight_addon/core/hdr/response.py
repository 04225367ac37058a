"""Camera response: recovery from a bracket, camera profiles, hdrgen ``.rsp`` files.

The response is kept as its logarithmic inverse g(z) = ln I(z) per channel on ``levels`` codes
(256): I(z) is the relative exposure [-] that produces code z, normalised so that I = 1 at the
highest trusted code. A frame's merged value is I(z) / H with H its relative exposure.

Two recovery methods:

- Debevec and Malik (1997) [1]: least squares on g with a smoothness term (lambda) and hat
  weights, solved per channel over samples chosen by Grossberg and Nayar's (2003) histogram
  method [2] (codes at equal quantiles of each frame's cumulative histogram: the brightness
  transfer between frames needs no registration and covers every code present).
- Robertson, Borman and Stevenson (2003) [3]: alternating maximum-likelihood estimates of the
  radiances and of I(z), on a spatially stratified grid of pixels, with Gaussian weights.

References
----------
1. Debevec, P. E., Malik, J. (1997). Recovering high dynamic range radiance maps from
   photographs. SIGGRAPH 97, 369-378.
2. Grossberg, M. D., Nayar, S. K. (2003). Determining the camera response from images: what is
   knowable? IEEE PAMI 25(11), 1455-1467.
3. Robertson, M. A., Borman, S., Stevenson, R. L. (2003). Estimation-theoretic approach to
   dynamic range enhancement using multiple exposures. J. Electronic Imaging 12(2), 219-228.
"""

import datetime
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..atomic import write_json
from ..errors import SkylightError
from ..optional import require
from ..provenance import Provenance

CHANNELS = ("red", "green", "blue")
PROFILE_FORMAT = "skylight-camera-profile"
#: Codes of the response table (8-bit resolution; 16-bit frames interpolate it).
LEVELS = 256
#: Normalised codes below / above which a pixel carries no weight (near black / near white).
WEIGHT_LOW = 0.01
WEIGHT_HIGH = 0.99


def hat_weights(levels=LEVELS, low=WEIGHT_LOW, high=WEIGHT_HIGH):
    """Debevec and Malik's hat weighting over codes 0..levels-1 [-].

    w(x) = x - low for x <= (low + high) / 2, high - x above, with x = z / (levels - 1);
    normalised to a maximum of 1 and clipped at 0.

    Parameters
    ----------
    levels : int
        Codes.
    low, high : float
        Normalised codes outside which the weight is 0 [-].

    Returns
    -------
    ndarray (levels,)
        The weights, peak 1 in the middle.

    References
    ----------
    .. [1] P. E. Debevec, J. Malik, SIGGRAPH 1997, eq. 4.

    Examples
    --------
    >>> [round(float(v), 3) for v in hat_weights(5, 0.0, 1.0)]
    [0.0, 0.5, 1.0, 0.5, 0.0]
    """
    x = np.linspace(0.0, 1.0, levels)
    w = np.where(x <= 0.5 * (low + high), x - low, high - x)
    w = w / w.max()
    return np.clip(w, 0.0, None)


def grossberg_samples(histograms, n_samples=1000):
    """Codes at equal quantiles of each frame's histogram (Grossberg and Nayar 2003).

    Parameters
    ----------
    histograms : ndarray, shape (frames, levels, channels)
        Pixel counts per code.
    n_samples : int
        Number of quantiles in [0, 1].

    Returns
    -------
    ndarray of int, shape (n_samples, frames, channels)
        Code of each quantile in each frame and channel.
    """
    histograms = np.asarray(histograms, dtype=np.float64)
    cdf = np.cumsum(histograms, axis=1)
    cdf /= cdf[:, -1:, :]
    q = np.linspace(0.0, 1.0, n_samples)
    out = np.empty((n_samples, histograms.shape[0], histograms.shape[2]), dtype=np.int64)
    for j in range(histograms.shape[0]):
        for c in range(histograms.shape[2]):
            out[:, j, c] = np.minimum(np.searchsorted(cdf[j, :, c], q, side="left"),
                                      histograms.shape[1] - 1)
    return out


def solve_debevec(codes, log_exposures, smoothness=30.0, weights=None, levels=LEVELS):
    """Debevec and Malik's g_solve for one channel.

    Minimises sum_ij [w(Z_ij) (g(Z_ij) - ln E_i - ln t_j)]^2 + lambda^2 sum_z [w(z) g''(z)]^2 with
    g(levels // 2) = 0, by sparse least squares (minimum-norm for codes no equation reaches).

    Parameters
    ----------
    codes : ndarray of int, shape (samples, frames)
        Z_ij, codes in 0..levels-1.
    log_exposures : ndarray, shape (frames,)
        ln t_j (or ln of the relative exposure) [ln s].
    smoothness : float
        lambda [-].
    weights : ndarray, shape (levels,), optional
        w(z); Debevec's hat (:func:`hat_weights`) by default.
    levels : int

    Returns
    -------
    g : ndarray, shape (levels,)
        ln relative exposure per code.
    log_irradiance : ndarray, shape (samples,)
        ln E_i of the samples.
    """
    require("scipy", "Camera response recovery")
    import scipy.sparse as sp  # optional wheel (core.optional)

    z = np.asarray(codes, dtype=np.int64)
    b_j = np.asarray(log_exposures, dtype=np.float64)
    w = hat_weights(levels) if weights is None else np.asarray(weights, dtype=np.float64)
    n_s, n_f = z.shape
    wij = w[z]
    # Data rows: w_ij g(Z_ij) - w_ij lE_i = w_ij B_j. The lE block of the normal equations is
    # diagonal, so lE is eliminated (Schur complement) and the small system in g is solved by
    # minimum-norm least squares; lE follows by back-substitution.
    rows = np.arange(n_s * n_f)
    a_g = sp.csr_matrix((wij.ravel(), (rows, z.ravel())), shape=(n_s * n_f, levels))
    a_e = sp.csr_matrix((-wij.ravel(), (rows, np.repeat(np.arange(n_s), n_f))), shape=(n_s * n_f, n_s))
    b = (wij * b_j[None, :]).ravel()
    d = np.asarray(a_e.multiply(a_e).sum(axis=0)).ravel()
    d_inv = np.where(d > 0, 1.0 / np.where(d > 0, d, 1.0), 0.0)
    gte = (a_g.T @ a_e).toarray()
    m = (a_g.T @ a_g).toarray() - (gte * d_inv[None, :]) @ gte.T
    rhs = a_g.T @ b - (gte * d_inv[None, :]) @ (a_e.T @ b)
    # g(mid) = 0 and the smoothness rows lambda w(z) (g(z-1) - 2 g(z) + g(z+1)) = 0
    anchor = np.zeros(levels)
    anchor[levels // 2] = 1.0
    m += np.outer(anchor, anchor)
    i = np.arange(1, levels - 1)
    lap = np.zeros((levels - 2, levels))
    lap[i - 1, i - 1] = 1.0
    lap[i - 1, i] = -2.0
    lap[i - 1, i + 1] = 1.0
    lap *= (smoothness * w[i])[:, None]
    m += lap.T @ lap
    g = np.linalg.lstsq(m, rhs, rcond=1e-13)[0]
    log_irradiance = d_inv * (a_e.T @ b - gte.T @ g)
    return g, log_irradiance


def solve_robertson(codes, exposures, levels=LEVELS, iterations=30, tolerance=1e-3):
    """Robertson et al. (2003) for one channel.

    Alternates E_i = sum_j w_ij t_j I(Z_ij) / sum_j w_ij t_j^2 and I(m) = mean of t_j E_i over
    the observations with Z_ij = m, normalising I(levels // 2) = 1, until I changes by less than
    ``tolerance`` (relative RMS).

    Parameters
    ----------
    codes : ndarray of int, shape (pixels, frames)
        Each pixel's code in each frame, 0..levels-1.
    exposures : ndarray, shape (frames,)
        Relative exposures t_j [s].
    levels : int
        Codes of the response table.
    iterations : int
        Most alternations.
    tolerance : float
        Relative RMS change of I that ends them [-].

    Returns
    -------
    ndarray, shape (levels,)
        g = ln I per code (codes never observed interpolated).

    References
    ----------
    .. [1] M. A. Robertson, S. Borman, R. L. Stevenson, "Estimation-theoretic approach to
       dynamic range enhancement using multiple exposures", Journal of Electronic Imaging
       12(2), 219-228, 2003.
    """
    z = np.asarray(codes, dtype=np.int64)
    t = np.asarray(exposures, dtype=np.float64)
    x = np.linspace(0.0, 1.0, levels)
    w = np.exp(-4.0 * (x - 0.5) ** 2 / 0.25) * (hat_weights(levels) > 0)
    inv = np.maximum(x, 0.5 / (levels - 1)) ** 2.2  # start: a display gamma (faster convergence)
    inv /= inv[levels // 2]
    wz = w[z]
    counts = np.bincount(z.ravel(), minlength=levels).astype(np.float64)
    observed = counts > 0
    for _ in range(iterations):
        num = (wz * t * inv[z]).sum(axis=1)
        den = (wz * t * t).sum(axis=1)
        e = np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)
        sums = np.bincount(z.ravel(), weights=(t[None, :] * e[:, None]).ravel(), minlength=levels)
        new = inv.copy()
        new[observed] = sums[observed] / counts[observed]
        new = np.interp(x, x[observed & (new > 0)], new[observed & (new > 0)])
        new /= new[levels // 2]
        change = np.sqrt(np.mean((new / inv - 1.0) ** 2))
        inv = new
        if change < tolerance:
            break
    return np.log(inv)


def _clean_log_response(g, weights):
    """Hold g constant beyond the codes that carry weight and make it non-decreasing."""
    g = np.array(g, dtype=np.float64)
    trusted = np.nonzero(weights > 0)[0]
    lo, hi = trusted[0], trusted[-1]
    g[:lo] = g[lo]
    g[hi + 1:] = g[hi]
    g = np.maximum.accumulate(g)
    return g - g[hi]


@dataclass
class ResponseCurve:
    """A camera's logarithmic inverse response per channel.

    Attributes
    ----------
    log_response : ndarray, shape (levels, 3)
        g = ln I per code and channel [ln of relative exposure]; I = 1 at the highest trusted code.
    method : str
        "debevec1997", "robertson2003", "rsp", "linear" (RAW) or "profile".
    camera, lens : str
    created : str
        ISO 8601 time the response was made.
    details : dict
        How it was made (frames, samples, lambda, source file).
    """

    log_response: np.ndarray
    method: str
    camera: str = ""
    lens: str = ""
    created: str = ""
    details: dict = field(default_factory=dict)

    @property
    def levels(self):
        return self.log_response.shape[0]

    def linear_lut(self, bit_depth):
        """I(code) for every code of a ``bit_depth``-bit frame, shape (2**bit_depth, 3), float32.

        Between the table's codes g = ln I is interpolated linearly in ln z (z the normalised
        code), which is exact for a linear (RAW) or power-law response; below the table's
        first non-zero code, linearly in z. On the table's own codes the values are the table's.
        """
        n = 1 << bit_depth
        x = np.linspace(0.0, 1.0, self.levels)
        xs = np.linspace(0.0, 1.0, n)
        low = xs < x[1]
        log_xs = np.log(np.maximum(xs, x[1]))
        out = np.empty((n, 3))
        for c in range(3):
            g = self.log_response[:, c]
            v = np.interp(log_xs, np.log(x[1:]), g[1:])
            v[low] = np.interp(xs[low], x[:2], g[:2])
            out[:, c] = np.exp(v)
        return out.astype(np.float32)

    def to_profile(self):
        """The camera profile as a JSON-ready dict."""
        return {
            "format": PROFILE_FORMAT,
            "version": 1,
            "camera": self.camera,
            "lens": self.lens,
            "method": self.method,
            "created": self.created,
            "levels": self.levels,
            "response_ln_relative_exposure": {name: [round(float(v), 8) for v in self.log_response[:, c]]
                                              for c, name in enumerate(CHANNELS)},
            "details": self.details,
        }

    def save(self, path, overwrite=False, command=""):
        """Write the camera profile JSON (atomically) for later brackets from the same camera;
        ``command`` (what recovered it) goes into its record."""
        return write_json(path, self.to_profile(), overwrite=overwrite,
                          provenance=Provenance(command=command))


def now_iso():
    """The current UTC time in ISO 8601, to the second, for a response's record.

    Returns
    -------
    str
        E.g. ``2026-06-21T12:00:00+00:00``.
    """
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def linear_response(levels=LEVELS):
    """The identity response of a linear (RAW) frame: I(z) = z / (levels - 1), floored above zero.

    Parameters
    ----------
    levels : int
        Codes of the table.

    Returns
    -------
    ResponseCurve
        Method ``linear``; code 0 is held at half a code.

    Examples
    --------
    >>> import math
    >>> curve = linear_response(256)
    >>> round(math.exp(float(curve.log_response[128, 0])), 6) == round(128 / 255, 6)
    True
    """
    x = np.linspace(0.0, 1.0, levels)
    g = np.log(np.maximum(x, 0.5 / (levels - 1)))
    return ResponseCurve(np.stack([g, g, g], axis=1), "linear", created=now_iso(),
                         details={"note": "RAW read linearly: black level subtracted, no curve"})


def load_profile(path):
    """Read a camera profile JSON written by ``ResponseCurve.save``.

    Parameters
    ----------
    path : str or path-like
        The profile.

    Returns
    -------
    ResponseCurve
        Its response per channel and record.

    Raises
    ------
    SkylightError
        For a file that cannot be read, is not a skylight profile, or whose response is not a
        finite, increasing table per channel.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, RecursionError):
        raise SkylightError(f"{path}: not a JSON camera profile (not UTF-8 text, or nested too "
                            "deep); give a profile saved by `skylight merge --recover "
                            "--save-profile FILE`, or an hdrgen .rsp file") from None
    except OSError as err:
        raise SkylightError(f"cannot read camera profile {path}: {err.strerror}; check the "
                            "path given to --profile") from err
    except json.JSONDecodeError as err:
        raise SkylightError(f"{path}: not a JSON camera profile ({err.msg}, line {err.lineno}); "
                            "give a profile saved by `skylight merge --recover --save-profile FILE`") from err
    if not isinstance(data, dict) or data.get("format") != PROFILE_FORMAT:
        raise SkylightError(f"{path}: not a skylight camera profile (no \"format\": "
                            f"\"{PROFILE_FORMAT}\"); give a profile saved by `skylight merge --recover --save-profile FILE`")
    try:
        table = np.array([data["response_ln_relative_exposure"][c] for c in CHANNELS], dtype=np.float64).T
    except (KeyError, TypeError, ValueError) as err:
        raise SkylightError(f"{path}: camera profile without a response per channel ({err}); "
                            "give a profile saved by `skylight merge --recover --save-profile FILE`") from err
    if table.ndim != 2 or table.shape[0] < 2 or not np.all(np.isfinite(table)):
        raise SkylightError(f"{path}: camera profile response is not a finite table per "
                            "channel; give a profile saved by `skylight merge --recover --save-profile FILE`")
    if np.any(np.diff(table, axis=0) < 0):
        raise SkylightError(f"{path}: camera profile response decreases somewhere; recover it again")
    details = dict(data.get("details") or {})
    details["profile_file"] = path.name
    return ResponseCurve(table, data.get("method", "profile"), data.get("camera", ""),
                         data.get("lens", ""), data.get("created", ""), details)


def read_rsp(path, levels=LEVELS):
    """Read an hdrgen / Photosphere ``.rsp`` response file.

    Each of three lines (red, green, blue) holds the order n and n + 1 coefficients, highest
    power first, of a polynomial mapping the normalised code x = z / (levels - 1) to relative
    exposure, with f(1) = 1. Codes where f <= 0 take the first positive value; wiggles below 0.1 %
    of f(1) are flattened, larger decreases are an error.

    Parameters
    ----------
    path : str or path-like
        The ``.rsp`` file.
    levels : int
        Codes of the table.

    Returns
    -------
    ResponseCurve
        Method ``rsp``, ln f(x) / f(1) per code.

    Raises
    ------
    SkylightError
        For a file that cannot be read, not three lines, coefficients that are not numbers or not
        order + 1, or a polynomial that is not an increasing response.

    References
    ----------
    .. [1] G. Ward, hdrgen man page (Anyhere Software): the response file's polynomials.
    """
    path = Path(path)
    try:
        lines = [ln.split() for ln in path.read_text(encoding="ascii", errors="replace").splitlines()
                 if ln.strip()]
    except OSError as err:
        raise SkylightError(f"cannot read response file {path}: {err.strerror}; check the "
                            "path given to --profile") from err
    if len(lines) != 3:
        raise SkylightError(f"{path}: an .rsp file has 3 lines (red, green, blue); found "
                            f"{len(lines)}; give the file hdrgen or pfshdrcalibrate wrote")
    x = np.linspace(0.0, 1.0, levels)
    table = np.empty((levels, 3))
    for c, fields in enumerate(lines):
        try:
            order = int(fields[0])
            coeffs = np.array([float(v) for v in fields[1:]])
        except (ValueError, IndexError) as err:
            raise SkylightError(f"{path}, line {c + 1}: not 'ORDER COEFFS...' numbers; give "
                                "the file hdrgen wrote") from err
        if order < 1 or coeffs.size != order + 1:
            raise SkylightError(f"{path}, line {c + 1}: order {order} needs {order + 1} coefficients, "
                                f"found {coeffs.size}")
        f = np.polyval(coeffs, x)
        positive = np.nonzero(f > 0)[0]
        if positive.size == 0 or np.any(np.diff(f[positive[0]:]) < -1e-3 * abs(f[-1])):
            raise SkylightError(f"{path}, line {c + 1}: the polynomial is not an increasing "
                                "response; recover the response again (--recover)")
        f[:positive[0]] = f[positive[0]]
        f = np.maximum.accumulate(f)  # flatten wiggles of a fitted polynomial
        table[:, c] = np.log(f / np.polyval(coeffs, 1.0))
    return ResponseCurve(table, "rsp", created="", details={"rsp_file": path.name})


def load_response(path):
    """A response from a camera profile (``.json``) or an hdrgen ``.rsp`` file.

    Parameters
    ----------
    path : str or path-like
        The file (``--profile``).

    Returns
    -------
    ResponseCurve
        `read_rsp` for ``.rsp``, else `load_profile`.

    Raises
    ------
    SkylightError
        For a missing file, or what the reader refuses.
    """
    path = Path(path)
    if not path.is_file():
        raise SkylightError(f"response file {path} not found; check the path given to "
                            "--profile")
    return read_rsp(path) if path.suffix.lower() == ".rsp" else load_profile(path)


def _level_codes(codes, bit_depth, levels=LEVELS):
    """Frame codes reduced to ``levels`` table codes (16-bit frames: the top 8 bits)."""
    if bit_depth == 8:
        return codes
    return (codes.astype(np.uint32) * (levels - 1) // ((1 << bit_depth) - 1)).astype(np.uint16)


def _read(frame, reader):
    return reader(frame) if reader is not None else frame.read_codes()


def bracket_histograms(bracket, levels=LEVELS, progress=None, reader=None):
    """Per-frame, per-channel code histograms, reading one frame at a time.

    Parameters
    ----------
    bracket : Bracket
        The frames.
    levels : int
        Codes (16-bit frames are reduced to their top 8 bits).
    progress : callable or None
        Called with the fraction of the frames read.
    reader : callable or None
        ``reader(frame) -> codes`` instead of reading the files.

    Returns
    -------
    ndarray of int64 (frames, levels, 3)
        Pixel counts.
    """
    hist = np.zeros((len(bracket.frames), levels, 3), dtype=np.int64)
    for j, frame in enumerate(bracket.frames):
        codes = _level_codes(_read(frame, reader), frame.bit_depth, levels)
        for c in range(3):
            hist[j, :, c] = np.bincount(codes[..., c].ravel(), minlength=levels)[:levels]
        if progress:
            progress((j + 1) / len(bracket.frames))
    return hist


def bracket_grid_samples(bracket, max_pixels=40000, levels=LEVELS, reader=None):
    """Codes of a regular pixel grid in every frame (one frame at a time).

    Parameters
    ----------
    bracket : Bracket
        The frames.
    max_pixels : int
        Most grid pixels.
    levels : int
        Codes (16-bit frames are reduced to their top 8 bits).
    reader : callable or None
        ``reader(frame) -> codes`` instead of reading the files.

    Returns
    -------
    ndarray of int64 (pixels, frames, 3)
        The codes.
    """
    h, w = bracket.shape
    step = max(1, int(np.ceil(np.sqrt(h * w / max_pixels))))
    out = []
    for frame in bracket.frames:
        codes = _level_codes(_read(frame, reader)[step // 2::step, step // 2::step], frame.bit_depth,
                             levels)
        out.append(codes.reshape(-1, 3))
    return np.stack(out, axis=1).astype(np.int64)


def recover_response(bracket, method="debevec", smoothness=30.0, n_samples=1000, progress=None,
                     reader=None):
    """Recover the camera response from a bracket (per channel).

    Parameters
    ----------
    bracket : Bracket
        Display-referred frames (a RAW bracket is linear and needs no recovery).
    method : {"debevec", "robertson"}
        Debevec and Malik's least squares [1]_ or Robertson et al.'s estimation [2]_.
    smoothness : float
        Debevec and Malik's lambda [-].
    n_samples : int
        Grossberg quantiles (Debevec) [-].
    progress : callable, optional
        Fraction of the frames read.
    reader : callable, optional
        ``reader(frame) -> codes`` instead of reading the files (frames in memory).

    Returns
    -------
    ResponseCurve
        ln I per code and channel, with the recovery's details; linear for a RAW bracket.

    Raises
    ------
    SkylightError
        For an unknown method, or frames that do not overlap in exposure.

    References
    ----------
    .. [1] P. E. Debevec, J. Malik, "Recovering high dynamic range radiance maps from
       photographs", SIGGRAPH 1997.
    .. [2] M. A. Robertson, S. Borman, R. L. Stevenson, Journal of Electronic Imaging 12(2),
       219-228, 2003.
    """
    if bracket.is_raw:
        return linear_response()
    frames = bracket.frames
    if len({f.f_number for f in frames}) > 1 or len({f.nd_transmittance for f in frames}) > 1:
        frames_note = "frames at several apertures/filters: exposures include N^2 and ND"
    else:
        frames_note = ""
    log_h = np.log([f.relative_exposure for f in frames])
    w = hat_weights()
    if method == "debevec":
        samples = grossberg_samples(bracket_histograms(bracket, progress=progress, reader=reader),
                                    n_samples)
        g = np.stack([solve_debevec(samples[..., c], log_h, smoothness, w)[0] for c in range(3)], axis=1)
        details = {"samples": "Grossberg and Nayar 2003 histogram quantiles", "n_samples": n_samples,
                   "lambda": smoothness, "weights": f"hat ({WEIGHT_LOW}, {WEIGHT_HIGH})"}
    elif method == "robertson":
        grid = bracket_grid_samples(bracket, reader=reader)
        exposures = np.exp(log_h)
        g = np.stack([solve_robertson(grid[..., c], exposures) for c in range(3)], axis=1)
        details = {"samples": "regular pixel grid", "n_pixels": int(grid.shape[0]),
                   "weights": "Gaussian, zero outside the hat's domain"}
    else:
        raise SkylightError(f"unknown response recovery method {method!r}; use debevec or robertson")
    if not np.all(np.isfinite(g)):
        raise SkylightError("response recovery failed (the frames do not overlap in exposure); "
                            "shoot a bracket with steps of at most 2-3 stops")
    g = np.stack([_clean_log_response(g[:, c], w) for c in range(3)], axis=1)
    details.update({"frames": [f.path.name for f in frames], "relative_exposures_s":
                    [float(np.exp(v)) for v in log_h]})
    if frames_note:
        details["note"] = frames_note
    first = frames[0]
    return ResponseCurve(g, {"debevec": "debevec1997", "robertson": "robertson2003"}[method],
                         camera=first.camera, lens=first.lens, created=now_iso(), details=details)
