"""Exact per-pixel solid angles and direction moments of a fisheye picture.

By Green's theorem the integral of dOmega over a pixel is the boundary integral of
``(1 - cos theta(rho)) dpsi`` (and of ``sin^2(theta)/2 dpsi`` for the cosine-weighted one),
computed by Gauss-Legendre quadrature on each pixel edge, split where an edge crosses the image
circle. Edges are shared by neighbouring pixels, so the sums telescope: over a 180-degree circle
they equal 2 pi and pi to rounding. ``FisheyeModel.geometry`` is the entry point.

The radial terms at the quadrature nodes of the edges inside or outside the circle come from
tables over s = rho^2 (``TABLE_KNOTS`` knots per unit, one at the circle, interpolated linearly:
within 1e-10 of the terms, far below the quadrature's own error), computed a block of rows at a
time; the edges that cross the circle, and the nodes near it, evaluate them directly.

References
----------
1. M. Inanici, "Evaluation of high dynamic range image-based sky models in lighting simulation",
   LEUKOS 7 (2010) 69-84, Eq. 1 (illuminance from a fisheye image), which these moments make
   exact per pixel.
"""

import functools
import math
import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .projection import Projection

_GL2 = np.polynomial.legendre.leggauss(2)
_GL8 = np.polynomial.legendre.leggauss(8)
#: Knots per unit of s = rho^2 in the tables of the radial terms, which reach s = S_TABLE.
TABLE_KNOTS = 1 << 16
S_TABLE = 16.0
#: Edges computed at a time, about (their temporaries stay in the processor's cache).
BLOCK_EDGES = 65536
#: Threads computing blocks of edges at once.
THREADS = max(1, min(4, os.cpu_count() or 1))
#: Nodes this close to the circle in s = rho^2 (or within 8 pixels of it) take the terms
#: themselves: the terms of a lens whose theta(rho) is steep there (orthographic: H0 =
#: 1 - sqrt(1 - s)) bend too fast for the table, and the edges of the pixels next to those
#: wholly outside the circle (whose values are zero) do not cancel in a sum.
NEAR_CIRCLE = 0.02


def solid_angle_density(projection, rho):
    """Solid angle per unit image-plane area, sin(theta) dtheta/drho / rho [sr], at radius rho <= 1.

    Used to share a pixel's exact solid angle among its sub-samples.

    Parameters
    ----------
    projection : core.fisheye.Projection
        The lens projection.
    rho : array_like
        Normalised image-plane radius (1 at the image circle) [-].

    Returns
    -------
    ndarray
        dOmega / (da db) at ``rho`` [sr per unit normalised area], of ``rho``'s shape.

    References
    ----------
    .. [1] K. Miyamoto, "Fish eye lens", J. Opt. Soc. Am. 54 (1964) 1060-1061 (the equisolid,
       equal-area, mapping r = 2 f sin(theta/2)).

    Examples
    --------
    The equisolid lens is equal-area: r = 2 f sin(theta/2) gives dOmega = dA / f^2 everywhere,
    4 sin^2(45 degrees) = 2 sr per unit area for a 180-degree circle of radius 1:

    >>> from skylight_addon.core.fisheye import Projection
    >>> lens = Projection("equisolid", 180.0)
    >>> [round(float(v), 6) for v in solid_angle_density(lens, [0.25, 0.5, 0.9])]
    [2.0, 2.0, 2.0]
    """
    r = np.clip(np.asarray(rho, dtype=np.float64), 1e-9, 1.0)
    eps = 1e-6
    lo = np.clip(r - eps, 0.0, 1.0)
    hi = np.clip(r + eps, 0.0, 1.0)
    dtheta = (projection.theta(hi) - projection.theta(lo)) / (hi - lo)
    return np.sin(projection.theta(r)) * dtheta / r


def _radial_terms(projection, rho):
    """(H0/rho^2, H1/rho^2, G/rho^3) at rho, with their limits at rho = 0.

    H0 = 1 - cos(theta), H1 = sin(theta)^2 / 2, G = theta/2 - sin(2 theta)/4: the radial
    antiderivatives of dOmega, cos(theta) dOmega and sin(theta) dOmega. Beyond the circle they
    keep their circle values (no light comes from there), hence theta(min(rho, 1)).
    """
    theta = projection.theta(np.minimum(rho, 1.0))
    c = np.cos(theta)
    s = np.sin(theta)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv2 = 1.0 / (rho * rho)
        h0 = (1.0 - c) * inv2
        h1 = (0.5 * s * s) * inv2
        g = (0.5 * (theta - s * c)) * inv2 / rho
    small = rho < 1e-5
    if np.any(small):
        k = projection.slope_at_centre()
        h0[small] = k * k / 2
        h1[small] = k * k / 2
        g[small] = k ** 3 / 3
    return h0, h1, g


class _RadialTable:
    """The radial terms of :func:`_radial_terms` tabulated over s = rho^2 in [0, s_max], and
    interpolated linearly (a knot at s = 1, where the terms stop following the lens)."""

    def __init__(self, projection, s_max, band=NEAR_CIRCLE):
        self.projection, self.band, self.s_max = projection, band, s_max
        n = int(math.ceil(s_max * TABLE_KNOTS)) + 2
        rho = np.sqrt(np.arange(n) / TABLE_KNOTS)
        self.values = _radial_terms(projection, rho)
        self.steps = [np.append(np.diff(v), 0.0) for v in self.values]

    def terms(self, a, b):
        """(H0/rho^2, H1/rho^2, G/rho^3) at image-plane points (a, b)."""
        s = a * a
        s += b * b
        x = np.minimum(s, self.s_max) * TABLE_KNOTS
        i = x.astype(np.intp)
        x -= i
        out = []
        for v, d in zip(self.values, self.steps):
            t = np.take(d, i)
            t *= x
            t += np.take(v, i)
            out.append(t)
        near = np.abs(s - 1.0) < self.band
        near |= s >= self.s_max   # beyond the table (a circle given far off the picture)
        if near.any():
            exact = _radial_terms(self.projection, np.sqrt(s[near]))
            for t, e in zip(out, exact):
                t[near] = e
        return out


@functools.lru_cache(maxsize=4)
def _radial_table(name, fov, coefficients, knots, band):
    """The _RadialTable of a projection up to s = knots / TABLE_KNOTS (cached)."""
    return _RadialTable(Projection(name, fov, coefficients), knots / TABLE_KNOTS, band)


def _edge_integrals(projection, fixed, lo, hi, vertical, nodes, table=None):
    """Integrals of the four 1-forms along straight edges (vectorised).

    For a vertical edge x = fixed, y from lo to hi: x dy - y dx = fixed dy. For a horizontal
    edge y = fixed, x from lo to hi: x dy - y dx = -fixed dx. Returns four arrays (omega,
    axis moment, a moment, b moment). With a ``_RadialTable`` the radial terms are
    interpolated in it.
    """
    g_x, g_w = nodes
    half = (hi - lo) / 2
    mid = (hi + lo) / 2
    out = [np.zeros(np.broadcast(fixed, lo).shape) for _ in range(4)]
    for x_n, w_n in zip(g_x, g_w):
        t = mid + half * x_n
        if vertical:
            a, b = np.broadcast_arrays(fixed, t)
            form = fixed * (w_n * half)
        else:
            a, b = np.broadcast_arrays(t, fixed)
            form = -fixed * (w_n * half)
        if table is not None:
            h0, h1, g = table.terms(a, b)
        else:
            h0, h1, g = _radial_terms(projection, np.hypot(a, b))
        out[0] += h0 * form
        out[1] += h1 * form
        out[2] += g * a * form
        out[3] += g * b * form
    return out


def _split_edges(projection, fixed, lo, hi, vertical):
    """Edge integrals split at the image circle (for edges that cross it), 8-point rule."""
    s = np.sqrt(np.clip(1.0 - fixed ** 2, 0.0, None))
    c1 = np.clip(-s, lo, hi)
    c2 = np.clip(s, lo, hi)
    total = [0.0] * 4
    for a_lo, a_hi in ((lo, c1), (c1, c2), (c2, hi)):
        part = _edge_integrals(projection, fixed, a_lo, a_hi, vertical, _GL8)
        total = [t + p for t, p in zip(total, part)]
    return total


def _edges(projection, fixed, lo, hi, vertical, table=None):
    """Edge integrals: 2-point rule (the radial terms from ``table`` where given), 3 x 8-point
    with the terms themselves where an edge crosses the image circle."""
    res = _edge_integrals(projection, fixed, lo, hi, vertical, _GL2, table)
    # an edge crosses rho = 1 when its nearest point is inside and an end is outside
    near = np.abs(fixed) if np.ndim(fixed) else abs(fixed)
    nearest = np.hypot(near, np.where((lo < 0) & (hi > 0), 0.0,
                                      np.minimum(np.abs(lo), np.abs(hi))))
    farthest = np.hypot(near, np.maximum(np.abs(lo), np.abs(hi)))
    cross = (nearest < 1.0) & (farthest > 1.0)
    if np.any(cross):
        fx, l2, h2 = (np.broadcast_to(v, cross.shape)[cross] for v in (fixed, lo, hi))
        part = _split_edges(projection, fx, l2, h2, vertical)
        for r, p in zip(res, part):
            r[cross] = p
    return res


@functools.lru_cache(maxsize=4)
def world_geometry(key, right, up, axis):
    """Per-pixel solid angle and world direction moment of a geometry (cached per geometry).

    Parameters
    ----------
    key : tuple
        ``FisheyeModel.key()``: size, projection and circle.
    right, up, axis : tuple of float
        The world unit vectors of the image's +a, +b and the optical axis (``FisheyeModel.frame``).

    Returns
    -------
    omega : ndarray (H, W)
        Each pixel's solid angle inside the image circle [sr] (read-only).
    moment : ndarray (H, W, 3)
        Each pixel's integral of the unit direction [sr], in world axes (read-only).

    References
    ----------
    .. [1] M. Inanici, "Evaluation of high dynamic range image-based sky models in lighting
       simulation", LEUKOS 7 (2010) 69-84, Eq. 1, which these moments make exact per pixel.
    """
    omega, m_axis, m_a, m_b = local_geometry(key)
    moment = (m_axis[..., None] * np.asarray(axis) + m_a[..., None] * np.asarray(right)
              + m_b[..., None] * np.asarray(up))
    omega.setflags(write=False)
    moment.setflags(write=False)
    return omega, moment


@functools.lru_cache(maxsize=8)
def local_geometry(key):
    """Per-pixel solid angle and direction moments in the image frame, by Green's theorem.

    Parameters
    ----------
    key : tuple
        ``FisheyeModel.key()``: (width, height, projection name, fov_deg, coefficients, cx, cy,
        rx, ry) [px, deg].

    Returns
    -------
    omega, axis_moment, a_moment, b_moment : ndarray (H, W)
        Each pixel's solid angle [sr] and the integrals of the unit direction's components along
        the optical axis and the image's +a and +b [sr]; zero outside the image circle.

    Examples
    --------
    Over a 180-degree circle the solid angles sum to the hemisphere's 2 pi sr, and the axis
    moments to its projected solid angle, pi sr:

    >>> omega, m_axis, _, _ = local_geometry((32, 32, "equidistant", 180.0, (), 16, 16, 16, 16))
    >>> print(f"{float(omega.sum()) / math.pi:.6f} {float(m_axis.sum()) / math.pi:.6f}")
    2.000000 1.000000
    """
    width, height, name, fov, coeffs, cx, cy, rx, ry = key
    projection = Projection(name, fov, coeffs)
    a_edges = (np.arange(width + 1) - cx) / rx          # vertical grid lines
    b_edges = (cy - np.arange(height + 1)) / ry          # horizontal grid lines (top first)
    s_max = float(np.max(np.abs(a_edges)) ** 2 + np.max(np.abs(b_edges)) ** 2)
    knots = 1 << max(10, int(math.ceil(math.log2(min(s_max, S_TABLE) * TABLE_KNOTS + 2))))
    band = max(NEAR_CIRCLE, round(16.0 / min(rx, ry), 4))  # s within 8 pixels of the circle
    table = _radial_table(name, fov, tuple(coeffs), knots, band)
    # jacobian: (a, b) are normalised coordinates; solid angle is an integral in (a, b) itself
    # horizontal edges: y = b_i, x from a_j to a_{j+1}; shape (H+1, W)
    rows = max(1, BLOCK_EDGES // (width + 1))
    horz = [np.empty((height + 1, width)) for _ in range(4)]

    def horizontal(r0):
        part = _edges(projection, b_edges[r0:r0 + rows, None], a_edges[None, :-1],
                      a_edges[None, 1:], False, table)
        for whole, piece in zip(horz, part):
            whole[r0:r0 + rows] = piece

    def vertical(r0):
        r1 = min(height, r0 + rows)
        part = _edges(projection, a_edges[None, :], b_edges[r0 + 1:r1 + 1, None],
                      b_edges[r0:r1, None], True, table)
        for whole, piece in zip(vert, part):
            whole[r0:r1] = piece

    # blocks of rows are independent: computed by THREADS threads (numpy's loops release
    # the interpreter lock)
    with ThreadPoolExecutor(max_workers=THREADS) as pool:
        list(pool.map(horizontal, range(0, height + 1, rows)))
    if width == height and cx == cy and rx == ry:
        # b_edges = -a_edges: by the substitution y = -t a vertical edge's integrals are the
        # transposed horizontal ones (the a and b moments swapped, with a sign)
        h0, h1, ha, hb = horz
        vert = [h0.T, h1.T, -hb.T, -ha.T]
    else:
        # vertical edges: x = a_j, y from b_{i+1} (bottom) to b_i (top); shape (H, W+1)
        vert = [np.empty((height, width + 1)) for _ in range(4)]
        with ThreadPoolExecutor(max_workers=THREADS) as pool:
            list(pool.map(vertical, range(0, height, rows)))
    out = []
    for v, h in zip(vert, horz):
        v = np.broadcast_to(v, (height, width + 1))
        h = np.broadcast_to(h, (height + 1, width))
        out.append(h[1:, :] + v[:, 1:] - h[:-1, :] - v[:, :-1])
    # a pixel wholly outside the circle sees nothing: exactly zero, not the rounding left over
    # from its telescoped edges (which far from the circle is not small)
    def nearest(lo, hi):
        return np.where((lo < 0) & (hi > 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))

    outside = np.hypot(nearest(a_edges[:-1], a_edges[1:])[None, :],
                       nearest(b_edges[1:], b_edges[:-1])[:, None]) >= 1.0
    omega, m_axis, m_a, m_b = (np.where(outside, 0.0, v) for v in out)
    omega = np.clip(omega, 0.0, None)
    return omega, m_axis, m_a, m_b
