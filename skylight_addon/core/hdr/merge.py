"""Streaming merge of a bracket into a radiance map, with saturation mask and deghosting.

Each frame is read, folded into running sums and dropped; the state per pixel is the weighted
sums (float32 RGB + one weight), the codes and index of the best-exposed frame so far, its
score, and two flags: 21 bytes a pixel (8-bit frames), plus the codes of the frame being
folded and of the ``DECODE_AHEAD`` frames decoded meanwhile in the background. The state is interleaved like
the picture, so the sums become the result in place (no float64, no second float32 copy), and
each frame is folded in strips of about 64k pixels by ``FOLD_THREADS`` threads at once, with
look-up tables indexed by the integer codes themselves for the response, the weights and the
deghosting test.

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

import os
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from ..errors import SkylightError
from .align import frame_shifts, shifted
from .response import linear_response

#: Pixels processed at a time: small enough for the temporaries to stay in the CPU cache.
STRIP_PIXELS = 65536
#: Threads folding a frame's strips at once (numpy releases the interpreter lock in its loops).
FOLD_THREADS = max(1, min(4, os.cpu_count() or 1))
#: Frames decoded ahead of the one being folded, in the background.
DECODE_AHEAD = 2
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


class _Packing:
    """The best-exposed frame of a pixel packed in one integer: its three codes and its index
    (8-bit frames: R | G << 8 | B << 16 | index << 24 in a uint32; 16-bit ones in 16-bit
    fields of a uint64), kept with one masked copy per strip."""

    def __init__(self, bits):
        self.bits = bits
        self.dtype = np.uint32 if bits == 8 else np.uint64
        self.mask = (1 << bits) - 1

    def pack(self, codes, j, out, tmp):
        """(3, n) intp codes of frame ``j`` packed into ``out`` (n,) intp (``tmp`` another
        such array); returns ``out``."""
        b = self.bits
        np.left_shift(codes[2], 2 * b, out=out)
        np.left_shift(codes[1], b, out=tmp)
        out |= tmp
        out |= codes[0]
        out |= j << (3 * b)
        return out

    def code(self, packed, c):
        """Channel c's code of packed values."""
        return ((packed >> self.dtype(c * self.bits)) & self.dtype(self.mask)).astype(np.intp)

    def green(self, packed):
        return self.code(packed, 1)

    def index(self, packed):
        """The frame index of packed values."""
        return (packed >> self.dtype(3 * self.bits)).astype(np.intp)

    def ghost_key(self, packed, green, out):
        """The ghost table's key (index << 16 | best green << 8 | green) of 8-bit packed values
        and the frame's green codes, into ``out`` (n,) intp."""
        np.copyto(out, packed >> np.uint32(8), casting="unsafe")
        out &= 0xFF0000
        tmp = packed & np.uint32(0xFF00)
        out |= tmp
        out |= green
        return out


class _Scratch:
    """One thread's scratch arrays for a strip of ``n`` pixels (no allocation while folding:
    the allocator's fresh pages for every temporary cost more than the arithmetic)."""

    def __init__(self, n):
        self.n = n
        self._codes = np.empty((3, n), dtype=np.intp)
        self._i = {k: np.empty(n, dtype=np.intp) for k in ("zmax", "zmin", "key", "other_key")}
        self._s = {k: np.empty(n, dtype=np.int16) for k in ("score", "other")}
        self._f = {k: np.empty(n, dtype=np.float32) for k in ("weight", "value")}
        self._b = {k: np.empty(n, dtype=bool) for k in ("flag", "flag2")}

    def view(self, n):
        self.codes = self._codes[:, :n]
        for group in (self._i, self._s, self._f, self._b):
            for k, v in group.items():
                setattr(self, k, v[:n])
        return self


class _ScratchPool:
    """A _Scratch per thread, made on its first strip."""

    def __init__(self, n):
        self.n = n
        self.local = threading.local()

    def get(self, n):
        t = getattr(self.local, "scratch", None)
        if t is None:
            t = self.local.scratch = _Scratch(self.n)
        return t.view(n)


def _frames_ahead(frames, read, pool):
    """(index, frame, codes) of each frame in order, the next DECODE_AHEAD frames decoded in
    ``pool`` while the caller folds the current one (at most DECODE_AHEAD + 1 frames of codes
    exist at once)."""
    pending = {}
    for j in range(min(DECODE_AHEAD, len(frames))):
        pending[j] = pool.submit(read, frames[j])
    for j, frame in enumerate(frames):
        codes = pending.pop(j).result()
        ahead = j + DECODE_AHEAD
        if ahead < len(frames):
            pending[ahead] = pool.submit(read, frames[ahead])
        yield j, frame, codes
        del codes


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
        The relative radiance map [1/s] (H, W, 3), the saturated pixels, the weights, the
        ghost mask and the merge's record.

    Raises
    ------
    SkylightError
        For fewer than two frames, display-referred frames without a response, or frames
        that do not read or differ in size.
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

    # running state, interleaved like the picture, so that the weighted sums become the result
    # in place; the best-exposed frame so far is packed per pixel as its three codes and its
    # index (``_Packing``): 21 bytes a pixel with 8-bit frames, 25 with 16-bit ones
    pack = _Packing(bits)
    num = np.zeros((h, w, 3), dtype=np.float32)
    den = np.zeros((h, w), dtype=np.float32)
    best = np.zeros((h, w), dtype=pack.dtype)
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
        shifts = frame_shifts(frames, read)

    rows = max(1, STRIP_PIXELS // w)
    strips = [(r0, min(h, r0 + rows)) for r0 in range(0, h, rows)]
    scratch = _ScratchPool(rows * w)
    previous_mean = None
    with ThreadPoolExecutor(max_workers=DECODE_AHEAD) as decoder, \
            ThreadPoolExecutor(max_workers=FOLD_THREADS) as folder:
        for j, frame, codes in _frames_ahead(frames, read, decoder):
            if codes.shape[:2] != (h, w):
                raise SkylightError(f"{frame.path}: {codes.shape[1]}x{codes.shape[0]} px differs "
                                    f"from the bracket's {w}x{h}; merge frames of one size only")
            if shifts[j] != (0, 0):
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
                ghost_table = _ghost_table(lut[:, 1], noise_lut, inv_exposure[:j + 1],
                                           ghost_floor, ghost_k)

            def fold(strip, z=codes, j=j, frame_lut=frame_lut, frame_precision=frame_precision,
                     ghost_table=ghost_table):
                """Fold the rows of ``strip`` of frame j into the state (disjoint from every
                other strip's, so strips fold in parallel), in this thread's scratch arrays."""
                r0, r1 = strip
                n = (r1 - r0) * w
                t = scratch.get(n)
                zs = z[r0:r1].reshape(-1, 3)
                zi = t.codes
                for c in range(3):
                    np.copyto(zi[c], zs[:, c])
                zmax, zmin = t.zmax, t.zmin
                np.maximum(zi[0], zi[1], out=zmax)
                np.maximum(zmax, zi[2], out=zmax)
                np.minimum(zi[0], zi[1], out=zmin)
                np.minimum(zmin, zi[2], out=zmin)
                score, other = t.score, t.other
                np.take(s_min_lut, zmin, out=score)
                np.take(s_max_lut, zmax, out=other)
                np.minimum(score, other, out=score)
                np.clip(score, 0, PLATEAU, out=other)
                wgt, v = t.weight, t.value
                np.copyto(wgt, other)
                np.take(frame_precision, zi[1], out=v)
                wgt *= v
                acc = num[r0:r1].reshape(-1, 3)
                for c in range(3):
                    np.take(frame_lut[c], zi[c], out=v)
                    v *= wgt
                    acc[:, c] += v
                den[r0:r1].reshape(-1)[...] += wgt
                flag, flag2 = t.flag, t.flag2
                np.greater_equal(zmax, white_code, out=flag)
                saturated[r0:r1].reshape(-1)[...] &= flag
                bs = best_score[r0:r1].reshape(-1)
                bp = best[r0:r1].reshape(-1)
                packed = pack.pack(zi, j, t.key, t.other_key)
                if j == 0:
                    bs[...] = score
                    np.copyto(bp, packed, casting="unsafe")
                    return
                if deghost:
                    np.greater(score, 0, out=flag)
                    np.greater(bs, 0, out=flag2)
                    flag &= flag2
                    if ghost_table is not None:
                        np.take(ghost_table, pack.ghost_key(bp, zi[1], t.other_key), out=flag2)
                        flag &= flag2
                    else:
                        b_green, b_index = pack.green(bp), pack.index(bp)
                        best_g = lut[b_green, 1] * inv_exposure[b_index]
                        tol = ghost_floor + ghost_k * (noise_lut[zi[1]] + noise_lut[b_green])
                        flag &= np.abs(frame_lut[1][zi[1]] - best_g) > tol * best_g
                    ghost[r0:r1].reshape(-1)[...] |= flag
                better, tie = t.flag, t.flag2
                np.greater(score, bs, out=better)
                np.equal(score, bs, out=tie)
                tie &= score < 0
                tie &= score >= -_SCORE_SCALE
                better |= tie
                np.copyto(bs, score, where=better)
                np.copyto(bp, packed, where=better, casting="unsafe")

            for _ in folder.map(fold, strips):
                pass
            del codes
            if progress:
                progress((j + 1) / len(frames))

    if not np.any(den > 0):
        where = "saturated" if saturated.all() else "saturated or black"
        raise SkylightError(f"every pixel is {where} in every frame "
                            f"({', '.join(f.path.name for f in frames)}): no usable exposure; "
                            "shoot a bracket that includes darker and brighter frames")
    # final values strip by strip, in place (no full-size temporaries): the weighted mean, or
    # the best-exposed frame's value where no frame has weight or the frames disagree (ghosts)
    def finish(strip):
        """Final values of a strip's rows, in place in ``num``; returns the unweighted count."""
        r0, r1 = strip
        d = den[r0:r1]
        fallback = d <= 0
        count = int(np.count_nonzero(fallback))
        if deghost:
            fallback |= ghost[r0:r1]
        bp = best[r0:r1]
        scale = inv_exposure[pack.index(bp)]
        safe = np.where(fallback, 1.0, d)
        block = num[r0:r1]
        block /= safe[..., None]
        for c in range(3):
            value = lut[pack.code(bp, c), c] * scale
            np.copyto(block[..., c], value, where=fallback)
        return count

    with ThreadPoolExecutor(max_workers=FOLD_THREADS) as folder:
        unweighted = sum(folder.map(finish, strips))
    unweighted_fraction = unweighted / float(h * w)
    del best, best_score
    rgb = num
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
