"""Absolute units from the frames' EXIF exposure: merged pixels of L / K (179 x Y = cd/m2).

A camera's reflected-light meter sets the exposure so that a scene of luminance L [cd/m2] comes
out at mid-grey, with N^2 / t = L S / K_m (ISO 2720; N the f-number, t the exposure time [s],
S the ISO speed, K_m = 12.5 cd s m^-2 the meter constant). A pixel whose linear response is the
camera's mid-grey level I_mid in a frame shot at (t, N, S) therefore has luminance
K_m N^2 / (t S), and, the response being linear in exposure, any pixel has

    L = K_m N^2 / (t S) * I(z) / I_mid                                        [cd/m2]

Radiance's convention stores L / K (K = 179 lm/W) in the picture. The merge's value is
I(z) / H with H = t S / (100 N^2) (:mod:`core.hdr.frames`), so the factor from the merge's
relative radiance to L / K is K_m / (100 K I_mid).

The mid-grey level I_mid, on the response normalised to 1 at the white end (:mod:`response`):

- display-referred frames (JPEG, TIFF, PNG): the response at half of full scale (code 127.5 of
  255), the middle of the code range where a camera's tone curve puts a metered scene; the
  luminance-weighted mean of the three channels' levels. An hdrgen ``.rsp`` curve of a Canon
  (``4 2.4836 -2.5791 1.0083 0.0852 0.0019``) has I_mid = 0.129;
- linear RAW frames (I = 1 at saturation): ISO 12232's saturation-based speed puts saturation at
  the focal-plane exposure 78 / S lx s and the metered scene at q K_m / S (q = 0.65, ISO 2720's
  lens factor), so I_mid = q K_m / 78 = 0.104.

Relation to hdrgen and Photosphere. Their source is not public; their man page and their author
say the output's scale comes from the exposure settings of the central frame, so it depends on
(t, N, S) and on the response alone, as here. pfstools' ``pfshdrcalibrate`` (Krawczyk 2004)
makes the same absolute scale the same way, with its response normalised to 1 at the middle
code and the constant 1.0592 x 11.4 = 12.07 cd s m^-2 in place of K_m, 3.5 % below this one.
For the example Canon ``.rsp`` curve above the factor is 1 / 185 of
skylight's earlier relative scale (``response / (t S / 100 / N^2)``); an hdrgen-based
pipeline's pictures of an 18-frame Canon 5D Mark II bracket were 1 / 196 to 1 / 209 of that
scale: agreement within 6 to 13 %, the spread of the makers' meter constants (ISO 2720 allows
10.6 to 13.4: 12.5 for Canon, Nikon and Sekonic, 14 for Minolta and Pentax) and of nominal
against true ISO speeds. Radiance's film-exposure note (``EXPOSURE = 179 pi / 200 t S / N^2``,
from the IES Lighting Handbook 1987) instead puts white, not mid-grey, at the metered level: 1 /
281 of the relative scale whatever the response, 40 % off those pictures, so not hdrgen's. A
calibration to a meter reading (``core.calibration``) then corrects the camera's own deviation,
with a factor within those 6 to 13 % of the one an hdrgen-based pipeline finds for the same
camera (1.18 for that bracket: 1.05 to 1.11 here); ``--scale`` applies such a factor as it is.

References
----------
1. ISO 2720:1974, General purpose photographic exposure meters (photoelectric type), guide to
   product specification (K = 10.6 to 13.4 cd s m^-2; q = 0.65).
2. ISO 12232:2006, Photography, digital still cameras, determination of exposure index, ISO speed
   ratings, standard output sensitivity and recommended exposure index (saturation-based speed
   S = 78 / H_sat).
3. G. Krawczyk, pfstools ``pfshdrcalibrate`` (2004), absolute calibration of merged HDR pictures.
4. G. Ward, hdrgen man page (Anyhere Software); "What is exposure, anyway?", Radiance discourse
   (2021): hdrgen's output multiplier from the central exposure's settings.
"""

import math
from dataclasses import dataclass

import numpy as np

from ..constants import (K_LM_PER_W, LENS_EXPOSURE_FACTOR_Q, LUMINANCE_WEIGHTS,
                         METER_CALIBRATION_K, SATURATION_SPEED_CONSTANT)

#: The ISO speed the relative exposure H = t S / (100 N^2) of core.hdr.frames divides by.
RELATIVE_EXPOSURE_ISO = 100.0


def mid_grey_level(response):
    """The linear level I_mid [-] at which the camera puts a metered scene (module docstring).

    Half of full scale for a display-referred response; q K_m / 78 for a linear (RAW) one.

    Parameters
    ----------
    response : ResponseCurve
        The camera's response, normalised to 1 at the white end.

    Returns
    -------
    float
        I_mid [-], the luminance-weighted mean of the channels' levels.

    References
    ----------
    .. [1] ISO 2720:1974 (K_m = 12.5 cd s m^-2, q = 0.65); ISO 12232:2006 (saturation-based
       speed S = 78 / H_sat).

    Examples
    --------
    A linear response: 0.65 x 12.5 / 78.

    >>> from skylight_addon.core.hdr.response import linear_response
    >>> round(mid_grey_level(linear_response()), 4)
    0.1042
    """
    if response.method == "linear":
        return METER_CALIBRATION_K * LENS_EXPOSURE_FACTOR_Q / SATURATION_SPEED_CONSTANT
    x = np.linspace(0.0, 1.0, response.levels)
    # between table codes the response is interpolated in ln z, as ResponseCurve.linear_lut does
    levels = [math.exp(float(np.interp(math.log(0.5), np.log(x[1:]), response.log_response[1:, c])))
              for c in range(3)]
    return float(np.dot(LUMINANCE_WEIGHTS, levels))


@dataclass(frozen=True)
class AbsoluteScale:
    """The factor from a merge's relative radiance [1/s] to L / K [W/(sr m2)], and its facts.

    Attributes
    ----------
    factor : float
        K_m / (100 K I_mid) [W s/(sr m2)].
    mid_grey_level : float
        I_mid [-] (:func:`mid_grey_level`).
    assumed : tuple of str
        What the frames do not say and the scale assumes (ISO 100, f/1): empty when absolute.
    """

    factor: float
    mid_grey_level: float
    assumed: tuple = ()

    @property
    def absolute(self):
        """True when every frame gave its exposure time, f-number and ISO speed."""
        return not self.assumed

    def as_dict(self):
        """Plain data for the merge's record."""
        return {"factor": self.factor, "mid_grey_level": self.mid_grey_level,
                "meter_constant_cd_s_m2": METER_CALIBRATION_K, "K_lm_per_W": K_LM_PER_W,
                "formula": "L = K_m N^2 / (t S) * I(z) / I_mid [cd/m2], pixel = L / K",
                "absolute": self.absolute, "assumed": list(self.assumed)}


def exif_scale(bracket, response):
    """The AbsoluteScale of a bracket merged with a response (module docstring).

    Frames without an ISO speed or f-number were given ISO 100 and f/1 by the bracket
    (``core.hdr.frames.Frame.relative_exposure``); the scale says so in ``assumed``.

    Parameters
    ----------
    bracket : Bracket
        The frames and their EXIF exposure.
    response : ResponseCurve
        The response the frames were merged with.

    Returns
    -------
    AbsoluteScale
        K_m / (100 K I_mid) [W s/(sr m2)] and what it assumes.

    References
    ----------
    .. [1] ISO 2720:1974, the reflected-light meter equation N^2 / t = L S / K_m.
    """
    level = mid_grey_level(response)
    assumed = []
    if any(f.iso is None for f in bracket.frames):
        assumed.append("ISO 100: the frames give no ISO speed")
    if any(f.f_number is None for f in bracket.frames):
        assumed.append("f/1: the frames give no f-number, so the scale is off by the square of "
                       "the true one")
    factor = METER_CALIBRATION_K / (RELATIVE_EXPOSURE_ISO * K_LM_PER_W * level)
    return AbsoluteScale(factor, level, tuple(assumed))
