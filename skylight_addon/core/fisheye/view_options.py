"""Radiance view options of a fisheye model: the ``-vt? -vp -vd -vu -vh -vv -vs -vl`` options
that make Radiance's programs see a picture as ``FisheyeModel`` does.

Radiance's image coordinates run over [0, 1] across the picture (plus the -vs, -vl shifts); the
horizontal field -vh spans the full width and -vv the full height. The model is read through its
attributes only (projection, circle, frame), so this module sits below ``model`` and
``radiance_view`` (which reads options back into a model).

References
----------
1. Radiance ``src/common/image.c`` (``setview``, ``viewray``).
"""

import math

from .projection import RADIANCE_VIEW_TYPES


def view_options(model, position=(0.0, 0.0, 0.0)):
    """The Radiance view options reproducing ``model``'s geometry seen from ``position`` [m],
    or None when none exists (a projection without a Radiance view type, a fisheye circle
    narrower than the picture, a mirrored picture).

    A perspective model's -vh and -vv span the picture's width and height; a fisheye's -vh is
    its field of view across the width, which the circle spans.
    """
    kind = {v: k for k, v in RADIANCE_VIEW_TYPES.items()}.get(model.projection.name)
    if kind is None or model.mirrored:
        return None
    if model.projection.name == "perspective":
        tan_max = math.tan(model.projection.theta_max_rad)
        vh = 2 * math.degrees(math.atan(tan_max * model.width / 2 / model.rx))
        vv = 2 * math.degrees(math.atan(tan_max * model.height / 2 / model.ry))
    elif abs(model.rx - model.width / 2) > 1e-6:
        return None
    else:
        vh = model.projection.fov_deg
        vv = _vertical_fov(model.projection, model.height / 2 / model.ry)
    return _view_options(model, kind, position, vh, vv)


def enclosing_view_options(model, position=(0.0, 0.0, 0.0)):
    """Radiance view options of the whole picture of a fisheye whose circle is narrower than the
    picture (a full-frame camera's circular fisheye): the view type's field widened to the
    picture's edges, for Radiance's programs (they see black beyond the circle). None for a
    projection without a Radiance view type, a field Radiance cannot widen that far
    (-vth stops at 180 degrees, -vta at 360, -vts below 360), or a mirrored picture."""
    p = model.projection
    if model.mirrored or p.name not in ("equidistant", "stereographic", "orthographic"):
        return None
    kind = {v: k for k, v in RADIANCE_VIEW_TYPES.items()}[p.name]

    def full_angle(rho):
        """The full angle [deg] across a picture edge at normalised radius ``rho``."""
        tm = p.theta_max_rad
        if p.name == "equidistant":
            theta = rho * tm
        elif p.name == "stereographic":
            theta = 2 * math.atan(rho * math.tan(tm / 2))
        else:
            s = rho * math.sin(tm)
            theta = math.asin(s) if s <= 1.0 else math.inf
        return 2 * math.degrees(theta)

    vh = full_angle(model.width / 2 / model.rx)
    vv = full_angle(model.height / 2 / model.ry)
    limit = {"equidistant": 360.0, "stereographic": 359.999, "orthographic": 180.0}[p.name]
    if not (vh <= limit and vv <= limit):
        return None
    return _view_options(model, kind, position, vh, vv)


def _view_options(model, kind, position, vh, vv):
    """Radiance's view options of ``model``'s picture as view type ``kind`` with fields ``vh``
    and ``vv`` [deg], seen from ``position`` [m]: the frame's axis and up, the circle's offset
    as -vs/-vl."""
    _, up, axis = model.frame
    vs = 0.5 - model.cx / model.width
    vl = model.cy / model.height - 0.5

    def fmt(vec):
        return " ".join(f"{v + 0.0:.6g}" for v in vec)
    return (f"-vt{kind} -vp {fmt(position)} -vd {fmt(axis)} -vu {fmt(up)} -vh {vh:.6g} "
            f"-vv {vv:.6g} -vo 0 -va 0 -vs {vs + 0.0:.6g} -vl {vl + 0.0:.6g}")


def _vertical_fov(projection, ratio):
    """Fisheye -vv giving a vertical half-extent ``ratio`` times the horizontal one [degrees]."""
    hh = math.radians(projection.fov_deg)
    if projection.name == "equidistant":
        return math.degrees(hh * ratio)
    if projection.name == "orthographic":
        return math.degrees(2 * math.asin(min(1.0, ratio * math.sin(hh / 2))))
    return math.degrees(4 * math.atan(ratio * math.tan(hh / 4)))  # stereographic
