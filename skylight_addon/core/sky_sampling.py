"""How well cosine-weighted directions sample a sky: the relative variance of that estimator.

A Lambertian receiver with normal n under a sky of luminance L(w) gets the irradiance
E = integral of L(w) max(0, w.n) dw. Sampling directions with the density cos / pi (what a
diffuse bounce does) gives the one-sample estimator pi L(w), whose relative variance is

    V(n) = pi * integral(L^2 cos) / (integral(L cos))^2 - 1   [1]

V = 0 for a uniform sky; 2/49 for the traditional overcast sky L = Lz (1 + 2 cos Z) / 3 seen
from a horizontal receiver; a sun of 0.5 degrees left in the picture makes it 10^5 and more.
``blender/bake_sampling.py`` samples a sky by diffuse rays alone when the largest V over the six axis
directions is small, and by the sky's importance map otherwise.
"""

import numpy as np

from .constants import LUMINANCE_WEIGHTS
from .equirect import row_solid_angles_sr, texel_directions

#: Largest V (over the six axis directions) for which diffuse rays alone sample a sky [1].
#: Smooth skies (CIE and gensky skies without their sun, sun altitude 5 to 60 degrees) stay
#: below 2; a sun disk in the texture gives 10^5 and more.
MAX_COSINE_VARIANCE = 10.0


def _block_means(luminance, block):
    """Solid-angle weighted means over blocks of ``block`` x ``block`` texels; their solid angles."""
    h, w = luminance.shape
    h2, w2 = h // block, w // block
    row_omega = row_solid_angles_sr(w, h)[:h2 * block]
    column_sums = luminance[:h2 * block, :w2 * block].reshape(h2 * block, w2, block).sum(axis=2)
    weighted = (column_sums * row_omega[:, None]).reshape(h2, block, w2).sum(axis=1)
    total = np.broadcast_to((block * row_omega.reshape(h2, block).sum(axis=1))[:, None], (h2, w2))
    return weighted / total, total


def cosine_sampling_variance(texture, normals=None, max_texels=256 * 128):
    """V(n) [1] of cosine-weighted sampling of an equirectangular sky (module docstring).

    Parameters
    ----------
    texture : array (H, W, 3) or (H, W)
        Sky radiance (RGB) or luminance in any unit, in Cycles' equirectangular mapping
        (core.equirect), H = W / 2.
    normals : array (M, 3) or None
        Unit receiver normals; None: the six axis directions +X, +Y, +Z, -X, -Y, -Z.
    max_texels : int
        Texels are averaged in square blocks (powers of two) down to at most this many; a
        concentrated source keeps V far above ``MAX_COSINE_VARIANCE`` at this size.

    Returns
    -------
    array (M,)
        V for each normal [1]_; 0 where the receiver gets no light.

    References
    ----------
    .. [1] E. Veach, "Robust Monte Carlo methods for light transport simulation", PhD thesis,
       Stanford University, 1997, chapter 2 (the variance of an importance-sampled estimator).

    Examples
    --------
    The traditional overcast sky L = (1 + 2 cos Z) / 3 seen from a horizontal receiver has
    V = 2/49 = 0.0408 (module docstring); a 256 x 128 texture gives it to three decimals:

    >>> import numpy as np
    >>> from skylight_addon.core.equirect import texel_directions
    >>> z = texel_directions(256, 128)[..., 2]
    >>> overcast = np.where(z > 0.0, (1.0 + 2.0 * z) / 3.0, 0.0)
    >>> round(float(cosine_sampling_variance(overcast, [[0.0, 0.0, 1.0]])[0]), 3)
    0.041
    """
    texture = np.asarray(texture, dtype=np.float32)
    if texture.ndim == 3:
        r, g, b = (float(c) for c in LUMINANCE_WEIGHTS)
        luminance = r * texture[..., 0] + g * texture[..., 1] + b * texture[..., 2]
    else:
        luminance = texture
    h, w = luminance.shape
    block = 1
    while (h // block) * (w // block) > max_texels and h // (2 * block) >= 2:
        block *= 2
    mean, solid_angle = _block_means(luminance, block)
    directions = texel_directions(mean.shape[1], mean.shape[0]).reshape(-1, 3)
    mean, solid_angle = mean.astype(np.float64).ravel(), solid_angle.ravel()
    normals = np.vstack([np.eye(3), -np.eye(3)]) if normals is None else np.asarray(normals, float)
    cosines = np.clip(directions @ np.atleast_2d(normals).T, 0.0, None)
    first = (mean * solid_angle) @ cosines
    second = (mean ** 2 * solid_angle) @ cosines
    lit = first > 0
    v = np.zeros_like(first)
    v[lit] = np.pi * second[lit] / first[lit] ** 2 - 1.0
    return np.maximum(v, 0.0)
