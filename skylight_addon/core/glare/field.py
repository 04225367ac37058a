"""The viewer's field of view in a fisheye picture: what each pixel subtends in front of the eye.

Glare is judged in the half-space in front of the eye: vertical illuminance at the eye counts the
light arriving there with the cosine of its angle to the line of sight, and glare sources behind
the eye do not exist for the viewer. For every pixel the field holds

- its solid angle in front of the eye, omega_i [sr]: the exact per-pixel solid angle of the lens
  model (``FisheyeModel.geometry``, Green's theorem on the pixel's edges, clipped to the image
  circle), times the share of the pixel in front of the eye;
- its projected solid angle, the integral of max(0, cos eta) d omega over the pixel [sr], with
  eta the angle to the line of sight: the exact direction moment of the pixel dotted with the line
  of sight.

A pixel that straddles the plane through the eye (a lens wider than 180 degrees, or a line of
sight other than the lens axis) is split by sub-sampling its footprint, each sub-sample weighted
by its exact share of solid angle (``core.fisheye.solid_angle_density``). When the image circle
lies in front of the eye, as for a 180-degree fisheye looking along the line of sight, no pixel
straddles and the field is the lens geometry itself: a uniform picture of luminance L then gives
E_v = pi L to rounding.

References
----------
1. M. Inanici, "Evaluation of high dynamic range photography as a luminance data acquisition
   system", Lighting Res. Technol. 38 (2006) 123-136 (per-pixel solid angles of fisheye pictures).
2. J. Wienold, J. Christoffersen, "Evaluation methods and development of a new glare prediction
   model for daylight environments with the use of CCD cameras", Energy and Buildings 38 (2006)
   743-757 (vertical illuminance at the eye from the picture).
"""

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SkylightError

#: Sub-samples per axis for pixels that straddle the plane through the eye.
STRADDLE_SUBSAMPLES = 16


def _unit(vector, what):
    v = np.asarray(vector, dtype=np.float64).reshape(3)
    norm = float(np.linalg.norm(v))
    if not norm > 0 or not np.isfinite(norm):
        raise SkylightError(f"the {what} has zero length; give a direction such as 0,1,0 or a "
                            "compass azimuth")
    return v / norm


def view_up_vector(line_of_sight, up_hint):
    """The unit vector of the picture's 'up' perpendicular to the line of sight.

    Parameters
    ----------
    line_of_sight : (3,) array_like
        Unit view direction (world axes).
    up_hint : (3,) array_like
        A direction toward the top of the view (Radiance's ``-vu``), not parallel to the line of
        sight.

    Returns
    -------
    ndarray (3,)
        The hint's part across the line of sight, made unit.

    Raises
    ------
    SkylightError
        For a zero line of sight, or a hint parallel to it.

    Examples
    --------
    >>> [float(c) for c in view_up_vector([0.0, 1.0, 0.0], [0.0, 1.0, 1.0])]
    [0.0, 0.0, 1.0]
    """
    v = _unit(line_of_sight, "line of sight")
    up = np.asarray(up_hint, dtype=np.float64).reshape(3)
    up = up - (up @ v) * v
    norm = float(np.linalg.norm(up))
    if norm < 1e-9:
        raise SkylightError("the view's up direction is parallel to the line of sight; give an "
                            "up direction across the view (--view-up)")
    return up / norm


@dataclass(frozen=True)
class ViewField:
    """Per-pixel geometry of a picture as the viewer sees it.

    Attributes
    ----------
    model : core.fisheye.FisheyeModel
        The lens geometry of the picture.
    line_of_sight : ndarray (3,)
        Unit view direction in world axes (+X east, +Y north, +Z up).
    up : ndarray (3,)
        Unit vector toward the top of the view, perpendicular to ``line_of_sight``.
    solid_angle_sr : ndarray (H, W)
        Solid angle of each pixel in front of the eye [sr].
    projected_sr : ndarray (H, W)
        Integral of max(0, cos eta) d omega over each pixel [sr] (its weight in E_v).
    moment : ndarray (H, W, 3)
        The lens model's direction moment of each pixel [sr] (read-only, shared with the model's
        cache); normalised it is the mean direction of the pixel's footprint.
    """

    model: object
    line_of_sight: np.ndarray
    up: np.ndarray
    solid_angle_sr: np.ndarray
    projected_sr: np.ndarray
    moment: np.ndarray

    @property
    def total_sr(self):
        """Solid angle of the picture in front of the eye [sr] (2 pi when it covers the half-space)."""
        return float(self.solid_angle_sr.sum())

    @property
    def coverage(self):
        """Share of the half-space in front of the eye that the picture covers [-]."""
        return self.total_sr / (2.0 * math.pi)

    def directions(self, rows, cols):
        """Unit mean directions (N, 3) of the pixels at ``rows``, ``cols``."""
        m = np.asarray(self.moment[rows, cols], dtype=np.float64)
        norm = np.linalg.norm(m, axis=-1, keepdims=True)
        return m / np.where(norm > 0, norm, 1.0)


def view_field(model, line_of_sight=None, up_hint=None):
    """The viewer's field in a picture of lens geometry ``model``.

    Parameters
    ----------
    model : core.fisheye.FisheyeModel
        Projection, image circle and orientation of the picture.
    line_of_sight : (3,) array_like, optional
        View direction in world axes; default the lens's optical axis.
    up_hint : (3,) array_like, optional
        Direction toward the top of the view; default the picture's up (its frame's 'up'
        vector, Radiance's ``-vu``) for the optical axis, else the zenith (or, for a line of sight
        within a degree of vertical, the picture's up).

    Returns
    -------
    ViewField
    """
    right, frame_up, axis = model.frame
    v = axis if line_of_sight is None else _unit(line_of_sight, "line of sight")
    if up_hint is None:
        along_axis = float(v @ axis) > 1.0 - 1e-12
        vertical = abs(float(v[2])) > math.cos(math.radians(1.0))
        up_hint = frame_up if along_axis or vertical else np.array([0.0, 0.0, 1.0])
    up = view_up_vector(v, up_hint)
    omega, moment = model.geometry()
    projected = moment @ v
    half_fov = model.projection.theta_max_rad
    offset = math.atan2(float(np.linalg.norm(np.cross(v, axis))), float(v @ axis))
    if offset + half_fov <= math.pi / 2 + 1e-6:
        # the image circle lies in front of the eye: every pixel is wholly in front
        return ViewField(model, v, up, np.asarray(omega), np.clip(projected, 0.0, None), moment)
    solid = np.array(omega, dtype=np.float64)
    projected = np.array(projected, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos_centre = np.where(omega > 0, projected / np.where(omega > 0, omega, 1.0), 0.0)
    # a pixel's half extent is about sqrt(omega); twice that is a safe straddle margin
    margin = 2.0 * np.sqrt(omega)
    behind = (omega > 0) & (cos_centre <= -margin)
    straddle = (omega > 0) & (np.abs(cos_centre) < margin)
    solid[behind] = 0.0
    projected[behind] = 0.0
    rows, cols = np.nonzero(straddle)
    if rows.size:
        front, cosine = _front_shares(model, rows, cols, v)
        solid[rows, cols] = omega[rows, cols] * front
        projected[rows, cols] = omega[rows, cols] * cosine
    return ViewField(model, v, up, solid, np.clip(projected, 0.0, None), moment)


def _front_shares(model, rows, cols, line_of_sight, n=STRADDLE_SUBSAMPLES):
    """For pixels (rows, cols): the share of their solid angle in front of the eye and the mean of
    max(0, cos eta) over it, from n x n sub-samples weighted by the lens's solid-angle density."""
    d, w = model.pixel_subsamples(rows, cols, n)
    cos_eta = d @ line_of_sight
    total = w.sum(axis=1)
    total = np.where(total > 0, total, 1.0)
    front = (w * (cos_eta > 0)).sum(axis=1) / total
    cosine = (w * np.clip(cos_eta, 0.0, None)).sum(axis=1) / total
    return front, cosine
