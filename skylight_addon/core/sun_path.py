"""The day's sun path, hour marks, compass and sky sources as world directions, for drawing.

Everything a viewport overlay needs to show where the rendered sky puts the sun, computed with
skylight's own solar position (core/solar.py, NREL SPA) and the scene's north offset, so that
what is drawn is what is rendered: a site direction d (+X east, +Y north, +Z up) appears in the
world at Rz(theta) d, theta the north offset (the angle from the world's +Y to true north,
counter-clockwise seen from above), as the Sun lamps and the world's Mapping node place it
(blender/world.py).

References
----------
1. Reda, I., Andreas, A. (2008). Solar Position Algorithm for Solar Radiation Applications.
   NREL/TP-560-34302 (the positions, through ``core.solar.sun_position``).
"""

import datetime as _dt
from dataclasses import dataclass, field

import numpy as np

from .equirect import angles_from_direction, direction_from_angles
from .site import require_aware
from .solar import sun_position

#: Spacing of the drawn path's points [minutes].
PATH_STEP_MINUTES = 5.0
#: Compass points and their azimuths [degrees clockwise from north].
COMPASS_POINTS = (("N", 0.0), ("E", 90.0), ("S", 180.0), ("W", 270.0))


def site_to_world(directions, north_offset_deg):
    """Site directions in world axes: rotated by the north offset about +Z.

    Parameters
    ----------
    directions : array_like
        Directions in site axes (+X east, +Y true north, +Z up), shape (..., 3).
    north_offset_deg : float
        The angle from the world's +Y to true north, counter-clockwise seen from above [deg].

    Returns
    -------
    ndarray
        Rz(theta) d, shape (..., 3).

    Examples
    --------
    With true north 90 deg counter-clockwise from +Y, the site's north is the world's -X:

    >>> [round(float(v), 6) + 0.0 for v in site_to_world([0.0, 1.0, 0.0], 90.0)]
    [-1.0, 0.0, 0.0]
    """
    d = np.asarray(directions, dtype=np.float64)
    theta = np.radians(float(north_offset_deg))
    c, s = np.cos(theta), np.sin(theta)
    return np.stack((c * d[..., 0] - s * d[..., 1], s * d[..., 0] + c * d[..., 1], d[..., 2]),
                    axis=-1)


def world_to_site(directions, north_offset_deg):
    """World directions in site axes: the inverse of `site_to_world`.

    Parameters
    ----------
    directions : array_like
        Directions in world axes, shape (..., 3).
    north_offset_deg : float
        The angle from the world's +Y to true north, counter-clockwise seen from above [deg].

    Returns
    -------
    ndarray
        Rz(-theta) d, shape (..., 3).
    """
    return site_to_world(directions, -float(north_offset_deg))


@dataclass
class HourMark:
    """The sun at a whole local hour: the hour (0-23) and its world direction."""

    hour: int
    direction: np.ndarray


@dataclass
class SkyMarker:
    """A concentrated source of an image sky: world direction and share of the image's
    horizontal illuminance [0-1]."""

    name: str
    direction: np.ndarray
    share: float


@dataclass
class SunPath:
    """What a sun-path overlay draws for one site, day and instant (world unit vectors).

    ``segments`` are the day's runs of the path above the horizon (one for an ordinary day, none
    in the polar night, a closed loop in the polar day); ``sun`` is None when the instant's sun is
    below the horizon.
    """

    segments: list
    hours: list
    sun: np.ndarray
    compass: dict
    north_offset_deg: float
    markers: list = field(default_factory=list)


def _day_instants(when, step_minutes):
    midnight = when.replace(hour=0, minute=0, second=0, microsecond=0)
    count = int(round(24 * 60 / step_minutes)) + 1
    return [midnight + _dt.timedelta(minutes=step_minutes * i) for i in range(count)]


def _runs_above_horizon(directions):
    """Consecutive runs of directions with z >= 0, each as an (n, 3) array (n >= 2)."""
    up = directions[:, 2] >= 0.0
    runs, start = [], None
    for i, flag in enumerate(up):
        if flag and start is None:
            start = i
        if (not flag or i == len(up) - 1) and start is not None:
            stop = i + 1 if flag else i
            if stop - start >= 2:
                runs.append(directions[start:stop])
            start = None
    return runs


def sun_path(site, when, north_offset_deg=0.0, step_minutes=PATH_STEP_MINUTES):
    """The day's sun path of ``when``'s local date at ``site``, its hours and the sun at ``when``.

    Parameters
    ----------
    site : core.site.Site
        Latitude [deg north], longitude [deg east], elevation [m].
    when : datetime.datetime
        Timezone-aware instant; the day is its local calendar day (midnight to midnight in its
        own UTC offset or time zone).
    north_offset_deg : float
        Angle from the world's +Y to true north, counter-clockwise seen from above [degrees].
    step_minutes : float
        Spacing of the path's points [minutes].

    Returns
    -------
    SunPath
        Directions in world axes; the sun at ``when`` is SPA's apparent (refracted) position,
        the one ``core.lighting`` gives the Sun lamp.
    """
    require_aware(when)
    instants = _day_instants(when, float(step_minutes))
    pos = sun_position(instants, site.latitude, site.longitude, site.elevation)
    site_dirs = direction_from_angles(pos.zenith, pos.azimuth)
    world = site_to_world(site_dirs, north_offset_deg)
    per_hour = int(round(60.0 / float(step_minutes)))
    hours = [HourMark(i // per_hour, world[i]) for i in range(0, len(instants) - 1, per_hour)
             if 60.0 % float(step_minutes) == 0.0 and world[i, 2] >= 0.0]
    now = sun_position(when, site.latitude, site.longitude, site.elevation)
    sun = site_to_world(direction_from_angles(now.zenith, now.azimuth), north_offset_deg)
    compass = {name: site_to_world(direction_from_angles(90.0, azimuth), north_offset_deg)
               for name, azimuth in COMPASS_POINTS}
    return SunPath(_runs_above_horizon(world), hours, sun if sun[2] >= 0.0 else None, compass,
                   float(north_offset_deg))


def source_markers(lamps, horizontal_lux):
    """Markers of an image sky's extracted sources from its lamps as the scene holds them.

    Parameters
    ----------
    lamps : iterable of (str, array_like, float)
        Name, world direction toward the source and normal illuminance E_n [lx] of each lamp.
    horizontal_lux : float
        The picture's horizontal illuminance E_h [lx] (sky and sources together).

    Returns
    -------
    list of SkyMarker
        Each with its share of E_h, E_n max(0, cos Z) / E_h (0 where E_h is not positive).
    """
    markers = []
    for name, direction, normal_lux in lamps:
        d = np.asarray(direction, dtype=np.float64)
        d = d / np.linalg.norm(d)
        share = float(normal_lux) * max(0.0, float(d[2])) / horizontal_lux \
            if horizontal_lux > 0.0 else 0.0
        markers.append(SkyMarker(str(name), d, share))
    return markers


def angle_between_deg(a, b):
    """Angle between two directions [deg], accurate for tiny angles.

    Parameters
    ----------
    a, b : array_like
        Two directions, shape (3,), not necessarily unit.

    Returns
    -------
    float
        atan2(|a x b|, a . b) [deg], 0..180.

    Examples
    --------
    >>> round(angle_between_deg([1.0, 0.0, 0.0], [1.0, 1.0, 0.0]), 6)
    45.0
    """
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return float(np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b)), float(a @ b))))


def direction_angles(direction, north_offset_deg=0.0):
    """Altitude and azimuth of a world direction.

    Parameters
    ----------
    direction : array_like
        A world direction, shape (3,).
    north_offset_deg : float
        The angle from the world's +Y to true north, counter-clockwise seen from above [deg].

    Returns
    -------
    altitude : float
        Above the horizon [deg].
    azimuth : float
        Clockwise from true north [deg], 0..360.

    Examples
    --------
    >>> altitude, azimuth = direction_angles([1.0, 0.0, 1.0])
    >>> round(altitude, 6), round(azimuth, 6)
    (45.0, 90.0)
    """
    zenith, azimuth = angles_from_direction(world_to_site(direction, north_offset_deg))
    return 90.0 - float(zenith), float(azimuth)
