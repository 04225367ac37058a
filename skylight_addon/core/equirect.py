"""Equirectangular world textures in Cycles' own mapping (DESIGN.md, "Conventions").

A direction (x, y, z) in world axes (+X east, +Y north, +Z up) maps to
u = 0.5 - atan2(y, x) / (2 pi), v = 1 - acos(z) / pi, with v measured up from the bottom row.
Arrays here are stored as image files are: row 0 is the top row (the zenith), shape (H, W, ...).
"""

import numpy as np


def row_polar_angles_rad(height):
    """Polar angle from the zenith of each row's centre [rad], shape (height,)."""
    return np.pi * (np.arange(height) + 0.5) / height


def column_phi_rad(width):
    """Counter-clockwise angle from +X, atan2(y, x), of each column's centre [rad], shape (width,)."""
    u = (np.arange(width) + 0.5) / width
    return np.pi - 2.0 * np.pi * u


def texel_directions(width, height):
    """Unit direction of every texel centre in world axes, shape (height, width, 3)."""
    theta = row_polar_angles_rad(height)[:, None]
    phi = column_phi_rad(width)[None, :]
    sin_t = np.sin(theta)
    return np.stack(
        np.broadcast_arrays(sin_t * np.cos(phi), sin_t * np.sin(phi), np.cos(theta)), axis=-1
    )


def row_solid_angles_sr(width, height):
    """Exact solid angle of one texel in each row [sr], shape (height,); all texels sum to 4 pi."""
    edges = np.pi * np.arange(height + 1) / height
    return (2.0 * np.pi / width) * (np.cos(edges[:-1]) - np.cos(edges[1:]))


def texel_solid_angles_sr(width, height):
    """Exact solid angle of every texel [sr], shape (height, width)."""
    return np.broadcast_to(row_solid_angles_sr(width, height)[:, None], (height, width))


def direction_to_uv(directions):
    """Texture coordinates (u, v) in [0, 1] of unit directions, shape (..., 3) -> two (...) arrays."""
    d = np.asarray(directions, dtype=np.float64)
    u = np.mod(0.5 - np.arctan2(d[..., 1], d[..., 0]) / (2.0 * np.pi), 1.0)
    v = 1.0 - np.arccos(np.clip(d[..., 2], -1.0, 1.0)) / np.pi
    return u, v


def direction_to_pixel(directions, width, height):
    """Integer (row, column) of the texel holding each unit direction (row 0 at the top)."""
    u, v = direction_to_uv(directions)
    col = np.minimum((u * width).astype(np.int64), width - 1)
    row = np.minimum(((1.0 - v) * height).astype(np.int64), height - 1)
    return row, col


def direction_from_angles(zenith_deg, azimuth_deg):
    """World direction for a zenith angle and an azimuth clockwise from north [degrees], (..., 3)."""
    zen = np.radians(np.asarray(zenith_deg, dtype=np.float64))
    az = np.radians(np.asarray(azimuth_deg, dtype=np.float64))
    return np.stack(
        (np.sin(az) * np.sin(zen), np.cos(az) * np.sin(zen), np.cos(zen)), axis=-1
    )


def angles_from_direction(directions):
    """(zenith, azimuth clockwise from north) [degrees] of world directions, shape (..., 3)."""
    d = np.asarray(directions, dtype=np.float64)
    norm = np.linalg.norm(d, axis=-1)
    zenith = np.degrees(np.arccos(np.clip(d[..., 2] / norm, -1.0, 1.0)))
    azimuth = np.mod(np.degrees(np.arctan2(d[..., 0], d[..., 1])), 360.0)
    return zenith, azimuth
