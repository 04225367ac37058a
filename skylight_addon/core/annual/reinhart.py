"""The Reinhart subdivision of the sky (Tregenza's 145 patches, split MF x MF), numbered as
Radiance numbers it.

Rows of patches run up from the horizon, each ``alpha = 90 / (7 MF + 0.5)`` degrees of altitude
high; Tregenza's seven rows hold 30, 30, 24, 24, 18, 12 and 6 patches [1], and subdivision MF
splits each row into MF rows of MF times as many patches [2]; a cap of half a row's height
covers the zenith. Within a row the first patch is centred on north and the numbers grow
clockwise seen from above (towards east), at equal azimuth steps. Patch 0 is the ground (every
direction below the horizon); the sky patches are 1..N, N = 144 MF^2 + 1: MF 1 has 145 patches
(146 with the ground), MF 2 577 and MF 4 2305. This is the order of Radiance's
``reinhart.cal`` (``rbin``, ground 0), of ``rfluxmtx``'s ``h=r`` receivers and of
``gendaymtx``'s rows [3], so that patch i here and there is the same part of the sky.

The centre of a patch is the middle of its altitude band and its azimuth range (the zenith cap's
is the zenith, the ground's straight down), as gendaymtx evaluates its sky there. Solid angles
are exact: a row's band between altitudes a0 and a1 is 2 pi (sin a1 - sin a0), shared equally
by its patches; the cap's is 2 pi (1 - sin(7 MF alpha)), the ground's 2 pi.

Azimuths are compass azimuths, degrees clockwise from north, in site axes (+X east, +Y north,
+Z up, DESIGN.md).

References
----------
.. [1] P. R. Tregenza, "Subdivision of the sky hemisphere for luminance measurements",
   Lighting Research and Technology 19(1), 13-14, 1987.
.. [2] C. F. Reinhart, "Tutorial on the use of Daysim simulations for sustainable design",
   Institute for Research in Construction, National Research Council Canada, 2006.
.. [3] G. Ward, reinhart.cal and rfluxmtx(1), gendaymtx(1), Radiance 5 (lib/reinhart.cal):
   checked against the rcalc and rfluxmtx of the pyradiance 1.3.1 wheel.
"""

import numpy as np

from ..equirect import column_phi_rad
from ..errors import SkylightError

#: Patches in each of Tregenza's seven rows, from the horizon up (the zenith cap apart).
TREGENZA_ROW_PATCHES = (30, 30, 24, 24, 18, 12, 6)
#: Subdivisions offered (Radiance accepts any positive MF; these are the ones in use).
SUBDIVISIONS = (1, 2, 4)


def _check(mf):
    if int(mf) != mf or int(mf) < 1:
        raise SkylightError(f"Reinhart subdivision MF {mf} must be a positive whole number "
                            f"(usually one of {', '.join(map(str, SUBDIVISIONS))})")
    return int(mf)


def row_height_deg(mf):
    """Altitude height of a row, alpha = 90 / (7 MF + 0.5) [deg].

    Parameters
    ----------
    mf : int
        The subdivision MF, a positive whole number.

    Returns
    -------
    float
        alpha [deg].

    Raises
    ------
    SkylightError
        For an MF that is not a positive whole number.

    Examples
    --------
    Tregenza's rows are 12 deg high:

    >>> row_height_deg(1)
    12.0
    """
    return 90.0 / (7 * _check(mf) + 0.5)


def row_patch_counts(mf):
    """Patches in each row from the horizon up, the zenith cap last (a row of one).

    Parameters
    ----------
    mf : int
        The subdivision MF.

    Returns
    -------
    ndarray of int (7 MF + 1,)
        MF times Tregenza's 30, 30, 24, 24, 18, 12, 6, each row repeated MF times [1]_, then 1.

    Raises
    ------
    SkylightError
        For an MF that is not a positive whole number.

    References
    ----------
    .. [1] P. R. Tregenza, Lighting Research and Technology 19(1), 13-14, 1987.

    Examples
    --------
    >>> row_patch_counts(1).tolist()
    [30, 30, 24, 24, 18, 12, 6, 1]
    """
    mf = _check(mf)
    return np.array([mf * n for n in TREGENZA_ROW_PATCHES for _ in range(mf)] + [1])


def patch_count(mf):
    """Number of patches including the ground.

    Parameters
    ----------
    mf : int
        The subdivision MF.

    Returns
    -------
    int
        144 MF^2 + 2: the ground and 144 MF^2 + 1 sky patches.

    Raises
    ------
    SkylightError
        For an MF that is not a positive whole number.

    References
    ----------
    .. [1] C. F. Reinhart, "Tutorial on the use of Daysim simulations for sustainable design",
       NRC Canada, 2006; Radiance's ``reinhart.cal``.

    Examples
    --------
    The sky patches of Tregenza's subdivision and of Reinhart's MF 2 and MF 4 (145, 577, 2305),
    with the ground:

    >>> [patch_count(mf) for mf in (1, 2, 4)]
    [146, 578, 2306]
    """
    return int(row_patch_counts(mf).sum()) + 1


def patch_rows(mf):
    """The row and the index within the row of every patch 0..N.

    Parameters
    ----------
    mf : int
        The subdivision MF.

    Returns
    -------
    rows : ndarray of int (N + 1,)
        -1 for the ground, 7 MF for the zenith cap.
    within : ndarray of int (N + 1,)
        From 0 at north, clockwise.

    Raises
    ------
    SkylightError
        For an MF that is not a positive whole number.
    """
    counts = row_patch_counts(mf)
    rows = np.concatenate([[-1], np.repeat(np.arange(counts.size), counts)])
    within = np.concatenate([[0]] + [np.arange(n) for n in counts])
    return rows, within


def patch_bounds_deg(mf):
    """Altitude and azimuth ranges of every patch [deg].

    Parameters
    ----------
    mf : int
        The subdivision MF.

    Returns
    -------
    low, high : ndarray (N + 1,)
        Altitude range [deg]; the ground spans -90..0.
    start, end : ndarray (N + 1,)
        Azimuth range [deg] clockwise from north; the end may pass 360.

    Raises
    ------
    SkylightError
        For an MF that is not a positive whole number.
    """
    alpha = row_height_deg(mf)
    counts = row_patch_counts(mf)
    rows, within = patch_rows(mf)
    sky = rows >= 0
    low = np.where(sky, rows * alpha, -90.0)
    high = np.where(sky, np.minimum((rows + 1) * alpha, 90.0), 0.0)
    width = np.where(sky, 360.0 / counts[np.maximum(rows, 0)], 360.0)
    start = np.where(sky, within * width - width / 2, 0.0)
    return low, high, start, start + width


def patch_altitudes_azimuths_deg(mf):
    """Centre altitude and azimuth of every patch [deg] (module docstring).

    Parameters
    ----------
    mf : int
        The subdivision MF.

    Returns
    -------
    altitude : ndarray (N + 1,)
        [deg]; -90 for the ground, 90 for the zenith cap.
    azimuth : ndarray (N + 1,)
        [deg] clockwise from north, 0..360.

    Raises
    ------
    SkylightError
        For an MF that is not a positive whole number.

    Examples
    --------
    Patch 1 is centred on north in the lowest row, 6 deg up; patch 31 starts the second row:

    >>> altitude, azimuth = patch_altitudes_azimuths_deg(1)
    >>> float(altitude[1]), float(azimuth[1]), float(altitude[31]), float(azimuth[2])
    (6.0, 0.0, 18.0, 12.0)
    """
    low, high, start, end = patch_bounds_deg(mf)
    altitude = 0.5 * (low + high)
    altitude[-1] = 90.0
    altitude[0] = -90.0
    azimuth = np.mod(0.5 * (start + end), 360.0)
    azimuth[0] = azimuth[-1] = 0.0
    return altitude, azimuth


def patch_directions(mf):
    """Unit vector to the centre of every patch in site axes (+X east, +Y north, +Z up).

    Parameters
    ----------
    mf : int
        The subdivision MF.

    Returns
    -------
    ndarray (N + 1, 3)
        Unit vectors; the ground's points straight down.

    Raises
    ------
    SkylightError
        For an MF that is not a positive whole number.
    """
    altitude, azimuth = (np.radians(a) for a in patch_altitudes_azimuths_deg(mf))
    return np.stack((np.cos(altitude) * np.sin(azimuth), np.cos(altitude) * np.cos(azimuth),
                     np.sin(altitude)), axis=-1)


def patch_solid_angles_sr(mf):
    """Exact solid angle of every patch [sr].

    Parameters
    ----------
    mf : int
        The subdivision MF.

    Returns
    -------
    ndarray (N + 1,)
        [sr]; the sky's sum to 2 pi, the ground's is 2 pi.

    Raises
    ------
    SkylightError
        For an MF that is not a positive whole number.

    Examples
    --------
    >>> import math
    >>> omega = patch_solid_angles_sr(2)
    >>> round(float(omega[1:].sum()) / (2 * math.pi), 12), round(float(omega[0]) / math.pi, 12)
    (1.0, 2.0)
    """
    low, high, start, end = (np.radians(b) for b in patch_bounds_deg(mf))
    return (end - start) * (np.sin(high) - np.sin(low))


def patch_of_direction(directions, mf):
    """The patch holding each unit direction, as reinhart.cal's ``rbin`` numbers it.

    Parameters
    ----------
    directions : array_like (..., 3)
        Unit directions in site axes.
    mf : int
        The subdivision MF.

    Returns
    -------
    ndarray of int (...)
        0 for the ground, 1..N for the sky.

    Raises
    ------
    SkylightError
        For an MF that is not a positive whole number.

    References
    ----------
    .. [1] G. Ward, Radiance ``lib/reinhart.cal`` (``rbin``).

    Examples
    --------
    North on the horizon, the centre of patch 9 (azimuth 8 x 12 = 96 deg, 6 deg up), the
    zenith and the ground:

    >>> from skylight_addon.core.equirect import direction_from_angles
    >>> ninth = direction_from_angles(84.0, 96.0)
    >>> patch_of_direction([[0.0, 1.0, 0.001], ninth, [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]],
    ...                    1).tolist()
    [1, 9, 145, 0]
    """
    d = np.asarray(directions, dtype=np.float64)
    alpha = row_height_deg(mf)
    counts = row_patch_counts(mf)
    first = np.concatenate([[1], 1 + np.cumsum(counts)[:-1]])
    altitude = np.degrees(np.arcsin(np.clip(d[..., 2], -1.0, 1.0)))
    azimuth = np.mod(np.degrees(np.arctan2(d[..., 0], d[..., 1])), 360.0)
    row = np.clip(np.floor(altitude / alpha).astype(int), 0, counts.size - 1)
    step = 360.0 / counts[row]
    within = np.where(azimuth < 359.9999 - 0.5 * step, np.floor((azimuth + 0.5 * step) / step), 0)
    return np.where(altitude < 0.0, 0, first[row] + within.astype(int))


def _altitude_fractions(low_deg, high_deg, height):
    """Fraction of each texture row's solid angle inside the altitude band, shape (height,)."""
    polar_edges = np.pi * np.arange(height + 1) / height
    top, bottom = np.cos(polar_edges[:-1]), np.cos(polar_edges[1:])  # sin(altitude) of edges
    inside = np.clip(np.minimum(top, np.sin(np.radians(high_deg)))
                     - np.maximum(bottom, np.sin(np.radians(low_deg))), 0.0, None)
    return inside / (top - bottom)


def _azimuth_fractions(start_deg, end_deg, width):
    """Fraction of each texture column's azimuth range inside [start, end), shape (width,)."""
    phi = column_phi_rad(width)
    centre = np.mod(90.0 - np.degrees(phi), 360.0)  # compass azimuth of each column's centre
    half = 180.0 / width
    fraction = np.zeros(width)
    for shift in (-360.0, 0.0, 360.0):
        lo, hi = start_deg + shift, end_deg + shift
        fraction += np.clip(np.minimum(centre + half, hi) - np.maximum(centre - half, lo),
                            0.0, None)
    return fraction / (2.0 * half)


def patch_texture(mf, patch, width):
    """The fraction of every texel of an equirectangular texture that lies in one patch.

    Cycles' mapping, row 0 at the zenith (``core.equirect``). The fractions are exact (solid angle
    in altitude, azimuth in azimuth), so the textures of all patches add up to 1 in every texel: a
    sky of patch values is their weighted sum.

    Parameters
    ----------
    mf : int
        The subdivision MF.
    patch : int
        0..N.
    width : int
        Texture width [texels]; the height is width / 2.

    Returns
    -------
    ndarray (width / 2, width)
        Fractions 0..1.

    Raises
    ------
    SkylightError
        For an MF that is not a positive whole number.
    """
    low, high, start, end = (b[int(patch)] for b in patch_bounds_deg(mf))
    height = int(width) // 2
    return np.outer(_altitude_fractions(low, high, height), _azimuth_fractions(start, end, width))
