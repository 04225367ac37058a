"""Conversions between scene-linear RGB and photometric quantities (DESIGN.md conventions).

A scene-linear Rec.709 value v has luminance L = K * Y(v) [cd/m2]; an irradiance E_e [W/m2]
is an illuminance K * E_e [lx]; a white Lambertian surface seen as pixel value v receives
pi * K * Y(v) [lx].
"""

import math

import numpy as np

from .constants import K_LM_PER_W, LUMINANCE_WEIGHTS


def relative_luminance(rgb):
    """Y of linear Rec.709 RGB, over the last axis [the unit of ``rgb``].

    Parameters
    ----------
    rgb : array_like
        Scene-linear Rec.709 values, shape (..., 3).

    Returns
    -------
    ndarray
        Y = 0.2126 R + 0.7152 G + 0.0722 B, shape (...) [1]_.

    References
    ----------
    .. [1] ITU-R Recommendation BT.709-6, "Parameter values for the HDTV standards for production
       and international programme exchange", 2015 (the luminance weights).

    Examples
    --------
    >>> float(relative_luminance([0.0, 1.0, 0.0]))
    0.7152
    """
    rgb = np.asarray(rgb, dtype=np.float64)
    return rgb @ np.asarray(LUMINANCE_WEIGHTS)


def luminance_cd_m2(rgb):
    """Luminance [cd/m2] of scene-linear RGB radiance values [W/(sr m2)].

    Parameters
    ----------
    rgb : array_like
        Radiance in Rec.709 channels [W/(sr m2)], shape (..., 3).

    Returns
    -------
    ndarray
        L = K Y(rgb) [cd/m2], K = 179 lm/W (Radiance's white efficacy), shape (...).

    References
    ----------
    .. [1] G. J. Ward, "The RADIANCE lighting simulation and rendering system", SIGGRAPH 1994
       (the 179 lm/W of equal-energy white).

    Examples
    --------
    Equal-energy white of 1 W/(sr m2) in each channel is 179 cd/m2:

    >>> round(float(luminance_cd_m2([1.0, 1.0, 1.0])), 6)
    179.0
    """
    return K_LM_PER_W * relative_luminance(rgb)


def white_surface_illuminance_lux(rgb):
    """Illuminance [lx] on a white Lambertian surface whose outgoing radiance is ``rgb``.

    Parameters
    ----------
    rgb : array_like
        Outgoing radiance [W/(sr m2)], shape (..., 3).

    Returns
    -------
    ndarray
        E = pi K Y [lx], shape (...): a Lambertian reflector of reflectance 1 has exitance
        pi times its radiance.

    Examples
    --------
    >>> round(float(white_surface_illuminance_lux([1.0, 1.0, 1.0])), 3)
    562.345
    """
    return math.pi * luminance_cd_m2(rgb)


def illuminance_lux(irradiance_w_m2):
    """Illuminance [lx] from a (Y-weighted) irradiance [W/m2].

    Parameters
    ----------
    irradiance_w_m2 : float or array_like
        Irradiance weighted by the Rec.709 luminance weights [W/m2].

    Returns
    -------
    ndarray
        K E_e [lx], K = 179 lm/W.

    Examples
    --------
    >>> float(illuminance_lux(100.0))
    17900.0
    """
    return K_LM_PER_W * np.asarray(irradiance_w_m2, dtype=np.float64)
