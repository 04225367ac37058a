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
from functools import partial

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


class _Tables:
    """The merge's look-up tables, indexed by the integer codes (module doc).

    ``lut`` (codes, 3) the response I(z) [-]; ``s_min``, ``s_max`` the scores of the darkest and
    the brightest channel (``_score_luts``) and ``white_code`` the first saturated code;
    ``noise`` the relative noise of a green code (``_noise_luts``); ``inv_exposure`` (frames,)
    1 / H [1/s]; ``precision`` (frames, codes) the inverse-variance weight H^2 / var(z),
    relative to the smallest variance so that weight sums of different brackets compare.
    """

    def __init__(self, bracket, response, read_noise, full_well, black_limit, white_limit):
        bits = bracket.bit_depth
        self.bits = bits
        self.full = float((1 << bits) - 1)
        self.lut = response.linear_lut(bits)  # (n, 3) float32 relative exposure per code
        self.s_min, self.s_max, self.white_code = _score_luts(bits, black_limit, white_limit)
        variance, self.noise = _noise_luts(response, bits, read_noise, full_well)
        exposures = np.array([f.relative_exposure for f in bracket.frames])
        self.inv_exposure = (1.0 / exposures).astype(np.float32)
        precision = exposures[:, None] ** 2 * (variance.min() / variance)[None, :]
        self.precision = precision.astype(np.float32)


@dataclass
class _Fold:
    """Frame ``j``'s codes (H, W, 3) and its tables: ``lut`` one contiguous I(z) / H_j table per
    channel [1/s], ``precision`` (codes,) its weights, ``ghost_table`` (``_ghost_table``, 8-bit
    frames after the first when deghosting; else None)."""

    j: int
    codes: np.ndarray
    lut: list
    precision: np.ndarray
    ghost_table: np.ndarray = None


class _MergeState:
    """The running state of a merge, interleaved like the picture so that the weighted sums
    become the result in place (module doc): ``num`` (H, W, 3) and ``den`` (H, W) the weighted
    sums, ``best`` the best-exposed frame so far per pixel packed as its codes and its index
    (``_Packing``: 21 bytes a pixel with 8-bit frames, 25 with 16-bit ones), ``best_score`` its
    score, ``saturated`` and ``ghost`` the flags. Strips of rows are disjoint, so they fold and
    finish in parallel, each in its thread's scratch arrays."""

    def __init__(self, shape, tables, ghost_floor, ghost_k, deghost):
        h, w = shape
        self.tables = tables
        self.pack = _Packing(tables.bits)
        self.deghost, self.ghost_floor, self.ghost_k = deghost, ghost_floor, ghost_k
        self.num = np.zeros((h, w, 3), dtype=np.float32)
        self.den = np.zeros((h, w), dtype=np.float32)
        self.best = np.zeros((h, w), dtype=self.pack.dtype)
        self.best_score = np.full((h, w), np.iinfo(np.int16).min, dtype=np.int16)
        self.saturated = np.ones((h, w), dtype=bool)
        self.ghost = np.zeros((h, w), dtype=bool)
        rows = max(1, STRIP_PIXELS // w)
        self.strips = [(r0, min(h, r0 + rows)) for r0 in range(0, h, rows)]
        self.scratch = _ScratchPool(rows * w)

    def frame(self, j, codes):
        """The ``_Fold`` of frame ``j``'s codes."""
        t = self.tables
        lut = [np.ascontiguousarray(t.lut[:, c] * t.inv_exposure[j]) for c in range(3)]
        ghost_table = None
        if self.deghost and j > 0 and t.bits == 8:
            ghost_table = _ghost_table(t.lut[:, 1], t.noise, t.inv_exposure[:j + 1],
                                       self.ghost_floor, self.ghost_k)
        return _Fold(j, codes, lut, t.precision[j], ghost_table)

    def fold(self, frame, strip):
        """Fold the rows ``strip`` of ``frame`` (a ``_Fold``) into the state."""
        r0, r1 = strip
        s = self.scratch.get((r1 - r0) * self.num.shape[1])
        self._weigh(frame, s, r0, r1)
        self._accumulate(frame, s, r0, r1)
        self._track_best(frame, s, r0, r1)

    def _weigh(self, frame, s, r0, r1):
        """The strip's codes into ``s.codes`` (3, n), their score into ``s.score`` and their
        weight (hat x precision) into ``s.weight``."""
        zs = frame.codes[r0:r1].reshape(-1, 3)
        zi = s.codes
        for c in range(3):
            np.copyto(zi[c], zs[:, c])
        zmax, zmin = s.zmax, s.zmin
        np.maximum(zi[0], zi[1], out=zmax)
        np.maximum(zmax, zi[2], out=zmax)
        np.minimum(zi[0], zi[1], out=zmin)
        np.minimum(zmin, zi[2], out=zmin)
        score, other = s.score, s.other
        np.take(self.tables.s_min, zmin, out=score)
        np.take(self.tables.s_max, zmax, out=other)
        np.minimum(score, other, out=score)
        np.clip(score, 0, PLATEAU, out=other)
        np.copyto(s.weight, other)
        np.take(frame.precision, zi[1], out=s.value)
        s.weight *= s.value

    def _accumulate(self, frame, s, r0, r1):
        """Add the strip's weighted values to the sums; keep ``saturated`` where it is white."""
        acc = self.num[r0:r1].reshape(-1, 3)
        v = s.value
        for c in range(3):
            np.take(frame.lut[c], s.codes[c], out=v)
            v *= s.weight
            acc[:, c] += v
        self.den[r0:r1].reshape(-1)[...] += s.weight
        np.greater_equal(s.zmax, self.tables.white_code, out=s.flag)
        self.saturated[r0:r1].reshape(-1)[...] &= s.flag

    def _track_best(self, frame, s, r0, r1):
        """Mark the strip's ghosts against the best frame so far, then make this frame the
        best where it scores higher (or ties unclipped below the black limit)."""
        bs = self.best_score[r0:r1].reshape(-1)
        bp = self.best[r0:r1].reshape(-1)
        packed = self.pack.pack(s.codes, frame.j, s.key, s.other_key)
        if frame.j == 0:
            bs[...] = s.score
            np.copyto(bp, packed, casting="unsafe")
            return
        if self.deghost:
            self._mark_ghosts(frame, s, bs, bp, r0, r1)
        better, tie, score = s.flag, s.flag2, s.score
        np.greater(score, bs, out=better)
        np.equal(score, bs, out=tie)
        tie &= score < 0
        tie &= score >= -_SCORE_SCALE
        better |= tie
        np.copyto(bs, score, where=better)
        np.copyto(bp, packed, where=better, casting="unsafe")

    def _mark_ghosts(self, frame, s, bs, bp, r0, r1):
        """Flag as ghosts the strip's pixels weighted in this frame and in the best frame whose
        green values disagree beyond the tolerance (module doc)."""
        flag, flag2, green = s.flag, s.flag2, s.codes[1]
        np.greater(s.score, 0, out=flag)
        np.greater(bs, 0, out=flag2)
        flag &= flag2
        if frame.ghost_table is not None:
            np.take(frame.ghost_table, self.pack.ghost_key(bp, green, s.other_key), out=flag2)
            flag &= flag2
        else:
            t = self.tables
            b_green, b_index = self.pack.green(bp), self.pack.index(bp)
            best_g = t.lut[b_green, 1] * t.inv_exposure[b_index]
            tol = self.ghost_floor + self.ghost_k * (t.noise[green] + t.noise[b_green])
            flag &= np.abs(frame.lut[1][green] - best_g) > tol * best_g
        self.ghost[r0:r1].reshape(-1)[...] |= flag

    def finish(self, strip):
        """Final values of a strip's rows, in place in ``num``: the weighted mean, or the
        best-exposed frame's value where no frame has weight or the frames disagree (ghosts);
        returns the count of pixels without weight."""
        r0, r1 = strip
        t = self.tables
        d = self.den[r0:r1]
        fallback = d <= 0
        count = int(np.count_nonzero(fallback))
        if self.deghost:
            fallback |= self.ghost[r0:r1]
        bp = self.best[r0:r1]
        scale = t.inv_exposure[self.pack.index(bp)]
        safe = np.where(fallback, 1.0, d)
        block = self.num[r0:r1]
        block /= safe[..., None]
        for c in range(3):
            value = t.lut[self.pack.code(bp, c), c] * scale
            np.copyto(block[..., c], value, where=fallback)
        return count

    def drop_best(self):
        """Free the best frame's codes and scores (not part of the result)."""
        self.best = self.best_score = None


def _checked_response(bracket, response):
    """The response to merge with: ``response``, or linear for RAW frames."""
    if len(bracket.frames) < 2:
        raise SkylightError("HDR assembly needs at least two exposures")
    if response is not None:
        return response
    if not bracket.is_raw:
        raise SkylightError("display-referred frames need a camera response: give a profile "
                            "or .rsp file, or recover it from the bracket")
    return linear_response()


def _checked_codes(frame, codes, shape, shift):
    """A frame's codes of the bracket's ``shape`` (H, W), shifted by ``shift`` (rows, columns)."""
    h, w = shape
    if codes.shape[:2] != (h, w):
        raise SkylightError(f"{frame.path}: {codes.shape[1]}x{codes.shape[0]} px differs "
                            f"from the bracket's {w}x{h}; merge frames of one size only")
    return shifted(codes, *shift) if shift != (0, 0) else codes


def _check_order(frames, j, mean, previous_mean):
    """Refuse frame ``j`` when it is darker (``mean``, 8-bit codes) than the one before."""
    if previous_mean is not None and mean < previous_mean - ORDER_TOLERANCE_CODES:
        raise SkylightError(f"{frames[j].path.name} is darker (mean code {mean:.1f}) than "
                            f"{frames[j - 1].path.name} ({previous_mean:.1f}) although its "
                            "exposure is longer: the exposures are out of order; check the "
                            "EXIF data or the exposure list")


def _fold_frames(state, frames, read, shifts, progress):
    """Fold every frame into ``state``, strip by strip in parallel, decoding ahead."""
    previous_mean = None
    with ThreadPoolExecutor(max_workers=DECODE_AHEAD) as decoder, \
            ThreadPoolExecutor(max_workers=FOLD_THREADS) as folder:
        for j, frame, codes in _frames_ahead(frames, read, decoder):
            codes = _checked_codes(frame, codes, state.den.shape, shifts[j])
            mean = float(codes[::16, ::16].mean()) * 255.0 / state.tables.full
            _check_order(frames, j, mean, previous_mean)
            previous_mean = mean
            current = state.frame(j, codes)
            for _ in folder.map(partial(state.fold, current), state.strips):
                pass
            del codes, current  # the next frames decode meanwhile: hold no third copy
            if progress:
                progress((j + 1) / len(frames))


def _finish(state, frames):
    """Finish every strip in place (``_MergeState.finish``); returns the unweighted share."""
    if not np.any(state.den > 0):
        where = "saturated" if state.saturated.all() else "saturated or black"
        raise SkylightError(f"every pixel is {where} in every frame "
                            f"({', '.join(f.path.name for f in frames)}): no usable exposure; "
                            "shoot a bracket that includes darker and brighter frames")
    with ThreadPoolExecutor(max_workers=FOLD_THREADS) as folder:
        unweighted = sum(folder.map(state.finish, state.strips))
    state.drop_best()
    return unweighted / float(state.den.size)


def _merge_record(bracket, response, state, black_limit, white_limit, unweighted_fraction,
                  shifts):
    """The merge's record (``MergeResult.metadata``)."""
    return {
        "frames": [f.describe() for f in bracket.frames],
        "response": response.method,
        "response_camera": response.camera,
        "weights": f"inverse variance x flat-topped hat of darkest and brightest channel, zero "
                   f"below {black_limit} and from {white_limit} of full scale",
        "saturated_code": state.tables.white_code,
        "deghost": bool(state.deghost),
        "ghost_fraction": float(state.ghost.mean()) if state.deghost else 0.0,
        "saturated_fraction": float(state.saturated.mean()),
        "unweighted_fraction": unweighted_fraction,
        "aligned_shifts_px": [list(s) for s in shifts] if shifts else None,
        "notes": list(bracket.notes),
    }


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
    response = _checked_response(bracket, response)
    read = reader or (lambda f: f.read_codes())
    tables = _Tables(bracket, response, read_noise, full_well, black_limit, white_limit)
    state = _MergeState(bracket.shape, tables, ghost_floor, ghost_k, deghost)
    shifts = frame_shifts(frames, read) if align else None
    _fold_frames(state, frames, read, shifts or [(0, 0)] * len(frames), progress)
    unweighted_fraction = _finish(state, frames)
    metadata = _merge_record(bracket, response, state, black_limit, white_limit,
                             unweighted_fraction, shifts)
    if not deghost:
        state.ghost[:] = False
    return MergeResult(state.num, state.saturated, state.den, state.ghost, metadata)
