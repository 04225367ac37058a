"""Glare-source detection in a luminance picture, as evalglare detects them [1, 2].

1. **Threshold**: a pixel is a glare-source pixel when its luminance is above the threshold: a
   fixed luminance [cd/m2], or a factor times the task luminance (the solid-angle-weighted mean
   over a task area, a cone around a direction) or, without a task, times the mean luminance of
   the field. Without a setting the threshold is 2000 cd/m2, or 5 times the task luminance when a
   task is given (evalglare's defaults since version 2.05 and 2.06).
2. **Merging**: source pixels closer than the merge angle (5.73 degrees) form one source, by single
   linkage on the sphere (``core.glare.grouping``).
3. **Peak extraction**: the pixels of a source at or above the peak luminance (50 000 cd/m2: the
   sun, a specular reflection of it, a bare lamp) are split off into sources of their own, grouped
   the same way, so that a small intense source is not averaged into the window around it; what
   is left of the parent stays a source.

Each source's luminance is its solid-angle-weighted mean [cd/m2], its solid angle the sum of
its pixels' [sr] and its direct illuminance at the eye the sum of L_i times each pixel's
projected solid angle [lx]. Its direction, where its position index is taken, is its centroid
weighted by L_i omega_i in the angular map of the view (the azimuthal equidistant map around the
line of sight, the plane of an angular fisheye): the position DGP was fitted with [1], evalglare's
on an angular fisheye, here for any lens. For a small source it is the mean direction; for a
large one (a whole window) it differs from the mean of the unit vectors, which leans toward the
line of sight.

References
----------
1. J. Wienold, J. Christoffersen, "Evaluation methods and development of a new glare prediction
   model for daylight environments with the use of CCD cameras", Energy and Buildings 38 (2006)
   743-757.
2. J. Wienold, evalglare (Radiance ``src/util/evalglare.c``), version 3.
"""

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SkylightError
from ..limits import require_positive
from .grouping import link_pixels
from .position import position_index, view_angles

#: Threshold without a setting and without a task [cd/m2] (evalglare's default).
DEFAULT_THRESHOLD_CD_M2 = 2000.0
#: Threshold factor times the task luminance when a task is given and no threshold [-].
DEFAULT_TASK_FACTOR = 5.0
#: Merge angle [degrees]: evalglare's -r 0.2 rad search angle, which merges pixels up to
#: 0.1 rad apart.
DEFAULT_MERGE_ANGLE_DEG = math.degrees(0.1)
#: Luminance from which pixels are split off as peak sources [cd/m2] (evalglare's -Y default).
DEFAULT_PEAK_CD_M2 = 50000.0


@dataclass(frozen=True)
class TaskArea:
    """A task area: the cone of full opening angle ``opening_angle_deg`` around ``direction``.

    Parameters
    ----------
    direction : (3,) array_like
        Unit direction of the task's centre in world axes.
    opening_angle_deg : float
        Full opening angle of the cone [degrees], 0 < angle <= 180 (evalglare's -t angle, there
        in radians).
    """

    direction: tuple
    opening_angle_deg: float

    def __post_init__(self):
        d = np.asarray(self.direction, dtype=np.float64).reshape(3)
        norm = float(np.linalg.norm(d))
        if not norm > 0:
            raise SkylightError("the task direction has zero length")
        object.__setattr__(self, "direction", tuple(float(v) for v in d / norm))
        angle = float(self.opening_angle_deg)
        if not 0.0 < angle <= 180.0:
            raise SkylightError(f"task opening angle {angle:g} degrees: give 0 < ANGLE <= 180 "
                                "(e.g. 30)")
        object.__setattr__(self, "opening_angle_deg", angle)

    def mask(self, field):
        """Pixels of ``field`` (a ViewField) whose direction lies in the cone, (H, W) bool."""
        cos_half = math.cos(math.radians(self.opening_angle_deg) / 2.0)
        m = field.moment
        along = m @ np.asarray(self.direction)
        norm = np.linalg.norm(m, axis=-1)
        return (field.solid_angle_sr > 0) & (along >= cos_half * norm) & (norm > 0)


@dataclass(frozen=True)
class GlareSource:
    """One glare source.

    Attributes
    ----------
    number : int
        1, 2, ... in decreasing order of their term L^2 omega / P^2 in DGP, UGR and CGI.
    pixels : int
        Number of pixels.
    luminance_cd_m2 : float
        Solid-angle-weighted mean luminance L_s [cd/m2].
    max_luminance_cd_m2 : float
        Brightest pixel [cd/m2].
    solid_angle_sr : float
        omega_s [sr].
    direction : tuple
        Unit direction (luminance-weighted mean) in world axes.
    position_index : float
        P [-] (``core.glare.position``).
    sigma_deg, tau_deg : float
        Angle from the line of sight and from 'up' across the view [degrees].
    illuminance_lux : float
        The source's share of the vertical illuminance at the eye [lx].
    centre_px : tuple
        (x, y) picture position of ``direction`` [pixels from the left / top edges] (NaN when
        the direction lies outside the image circle; None in ``as_dict``).
    peak : bool
        True for a source split off by peak extraction.
    """

    number: int
    pixels: int
    luminance_cd_m2: float
    max_luminance_cd_m2: float
    solid_angle_sr: float
    direction: tuple
    position_index: float
    sigma_deg: float
    tau_deg: float
    illuminance_lux: float
    centre_px: tuple
    peak: bool

    @property
    def glare_term(self):
        """L_s^2 omega_s / P^2 [cd^2 sr / m^4], the source's term in DGP, UGR and CGI."""
        return self.luminance_cd_m2 ** 2 * self.solid_angle_sr / self.position_index ** 2

    def as_dict(self):
        """Plain data for JSON (units in the keys)."""
        return {"number": self.number, "pixels": self.pixels,
                "luminance_cd_m2": self.luminance_cd_m2,
                "max_luminance_cd_m2": self.max_luminance_cd_m2,
                "solid_angle_sr": self.solid_angle_sr,
                "direction": list(self.direction), "position_index": self.position_index,
                "sigma_deg": self.sigma_deg, "tau_deg": self.tau_deg,
                "illuminance_lux": self.illuminance_lux,
                "centre_px": list(self.centre_px) if all(map(math.isfinite, self.centre_px))
                else None, "peak": self.peak}


def solid_angle_mean(values, field, mask):
    """Solid-angle-weighted mean of per-pixel values over the pixels of a mask.

    Parameters
    ----------
    values : ndarray (H, W)
        Per-pixel values, in any unit (luminance [cd/m2] here).
    field : core.glare.field.ViewField
        The picture's pixel solid angles [sr].
    mask : ndarray of bool (H, W)
        The pixels to average.

    Returns
    -------
    float
        sum(v omega) / sum(omega) [the unit of ``values``].

    Raises
    ------
    SkylightError
        When the mask holds no pixel of the field of view.
    """
    w = field.solid_angle_sr * mask
    total = float(w.sum())
    if not total > 0:
        raise SkylightError("the area to average lies outside the picture's field of view; "
                            "choose a task area inside the image circle")
    return float(np.sum(values * w) / total)


def source_threshold(luminance, field, threshold_cd_m2=None, threshold_factor=None,
                     task_mask=None):
    """The glare-source threshold of a picture (module docstring, step 1).

    Parameters
    ----------
    luminance : ndarray (H, W)
        Luminance [cd/m2].
    field : core.glare.field.ViewField
        The picture's pixel directions and solid angles as the viewer sees them.
    threshold_cd_m2 : float, optional
        Fixed threshold [cd/m2].
    threshold_factor : float, optional
        Threshold as a multiple of the task luminance (or of the field's mean luminance) [-].
    task_mask : ndarray of bool (H, W), optional
        The task area's pixels (``TaskArea.mask``).

    Returns
    -------
    threshold_cd_m2 : float
        The threshold [cd/m2]: fixed, or the factor times the task's (or the field's) mean;
        without a setting 5 times the task's mean, or 2000 cd/m2 without a task (evalglare's
        defaults [1]_).
    task_luminance_cd_m2 : float or None
        The task area's mean luminance when a task is given [cd/m2].
    mean_luminance_cd_m2 : float
        The field's mean luminance [cd/m2].

    Raises
    ------
    SkylightError
        For both a threshold and a factor, one that is not positive, or a task area outside
        the field of view.

    References
    ----------
    .. [1] J. Wienold, evalglare (Radiance ``src/util/evalglare.c``): the threshold options
       ``-b``.
    """
    if threshold_cd_m2 is not None and threshold_factor is not None:
        raise SkylightError("give a fixed threshold (cd/m2) or a threshold factor, not both")
    mean = solid_angle_mean(luminance, field, field.solid_angle_sr > 0)
    task = task_mask is not None
    task_lum = solid_angle_mean(luminance, field, task_mask) if task else None
    if threshold_cd_m2 is not None:
        value = require_positive(threshold_cd_m2, "the glare-source threshold", unit="cd/m2")
        return value, task_lum, mean
    if threshold_factor is None:
        if not task:
            return DEFAULT_THRESHOLD_CD_M2, None, mean
        threshold_factor = DEFAULT_TASK_FACTOR
    factor = require_positive(threshold_factor, "the threshold factor (e.g. 5)")
    reference = task_lum if task else mean
    return factor * reference, task_lum, mean


def detect_sources(luminance, field, threshold_cd_m2, merge_angle_deg=DEFAULT_MERGE_ANGLE_DEG,
                   peak_cd_m2=DEFAULT_PEAK_CD_M2):
    """Find the glare sources of a picture (module docstring, steps 2 and 3).

    Parameters
    ----------
    luminance : ndarray (H, W)
        Luminance [cd/m2].
    field : core.glare.field.ViewField
        The picture's pixel directions and solid angles as the viewer sees them.
    threshold_cd_m2 : float
        Pixels above it are source pixels [cd/m2].
    merge_angle_deg : float
        Single-linkage angle [degrees].
    peak_cd_m2 : float or None
        Peak-extraction luminance [cd/m2]; None turns peak extraction off.

    Returns
    -------
    labels : ndarray of int32 (H, W)
        0 for background pixels, else the source's ``number``.
    sources : list of GlareSource
        In decreasing order of their glare term.

    Raises
    ------
    SkylightError
        For a merge angle that is not positive.

    References
    ----------
    .. [1] J. Wienold, J. Christoffersen, Energy and Buildings 38 (2006) 743-757 (sources as
       pixels above a threshold, joined within a search angle; peak extraction).
    """
    merge_angle_deg = require_positive(merge_angle_deg, "the merge angle", unit="degrees")
    angle = math.radians(float(merge_angle_deg))
    candidate = (luminance > threshold_cd_m2) & (field.solid_angle_sr > 0)
    labels, count = link_pixels(candidate, field.directions, angle)
    peak_parent = np.zeros(0, dtype=bool)
    if peak_cd_m2 is not None and count:
        peaks = candidate & (luminance >= float(peak_cd_m2))
        if peaks.any():
            peak_labels, n_peaks = link_pixels(peaks, field.directions, angle)
            labels = np.where(peaks, peak_labels + count, labels)
            peak_parent = np.zeros(count + n_peaks + 1, dtype=bool)
            peak_parent[count + 1:] = True
            count += n_peaks
    return _describe(luminance, field, labels, count, peak_parent)


def angular_map(directions, line_of_sight, up):
    """Coordinates of unit directions in the angular map around a line of sight.

    The azimuthal equidistant map, the plane of an angular fisheye (Radiance's -vta): the angle
    from the line of sight times the unit vector across the view, x to the right and y up.

    Parameters
    ----------
    directions : ndarray (N, 3)
        Unit directions.
    line_of_sight : array_like (3,)
        Unit view direction.
    up : array_like (3,)
        Unit 'up', perpendicular to the line of sight.

    Returns
    -------
    x, y : ndarray (N,)
        Map coordinates [rad].

    Examples
    --------
    A direction 30 deg to the right of the line of sight lies pi / 6 along x:

    >>> import math, numpy as np
    >>> d = np.array([[math.sin(math.pi / 6), math.cos(math.pi / 6), 0.0]])
    >>> x, y = angular_map(d, [0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
    >>> round(float(x[0]) / (math.pi / 6), 6), round(float(y[0]), 6)
    (1.0, 0.0)
    """
    v = np.asarray(line_of_sight)
    u = np.asarray(up)
    right = np.cross(v, u)
    across_x, across_y = directions @ right, directions @ u
    across = np.hypot(across_x, across_y)
    angle = np.arctan2(across, directions @ v)
    scale = np.where(across > 0, angle / np.where(across > 0, across, 1.0), 1.0)
    return across_x * scale, across_y * scale


def from_angular_map(x, y, line_of_sight, up):
    """Unit directions of angular-map coordinates (the inverse of `angular_map`).

    Parameters
    ----------
    x, y : ndarray (N,)
        Map coordinates [rad].
    line_of_sight : array_like (3,)
        Unit view direction.
    up : array_like (3,)
        Unit 'up', perpendicular to the line of sight.

    Returns
    -------
    ndarray (N, 3)
        Unit directions.
    """
    v = np.asarray(line_of_sight)
    u = np.asarray(up)
    right = np.cross(v, u)
    angle = np.hypot(x, y)
    scale = np.where(angle > 0, np.sin(angle) / np.where(angle > 0, angle, 1.0), 1.0)
    return (np.cos(angle)[:, None] * v + (scale * x)[:, None] * right
            + (scale * y)[:, None] * u)


def _describe(luminance, field, labels, count, is_peak):
    """Sources (numbered by glare term) of the labelled pixels and the renumbered labels."""
    rows, cols = np.nonzero(labels)
    if rows.size == 0:
        return np.zeros(labels.shape, dtype=np.int32), []
    lab = labels[rows, cols]
    lum = luminance[rows, cols]
    omega = field.solid_angle_sr[rows, cols]
    n = count + 1
    solid = np.bincount(lab, omega, n)
    flux = np.bincount(lab, lum * omega, n)
    direct = np.bincount(lab, lum * field.projected_sr[rows, cols], n)
    pixels = np.bincount(lab, minlength=n)
    brightest = np.zeros(n)
    np.maximum.at(brightest, lab, lum)
    # the centroid in the angular map around the line of sight, weighted by L omega
    x, y = angular_map(field.directions(rows, cols), field.line_of_sight, field.up)
    weight = lum * omega
    present = np.flatnonzero((pixels > 0) & (solid > 0))
    present = present[present > 0]
    total = np.bincount(lab, weight, n)[present]
    directions = from_angular_map(np.bincount(lab, weight * x, n)[present] / total,
                                  np.bincount(lab, weight * y, n)[present] / total,
                                  field.line_of_sight, field.up)
    mean_lum = flux[present] / solid[present]
    p = position_index(directions, field.line_of_sight, field.up)
    sigma, tau, _ = view_angles(directions, field.line_of_sight, field.up)
    rows_c, cols_c = field.model.pixel_of_directions(directions)
    term = mean_lum ** 2 * solid[present] / p ** 2
    order = np.argsort(-term, kind="stable")
    sources = []
    renumber = np.zeros(n, dtype=np.int32)
    for number, k in enumerate(order.tolist(), start=1):
        label = int(present[k])
        renumber[label] = number
        sources.append(GlareSource(
            number=number, pixels=int(pixels[label]), luminance_cd_m2=float(mean_lum[k]),
            max_luminance_cd_m2=float(brightest[label]), solid_angle_sr=float(solid[label]),
            direction=tuple(float(v) for v in directions[k]), position_index=float(p[k]),
            sigma_deg=float(sigma[k]), tau_deg=float(tau[k]),
            illuminance_lux=float(direct[label]),
            centre_px=(float(cols_c[k]), float(rows_c[k])),
            peak=bool(is_peak[label]) if label < is_peak.size else False))
    return renumber[labels], sources
