"""Equirectangular sky textures in Cycles' mapping (``core/equirect.py``), texel = L / K.

Each texel holds the mean luminance over its footprint divided by K [W/(sr m2)], the sun's disk
excluded (the sun is a lamp). The mean is taken exactly in the azimuth direction to first order
(texel-centre column) and, in the zenith direction, with a Gauss-Legendre rule in mu = cos(theta)
(d omega = d mu d phi): one node per row in general, several in the rows near the horizon where
the gradation changes fastest, and a rule split at the horizon for a row that straddles it (a
height that is odd), so that the step from sky to ground keeps its exact flux.

The sky depends only on the zenith angle and the angle to the sun, so the work is one broadcast
of cos(angle to sun) = mu mu_s + sin(theta) sin(theta_s) cos(phi - phi_s) over rows and columns
and one vectorised evaluation; for a uniform ground only the sky half is evaluated.
"""

import numpy as np

from ..constants import K_LM_PER_W
from ..equirect import column_phi_rad
from ..errors import SkylightError
from ..image_limits import check_texture_width

#: Rows whose polar angle lies beyond this [degrees] get ``_HORIZON_NODES`` nodes.
_SUPERSAMPLE_FROM_DEG = 75.0
_HORIZON_NODES = 3


def _row_rule(height):
    """Sample rows: ``single`` (row, mu) with one node, and ``multi`` (row, mu, weight) groups.

    A multi-node row's weights sum to 1 (the footprint mean); nodes below the horizon of a row
    that straddles it are kept apart from those above.
    """
    mu_edges = np.cos(np.pi * np.arange(height + 1) / height)
    hi, lo = mu_edges[:-1], mu_edges[1:]
    theta_mid = 180.0 * (np.arange(height) + 0.5) / height
    multi = np.abs(theta_mid - 90.0) < 90.0 - _SUPERSAMPLE_FROM_DEG
    multi |= (lo < 0.0) & (hi > 0.0)
    single = np.flatnonzero(~multi)
    x, w = np.polynomial.legendre.leggauss(_HORIZON_NODES)
    rows, mus, weights = [], [], []
    for r in np.flatnonzero(multi):
        pieces = [(lo[r], hi[r])] if not lo[r] < 0.0 < hi[r] else [(lo[r], 0.0), (0.0, hi[r])]
        for a, b in pieces:
            rows.append(np.full(x.size, r))
            mus.append(0.5 * (b - a) * x + 0.5 * (a + b))
            weights.append(0.5 * w * (b - a) / (hi[r] - lo[r]))
    return ((single, 0.5 * (hi[single] + lo[single])),
            (np.concatenate(rows), np.concatenate(mus), np.concatenate(weights)))


def sky_luminance_map(model, width=2048):
    """Footprint-mean luminance of every texel of an equirectangular sky map [cd/m2].

    Parameters
    ----------
    model : SkyModel
        A sky (``luminance_from_cosines``, ``sun_direction``, ``ground_is_uniform``).
    width : int
        Map width [pixels], even and at least 8; the height is width / 2.

    Returns
    -------
    ndarray
        float32 (width/2, width), row 0 at the zenith, column 0 at Cycles' azimuth origin; each
        texel the mean luminance over its rows' band of cos(zenith), so a row that straddles the
        horizon mixes sky and ground in proportion.

    Raises
    ------
    SkylightError
        For an odd width or one under 8.

    Examples
    --------
    The uniform sky (CIE type 5) of 1000 cd/m2 is 1000 in every sky texel:

    >>> from skylight_addon.core.sky import CIESky
    >>> sky = CIESky(5, sun_zenith_deg=40.0, sun_azimuth_deg=180.0, zenith_luminance_cd_m2=1000.0)
    >>> lum = sky_luminance_map(sky, width=16)
    >>> lum.shape, float(lum[0, 0]), float(lum[3, 5])
    ((8, 16), 1000.0, 1000.0)
    """
    width = int(width)
    if width < 8 or width % 2:
        raise SkylightError(f"texture width {width} must be an even number of at least 8 pixels")
    height = width // 2
    (rows_1, mu_1), (rows_n, mu_n, weight_n) = _row_rule(height)
    if model.ground_is_uniform:
        keep_1, keep_n = mu_1 >= 0.0, mu_n >= 0.0
        rows_1, mu_1 = rows_1[keep_1], mu_1[keep_1]
        rows_n, mu_n, weight_n = rows_n[keep_n], mu_n[keep_n], weight_n[keep_n]
    mu = np.concatenate((mu_1, mu_n))
    sun = model.sun_direction
    sin_s = float(np.hypot(sun[0], sun[1]))
    cos_dphi = np.cos(column_phi_rad(width) - np.arctan2(sun[1], sun[0])).astype(np.float32)
    sin_t = np.sqrt(np.clip(1.0 - mu * mu, 0.0, None))
    # cos(angle to the sun) in float32: the one (rows x columns) array the models work on
    cos_chi = (sin_t * sin_s).astype(np.float32)[:, None] * cos_dphi[None, :]
    cos_chi += (mu * float(sun[2])).astype(np.float32)[:, None]
    lum = model.luminance_from_cosines(mu[:, None], cos_chi)
    out = np.empty((height, width), dtype=np.float32)
    if model.ground_is_uniform:
        out[:] = model.ground_luminance_cd_m2
    out[rows_1] = lum[: rows_1.size]
    if rows_n.size:
        starts = np.flatnonzero(np.r_[True, rows_n[1:] != rows_n[:-1]])
        row_ids = rows_n[starts]
        multi = lum[rows_1.size:]
        multi *= weight_n[:, None]
        sizes = np.diff(np.r_[starts, rows_n.size])
        if np.all(sizes == sizes[0]):
            summed = multi.reshape(row_ids.size, sizes[0], width).sum(axis=1)
        else:
            summed = np.add.reduceat(multi, starts, axis=0)
        if model.ground_is_uniform:
            # the uniform ground's share of a row that straddles the horizon
            sky_share = np.add.reduceat(weight_n, starts)
            summed += ((1.0 - sky_share) * model.ground_luminance_cd_m2)[:, None]
        out[row_ids] = summed
    return out


def sky_texture(model, width=2048):
    """The world texture of a sky model: grey texels L / K [W/(sr m2)].

    Parameters
    ----------
    model : SkyModel
        A CIE or gensky-compatible sky (``luminance_from_cosines``, ``sun_direction``).
    width : int
        Texture width [pixels], even; the height is width / 2 (Cycles' equirectangular mapping).

    Returns
    -------
    ndarray
        float32 (width/2, width, 3), three equal channels: luminance / 179 lm/W, the radiance that
        Cycles and Radiance turn back into the luminance.

    Raises
    ------
    SkylightError
        For a width out of ``check_texture_width``'s range.
    """
    lum = sky_luminance_map(model, check_texture_width(width, "texture width"))
    lum *= np.float32(1.0 / K_LM_PER_W)
    out = np.empty(lum.shape + (3,), dtype=np.float32)
    for channel in range(3):
        out[..., channel] = lum
    return out
