"""Illuminance from a fisheye picture: the seed paper's Eq. 1 with exact per-pixel moments.

References
----------
1. M. Inanici, "Evaluation of high dynamic range image-based sky models in lighting simulation",
   LEUKOS 7 (2010) 69-84, Eq. 1.
"""

import math

import numpy as np

from ..constants import K_LM_PER_W
from ..photometry import relative_luminance
from .model import normalise

#: Rows of a picture summed at a time (bounds the temporaries of a large picture).
ROWS = 256


def illuminance_lux(model, rgb, normal=None):
    """Illuminance [lx] on a sensor facing ``normal`` from the picture, the seed paper's Eq. 1.

    E = K sum_i Y_i max(0, n . m_i), m_i the exact direction moment of pixel i (its integral of
    the unit direction): exact for every pixel wholly in front of the sensor, and within the
    square of a pixel's size for one straddling its plane (where cos is about 0).

    Parameters
    ----------
    model : core.fisheye.FisheyeModel
        The picture's lens geometry.
    rgb : ndarray (H, W, 3)
        The picture's scene-linear radiance [W/(sr m2)], of the model's size.
    normal : array_like (3,), optional
        The sensor's normal in world axes (+X east, +Y north, +Z up); any length but zero.
        Default :func:`default_normal`: the zenith for an upward view, else the optical axis.

    Returns
    -------
    float
        The illuminance [lx] (K = 179 lm/W).

    References
    ----------
    .. [1] M. Inanici, "Evaluation of high dynamic range image-based sky models in lighting
       simulation", LEUKOS 7 (2010) 69-84, Eq. 1: E = sum of L(theta, phi) cos(theta) dOmega over
       the hemisphere.

    Examples
    --------
    A uniform sky of luminance L gives a horizontal plane E = pi L. White of 1 W/(sr m2) is
    L = 179 cd/m2, so E = 179 pi = 562.35 lx, here from a 64 x 64 picture:

    >>> from skylight_addon.core.fisheye import FisheyeModel, Projection
    >>> model = FisheyeModel(64, 64, Projection("equidistant", 180.0))
    >>> sky = np.ones((64, 64, 3))
    >>> print(f"{illuminance_lux(model, sky):.2f} {math.pi * 179.0:.2f}")
    562.35 562.35

    A wall facing east sees half that sky (and nothing of the ground the picture lacks):

    >>> print(f"{illuminance_lux(model, sky, normal=(1, 0, 0)) / (math.pi * 179.0):.4f}")
    0.5000
    """
    _, moment = model.geometry()
    n = default_normal(model) if normal is None else normalise(normal)
    total = 0.0
    for r0 in range(0, moment.shape[0], ROWS):
        y = relative_luminance(rgb[r0:r0 + ROWS])
        w = np.clip(moment[r0:r0 + ROWS] @ n, 0.0, None)
        total += float(np.sum(y * w))
    return float(K_LM_PER_W * total)


def front_coverage(model, normal=None):
    """The share [-] of the half-space in front of a sensor that the picture covers.

    The solid angle of the picture's pixels whose moment faces the sensor, over 2 pi: 1 for a
    180-degree fisheye along the normal.

    Parameters
    ----------
    model : core.fisheye.FisheyeModel
        The picture's lens geometry.
    normal : array_like (3,), optional
        The sensor's normal in world axes; default :func:`default_normal`.

    Returns
    -------
    float
        The covered share of the sensor's 2 pi sr [-].

    Examples
    --------
    >>> from skylight_addon.core.fisheye import FisheyeModel, Projection
    >>> model = FisheyeModel(32, 32, Projection("equisolid", 180.0))
    >>> print(f"{front_coverage(model):.4f}")
    1.0000
    """
    omega, moment = model.geometry()
    n = default_normal(model) if normal is None else normalise(normal)
    front = 0.0
    for r0 in range(0, moment.shape[0], ROWS):
        front += float(np.sum(omega[r0:r0 + ROWS] * (moment[r0:r0 + ROWS] @ n > 0)))
    return front / (2.0 * math.pi)


def default_normal(model):
    """The natural sensor normal of a picture: the zenith for an upward view, else the optical axis.

    Parameters
    ----------
    model : core.fisheye.FisheyeModel
        The picture's lens geometry.

    Returns
    -------
    ndarray (3,)
        A unit vector in world axes (+X east, +Y north, +Z up).

    Examples
    --------
    >>> from skylight_addon.core.fisheye import FisheyeModel
    >>> [float(v) for v in default_normal(FisheyeModel(8, 8))]
    [0.0, 0.0, 1.0]
    """
    axis = np.asarray(model.axis)
    return np.array([0.0, 0.0, 1.0]) if axis[2] > 0.999 else axis
