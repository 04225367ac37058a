"""Equirectangular world textures in Cycles' own mapping (DESIGN.md, "Conventions").

A direction (x, y, z) in world axes (+X east, +Y north, +Z up) maps to
u = 0.5 - atan2(y, x) / (2 pi), v = 1 - acos(z) / pi, with v measured up from the bottom row.
Arrays here are stored as image files are: row 0 is the top row (the zenith), shape (H, W, ...).
"""

import numpy as np


def row_polar_angles_rad(height):
    """Polar angle from the zenith of each row's centre [rad].

    Parameters
    ----------
    height : int
        Rows of the texture.

    Returns
    -------
    ndarray (height,)
        pi (i + 0.5) / height [rad], row 0 at the top.
    """
    return np.pi * (np.arange(height) + 0.5) / height


def column_phi_rad(width):
    """Counter-clockwise angle from +X, atan2(y, x), of each column's centre [rad].

    Parameters
    ----------
    width : int
        Columns of the texture.

    Returns
    -------
    ndarray (width,)
        pi - 2 pi (j + 0.5) / width [rad]: Cycles' u = 0.5 - phi / (2 pi) solved for phi.
    """
    u = (np.arange(width) + 0.5) / width
    return np.pi - 2.0 * np.pi * u


def texel_directions(width, height):
    """Unit direction of every texel centre in world axes (+X east, +Y north, +Z up).

    Parameters
    ----------
    width, height : int
        The texture's size [texels].

    Returns
    -------
    ndarray (height, width, 3)
        Unit vectors.

    Examples
    --------
    In a 4 x 2 texture, row 1 is centred 45 deg below the horizon and column 1 at
    u = 0.375, phi = 45 deg (north-east):

    >>> d = texel_directions(4, 2)
    >>> [round(float(c), 6) + 0.0 for c in d[1, 1]]
    [0.5, 0.5, -0.707107]
    """
    theta = row_polar_angles_rad(height)[:, None]
    phi = column_phi_rad(width)[None, :]
    sin_t = np.sin(theta)
    return np.stack(
        np.broadcast_arrays(sin_t * np.cos(phi), sin_t * np.sin(phi), np.cos(theta)), axis=-1
    )


def row_solid_angles_sr(width, height):
    """Exact solid angle of one texel in each row [sr].

    Parameters
    ----------
    width, height : int
        The texture's size [texels].

    Returns
    -------
    ndarray (height,)
        (2 pi / width) (cos theta_top - cos theta_bottom) [sr]; all texels sum to 4 pi.

    Examples
    --------
    >>> import math
    >>> round(float(row_solid_angles_sr(64, 32).sum()) * 64 / (4 * math.pi), 12)
    1.0
    """
    edges = np.pi * np.arange(height + 1) / height
    return (2.0 * np.pi / width) * (np.cos(edges[:-1]) - np.cos(edges[1:]))


def texel_solid_angles_sr(width, height):
    """Exact solid angle of every texel [sr].

    Parameters
    ----------
    width, height : int
        The texture's size [texels].

    Returns
    -------
    ndarray (height, width)
        A read-only broadcast of `row_solid_angles_sr` [sr].
    """
    return np.broadcast_to(row_solid_angles_sr(width, height)[:, None], (height, width))


def direction_to_uv(directions):
    """Texture coordinates in Cycles' equirectangular mapping of unit directions.

    Parameters
    ----------
    directions : array_like (..., 3)
        Unit directions in world axes.

    Returns
    -------
    u, v : ndarray (...)
        u = 0.5 - atan2(y, x) / (2 pi) mod 1, v = 1 - acos(z) / pi, in [0, 1] (v up from the
        bottom row).

    Examples
    --------
    North (+Y) is at u = 0.25 on the horizon:

    >>> u, v = direction_to_uv([0.0, 1.0, 0.0])
    >>> float(u), float(v)
    (0.25, 0.5)
    """
    d = np.asarray(directions, dtype=np.float64)
    u = np.mod(0.5 - np.arctan2(d[..., 1], d[..., 0]) / (2.0 * np.pi), 1.0)
    v = 1.0 - np.arccos(np.clip(d[..., 2], -1.0, 1.0)) / np.pi
    return u, v


def direction_to_pixel(directions, width, height):
    """Integer (row, column) of the texel holding each unit direction (row 0 at the top).

    Parameters
    ----------
    directions : array_like (..., 3)
        Unit directions in world axes.
    width, height : int
        The texture's size [texels].

    Returns
    -------
    row, col : ndarray of int64 (...)
        The texel's indices.
    """
    u, v = direction_to_uv(directions)
    col = np.minimum((u * width).astype(np.int64), width - 1)
    row = np.minimum(((1.0 - v) * height).astype(np.int64), height - 1)
    return row, col


def direction_from_angles(zenith_deg, azimuth_deg):
    """World direction of a zenith angle and an azimuth clockwise from north.

    Parameters
    ----------
    zenith_deg : float or array_like
        Zenith angle [deg].
    azimuth_deg : float or array_like
        Azimuth clockwise from north [deg] (90 is east).

    Returns
    -------
    ndarray (..., 3)
        Unit vectors in world axes (+X east, +Y north, +Z up).

    Examples
    --------
    >>> [round(float(c), 6) + 0.0 for c in direction_from_angles(90.0, 90.0)]
    [1.0, 0.0, 0.0]
    """
    zen = np.radians(np.asarray(zenith_deg, dtype=np.float64))
    az = np.radians(np.asarray(azimuth_deg, dtype=np.float64))
    return np.stack(
        (np.sin(az) * np.sin(zen), np.cos(az) * np.sin(zen), np.cos(zen)), axis=-1
    )


def angles_from_direction(directions):
    """Zenith angle and azimuth clockwise from north of world directions.

    Parameters
    ----------
    directions : array_like (..., 3)
        Directions in world axes, not necessarily unit.

    Returns
    -------
    zenith : ndarray (...)
        Zenith angle [deg], 0..180.
    azimuth : ndarray (...)
        Azimuth clockwise from north [deg], 0..360.

    Examples
    --------
    >>> zenith, azimuth = angles_from_direction([0.0, -1.0, 1.0])
    >>> round(float(zenith), 6), round(float(azimuth), 6)
    (45.0, 180.0)
    """
    d = np.asarray(directions, dtype=np.float64)
    norm = np.linalg.norm(d, axis=-1)
    zenith = np.degrees(np.arccos(np.clip(d[..., 2] / norm, -1.0, 1.0)))
    azimuth = np.mod(np.degrees(np.arctan2(d[..., 0], d[..., 1])), 360.0)
    return zenith, azimuth
