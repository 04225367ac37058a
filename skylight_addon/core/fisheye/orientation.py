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
    """
    axis, up = parse_view_direction(view)
    if up is None:
        az = math.radians(require_number(north_deg, "north azimuth [deg]"))
        up = np.array([math.sin(az), math.cos(az), 0.0])
    return model.with_orientation(axis=axis, up_hint=up, mirrored=mirrored, source=source)
