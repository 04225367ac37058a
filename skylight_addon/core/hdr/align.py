"""Alignment of hand-held brackets by median threshold bitmaps (Ward 2003).

Each frame's grey image is thresholded at its own median, which makes the bitmaps of different
exposures comparable without a response curve; pixels within a few codes of the median are
excluded (noise). Integer translations are found coarse to fine on an image pyramid, testing the
nine shifts around twice the coarser level's shift and keeping the one with the smallest
fraction of differing bits. Frames are aligned to the middle exposure. Rotation is not corrected.

References
----------
1. Ward, G. (2003). Fast, robust image registration for compositing high dynamic range
   photographs from hand-held exposures. Journal of Graphics Tools 8(2), 17-30.
"""

import numpy as np

#: Codes (8-bit scale) around the median excluded from the comparison.
EXCLUSION_CODES = 4
#: Pyramid levels: the largest shift found is 2**LEVELS - 1 pixels.
LEVELS = 6


def _grey(codes):
    """Ward's grey (54 R + 183 G + 19 B) / 256 on the 8-bit scale [-]."""
    scale = 1.0 if codes.dtype == np.uint8 else 255.0 / 65535.0
    c = codes.astype(np.float32)
    return (c[..., 0] * 54 + c[..., 1] * 183 + c[..., 2] * 19) * (scale / 256.0)


def _bitmaps(grey):
    median = np.median(grey)
    return grey > median, np.abs(grey - median) > EXCLUSION_CODES


def _half(grey):
    h, w = (grey.shape[0] // 2) * 2, (grey.shape[1] // 2) * 2
    g = grey[:h, :w]
    return 0.25 * (g[0::2, 0::2] + g[1::2, 0::2] + g[0::2, 1::2] + g[1::2, 1::2])


def _pyramid(grey, levels):
    out = [grey]
    for _ in range(levels):
        if min(out[-1].shape) < 16:
            break
        out.append(_half(out[-1]))
    return out


def shifted(a, dy, dx):
    """An array moved by whole pixels along its first two axes, the uncovered borders 0.

    Parameters
    ----------
    a : ndarray (H, W, ...)
        A bitmap or a frame's codes.
    dy, dx : int
        The move [px], down and right positive.

    Returns
    -------
    ndarray
        Of ``a``'s shape and type; the uncovered borders 0 (False in a bitmap; in frame codes,
        black: no weight).

    Examples
    --------
    >>> import numpy as np
    >>> shifted(np.arange(1, 5).reshape(2, 2), 0, 1).tolist()
    [[0, 1], [0, 3]]
    """
    out = np.zeros_like(a)
    h, w = a.shape[:2]
    ys, yd = (slice(0, h - dy), slice(dy, h)) if dy >= 0 else (slice(-dy, h), slice(0, h + dy))
    xs, xd = (slice(0, w - dx), slice(dx, w)) if dx >= 0 else (slice(-dx, w), slice(0, w + dx))
    out[yd, xd] = a[ys, xs]
    return out


#: Candidate steps at each level, the unmoved one first so that ties keep it.
_STEPS = ((0, 0), (-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1))


def find_shift(reference_grey, grey, levels=LEVELS):
    """The integer shift that moves a frame onto a reference, by median threshold bitmaps.

    Ward's alignment [1]_: each level of an image pyramid compares the frames' median threshold
    bitmaps, outside an exclusion band about the median, over the nine one-pixel steps about the
    coarser level's shift, doubled at each finer level.

    Parameters
    ----------
    reference_grey : ndarray (H, W)
        The reference frame's grey levels.
    grey : ndarray (H, W)
        The frame to move.
    levels : int
        Pyramid levels (a shift of up to 2^levels - 1 pixels).

    Returns
    -------
    dy, dx : int
        The shift [px] (`shifted`).

    References
    ----------
    .. [1] G. Ward, "Fast, robust image registration for compositing high dynamic range
       photographs from hand-held exposures", Journal of Graphics Tools 8(2), 17-30, 2003.
    """
    ref_pyr = _pyramid(reference_grey, levels)
    pyr = _pyramid(grey, levels)
    dy = dx = 0
    for level in range(len(ref_pyr) - 1, -1, -1):
        rb, re = _bitmaps(ref_pyr[level])
        b, e = _bitmaps(pyr[level])
        best = None
        for sy, sx in _STEPS:
            ty, tx = dy + sy, dx + sx
            valid = re & shifted(e, ty, tx)
            n = int(valid.sum())
            # fraction of differing bits among the pixels compared (borders uncovered by the
            # shift are not compared, so a raw count would favour large shifts)
            score = int(((rb ^ shifted(b, ty, tx)) & valid).sum()) / n if n else 1.0
            if best is None or score < best[0]:
                best = (score, ty, tx)
        dy, dx = best[1], best[2]
        if level:
            dy, dx = 2 * dy, 2 * dx
    return dy, dx


def frame_shifts(frames, read):
    """The shift of each frame onto the middle exposure (each frame read once more).

    Parameters
    ----------
    frames : sequence of Frame
        The bracket's frames, in exposure order.
    read : callable
        ``read(frame)`` -> the frame's pixels.

    Returns
    -------
    list of (int, int)
        (dy, dx) [px] per frame; (0, 0) for the middle one.

    References
    ----------
    .. [1] G. Ward, Journal of Graphics Tools 8(2), 17-30, 2003.
    """
    middle = len(frames) // 2
    ref = _grey(read(frames[middle]))
    shifts = []
    for j, frame in enumerate(frames):
        shifts.append((0, 0) if j == middle else find_shift(ref, _grey(read(frame))))
    return shifts
