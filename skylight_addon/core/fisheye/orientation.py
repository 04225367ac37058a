"""Orienting a fisheye model: the optical axis of a view ('up', a compass azimuth) and north.

Azimuths are degrees clockwise from north; world axes +X east, +Y north, +Z up (DESIGN.md).
"""

import math

import numpy as np

from ..errors import SkylightError
from ..limits import require_number


#: Azimuths a view direction or north offset takes [deg clockwise from north].
AZIMUTH_RANGE_DEG = (-360.0, 360.0)

_COMPASS = {"n": 0.0, "north": 0.0, "e": 90.0, "east": 90.0, "s": 180.0, "south": 180.0,
            "w": 270.0, "west": 270.0, "ne": 45.0, "se": 135.0, "sw": 225.0, "nw": 315.0}


def parse_view_direction(text):
    """The optical axis and up direction of a view: 'up' (sky dome), 'down', or a compass azimuth.

    For 'up' and 'down' the picture's top direction is set by :func:`oriented`'s north rotation;
    for a horizontal view the zenith is at the top.

    Parameters
    ----------
    text : str
        'up' ('zenith', 'sky'), 'down' ('nadir'), a compass point ('n', 'east', 'sw', ...) or an
        azimuth [deg clockwise from north] from -360 to 360.

    Returns
    -------
    axis : ndarray (3,)
        The optical axis, a unit vector in world axes (+X east, +Y north, +Z up).
    up_hint : ndarray (3,) or None
        The world direction at the top of the picture; None for 'up' and 'down'.

    Raises
    ------
    SkylightError
        For text that is none of these (or an azimuth out of range).

    Examples
    --------
    >>> axis, up = parse_view_direction("west")
    >>> [round(float(v), 6) + 0.0 for v in axis], [float(v) for v in up]
    ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    >>> parse_view_direction("up")[1] is None
    True
    """
    key = str(text).strip().lower()
    if key in ("up", "zenith", "sky"):
        return np.array([0.0, 0.0, 1.0]), None
    if key in ("down", "nadir"):
        return np.array([0.0, 0.0, -1.0]), None
    azimuth = _COMPASS.get(key)
    if azimuth is None:
        try:
            azimuth = require_number(key, "--view", *AZIMUTH_RANGE_DEG, "deg")
        except SkylightError:
            raise SkylightError(f"--view {text!r}: give up, down or a compass azimuth (west, "
                                f"270: a number from {AZIMUTH_RANGE_DEG[0]:g} to "
                                f"{AZIMUTH_RANGE_DEG[1]:g} degrees)") from None
    az = math.radians(azimuth)
    return np.array([math.sin(az), math.cos(az), 0.0]), np.array([0.0, 0.0, 1.0])


def oriented(model, view="up", north_deg=0.0, mirrored=False, source=None):
    """``model`` with the optical axis of ``view`` and the compass azimuth ``north_deg`` at the top.

    For a sky dome ('up') ``north_deg`` is the azimuth (clockwise from north) of the direction at
    the top of the picture (0: north at the top); for a horizontal view the zenith is at the top.

    Parameters
    ----------
    model : core.fisheye.FisheyeModel
        The picture's geometry (projection and circle kept).
    view : str
        Which way the lens looks (:func:`parse_view_direction`).
    north_deg : float
        For 'up' and 'down': the azimuth at the top of the picture [deg clockwise from north].
    mirrored : bool
        True for a picture left-right flipped relative to a view through the lens.
    source : str, optional
        The new model's ``source`` (default: the model's).

    Returns
    -------
    core.fisheye.FisheyeModel
        The model with the new axis, up direction and mirroring.

    References
    ----------
    .. [1] Radiance ``rpict`` manual page (-vd, the view direction; -vu, the view up vector).

    Examples
    --------
    Looking up with east at the top of the picture:

    >>> from skylight_addon.core.fisheye import FisheyeModel
    >>> dome = oriented(FisheyeModel(16, 16), "up", north_deg=90.0)
    >>> [round(v, 6) + 0.0 for v in dome.up_hint]
    [1.0, 0.0, 0.0]
    """
    axis, up = parse_view_direction(view)
    if up is None:
        az = math.radians(require_number(north_deg, "north azimuth [deg]"))
        up = np.array([math.sin(az), math.cos(az), 0.0])
    return model.with_orientation(axis=axis, up_hint=up, mirrored=mirrored, source=source)
