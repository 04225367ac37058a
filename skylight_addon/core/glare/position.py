"""The position index: how much less a glare source glares away from the line of sight.

A source's glare falls with its angular distance from the line of sight; discomfort glare
formulas divide by the position index P (1 on the line of sight, growing outward). The angles,
in degrees, of a direction d seen along the line of sight v with 'up' u (perpendicular to v):

- sigma = angle between d and v;
- tau = angle, in the plane across the view, between u and the projection of d on that plane
  (0 straight up, 90 to either side, 180 straight down).

Above the line of sight (d . u >= 0) P is Guth's index in Levin's fit [1, 2]::

    P = exp[(35.2 - 0.31889 tau - 1.22 exp(-2 tau / 9)) 1e-3 sigma
            + (21 + 0.26667 tau - 0.002963 tau^2) 1e-5 sigma^2]

Below it, Guth's index overstates glare; P follows Iwata and Osterhaus [3], in the angular form
evalglare uses since version 3.02 [4]: Guth's index across the view (tau = 90) at the angle beta
whose tangent weights the vertical displacement by sqrt(1.3225) = 1.15::

    beta = atan(tan(sigma) sqrt(1 + 0.3225 cos^2 tau))
    P = exp(6.49e-3 beta + 21e-5 beta^2)

Both are held at 16, the edge of Guth's data, as evalglare holds them (the fit grows without
bound beyond it).

References
----------
1. S. K. Guth, "A method for the evaluation of discomfort glare", Illuminating Engineering 58
   (1963) 351-364.
2. R. E. Levin, "Position index in VCP calculations", J. Illum. Eng. Soc. 4 (1975) 99-105.
3. T. Iwata, W. Osterhaus, "Assessment of discomfort glare from daylight: position index for
   glare sources below the line of sight", Proc. CIE 2010 Lighting Quality and Energy
   Efficiency, Vienna (2010).
4. J. Wienold, evalglare 3.02 (2022) release notes: the position index below the line of sight
   (Radiance ``src/util/evalglare.c``).
"""

import numpy as np

#: Largest position index (the edge of Guth's data; evalglare's cap).
POSITION_INDEX_MAX = 16.0


def view_angles(directions, line_of_sight, up):
    """The angles sigma and tau [degrees] of unit directions seen along a line of sight.

    Parameters
    ----------
    directions : array_like (..., 3)
        Unit directions in world axes.
    line_of_sight : (3,) array_like
        Unit view direction.
    up : (3,) array_like
        Unit vector toward the top of the view, perpendicular to ``line_of_sight``.

    Returns
    -------
    sigma_deg : ndarray (...)
        Angle from the line of sight, 0..180 [degrees].
    tau_deg : ndarray (...)
        Angle from 'up' across the view, 0..180 [degrees] (90 for a direction on the line of
        sight, where it is undefined and does not matter).
    above : ndarray of bool (...)
        True where the direction is on or above the horizontal plane of the view (d . up >= 0).
    """
    d = np.asarray(directions, dtype=np.float64)
    v = np.asarray(line_of_sight, dtype=np.float64)
    u = np.asarray(up, dtype=np.float64)
    along = d @ v
    vertical = d @ u
    side = d @ np.cross(v, u)
    across = np.hypot(vertical, side)
    sigma = np.degrees(np.arctan2(across, along))
    tau = np.where(across > 0, np.degrees(np.arctan2(np.abs(side), vertical)), 90.0)
    return sigma, tau, vertical >= 0


def guth_position_index(sigma_deg, tau_deg):
    """Guth's position index in Levin's fit [-] (module docstring), not capped.

    Parameters
    ----------
    sigma_deg, tau_deg : array_like
        Angles from the line of sight and from 'up' across the view [degrees].

    Returns
    -------
    ndarray
        P [-], 1 on the line of sight.

    References
    ----------
    .. [1] S. K. Guth, Illuminating Engineering 58 (1963) 351-364.
    .. [2] R. E. Levin, "Position index in VCP calculations", J. Illum. Eng. Soc. 4 (1975)
       99-105.

    Examples
    --------
    Across the view (tau = 90) Levin's fit is exp(6.4999e-3 sigma + 21e-5 sigma^2), within
    a thousandth of the form Iwata's index takes there (6.49e-3 in the linear term):

    >>> guth = float(guth_position_index(30.0, 90.0))
    >>> iwata = float(iwata_position_index(30.0, 90.0))
    >>> round(guth, 3), round(iwata, 3)
    (1.468, 1.468)
    """
    s = np.asarray(sigma_deg, dtype=np.float64)
    t = np.asarray(tau_deg, dtype=np.float64)
    linear = (35.2 - 0.31889 * t - 1.22 * np.exp(-2.0 * t / 9.0)) * 1e-3
    quadratic = (21.0 + 0.26667 * t - 0.002963 * t * t) * 1e-5
    return np.exp(linear * s + quadratic * s * s)


def iwata_position_index(sigma_deg, tau_deg):
    """The position index below the line of sight (Iwata and Osterhaus; module docstring) [-].

    Not capped.

    Parameters
    ----------
    sigma_deg, tau_deg : array_like
        Angles from the line of sight and from 'up' across the view [degrees], sigma < 90.

    Returns
    -------
    ndarray
        P [-], 1 on the line of sight.

    References
    ----------
    .. [1] T. Iwata, W. Osterhaus, "Assessment of discomfort glare from daylight: position
       index for glare sources below the line of sight", Proc. CIE 2010, Vienna.
    .. [2] J. Wienold, evalglare 3.02 (Radiance ``src/util/evalglare.c``): the angular form.
    """
    s = np.radians(np.asarray(sigma_deg, dtype=np.float64))
    t = np.radians(np.asarray(tau_deg, dtype=np.float64))
    beta = np.degrees(np.arctan(np.tan(s) * np.sqrt(1.0 + 0.3225 * np.cos(t) ** 2)))
    return np.exp(6.49e-3 * beta + 21e-5 * beta * beta)


def position_index(directions, line_of_sight, up):
    """The position index [-] of unit directions in front of the eye, held at 16.

    Guth's index above the line of sight, Iwata's below it.

    Parameters
    ----------
    directions : array_like (..., 3)
        Unit directions in world axes (in front of the eye).
    line_of_sight, up : (3,) array_like
        Unit view direction and unit 'up' perpendicular to it.

    Returns
    -------
    ndarray (...)
        P in 1..16 [-].

    References
    ----------
    .. [1] S. K. Guth, Illuminating Engineering 58 (1963) 351-364; R. E. Levin, J. Illum. Eng.
       Soc. 4 (1975) 99-105.
    .. [2] T. Iwata, W. Osterhaus, Proc. CIE 2010, Vienna.

    Examples
    --------
    On the line of sight P = 1; straight below it (sigma = beta = 90 deg) Iwata's index is
    exp(6.49e-3 x 90 + 21e-5 x 90^2) = 9.83:

    >>> p = position_index([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0]], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
    >>> [round(float(v), 3) for v in p]
    [1.0, 9.827]
    """
    sigma, tau, above = view_angles(directions, line_of_sight, up)
    with np.errstate(over="ignore", invalid="ignore"):
        p = np.where(above, guth_position_index(sigma, tau),
                     iwata_position_index(np.minimum(sigma, 90.0), tau))
    return np.minimum(np.nan_to_num(p, nan=POSITION_INDEX_MAX, posinf=POSITION_INDEX_MAX),
                      POSITION_INDEX_MAX)
