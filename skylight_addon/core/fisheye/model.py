"""The fisheye camera model: a picture's size, projection, image circle and orientation.

The world direction of image point (rho, psi = atan2(b, a)) at polar angle theta is
``cos(theta) axis + sin(theta) (cos(psi) right + sin(psi) up)``, with ``right = axis x up_hint``
and ``up = right x axis`` as in Radiance's ``setview`` (``hvec = vdir x vup``); a mirrored image
flips ``right``. A sky dome photographed looking up with north at the top therefore has east on
the left, as ``rpict -vta -vd 0 0 1 -vu 0 1 0`` renders it. Image-plane coordinates (a, b) and
the projections are those of :mod:`core.fisheye.projection`.

References
----------
1. Radiance ``src/common/image.c`` (``setview``, ``viewray``).
"""

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import SkylightError
from ..image_limits import MAX_IMAGE_SIDE_PX
from ..limits import require_number
from .geometry import solid_angle_density, world_geometry
from .projection import Projection
from .view_options import view_options


def normalise(v):
    """The unit vector along ``v``.

    Parameters
    ----------
    v : array_like (3,)
        A direction, of any length but zero.

    Returns
    -------
    ndarray (3,)
        ``v / |v|``.

    Raises
    ------
    SkylightError
        For a vector of zero length (or NaN).

    Examples
    --------
    >>> [float(x) for x in normalise((3.0, 0.0, 4.0))]
    [0.6, 0.0, 0.8]
    """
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
    assumed : tuple of str
        What the geometry assumes rather than knows (a default projection or field of view, a
        detected circle), one phrase each; recorded in the outputs and said to the user.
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
    assumed: tuple = ()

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
        largest = 4.0 * MAX_IMAGE_SIDE_PX  # a circle far larger than any picture
        for name in ("cx", "cy", "rx", "ry"):
            object.__setattr__(self, name, require_number(
                getattr(self, name), f"image circle {name} [px]",
                high=largest if name in ("rx", "ry") else math.inf))
        axis = normalise(self.axis)
        up = np.asarray(self.up_hint, dtype=np.float64)
        if np.linalg.norm(np.cross(axis, up)) < 1e-9 * max(np.linalg.norm(up), 1e-300):
            raise SkylightError("the 'up' direction is parallel to the optical axis; give an up "
                                "direction across the view (Radiance -vu)")
        object.__setattr__(self, "assumed", tuple(str(a) for a in self.assumed))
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

    def pixel_subsamples(self, rows, cols, n):
        """Directions and solid-angle weights of n x n sub-samples of each pixel (rows, cols).

        Parameters
        ----------
        rows, cols : ndarray of int (P,)
            The pixels [from the top and left edges].
        n : int
            Sub-samples per pixel side, at the centres of an n x n grid.

        Returns
        -------
        directions : ndarray (P, n * n, 3)
            World unit directions of the sub-samples.
        weights : ndarray (P, n * n)
            The lens's solid angle per image-plane area there (`solid_angle_density`) [sr], 0
            outside the image circle: the sub-samples' shares of a pixel's solid angle.
        """
        offsets = (np.arange(n) + 0.5) / n
        ox, oy = np.meshgrid(offsets, offsets)
        a, b = self.image_coords(cols[:, None] + ox.ravel()[None, :],
                                 rows[:, None] + oy.ravel()[None, :])
        directions, inside = self.directions_from_coords(a, b)
        return directions, solid_angle_density(self.projection, np.hypot(a, b)) * inside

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
        return world_geometry(self.key(), tuple(right), tuple(up), tuple(axis))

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
                "source": self.source, "assumed": list(self.assumed)}

    def assumption_note(self):
        """One line saying what the geometry assumes (empty when nothing is assumed)."""
        if not self.assumed:
            return ""
        return ("lens geometry assumed: " + "; ".join(self.assumed) + "; give the lens options "
                "(--projection, --fov, --centre, --radius) to state it")

    def radiance_view(self, position=(0.0, 0.0, 0.0)):
        """The Radiance view options reproducing this geometry from ``position`` [m], or None
        when none exists (:func:`core.fisheye.view_options.view_options`)."""
        return view_options(self, position)
