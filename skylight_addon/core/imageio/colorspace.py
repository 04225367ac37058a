"""RGB colour spaces given by chromaticities, and the conversion of pictures to Rec.709.

A file's RGB (chromaticities of its primaries and white) is converted to Blender's working space
(Rec.709 primaries, D65 white) with a 3 x 3 matrix that (a) maps the file's white to Rec.709 white
(Bradford chromatic adaptation) and (b) keeps every pixel's luminance Y exactly, so that
luminance = K * Y is the same before and after import (DESIGN.md).

References
----------
1. SMPTE RP 177-1993, derivation of the RGB to XYZ matrix from chromaticities.
2. K. M. Lam, "Metamerism and colour constancy", PhD thesis, 1985 (the Bradford transform).
"""

import numpy as np

from ..constants import LUMINANCE_WEIGHTS

#: Rec.709 primaries and D65 white (rx, ry, gx, gy, bx, by, wx, wy).
REC709_PRIMARIES = (0.640, 0.330, 0.300, 0.600, 0.150, 0.060, 0.3127, 0.3290)
#: Radiance's standard primaries (STDPRIMS in color.h), equal-energy white.
RADIANCE_STD_PRIMARIES = (0.640, 0.330, 0.290, 0.600, 0.150, 0.060, 1.0 / 3.0, 1.0 / 3.0)

_BRADFORD = np.array([[0.8951, 0.2664, -0.1614],
                      [-0.7502, 1.7135, 0.0367],
                      [0.0389, -0.0685, 1.0296]])


def _xyz(x, y):
    return np.array([x / y, 1.0, (1.0 - x - y) / y])


def invalid_primaries(primaries):
    """Why chromaticities define no RGB space, or "" when they do.

    Each must be finite, each y away from 0 (x / y, z / y), the white's y positive, the three
    primaries not on one line (an invertible RGB -> XYZ matrix) and the white inside their
    triangle.

    Parameters
    ----------
    primaries : sequence of float (8,)
        (rx, ry, gx, gy, bx, by, wx, wy), CIE 1931 xy.

    Returns
    -------
    str
        The reason, a phrase, or "".

    Examples
    --------
    >>> invalid_primaries(REC709_PRIMARIES)
    ''
    >>> invalid_primaries((0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.90, 0.05))
    "has a white outside the primaries' triangle"
    """
    p = np.asarray(primaries, dtype=float)
    if p.shape != (8,) or not np.all(np.isfinite(p)):
        return "must be 8 finite chromaticities"
    if np.any(np.abs(p[1::2]) < 1e-6) or p[7] <= 0:
        return "has a chromaticity y of zero (or a white with y <= 0)"
    cols = np.stack([_xyz(p[0], p[1]), _xyz(p[2], p[3]), _xyz(p[4], p[5])], axis=1)
    if not np.linalg.cond(cols) < 1e8:
        return "has primaries on one line (no colour space)"
    scale = np.linalg.solve(cols, _xyz(p[6], p[7]))
    if not np.all(scale * np.sign(p[1:6:2]) > 0):  # a primary of y < 0 points the other way
        return "has a white outside the primaries' triangle"
    return ""


def rgb_to_xyz_matrix(primaries):
    """The RGB -> XYZ matrix of chromaticities, white at Y = 1 (SMPTE RP 177 [1]_).

    Parameters
    ----------
    primaries : sequence of float (8,)
        (rx, ry, gx, gy, bx, by, wx, wy), CIE 1931 xy, valid (`invalid_primaries`).

    Returns
    -------
    ndarray (3, 3)
        M with XYZ = M @ rgb; its middle row is the luminance weights.

    References
    ----------
    .. [1] SMPTE RP 177-1993, "Derivation of basic television color equations".

    Examples
    --------
    The luminance rows are ITU-R BT.709's weights and Radiance's ``CIE_rf``, ``CIE_gf``,
    ``CIE_bf``:

    >>> [round(float(v), 4) for v in rgb_to_xyz_matrix(REC709_PRIMARIES)[1]]
    [0.2126, 0.7152, 0.0722]
    >>> [round(float(v), 3) for v in rgb_to_xyz_matrix(RADIANCE_STD_PRIMARIES)[1]]
    [0.265, 0.67, 0.065]
    """
    p = [float(v) for v in primaries]
    cols = np.stack([_xyz(p[0], p[1]), _xyz(p[2], p[3]), _xyz(p[4], p[5])], axis=1)
    scale = np.linalg.solve(cols, _xyz(p[6], p[7]))
    return cols * scale[None, :]


def conversion_matrix(src_primaries, dst_primaries=REC709_PRIMARIES):
    """The 3 x 3 matrix M with rgb_dst = M @ rgb_src: white to white, luminance Y preserved exactly.

    Bradford adaptation from the source white to the destination white, followed by the smallest
    (Frobenius) rank-one correction that makes Y(M rgb) equal the source Y for every rgb while
    still mapping white to white.

    Parameters
    ----------
    src_primaries : sequence of float (8,)
        The file's chromaticities (rx, ry, gx, gy, bx, by, wx, wy).
    dst_primaries : sequence of float (8,)
        The destination's, Rec.709 and D65 by default.

    Returns
    -------
    ndarray (3, 3)
        M.

    References
    ----------
    .. [1] K. M. Lam, "Metamerism and colour constancy", PhD thesis, University of Bradford, 1985
       (the Bradford transform).

    Examples
    --------
    Radiance's equal-energy white goes to Rec.709's white, (1, 1, 1):

    >>> m = conversion_matrix(RADIANCE_STD_PRIMARIES)
    >>> [round(float(v), 6) for v in m.sum(axis=1)]
    [1.0, 1.0, 1.0]
    """
    m_src = rgb_to_xyz_matrix(src_primaries)
    m_dst = rgb_to_xyz_matrix(dst_primaries)
    w_src = m_src @ np.ones(3)
    w_dst = m_dst @ np.ones(3)
    cone_src = _BRADFORD @ w_src
    cone_dst = _BRADFORD @ w_dst
    adapt = np.linalg.inv(_BRADFORD) @ np.diag(cone_dst / cone_src) @ _BRADFORD
    m = np.linalg.inv(m_dst) @ adapt @ m_src
    y_src = m_src[1]
    # the project's luminance weights when converting to Rec.709, so K * Y is kept exactly
    y_dst = np.asarray(LUMINANCE_WEIGHTS) if tuple(dst_primaries) == REC709_PRIMARIES else m_dst[1]
    residual = y_src - y_dst @ m  # sums to ~zero: both map white to Y = 1
    m = m + np.outer(y_dst / (y_dst @ y_dst), residual)
    return m
