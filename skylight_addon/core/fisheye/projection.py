"""Lens projections: the normalised radius r(theta) of each fisheye type and its inverse.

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

References
----------
1. Radiance ``src/common/image.c`` (``setview``, ``viewray``) for the view types.
2. K. Miyamoto, "Fish eye lens", J. Opt. Soc. Am. 54 (1964) 1060 (projection functions).
"""

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SkylightError
from ..limits import require_number

#: A polynomial lens's coefficients: how many, and the range of each [1/rad^k] (a real lens's
#: are of order 1; larger ones overflow the polynomial's powers).
MAX_COEFFICIENTS = 12
COEFFICIENT_RANGE = (-1e3, 1e3)
#: The smallest c1 [1/rad]: r/R grows by at least this near the axis (an equidistant 360-degree
#: lens has 1/pi; below, the inverse's Newton steps overflow).
MIN_C1 = 1e-3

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
#: Radiance view types (``-vt?`` letters) and the projection each one is.
RADIANCE_VIEW_TYPES = {"a": "equidistant", "h": "orthographic", "s": "stereographic",
                       "v": "perspective"}


def canonical_projection(name):
    """The canonical projection name for ``name``, aliases such as 'angular' accepted.

    Parameters
    ----------
    name : str
        A projection name or alias (``PROJECTION_ALIASES``), in any case, spaces around ignored.

    Returns
    -------
    str
        One of ``PROJECTIONS``.

    Raises
    ------
    SkylightError
        For a name that is no projection (the message lists the projections).

    References
    ----------
    .. [1] Radiance ``rpict`` manual page: the view types ``-vta`` (angular fisheye), ``-vth``
       (hemispherical), ``-vts`` (planisphere), ``-vtv`` (perspective).

    Examples
    --------
    Radiance's names for its view types are aliases of the projections they are:

    >>> canonical_projection("Angular"), canonical_projection("hemispherical")
    ('equidistant', 'orthographic')
    >>> canonical_projection("planisphere")
    'stereographic'
    """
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

    References
    ----------
    .. [1] K. Miyamoto, "Fish eye lens", J. Opt. Soc. Am. 54 (1964) 1060-1061 (the mapping
       functions r = f theta, 2 f sin(theta/2), f sin(theta), 2 f tan(theta/2)).

    Examples
    --------
    A ray 60 degrees off the axis of a 180-degree lens whose circle has radius R = 1, against
    the textbook mappings with the focal length f that puts 90 degrees on the circle:

    >>> theta = math.radians(60.0)
    >>> f = 1.0 / (math.pi / 2)                  # equidistant: r = f theta
    >>> print(f"{float(Projection('equidistant').radius(theta)):.6f} {f * theta:.6f}")
    0.666667 0.666667
    >>> f = 1.0 / (2 * math.sin(math.pi / 4))    # equisolid: r = 2 f sin(theta / 2)
    >>> r = 2 * f * math.sin(theta / 2)
    >>> print(f"{float(Projection('equisolid').radius(theta)):.6f} {r:.6f}")
    0.707107 0.707107
    >>> f = 1.0                                  # orthographic: r = f sin(theta)
    >>> r = f * math.sin(theta)
    >>> print(f"{float(Projection('orthographic').radius(theta)):.6f} {r:.6f}")
    0.866025 0.866025
    >>> f = 1.0 / (2 * math.tan(math.pi / 4))    # stereographic: r = 2 f tan(theta / 2)
    >>> r = 2 * f * math.tan(theta / 2)
    >>> print(f"{float(Projection('stereographic').radius(theta)):.6f} {r:.6f}")
    0.577350 0.577350

    ``theta`` inverts ``radius`` (equisolid: 2 arcsin(sqrt(1/2) sin(45 degrees)) = 60 degrees):

    >>> print(f"{math.degrees(float(Projection('equisolid').theta(math.sqrt(0.5)))):.6f}")
    60.000000
    """

    name: str = "equidistant"
    fov_deg: float = 180.0
    coefficients: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "name", canonical_projection(self.name))
        if self.name == "polynomial":
            if not 0 < len(self.coefficients) <= MAX_COEFFICIENTS:
                raise SkylightError(f"a polynomial projection takes 1 to {MAX_COEFFICIENTS} "
                                    "coefficients c1, c2, ... (--poly)")
            c = tuple(require_number(v, f"lens coefficient c{k + 1} (--poly)",
                                     *COEFFICIENT_RANGE)
                      for k, v in enumerate(self.coefficients))
            if not c or c[0] < MIN_C1:
                raise SkylightError("a polynomial projection needs coefficients c1, c2, ... "
                                    f"with c1 of at least {MIN_C1:g} (r/R = c1 theta + c2 "
                                    "theta^2 + ...)")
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

