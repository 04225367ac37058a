"""The fisheye camera model: projections, image circle, orientation, per-pixel geometry.

Image-plane coordinates: for pixel centre (column px + 0.5, row py + 0.5, row 0 at the top),
``a = (px + 0.5 - cx) / rx`` (right) and ``b = (cy - py - 0.5) / ry`` (up), so the image circle
(polar angle ``theta_max = fov / 2``) is ``rho = hypot(a, b) = 1``. A projection gives the
normalised radius ``r(theta)`` with ``r(theta_max) = 1``:

==============  ===================================  ===================
projection      r(theta)                             Radiance view type
==============  ===================================  ===================
equidistant     theta / theta_max                    ``-vta`` (angular)
equisolid       sin(theta/2) / sin(theta_max/2)      (none)
orthographic    sin(theta) / sin(theta_max)          ``-vth`` (hemispherical)
stereographic   tan(theta/2) / tan(theta_max/2)      ``-vts`` (planisphere)
perspective     tan(theta) / tan(theta_max)          ``-vtv``
polynomial      sum_k c_k theta^k  (theta in rad)    (calibrated lens)
==============  ===================================  ===================

The world direction of image point (rho, psi = atan2(b, a)) at polar angle theta is
``cos(theta) axis + sin(theta) (cos(psi) right + sin(psi) up)``, with ``right = axis x up_hint``
and ``up = right x axis`` as in Radiance's ``setview`` (``hvec = vdir x vup``); a mirrored image
flips ``right``. A sky dome photographed looking up with north at the top therefore has east on
the left, as ``rpict -vta -vd 0 0 1 -vu 0 1 0`` renders it.

Per-pixel solid angles and direction moments are exact: by Green's theorem the integral of
dOmega over a pixel is the boundary integral of ``(1 - cos theta(rho)) dpsi`` (and of
``sin^2(theta)/2 dpsi`` for the cosine-weighted one), computed by Gauss-Legendre quadrature on each
pixel edge, split where an edge crosses the image circle. Edges are shared by neighbouring pixels,
so the sums telescope: over a 180-degree circle they equal 2 pi and pi to rounding.

References
----------
1. Radiance ``src/common/image.c`` (``setview``, ``viewray``) for the view types and options.
2. K. Miyamoto, "Fish eye lens", J. Opt. Soc. Am. 54 (1964) 1060 (projection functions).
3. M. Inanici, "Evaluation of high dynamic range image-based sky models in lighting simulation",
   LEUKOS 7 (2010) 69-84, Eq. 1 (illuminance from a fisheye image).
"""

import functools
import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .constants import K_LM_PER_W, LUMINANCE_WEIGHTS
from .errors import SkylightError

#: Canonical projection names and their accepted aliases.
PROJECTION_ALIASES = {
    "equidistant": "equidistant", "angular": "equidistant", "equiangular": "equidistant",
    "equi-angle": "equidistant",
    "equisolid": "equisolid", "equal-area": "equisolid", "equalarea": "equisolid",
    "orthographic": "orthographic", "hemispherical": "orthographic",
    "stereographic": "stereographic", "planisphere": "stereographic",
    "perspective": "perspective", "rectilinear": "perspective",
    "polynomial": "polynomial",
}
PROJECTIONS = ("equidistant", "equisolid", "orthographic", "stereographic", "perspective",
               "polynomial")
_RADIANCE_TYPES = {"a": "equidistant", "h": "orthographic", "s": "stereographic",
                   "v": "perspective"}
_GL2 = np.polynomial.legendre.leggauss(2)
_GL8 = np.polynomial.legendre.leggauss(8)


def canonical_projection(name):
    """The canonical projection name for ``name`` (aliases such as 'angular' accepted)."""
    key = str(name).strip().lower()
    if key not in PROJECTION_ALIASES:
        raise SkylightError(f"unknown fisheye projection {name!r}; choose one of "
                            f"{', '.join(PROJECTIONS)}")
    return PROJECTION_ALIASES[key]


@dataclass(frozen=True)
class Projection:
    """A radially symmetric lens projection normalised to the image circle.

    Parameters
    ----------
    name : str
        One of PROJECTIONS.
    fov_deg : float
        Full field of view across the image circle [degrees] (ignored for 'polynomial', where
        it follows from r(theta) = 1).
    coefficients : tuple of float
        For 'polynomial': c_1, c_2, ... with r/R = sum c_k theta^k, theta [rad], R the circle
        radius.
    """

    name: str = "equidistant"
    fov_deg: float = 180.0
    coefficients: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "name", canonical_projection(self.name))
        if self.name == "polynomial":
            c = tuple(float(v) for v in self.coefficients)
            if not c or c[0] <= 0:
                raise SkylightError("a polynomial projection needs coefficients c1, c2, ... "
                                    "with c1 > 0 (r/R = c1 theta + c2 theta^2 + ...)")
            object.__setattr__(self, "coefficients", c)
            object.__setattr__(self, "fov_deg", 2.0 * math.degrees(self._poly_theta_max()))
        fov = float(self.fov_deg)
        limits = {"orthographic": 180.0, "perspective": 179.0, "equidistant": 360.0,
                  "equisolid": 360.0, "stereographic": 359.0, "polynomial": 360.0}
        if not 0.0 < fov <= limits[self.name] + 1e-9:
            raise SkylightError(f"field of view {fov:g} degrees is impossible for the "
                                f"{self.name} projection (at most {limits[self.name]:g}); give a "
                                "smaller field of view (--fov) or another projection")
        object.__setattr__(self, "fov_deg", fov)

    @property
    def theta_max_rad(self):
        """Polar angle at the image circle [rad]."""
        return math.radians(self.fov_deg) / 2.0

    def _poly(self, theta):
        return sum(c * theta ** (k + 1) for k, c in enumerate(self.coefficients))

    def _poly_deriv(self, theta):
        return sum((k + 1) * c * theta ** k for k, c in enumerate(self.coefficients))

    def _poly_theta_max(self):
        grid = np.linspace(0.0, math.pi, 4097)
        r = self._poly(grid)
        if np.any(np.diff(r) <= 0):
            bad = grid[1:][np.diff(r) <= 0][0]
            if self._poly(bad) < 1.0:
                raise SkylightError("polynomial r(theta) is not increasing up to the circle; check "
                                    "the lens coefficients (--poly) or calibrate the lens again")
        if r[-1] < 1.0:
            return math.pi
        return float(self._poly_inverse(np.array(1.0)))

    def _poly_inverse(self, r):
        # the grid stops where r(theta) stops increasing (np.interp needs increasing samples)
        grid = np.linspace(0.0, math.pi, 65537)
        values = self._poly(grid)
        rising = np.flatnonzero(np.diff(values) <= 0)
        end = int(rising[0]) + 1 if rising.size else grid.size
        t = np.interp(r, values[:end], grid[:end])
        for _ in range(2):      # from a 5e-5 rad start, two Newton steps reach rounding
            t = t - (self._poly(t) - r) / self._poly_deriv(t)
        return t

    def radius(self, theta_rad):
        """Normalised radius r(theta) (1 at the circle) for polar angles [rad]."""
        t = np.asarray(theta_rad, dtype=np.float64)
        tm = self.theta_max_rad
        if self.name == "equidistant":
            return t / tm
        if self.name == "equisolid":
            return np.sin(t / 2) / math.sin(tm / 2)
        if self.name == "orthographic":
            return np.sin(t) / math.sin(tm)
        if self.name == "stereographic":
            return np.tan(t / 2) / math.tan(tm / 2)
        if self.name == "perspective":
            return np.tan(t) / math.tan(tm)
        return self._poly(t)

    def theta(self, rho):
        """Polar angle [rad] at normalised radius rho (valid for rho <= 1)."""
        r = np.minimum(np.asarray(rho, dtype=np.float64), 1.0)
        tm = self.theta_max_rad
        if self.name == "equidistant":
            return r * tm
        if self.name == "equisolid":
            return 2 * np.arcsin(np.clip(r * math.sin(tm / 2), -1, 1))
        if self.name == "orthographic":
            return np.arcsin(np.clip(r * math.sin(tm), -1, 1))
        if self.name == "stereographic":
            return 2 * np.arctan(r * math.tan(tm / 2))
        if self.name == "perspective":
            return np.arctan(r * math.tan(tm))
        return self._poly_inverse(r)

    def slope_at_centre(self):
        """d theta / d rho at rho = 0 [rad per unit radius]."""
        eps = 1e-7
        return float(self.theta(np.array(eps))) / eps


def _normalise(v):
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v)
    if not n > 0:
        raise SkylightError("a direction vector of zero length was given; give a direction "
                            "such as 0,0,1 (or --view up / a compass azimuth)")
    return v / n


@dataclass(frozen=True)
class FisheyeModel:
    """A fisheye picture's geometry: size, projection, image circle and orientation.

    Parameters
    ----------
    width, height : int
        Picture size [pixels].
    projection : Projection
    cx, cy : float
        Image-circle centre [pixels from the left / top edge of the picture].
    rx, ry : float
        Circle radius along the image's x and y axes [pixels] (equal for a photograph).
    axis : (3,) array
        Optical axis in world axes (+X east, +Y north, +Z up): (0, 0, 1) for a sky dome.
    up_hint : (3,) array
        A world direction that appears toward the top of the picture (Radiance's ``-vu``).
    mirrored : bool
        True when the picture is left-right flipped relative to a view through the lens.
    source : str
        How the geometry was found ('VIEW= header', 'detected circle', 'given').
    """

    width: int
    height: int
    projection: Projection = field(default_factory=Projection)
    cx: float = None
    cy: float = None
    rx: float = None
    ry: float = None
    axis: tuple = (0.0, 0.0, 1.0)
    up_hint: tuple = (0.0, 1.0, 0.0)
    mirrored: bool = False
    source: str = "given"

    def __post_init__(self):
        w, h = int(self.width), int(self.height)
        if w < 2 or h < 2:
            raise SkylightError(f"picture of {w} x {h} pixels is too small for a fisheye; give "
                                "the full-resolution picture")
        object.__setattr__(self, "width", w)
        object.__setattr__(self, "height", h)
        if self.cx is None:
            object.__setattr__(self, "cx", w / 2.0)
        if self.cy is None:
            object.__setattr__(self, "cy", h / 2.0)
        if self.rx is None:
            object.__setattr__(self, "rx", min(w, h) / 2.0)
        if self.ry is None:
            object.__setattr__(self, "ry", self.rx)
        if not (self.rx > 0 and self.ry > 0):
            raise SkylightError("image circle radius must be positive")
        axis = _normalise(self.axis)
        up = np.asarray(self.up_hint, dtype=np.float64)
        if np.linalg.norm(np.cross(axis, up)) < 1e-9 * max(np.linalg.norm(up), 1e-300):
            raise SkylightError("the 'up' direction is parallel to the optical axis; give an up "
                                "direction across the view (Radiance -vu)")
        object.__setattr__(self, "axis", tuple(axis))
        object.__setattr__(self, "up_hint", tuple(float(v) for v in up))

    # ----------------------------------------------------------------- frame
    @property
    def frame(self):
        """(right, up, axis): world unit vectors of the image's +a, +b and the optical axis."""
        axis = np.asarray(self.axis)
        right = np.cross(axis, np.asarray(self.up_hint))
        right /= np.linalg.norm(right)
        up = np.cross(right, axis)
        if self.mirrored:
            right = -right
        return right, up, axis

    def key(self):
        """A hashable description of the geometry (for caches)."""
        p = self.projection
        return (self.width, self.height, p.name, p.fov_deg, p.coefficients, self.cx, self.cy,
                self.rx, self.ry)

    # ----------------------------------------------------------------- coordinates
    def image_coords(self, px, py):
        """Image-plane (a, b) of picture positions [pixels from left / top edges]."""
        return (np.asarray(px) - self.cx) / self.rx, (self.cy - np.asarray(py)) / self.ry

    def pixel_coords(self):
        """(a, b) of every pixel centre, two (H, W) arrays."""
        a = (np.arange(self.width) + 0.5 - self.cx) / self.rx
        b = (self.cy - np.arange(self.height) - 0.5) / self.ry
        return np.broadcast_to(a[None, :], (self.height, self.width)), \
            np.broadcast_to(b[:, None], (self.height, self.width))

    def directions_from_coords(self, a, b):
        """World unit directions (..., 3) and inside-circle mask for image-plane (a, b)."""
        a = np.asarray(a, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64)
        rho = np.hypot(a, b)
        inside = rho <= 1.0
        theta = self.projection.theta(rho)
        s = np.where(rho > 0, np.sin(theta) / np.where(rho > 0, rho, 1.0), 0.0)
        right, up, axis = self.frame
        d = (np.cos(theta)[..., None] * axis + (s * a)[..., None] * right
             + (s * b)[..., None] * up)
        return d, inside

    def coords_from_directions(self, directions):
        """Image-plane (a, b) of world directions (..., 3); rho > 1 outside the field of view."""
        d = np.asarray(directions, dtype=np.float64)
        right, up, axis = self.frame
        x, y, z = d @ right, d @ up, d @ axis
        theta = np.arccos(np.clip(z / np.linalg.norm(d, axis=-1), -1.0, 1.0))
        r = np.where(theta <= self.projection.theta_max_rad + 1e-12,
                     self.projection.radius(np.minimum(theta, self.projection.theta_max_rad)),
                     np.inf)
        if self.projection.name == "perspective":
            r = np.where(z > 0, r, np.inf)
        hyp = np.hypot(x, y)
        cos_psi = np.where(hyp > 0, x / np.where(hyp > 0, hyp, 1), 1.0)
        sin_psi = np.where(hyp > 0, y / np.where(hyp > 0, hyp, 1), 0.0)
        return r * cos_psi, r * sin_psi

    def pixel_of_directions(self, directions):
        """(row, column) float picture positions [pixels] of world directions (NaN outside)."""
        a, b = self.coords_from_directions(directions)
        px = self.cx + a * self.rx
        py = self.cy - b * self.ry
        bad = ~np.isfinite(a) | ~np.isfinite(b)
        return np.where(bad, np.nan, py), np.where(bad, np.nan, px)

    def pixel_directions(self):
        """World unit direction of every pixel centre (H, W, 3) and inside-circle mask (H, W)."""
        return self.directions_from_coords(*self.pixel_coords())

    def angle_from_axis_deg(self):
        """Angle between each pixel centre's ray and the optical axis [degrees], (H, W).

        NaN outside the image circle (no ray there for the lens).
        """
        a, b = self.pixel_coords()
        rho = np.hypot(a, b)
        theta = np.degrees(self.projection.theta(rho))
        return np.where(rho <= 1.0, theta, np.nan)

    def inside_mask(self):
        """True for pixels whose centre lies inside the image circle, (H, W)."""
        a, b = self.pixel_coords()
        return np.hypot(a, b) <= 1.0

    # ----------------------------------------------------------------- exact geometry
    def geometry(self):
        """Exact per-pixel solid angle and direction moment (cached per geometry).

        Returns
        -------
        solid_angle_sr : ndarray (H, W)
            The solid angle of the part of each pixel inside the image circle [sr].
        moment : ndarray (H, W, 3)
            The integral of the unit direction over each pixel [sr], in world axes: its
            component along a unit normal n is the pixel's cosine-weighted solid angle for a
            sensor facing n (exact whenever the pixel lies wholly in front of the sensor).
        """
        right, up, axis = self.frame
        return _world_geometry(self.key(), tuple(right), tuple(up), tuple(axis))

    def with_orientation(self, axis=None, up_hint=None, mirrored=None, source=None):
        """A copy with another orientation (same projection and circle)."""
        return replace(self, axis=self.axis if axis is None else tuple(axis),
                       up_hint=self.up_hint if up_hint is None else tuple(up_hint),
                       mirrored=self.mirrored if mirrored is None else bool(mirrored),
                       source=self.source if source is None else source)

    def describe(self):
        """Plain-data description for metadata / sources.json."""
        return {"width": self.width, "height": self.height, "projection": self.projection.name,
                "fov_deg": self.projection.fov_deg,
                "coefficients": list(self.projection.coefficients),
                "centre_px": [self.cx, self.cy], "radius_px": [self.rx, self.ry],
                "axis": list(self.axis), "up": list(self.up_hint), "mirrored": self.mirrored,
                "source": self.source}

    def radiance_view(self):
        """The Radiance view options reproducing this geometry, or None when none exists."""
        kind = {v: k for k, v in _RADIANCE_TYPES.items()}.get(self.projection.name)
        if kind is None or abs(self.rx - self.width / 2) > 1e-6:
            return None
        fov = self.projection.fov_deg
        vv = _vertical_fov(self.projection, self.height / 2 / self.ry)
        _, up, axis = self.frame
        if self.mirrored:
            return None
        vs = 0.5 - self.cx / self.width
        vl = self.cy / self.height - 0.5
        def fmt(vec):
            return " ".join(f"{v + 0.0:.6g}" for v in vec)
        return (f"-vt{kind} -vp 0 0 0 -vd {fmt(axis)} -vu {fmt(up)} -vh {fov:.6g} -vv {vv:.6g} "
                f"-vo 0 -va 0 -vs {vs + 0.0:.6g} -vl {vl + 0.0:.6g}")


def solid_angle_density(projection, rho):
    """Solid angle per unit image-plane area, sin(theta) dtheta/drho / rho, at radius rho <= 1 [sr].

    Used to share a pixel's exact solid angle among its sub-samples.
    """
    r = np.clip(np.asarray(rho, dtype=np.float64), 1e-9, 1.0)
    eps = 1e-6
    lo = np.clip(r - eps, 0.0, 1.0)
    hi = np.clip(r + eps, 0.0, 1.0)
    dtheta = (projection.theta(hi) - projection.theta(lo)) / (hi - lo)
    return np.sin(projection.theta(r)) * dtheta / r


def _vertical_fov(projection, ratio):
    """Radiance -vv giving a vertical half-extent ``ratio`` times the horizontal one [degrees]."""
    hh = math.radians(projection.fov_deg)
    name = projection.name
    if name == "equidistant":
        return math.degrees(hh * ratio)
    if name == "orthographic":
        return math.degrees(2 * math.asin(min(1.0, ratio * math.sin(hh / 2))))
    if name == "stereographic":
        return math.degrees(4 * math.atan(ratio * math.tan(hh / 4)))
    return math.degrees(2 * math.atan(ratio * math.tan(hh / 2)))


# ---------------------------------------------------------------------- Green's theorem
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


def _edge_integrals(projection, fixed, lo, hi, vertical, nodes):
    """Integrals of the four 1-forms along straight edges (vectorised).

    For a vertical edge x = fixed, y from lo to hi: x dy - y dx = fixed dy. For a horizontal
    edge y = fixed, x from lo to hi: x dy - y dx = -fixed dx. Returns four arrays (omega,
    axis moment, a moment, b moment).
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
        rho = np.hypot(a, b)
        h0, h1, g = _radial_terms(projection, rho)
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


def _edges(projection, fixed, lo, hi, vertical):
    """Edge integrals: 2-point rule, 3 x 8-point where an edge crosses the image circle."""
    res = _edge_integrals(projection, fixed, lo, hi, vertical, _GL2)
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
def _world_geometry(key, right, up, axis):
    """(omega, world moment) for a geometry key and image frame (cached: one import reuses it)."""
    omega, m_axis, m_a, m_b = _local_geometry(key)
    moment = (m_axis[..., None] * np.asarray(axis) + m_a[..., None] * np.asarray(right)
              + m_b[..., None] * np.asarray(up))
    omega.setflags(write=False)
    moment.setflags(write=False)
    return omega, moment


@functools.lru_cache(maxsize=8)
def _local_geometry(key):
    """Per-pixel (omega, axis moment, a moment, b moment) in the image frame [sr]."""
    width, height, name, fov, coeffs, cx, cy, rx, ry = key
    projection = Projection(name, fov, coeffs)
    a_edges = (np.arange(width + 1) - cx) / rx          # vertical grid lines
    b_edges = (cy - np.arange(height + 1)) / ry          # horizontal grid lines (top first)
    # jacobian: (a, b) are normalised coordinates; solid angle is an integral in (a, b) itself
    # horizontal edges: y = b_i, x from a_j to a_{j+1}; shape (H+1, W)
    horz = _edges(projection, b_edges[:, None], a_edges[None, :-1], a_edges[None, 1:], False)
    if width == height and cx == cy and rx == ry:
        # b_edges = -a_edges: by the substitution y = -t a vertical edge's integrals are the
        # transposed horizontal ones (the a and b moments swapped, with a sign)
        h0, h1, ha, hb = (np.broadcast_to(v, (height + 1, width)) for v in horz)
        vert = [h0.T, h1.T, -hb.T, -ha.T]
    else:
        # vertical edges: x = a_j, y from b_{i+1} (bottom) to b_i (top); shape (H, W+1)
        vert = _edges(projection, a_edges[None, :], b_edges[1:, None], b_edges[:-1, None], True)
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


# ---------------------------------------------------------------------- circle detection
@dataclass
class Circle:
    """An image circle found in a picture [pixels] and how well it fits."""

    cx: float
    cy: float
    radius: float
    residual_px: float
    snapped: bool = False


def _otsu_log_level(y):
    """Threshold between the dark surround and the lit circle: Otsu's split of log luminance."""
    logs = np.log10(y[y > 0])
    hist, edges = np.histogram(logs, bins=256)
    centres = (edges[:-1] + edges[1:]) / 2
    w0 = np.cumsum(hist)
    w1 = w0[-1] - w0
    m0 = np.cumsum(hist * centres)
    mu0 = m0 / np.maximum(w0, 1)
    mu1 = (m0[-1] - m0) / np.maximum(w1, 1)
    between = w0 * w1 * (mu0 - mu1) ** 2
    return 10.0 ** centres[int(np.argmax(between[:-1]))]


def _fit_circle(x, y):
    """Least-squares (Kasa) circle through points: (cx, cy, r, rms residual)."""
    a = np.column_stack([x, y, np.ones_like(x)])
    rhs = -(x * x + y * y)
    (d, e, f), *_ = np.linalg.lstsq(a, rhs, rcond=None)
    cx, cy = -d / 2, -e / 2
    r = math.sqrt(max(cx * cx + cy * cy - f, 0.0))
    return cx, cy, r, float(np.sqrt(np.mean((np.hypot(x - cx, y - cy) - r) ** 2)))


def detect_circle(rgb, relative_threshold=1e-3):
    """Find the image circle of a fisheye picture from its lit pixels.

    The lit region: luminance above ``relative_threshold`` times the median of the lit pixels
    when the surround is black (renders, masked photographs), else above Otsu's split of the log
    luminance or four times the darkest 5 % (a photograph's dark, noisy surround); its largest
    connected part, holes
    filled. A least-squares circle is fitted to its boundary (points on the frame's edge left
    out); the area gives the radius where the circle lies wholly in the frame. Within 1.5 pixels
    of the circle inscribed in the frame, the inscribed circle is returned (``snapped``).

    Raises
    ------
    SkylightError
        When no dark surround is found (not a circular fisheye), the lit region is not round, or
        the circle runs off the frame (the message gives the fitted circle to pass explicitly).
    """
    from .optional import require

    require("scipy", "Image circle detection")
    from scipy import ndimage

    y = np.asarray(rgb, dtype=np.float64) @ np.asarray(LUMINANCE_WEIGHTS)
    height, width = y.shape
    lit = y > 0
    if not np.any(lit):
        raise SkylightError("circle detection: the picture is black; nothing to find; check "
                            "the file (its EXPOSURE=, or the merge that made it)")
    if (~lit).mean() > 0.05:
        level = relative_threshold * float(np.median(y[lit]))
    else:
        # a photograph: the surround is the darkest tenth (corners) plus noise and flare; the
        # lit circle starts well above it (Otsu's split when the surround is not that dark)
        level = min(4.0 * float(np.percentile(y, 5)), _otsu_log_level(y))
    mask = y > level
    labels, count = ndimage.label(mask)
    if count == 0:
        raise SkylightError("circle detection: no lit region found; give the image circle "
                            "(--centre X,Y and --radius R in pixels) or the lens calibration "
                            "(--lens)")
    sizes = ndimage.sum(mask, labels, index=np.arange(1, count + 1))
    region = ndimage.binary_fill_holes(labels == (int(np.argmax(sizes)) + 1))
    region = ndimage.binary_opening(region, iterations=2) if region.sum() > 400 else region
    area = float(region.sum())
    if area > 0.97 * width * height or area == 0:
        raise SkylightError("circle detection: no dark surround around an image circle (a "
                            "full-frame or cropped picture?); give --centre and --radius, or a "
                            "picture with the whole circle")
    edge = region & ~ndimage.binary_erosion(region)
    er, ec = np.nonzero(edge)
    inner = (er > 0) & (er < height - 1) & (ec > 0) & (ec < width - 1)
    if inner.sum() < 16:
        raise SkylightError("circle detection: the lit region has no boundary inside the frame; "
                            "give --centre and --radius")
    ex, ey = ec[inner] + 0.5, er[inner] + 0.5
    cx, cy, r_fit, residual = _fit_circle(ex, ey)
    if residual > max(2.0, 0.02 * r_fit):
        raise SkylightError(f"circle detection: the lit region is not round (boundary deviates "
                            f"{residual:.1f} px rms from a circle); not a circular fisheye, or "
                            "obstructions at the circle's edge? Give the circle with --centre "
                            "and --radius")
    off = (cx - r_fit < -1.5 or cy - r_fit < -1.5 or cx + r_fit > width + 1.5
           or cy + r_fit > height + 1.5)
    if off:
        raise SkylightError(f"circle detection: the image circle runs off the frame (cropped "
                            f"fisheye): fitted centre {cx:.1f},{cy:.1f} px, radius {r_fit:.1f} "
                            "px; if that is the lens's circle pass it as --centre X,Y --radius R")
    rows, cols = np.nonzero(region)
    cy_a, cx_a = rows.mean() + 0.5, cols.mean() + 0.5
    radius = math.sqrt(area / math.pi)
    circle = Circle(cx_a, cy_a, radius, residual)
    inscribed = min(width, height) / 2.0
    if (abs(cx_a - width / 2) < 1.5 and abs(cy_a - height / 2) < 1.5
            and abs(radius - inscribed) < 1.5):
        circle = Circle(width / 2.0, height / 2.0, inscribed, residual, snapped=True)
    return circle


# ---------------------------------------------------------------------- Radiance views
@dataclass
class RadianceView:
    """Radiance view parameters (``rpict``'s -v options) after cumulative parsing."""

    type: str = "v"
    vp: tuple = (0.0, 0.0, 0.0)
    vd: tuple = (0.0, 1.0, 0.0)
    vu: tuple = (0.0, 0.0, 1.0)
    vh: float = 45.0
    vv: float = 45.0
    vo: float = 0.0
    va: float = 0.0
    vs: float = 0.0
    vl: float = 0.0


_VIEW_ARGS = {"-vp": 3, "-vd": 3, "-vu": 3, "-vh": 1, "-vv": 1, "-vo": 1, "-va": 1, "-vs": 1,
              "-vl": 1}


def parse_radiance_view(text, base=None):
    """Apply Radiance view options (a ``VIEW=`` line or several) to ``base`` (Radiance's default).

    Options are applied in order as Radiance's ``sscanview`` does; unknown options raise.
    """
    view = replace(base) if base is not None else RadianceView()
    tokens = str(text).replace("VIEW=", " ").split()
    i = 0
    while i < len(tokens):
        tok = tokens[i]
        if re.fullmatch(r"-vt[a-z]", tok):
            view.type = tok[3]
            i += 1
            continue
        if tok in _VIEW_ARGS:
            n = _VIEW_ARGS[tok]
            try:
                vals = [float(v) for v in tokens[i + 1:i + 1 + n]]
            except ValueError as err:
                raise SkylightError(f"VIEW: bad number after {tok} in {text!r}; fix the header "
                                    "line or override it with --projection and --fov") from err
            if len(vals) != n:
                raise SkylightError(f"VIEW: {tok} needs {n} value(s) in {text!r}; fix the header "
                                    "line or override it with --projection and --fov")
            setattr(view, tok[1:], tuple(vals) if n == 3 else vals[0])
            i += 1 + n
            continue
        if tok == "-vf":
            raise SkylightError("VIEW: -vf (a view file) cannot be followed from a header; give "
                                "the view with --projection, --fov and --view instead")
        raise SkylightError(f"VIEW: unknown option {tok!r} in {text!r}; fix the header line "
                            "or override it with --projection and --fov")
    return view


def model_from_view(view, width, height, source="VIEW= header"):
    """The FisheyeModel of a Radiance view for a ``width`` x ``height`` picture.

    Radiance's image coordinates run over [0, 1] across the picture (plus -vs, -vl shifts); the
    horizontal field -vh spans the full width and -vv the full height.
    """
    if isinstance(view, str):
        view = parse_radiance_view(view)
    if view.type not in _RADIANCE_TYPES:
        raise SkylightError(f"Radiance view type -vt{view.type} is not a fisheye or perspective "
                            "view; skylight imports -vta, -vth, -vts and -vtv pictures")
    name = _RADIANCE_TYPES[view.type]
    hh, vv = math.radians(view.vh) / 2, math.radians(view.vv) / 2
    if name == "perspective":
        # the "circle" of a perspective picture passes through its corners
        t_h, t_v = math.tan(hh), math.tan(vv)
        t_d = math.hypot(t_h, t_v)
        return FisheyeModel(width, height, Projection(name, 2 * math.degrees(math.atan(t_d))),
                            cx=width * (0.5 - view.vs), cy=height * (0.5 + view.vl),
                            rx=width / 2.0 * t_d / t_h, ry=height / 2.0 * t_d / t_v,
                            axis=view.vd, up_hint=view.vu, mirrored=False, source=source)
    projection = Projection(name, view.vh)
    ratio = {"equidistant": vv / hh,
             "orthographic": math.sin(vv) / math.sin(hh),
             "stereographic": math.tan(vv / 2) / math.tan(hh / 2)}[name]
    return FisheyeModel(width, height, projection,
                        cx=width * (0.5 - view.vs), cy=height * (0.5 + view.vl),
                        rx=width / 2.0, ry=height / 2.0 / ratio,
                        axis=view.vd, up_hint=view.vu, mirrored=False, source=source)


# ---------------------------------------------------------------------- orientation
_COMPASS = {"n": 0.0, "north": 0.0, "e": 90.0, "east": 90.0, "s": 180.0, "south": 180.0,
            "w": 270.0, "west": 270.0, "ne": 45.0, "se": 135.0, "sw": 225.0, "nw": 315.0}


def parse_view_direction(text):
    """'up' (sky dome), 'down', or a horizontal azimuth ('west', '270') -> (axis, up_hint).

    For 'up' the picture's top direction is set by ``orient``'s north rotation; for a horizontal
    view the zenith is at the top.
    """
    key = str(text).strip().lower()
    if key in ("up", "zenith", "sky"):
        return np.array([0.0, 0.0, 1.0]), None
    if key in ("down", "nadir"):
        return np.array([0.0, 0.0, -1.0]), None
    azimuth = _COMPASS.get(key)
    if azimuth is None:
        try:
            azimuth = float(key)
        except ValueError as err:
            raise SkylightError(f"--view must be 'up', 'down' or a compass azimuth (e.g. west, "
                                f"270), got {text!r}") from err
    az = math.radians(azimuth)
    return np.array([math.sin(az), math.cos(az), 0.0]), np.array([0.0, 0.0, 1.0])


def oriented(model, view="up", north_deg=0.0, mirrored=False, source=None):
    """``model`` with the optical axis of ``view`` and the compass azimuth ``north_deg`` at the top.

    For a sky dome ('up') ``north_deg`` is the azimuth (clockwise from north) of the direction at
    the top of the picture (0: north at the top); for a horizontal view the zenith is at the top.
    """
    axis, up = parse_view_direction(view)
    if up is None:
        az = math.radians(float(north_deg))
        up = np.array([math.sin(az), math.cos(az), 0.0])
    return model.with_orientation(axis=axis, up_hint=up, mirrored=mirrored, source=source)


# ---------------------------------------------------------------------- photometry
def luminance_image(rgb):
    """Relative luminance Y of scene-linear Rec.709 pixels [W/(sr m2)], (H, W)."""
    return np.asarray(rgb, dtype=np.float64) @ np.asarray(LUMINANCE_WEIGHTS)


def illuminance_lux(model, rgb, normal=None):
    """Illuminance on a sensor facing ``normal`` from the picture (Eq. 1 of the seed paper) [lx].

    E = K sum_i Y_i max(0, n . m_i), m_i the exact direction moment of pixel i (its integral of
    the unit direction). ``normal`` defaults to the zenith for an upward view and to the optical
    axis otherwise.
    """
    _, moment = model.geometry()
    n = default_normal(model) if normal is None else _normalise(normal)
    y = luminance_image(rgb)
    w = np.clip(moment @ n, 0.0, None)
    return float(K_LM_PER_W * np.sum(y * w))


def default_normal(model):
    """The natural sensor normal: zenith for an upward view, else the optical axis."""
    axis = np.asarray(model.axis)
    return np.array([0.0, 0.0, 1.0]) if axis[2] > 0.999 else axis


def check_pixels(rgb):
    """Raise SkylightError for NaN, infinite, negative or all-zero pictures (names the check)."""
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise SkylightError(f"expected an RGB picture (H, W, 3), got shape {rgb.shape}")
    bad = ~np.isfinite(rgb)
    if np.any(bad):
        n = int(bad.any(axis=-1).sum())
        raise SkylightError(f"pixel check: {n} pixels are NaN or infinite; repair the HDR merge "
                            "(or mask them) before importing")
    neg = rgb < 0
    if np.any(neg):
        n = int(neg.any(axis=-1).sum())
        raise SkylightError(f"pixel check: {n} pixels are negative; luminance cannot be negative "
                            "(clip them or fix the colour conversion)")
    if not np.any(rgb > 0):
        raise SkylightError("pixel check: the picture is all zero; nothing to light with")


# ---------------------------------------------------------------------- calibration
@dataclass
class Calibration:
    """A linear calibration factor and what it was derived from (for metadata)."""

    factor: float
    method: str
    measured: float
    image_value: float
    unit: str
    details: dict = field(default_factory=dict)

    def as_dict(self):
        return {"factor": self.factor, "method": self.method, "measured": self.measured,
                "image_value_before": self.image_value, "unit": self.unit, **self.details}


def calibrate_to_illuminance(model, rgb, measured_lux, normal=None):
    """Factor making the picture's illuminance (on ``normal``, default as ``illuminance_lux``)
    equal a measured one [lx]."""
    measured_lux = float(measured_lux)
    if not measured_lux > 0:
        raise SkylightError(f"measured illuminance must be positive, got {measured_lux} lx")
    n = default_normal(model) if normal is None else _normalise(normal)
    e = illuminance_lux(model, rgb, n)
    if not e > 0:
        raise SkylightError("calibration: the picture gives zero illuminance on the sensor; "
                            "check the view direction")
    return Calibration(measured_lux / e, "illuminance", measured_lux, e, "lx",
                       {"sensor_normal": [float(v) for v in n]})


def calibrate_to_gray_card(model, rgb, region, measured_cd_m2):
    """Factor making a region's solid-angle-weighted mean luminance equal a measured one.

    ``region`` is (row0, row1, col0, col1) [pixels, ends exclusive] or an (H, W) boolean mask.
    """
    measured = float(measured_cd_m2)
    if not measured > 0:
        raise SkylightError(f"measured luminance must be positive, got {measured} cd/m2")
    omega, _ = model.geometry()
    if isinstance(region, np.ndarray) and region.dtype == bool:
        mask = region
    else:
        bounds = tuple(region)
        if len(bounds) != 4:
            raise SkylightError(f"gray-card region needs 4 numbers ROW0,ROW1,COL0,COL1 [pixels], "
                                f"got {len(bounds)}")
        r0, r1, c0, c1 = (int(v) for v in bounds)
        if not (0 <= r0 < r1 <= omega.shape[0] and 0 <= c0 < c1 <= omega.shape[1]):
            raise SkylightError(f"gray-card region rows {r0}..{r1}, columns {c0}..{c1} is not "
                                f"inside the {omega.shape[1]} x {omega.shape[0]} picture; give "
                                "0 <= ROW0 < ROW1 <= height and 0 <= COL0 < COL1 <= width")
        mask = np.zeros(omega.shape, dtype=bool)
        mask[r0:r1, c0:c1] = True
    w = omega * mask
    if not w.sum() > 0:
        raise SkylightError("gray-card region lies outside the image circle or is empty; give "
                            "ROW0,ROW1,COL0,COL1 [pixels] of the card inside the circle")
    lum = K_LM_PER_W * float(np.sum(luminance_image(rgb) * w) / w.sum())
    if not lum > 0:
        raise SkylightError("gray-card region is black; choose the card's pixels")
    return Calibration(measured / lum, "gray card", measured, lum, "cd/m2",
                       {"region_pixels": int(mask.sum())})


# ---------------------------------------------------------------------- from a picture
#: Header line skylight writes for projections Radiance has no view type for (equisolid,
#: polynomial): ``FISHEYE= projection=equisolid fov=180 axis=0,0,1 up=0,1,0 mirrored=0``.
FISHEYE_HEADER = "FISHEYE="


def fisheye_header_line(model):
    """The ``FISHEYE=`` header line describing ``model`` (projection, field, orientation)."""
    p = model.projection
    coeffs = ",".join(f"{c:.9g}" for c in p.coefficients)
    parts = [f"projection={p.name}", f"fov={p.fov_deg:.9g}",
             "axis=" + ",".join(f"{v:.9g}" for v in model.axis),
             "up=" + ",".join(f"{v:.9g}" for v in model.up_hint),
             f"mirrored={int(model.mirrored)}",
             f"centre={model.cx:.9g},{model.cy:.9g}", f"radius={model.rx:.9g},{model.ry:.9g}"]
    if coeffs:
        parts.append(f"coefficients={coeffs}")
    return FISHEYE_HEADER + " " + " ".join(parts)


def _parse_fisheye_header(line, width, height):
    fields = dict(tok.split("=", 1) for tok in line[len(FISHEYE_HEADER):].split() if "=" in tok)
    try:
        vec = lambda k, d: tuple(float(v) for v in fields[k].split(",")) if k in fields else d
        coeffs = vec("coefficients", ())
        projection = Projection(fields.get("projection", "equidistant"),
                                float(fields.get("fov", 180.0)), coeffs)
        centre = vec("centre", (width / 2.0, height / 2.0))
        radius = vec("radius", (min(width, height) / 2.0,) * 2)
        return FisheyeModel(width, height, projection, cx=centre[0], cy=centre[1],
                            rx=radius[0], ry=radius[1], axis=vec("axis", (0.0, 0.0, 1.0)),
                            up_hint=vec("up", (0.0, 1.0, 0.0)),
                            mirrored=fields.get("mirrored", "0") not in ("0", "false"),
                            source="FISHEYE= header")
    except (ValueError, KeyError) as err:
        raise SkylightError(f"unreadable {FISHEYE_HEADER} header line {line!r}; fix the line "
                            "or override it with --projection, --fov, --centre and "
                            "--radius") from err


def model_for_image(rgb, header=(), view=None, projection=None, fov_deg=None, coefficients=(),
                    centre_px=None, radius_px=None, view_direction=None, north_deg=None,
                    mirrored=None):
    """The geometry of a fisheye picture: from its header, the image, and the user's overrides.

    Order: a fisheye ``VIEW=`` (Radiance ``-vta/-vth/-vts/-vtv``) or skylight ``FISHEYE=`` line
    fixes projection, circle and orientation; otherwise the circle is detected in the picture and
    the projection is ``projection`` (equidistant, the seed paper's lens, when not given). Every
    argument given overrides what the header says; ``north_deg`` alone (without
    ``view_direction``) is refused for a header whose axis is not the zenith.
    """
    height, width = np.asarray(rgb).shape[:2]
    if centre_px is not None and len(tuple(centre_px)) != 2:
        raise SkylightError(f"the image circle centre needs 2 numbers X,Y [pixels], got "
                            f"{len(tuple(centre_px))}")
    model = None
    if view:
        parsed = parse_radiance_view(view)
        if parsed.type in _RADIANCE_TYPES:
            model = model_from_view(parsed, width, height)
    if model is None:
        lines = [ln for ln in header if str(ln).startswith(FISHEYE_HEADER)]
        if lines:
            model = _parse_fisheye_header(lines[-1], width, height)
    if model is None:
        if projection is None:
            projection = "equidistant"
        proj = Projection(projection, 180.0 if fov_deg is None else fov_deg, coefficients)
        if centre_px is None or radius_px is None:
            circle = detect_circle(rgb)
            cx, cy, r = circle.cx, circle.cy, circle.radius
            source = "detected circle" + (" (inscribed)" if circle.snapped else "")
        else:
            cx = cy = r = None
            source = "given circle"
        if centre_px is not None:
            cx, cy = (float(v) for v in centre_px)
        if radius_px is not None:
            r = float(radius_px)
        model = FisheyeModel(width, height, proj, cx=cx, cy=cy, rx=r, ry=r, source=source)
        if view_direction is None:
            view_direction = "up"
    else:
        if projection is not None or fov_deg is not None or coefficients:
            proj = Projection(projection or model.projection.name,
                              model.projection.fov_deg if fov_deg is None else fov_deg,
                              coefficients or model.projection.coefficients)
            model = replace(model, projection=proj, source=model.source + " + options")
        if centre_px is not None:
            model = replace(model, cx=float(centre_px[0]), cy=float(centre_px[1]))
        if radius_px is not None:
            model = replace(model, rx=float(radius_px), ry=float(radius_px))
        if centre_px is not None or radius_px is not None:
            model = replace(model, source=model.source + " + given circle")
        if view_direction is None and north_deg is not None and model.axis[2] < 0.999:
            raise SkylightError(f"the {model.source} gives an optical axis of "
                                f"{', '.join(f'{v:.3g}' for v in model.axis)}, not the zenith; "
                                "--north turns upward pictures only: give --view up with it "
                                "(or --view with the azimuth the lens faces, without --north)")
    if view_direction is not None or north_deg is not None:
        model = oriented(model, view_direction or "up", north_deg or 0.0,
                         bool(mirrored) if mirrored is not None else model.mirrored,
                         source=model.source)
    elif mirrored is not None:
        model = model.with_orientation(mirrored=mirrored)
    return model


# ---------------------------------------------------------------------- lens calibrations
def model_from_kannala_brandt(width, height, fx, fy, cx, cy, distortion, fov_deg=180.0,
                              source="Kannala-Brandt calibration"):
    """The FisheyeModel of an OpenCV fisheye (Kannala-Brandt) calibration.

    OpenCV's model: a ray at polar angle theta lands at radius f * theta_d with
    theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8) [px], around the
    principal point (cx, cy) in OpenCV's pixel coordinates (pixel centres at integers, so skylight's
    centre is cx + 0.5). The image circle is the field ``fov_deg``; r/R is the polynomial scaled
    by theta_d at its edge.

    References
    ----------
    J. Kannala, S. S. Brandt, "A generic camera model and calibration method for conventional,
    wide-angle, and fish-eye lenses", IEEE PAMI 28 (2006) 1335-1340; OpenCV ``cv::fisheye``.
    """
    k = [float(v) for v in distortion]
    if len(k) != 4:
        raise SkylightError(f"a Kannala-Brandt calibration has 4 coefficients, got {len(k)}; "
                            "give the D: line of OpenCV's fisheye calibration (k1 k2 k3 k4)")
    t = math.radians(fov_deg) / 2
    edge = t * (1 + k[0] * t ** 2 + k[1] * t ** 4 + k[2] * t ** 6 + k[3] * t ** 8)
    if not edge > 0:
        raise SkylightError("Kannala-Brandt polynomial is not positive at the circle's edge; "
                            "check the calibration's D: coefficients and the field of view (--fov)")
    coeffs = (1 / edge, 0.0, k[0] / edge, 0.0, k[1] / edge, 0.0, k[2] / edge, 0.0, k[3] / edge)
    return FisheyeModel(width, height, Projection("polynomial", coefficients=coeffs),
                        cx=float(cx) + 0.5, cy=float(cy) + 0.5, rx=float(fx) * edge,
                        ry=float(fy) * edge, source=source)


def read_kannala_brandt(path, fov_deg=180.0):
    """Read an OpenCV fisheye calibration text file (``image_size: W H``, ``K:`` 3 rows,
    ``D:`` 4 values) as a FisheyeModel."""
    try:
        tokens = Path(path).read_text(encoding="utf-8").replace(":", " : ").split()
    except OSError as err:
        raise SkylightError(f"cannot read lens calibration {path}: {err.strerror}; check the "
                            "path given to --lens") from err
    try:
        i = tokens.index("image_size")
        width, height = int(tokens[i + 2]), int(tokens[i + 3])
        j = tokens.index("K")
        kmat = [float(v) for v in tokens[j + 2:j + 11]]
        d = tokens.index("D")
        dist = [float(v) for v in tokens[d + 2:d + 6]]
    except (ValueError, IndexError) as err:
        raise SkylightError(f"{path}: not an OpenCV fisheye calibration (image_size, K, "
                            "D)") from err
    return model_from_kannala_brandt(width, height, kmat[0], kmat[4], kmat[2], kmat[5], dist,
                                     fov_deg, source=f"Kannala-Brandt calibration {path}")
