"""Streaming merge of a bracket into a radiance map, with saturation mask and deghosting.

Each frame is read, folded into running sums and dropped before the next is read; the state per
pixel is the weighted sums (float32 RGB + one weight), the codes and index of the best-exposed
frame so far, its score, and two flags: about 24 bytes a pixel, plus one frame of codes. The
state is kept channel-first and frames are folded in strips of about 32k pixels, with
look-up tables on the integer codes for the response, the weights and the deghosting test.

The weight of a pixel in a frame is the product of

- a flat-topped hat of its darkest and of its brightest channel (whichever is lower): zero for a
  channel below ``black_limit`` (1 %) or at/above ``white_limit`` (98 % of full scale: JPEG
  encoders leave clipped highlights anywhere from 250 to 255), rising linearly from the limits to
  a flat top over the first and last eighth of the range, so all three channels are averaged with the same weights
  (no colour shifts at partial clipping);
- the inverse variance of the frame's estimate I(z) / H: H^2 / var(x), with var(x) =
  read_noise^2 + x / full_well + (dI/dz)^2 / 12 (read, photon and quantisation noise of the
  linear signal x = I(z)). Short exposures of dark pixels, where a code is mostly noise, thus
  count little (the flaw of the plain hat-weighted average in the tails of the range).

The merged value is

    E = sum_j w_j I(Z_j) / H_j / sum_j w_j            [relative radiance, 1/s]

with I the response (:mod:`response`) and H_j the frame's relative exposure (:mod:`frames`).

Saturation: a pixel whose brightest channel is at or above the white limit in *every* frame is
flagged in the mask ``saturated`` and takes the shortest exposure's value, a lower bound of its
true radiance (the sun is clipped there). Pixels with no weight that are not saturated (black in
every frame) take the value of the frame with the highest codes (an upper bound).

Deghosting (moving clouds, people): while frames are folded in, each weighted frame value is
compared with the best-exposed frame so far; where the green values disagree by more than
``ghost_floor`` (15 %) + ``ghost_k`` (3) times the sum of their relative noise (the noise model
above), the pixel is marked a ghost and finally takes the value of its best-exposed frame
(the frame whose codes are nearest mid-range) instead of the average. On by default.

References
----------
1. Debevec, P. E., Malik, J. (1997). Recovering high dynamic range radiance maps from
   photographs. SIGGRAPH 97 (weighted average, hat weights).
2. Granados, M., Ajdin, B., Wand, M., Theobalt, C., Seidel, H.-P., Lensch, H. P. A. (2010).
   Optimal HDR reconstruction with linear digital cameras. CVPR 2010 (inverse-variance weights).
3. Reinhard, E., Ward, G., et al. (2010). High Dynamic Range Imaging, 2nd ed., ch. 5
   (ghost removal by falling back to a single well-exposed frame).
"""

from dataclasses import dataclass, field

import numpy as np

from ..errors import SkylightError
from .response import linear_response

#: Pixels processed at a time: small enough for the temporaries to stay in the CPU cache.
STRIP_PIXELS = 32768
#: Default limits of the weights [fraction of full scale]: JPEG encoders leave clipped
#: highlights anywhere from 250 to 255, so "white" starts at 98 % (code 250 of 255).
BLACK_LIMIT = 0.01
WHITE_LIMIT = 0.98
#: Score scale: scores are stored as int16 thousandths.
_SCORE_SCALE = 1000
#: Hat value (thousandths) above which the hat is flat (reached 1/8 of the range from a limit).
PLATEAU = 250
#: Frames darker on average than the previous (shorter) frame by more than this many 8-bit codes
#: mean the exposures are out of order.
ORDER_TOLERANCE_CODES = 3.0


@dataclass
class MergeResult:
    """A merged radiance map.

    Attributes
    ----------
    rgb : ndarray float32 (H, W, 3)
        Relative radiance [1/s] (response / relative exposure); calibrate for cd/m2.
    saturated : ndarray bool (H, W)
        Saturated in every frame (value is a lower bound).
    weight : ndarray float32 (H, W)
        Sum of the frames' weights (0: no frame was well exposed) [-].
    ghost : ndarray bool (H, W)
        Frames disagreed beyond noise; the value is the best-exposed frame's.
    metadata : dict
        How the map was made (frames, response, settings, fractions flagged).
    """

    rgb: np.ndarray
    saturated: np.ndarray
    weight: np.ndarray
    ghost: np.ndarray
    metadata: dict = field(default_factory=dict)


def _score_luts(bit_depth, low, high):
    """int16 score tables (thousandths) for the darkest and the brightest channel's code.

    score = hat(x) in [-1, 1] (unclipped: negative below ``low``), and -2 for a brightest
    channel at or above ``high`` (saturated: all saturated frames tie, so the first, shortest
    one stays best). Weight = clip(score, 0, PLATEAU). Also returns the first saturated code.
    """
    n = 1 << bit_depth
    x = np.arange(n) / (n - 1.0)
    mid = 0.5 * (low + high)
    hat = np.maximum(np.where(x <= mid, (x - low) / (mid - low), (high - x) / (high - mid)), -1.0)
    white_code = int(np.ceil(high * (n - 1) - 1e-9))
    s_max = np.where(np.arange(n) >= white_code, -2.0, hat)
    to_int = lambda s: np.round(s * _SCORE_SCALE).astype(np.int16)  # noqa: E731
    return to_int(hat), to_int(s_max), white_code


def _noise_luts(response, bit_depth, read_noise, full_well):
    """Noise of the linear signal per code of the green channel.

    The linear signal x = I(z) (1 at full scale) has variance read_noise^2 + x / full_well
    (read and photon noise) + (dI/dz)^2 / 12 (quantisation of the code) [-].

    Returns
    -------
    variance : ndarray float64 (codes,)
        Variance of x [-].
    relative_sigma : ndarray float32 (codes,)
        sqrt(variance) / x: relative noise of a frame's radiance estimate [-].
    """
    x = response.linear_lut(bit_depth)[:, 1].astype(np.float64)
    step = np.gradient(x)
    variance = read_noise ** 2 + x / full_well + step ** 2 / 12.0
    return variance, (np.sqrt(variance) / np.maximum(x, 1e-12)).astype(np.float32)


def _ghost_table(lut_green, relative_sigma, inv_exposure, floor, k):
    """Disagreement of frame j with an earlier best frame b, as a table over (b, code_b, code_j).

    True where |I(z_j)/H_j - I(z_b)/H_b| > (floor + k (sigma(z_j) + sigma(z_b))) I(z_b)/H_b,
    flattened for the key (b << 16) | (z_b << 8) | z_j (8-bit frames, j = len(inv_exposure) - 1).
    """
    v = lut_green.astype(np.float64)
    vj = v * inv_exposure[-1]
    table = np.empty((len(inv_exposure) - 1, v.size, v.size), dtype=bool)
    tol = floor + k * (relative_sigma[:, None] + relative_sigma[None, :])  # (z_b, z_j)
    for b in range(len(inv_exposure) - 1):
        vb = v * inv_exposure[b]
        table[b] = np.abs(vj[None, :] - vb[:, None]) > tol * vb[:, None]
    return table.ravel()


def _max3(z):
    return np.maximum(np.maximum(z[..., 0], z[..., 1]), z[..., 2])


def _min3(z):
    return np.minimum(np.minimum(z[..., 0], z[..., 1]), z[..., 2])


def merge_bracket(bracket, response=None, deghost=True, ghost_floor=0.15, ghost_k=3.0,
                  read_noise=1e-3, full_well=1e4, black_limit=BLACK_LIMIT, white_limit=WHITE_LIMIT,
                  align=False, reader=None, progress=None):
    """Merge a bracket into a relative radiance map, one frame at a time.

    Parameters
    ----------
    bracket : frames.Bracket
        Frames sorted by increasing relative exposure.
    response : response.ResponseCurve, optional
        The camera response; required for display-referred frames, linear for RAW.
    deghost : bool
        Fall back to the best-exposed frame where frames disagree beyond noise (default on).
    ghost_floor : float
        Relative difference always tolerated (response and flare errors) [-].
    ghost_k : float
        Multiple of the combined quantisation noise tolerated [-].
    read_noise : float
        Read noise of the linear signal as a fraction of full scale [-].
    full_well : float
        Photo-electrons at full scale (photon noise: variance x / full_well) [-].
    black_limit, white_limit : float
        Fractions of full scale below / at or above which a channel carries no weight; a pixel
        whose brightest channel is at or above ``white_limit`` in every frame is saturated.
    align : bool
        Align hand-held frames to the middle exposure by median threshold bitmaps (integer shifts).
    reader : callable, optional
        ``reader(frame) -> codes`` instead of reading the file (frames already in memory).
    progress : callable, optional
        Called with the fraction done after each frame.

    Returns
    -------
    MergeResult
    """
    frames = bracket.frames
    if len(frames) < 2:
        raise SkylightError("HDR assembly needs at least two exposures")
    if response is None:
        if not bracket.is_raw:
            raise SkylightError("display-referred frames need a camera response: give a profile "
                                "or .rsp file, or recover it from the bracket")
        response = linear_response()
    read = reader or (lambda f: f.read_codes())
    bits = bracket.bit_depth
    h, w = bracket.shape
    lut = response.linear_lut(bits)  # (n, 3) float32 relative exposure per code
    s_min_lut, s_max_lut, white_code = _score_luts(bits, black_limit, white_limit)
    variance, noise_lut = _noise_luts(response, bits, read_noise, full_well)
    full = float((1 << bits) - 1)

    # running state, planar (channel-first) so that every per-channel operation is contiguous
    num = np.zeros((3, h, w), dtype=np.float32)
    den = np.zeros((h, w), dtype=np.float32)
    best_codes = np.zeros((3, h, w), dtype=np.uint8 if bits == 8 else np.uint16)
    best_index = np.zeros((h, w), dtype=np.uint8)
    best_score = np.full((h, w), np.iinfo(np.int16).min, dtype=np.int16)
    saturated = np.ones((h, w), dtype=bool)
    ghost = np.zeros((h, w), dtype=bool)
    exposures = np.array([f.relative_exposure for f in frames])
    inv_exposure = (1.0 / exposures).astype(np.float32)
    # inverse-variance weight of a frame's estimate I(z) / H: H^2 / var(z) (H in seconds, var
    # relative to its minimum), so that weight sums of different brackets compare
    precision = exposures[:, None] ** 2 * (variance.min() / variance)[None, :]
    precision = precision.astype(np.float32)

    shifts = [(0, 0)] * len(frames)
    if align:
        from .align import frame_shifts
        shifts = frame_shifts(frames, read)

    previous_mean = None
    rows = max(1, STRIP_PIXELS // w)
    for j, frame in enumerate(frames):
        codes = read(frame)
        if codes.shape[:2] != (h, w):
            raise SkylightError(f"{frame.path}: {codes.shape[1]}x{codes.shape[0]} px differs from the "
                                f"bracket's {w}x{h}; merge frames of one size only")
        if shifts[j] != (0, 0):
            from .align import shifted
            codes = shifted(codes, *shifts[j])
        mean = float(codes[::16, ::16].mean()) * 255.0 / full
        if previous_mean is not None and mean < previous_mean - ORDER_TOLERANCE_CODES:
            raise SkylightError(f"{frame.path.name} is darker (mean code {mean:.1f}) than "
                                f"{frames[j - 1].path.name} ({previous_mean:.1f}) although its "
                                "exposure is longer: the exposures are out of order; check the "
                                "EXIF data or the exposure list")
        previous_mean = mean
        frame_lut = [np.ascontiguousarray(lut[:, c] * inv_exposure[j]) for c in range(3)]
        frame_precision = precision[j]
        ghost_table = None
        if deghost and j > 0 and bits == 8:
            ghost_table = _ghost_table(lut[:, 1], noise_lut, inv_exposure[:j + 1], ghost_floor,
                                       ghost_k)
        def fold(r0, r1, z):
            """Fold rows r0:r1 of this frame (codes z) into the state; temporaries die here."""
            zi = [z[..., c].astype(np.intp) for c in range(3)]  # np.take is fastest on intp
            zmax = _max3(z)
            score = np.minimum(np.take(s_min_lut, _min3(z).astype(np.intp)),
                               np.take(s_max_lut, zmax.astype(np.intp)))
            wgt = np.clip(score, 0, PLATEAU).astype(np.float32)
            wgt *= np.take(frame_precision, zi[1])
            for c in range(3):
                v = np.take(frame_lut[c], zi[c])
                v *= wgt
                num[c, r0:r1] += v
            den[r0:r1] += wgt
            saturated[r0:r1] &= zmax >= white_code
            bs = best_score[r0:r1]
            if j == 0:
                bs[...] = score
                for c in range(3):
                    best_codes[c, r0:r1] = z[..., c]
                return
            if deghost:
                check = (score > 0) & (bs > 0)
                bc = best_codes[1, r0:r1]
                bi = best_index[r0:r1]
                if ghost_table is not None:
                    key = bi.astype(np.intp) << 16
                    key |= bc.astype(np.intp) << 8
                    key |= zi[1]
                    check &= np.take(ghost_table, key)
                else:
                    best_g = np.take(lut[:, 1], bc.astype(np.intp)) * np.take(inv_exposure, bi)
                    tol = ghost_floor + ghost_k * (np.take(noise_lut, zi[1]) + np.take(noise_lut, bc))
                    check &= np.abs(np.take(frame_lut[1], zi[1]) - best_g) > tol * best_g
                ghost[r0:r1] |= check
            better = score > bs
            better |= (score == bs) & (score < 0) & (score >= -_SCORE_SCALE)
            np.copyto(bs, score, where=better)
            np.copyto(best_index[r0:r1], j, where=better)
            for c in range(3):
                np.copyto(best_codes[c, r0:r1], z[..., c], where=better)

        for r0 in range(0, h, rows):
            r1 = min(h, r0 + rows)
            fold(r0, r1, codes[r0:r1])
        del codes
        if progress:
            progress((j + 1) / len(frames))

    if not np.any(den > 0):
        where = "saturated" if saturated.all() else "saturated or black"
        raise SkylightError(f"every pixel is {where} in every frame "
                            f"({', '.join(f.path.name for f in frames)}): no usable exposure; "
                            "shoot a bracket that includes darker and brighter frames")
    # final values strip by strip, in place (no full-size temporaries): the weighted mean, or
    # the best-exposed frame's value where no frame has weight or the frames disagree (ghosts);
    # then the state is dropped before the channel-first sums become the interleaved picture
    def finish(r0, r1):
        """Final values of rows r0:r1, in place in ``num``; returns the unweighted pixel count."""
        d = den[r0:r1]
        fallback = d <= 0
        count = int(np.count_nonzero(fallback))
        if deghost:
            fallback |= ghost[r0:r1]
        scale = np.take(inv_exposure, best_index[r0:r1].astype(np.intp))
        safe = np.where(fallback, 1.0, d)
        for c in range(3):
            plane = num[c, r0:r1]
            plane /= safe
            best = np.take(lut[:, c], best_codes[c, r0:r1].astype(np.intp)) * scale
            np.copyto(plane, best, where=fallback)
        return count

    unweighted = sum(finish(r0, min(h, r0 + rows)) for r0 in range(0, h, rows))
    unweighted_fraction = unweighted / float(h * w)
    del best_codes, best_score, best_index
    rgb = np.empty((h, w, 3), dtype=np.float32)
    for c in range(3):
        rgb[..., c] = num[c]
    del num
    metadata = {
        "frames": [f.describe() for f in frames],
        "response": response.method,
        "response_camera": response.camera,
        "weights": f"inverse variance x flat-topped hat of darkest and brightest channel, zero "
                   f"below {black_limit} and from {white_limit} of full scale",
        "saturated_code": white_code,
        "deghost": bool(deghost),
        "ghost_fraction": float(ghost.mean()) if deghost else 0.0,
        "saturated_fraction": float(saturated.mean()),
        "unweighted_fraction": unweighted_fraction,
        "aligned_shifts_px": [list(s) for s in shifts] if align else None,
        "notes": list(bracket.notes),
    }
    if not deghost:
        ghost[:] = False
    return MergeResult(rgb, saturated, den, ghost, metadata)
