"""A sun the photograph could not hold, and the check that catches a wrongly oriented picture.

Clipped sun: when the sun's region is saturated (flagged by the HDR merge, or found here as a
plateau of equal peak values, small and far above the rest of the sky), the picture
under-reports it. Given a measured illuminance, the site and the time, the sun lamp goes at the
computed position with normal illuminance
``(E_measured - E_image_without_sun) / cos(incidence)``; a negative or implausible value (above
the clear-sky direct normal illuminance for that altitude at turbidity 2) is reported.

Orientation check: the brightest extracted source against the computed sun position; over
2 degrees apart is reported as a likely wrong rotation, mirror, projection or clock, with the
rotation or mirror that would fit.
"""

import math
from pathlib import Path

import numpy as np

from ..equirect import angles_from_direction
from ..errors import SkylightError
from ..optional import require
from ..sky.levels import direct_normal_illuminance
from ..world import SunLamp

#: Largest accepted angle between the extracted and the computed sun [degrees].
ORIENTATION_TOLERANCE_DEG = 2.0
#: Turbidity of the clear-sky maximum used for the plausibility check [-].
CLEAR_SKY_TURBIDITY = 2.0


#: A clipped sun's plateau is at least this many times the median luminance of the picture [1]
#: (a real sky photograph's: over 100; the zenith of an overcast sky: about 1.5).
PLATEAU_MIN_CONTRAST = 10.0
#: and no larger than a disk of this diameter [degrees] (a clear sky of one level is not a sun).
PLATEAU_MAX_DIAMETER_DEG = 10.0


def saturated_plateau(lum_cd_m2, omega_sr, relative=0.999, min_pixels=3,
                      min_contrast=PLATEAU_MIN_CONTRAST,
                      max_diameter_deg=PLATEAU_MAX_DIAMETER_DEG):
    """Mask of a clipped peak: the connected pixels within ``relative`` of the maximum.

    An unclipped sun has one brightest pixel; a clipped one a flat top of several equal pixels,
    small and far above the rest of the sky. Returns None when the top is not a plateau of at
    least ``min_pixels`` pixels, is under ``min_contrast`` times the median luminance of the
    picture's pixels, or covers more solid angle [sr] than a disk of ``max_diameter_deg`` (the
    smooth maximum of an overcast or uniform sky is no sun).

    Parameters
    ----------
    lum_cd_m2 : ndarray (H, W)
        Luminance [cd/m2].
    omega_sr : ndarray (H, W)
        The pixels' solid angles [sr]; 0 outside the image circle.
    relative : float
        Share of the maximum a plateau pixel reaches [-].
    min_pixels : int
        Fewest pixels of a plateau.
    min_contrast : float
        Least ratio of the maximum to the median luminance [-].
    max_diameter_deg : float
        Largest plateau, as a disk's diameter [deg].

    Returns
    -------
    ndarray of bool (H, W) or None
        The plateau's pixels (8-connected), or None.

    Raises
    ------
    SkylightError
        Without scipy.
    """
    require("scipy", "Saturated sun detection")
    from scipy import ndimage  # optional wheel (core.optional)

    lum = np.where(omega_sr > 0, lum_cd_m2, 0.0)
    peak = float(lum.max())
    if not peak > 0:
        return None
    top = lum >= relative * peak
    labels, count = ndimage.label(top, structure=np.ones((3, 3)))
    if count == 0:
        return None
    sizes = ndimage.sum(top, labels, index=np.arange(1, count + 1))
    best = int(np.argmax(sizes)) + 1
    if sizes[best - 1] < min_pixels:
        return None
    if peak < min_contrast * float(np.median(lum[omega_sr > 0])):
        return None
    plateau = labels == best
    disk_sr = 2 * math.pi * (1 - math.cos(math.radians(max_diameter_deg) / 2))
    if float(np.sum(np.where(plateau, omega_sr, 0.0))) > disk_sr:
        return None
    return plateau


def load_saturation_mask(image, shape):
    """The HDR merge's saturation mask of a picture, where the merge wrote one.

    Parameters
    ----------
    image : core.imageio picture
        The picture read (its ``channels`` and ``path``, where it has them).
    shape : tuple of int
        The picture's (H, W) [px].

    Returns
    -------
    ndarray of bool (H, W) or None
        True where the merge flagged a pixel saturated: the EXR channel ``saturated`` (or
        ``LAYER.saturated``) above 0.5, else the ``STEM.saturated.png`` sidecar beside the
        picture above 127; None when neither exists.

    Raises
    ------
    SkylightError
        When the sidecar's size is not ``shape``.
    """
    for key, plane in getattr(image, "channels", {}).items():
        if key == "saturated" or key.endswith(".saturated"):
            return np.asarray(plane) > 0.5
    path = Path(getattr(image, "path", "") or "")
    if path.name:
        sidecar = path.with_name(path.stem + ".saturated.png")
        if sidecar.is_file():
            require("PIL", "Reading the saturation mask")
            from PIL import Image  # optional wheel (core.optional)

            mask = np.asarray(Image.open(sidecar).convert("L")) > 127
            if mask.shape != tuple(shape):
                raise SkylightError(f"{sidecar}: mask is {mask.shape[1]}x{mask.shape[0]}, the "
                                    f"picture {shape[1]}x{shape[0]}; give the mask the "
                                    "merge wrote for this picture")
            return mask
    return None


def clear_sky_max_normal_lux(sun_zenith_deg, day_of_year=None):
    """Clear-sky direct normal illuminance at the sun's altitude: the plausibility limit.

    Parameters
    ----------
    sun_zenith_deg : float
        The sun's zenith angle [deg]; at or above 90 the result is 0.
    day_of_year : int or None
        1..366 adds the orbital eccentricity correction; None uses the mean distance.

    Returns
    -------
    float
        E_n [lx] of the luminous turbidity model at ``CLEAR_SKY_TURBIDITY`` (2)
        (``core.sky.levels.direct_normal_illuminance``).

    References
    ----------
    1. M. Navvab et al., "Analysis of atmospheric turbidity for daylight calculations", Energy
       and Buildings 6 (1984) 293-303.
    """
    return float(direct_normal_illuminance(sun_zenith_deg, turbidity=CLEAR_SKY_TURBIDITY,
                                           day_of_year=day_of_year))


def clipped_sun_lamp(sun_direction, measured_lux, image_without_sun_lux, normal,
                     day_of_year=None):
    """Sun lamp for a clipped sun and the warnings about it.

    Parameters
    ----------
    sun_direction : (3,)
        Computed sun direction (world axes).
    measured_lux : float
        Measured illuminance on the sensor facing ``normal`` [lx].
    image_without_sun_lux : float
        The picture's illuminance on that sensor without the sun's region [lx].
    normal : (3,)
        The sensor's normal (world axes).
    day_of_year : int or None
        For the clear-sky plausibility limit's eccentricity correction.

    Returns
    -------
    lamp : SunLamp or None
        The sun of normal illuminance E_n = (E_measured - E_picture) / cos(i) [lx]; None when
        the sun grazes or is behind the sensor, or E_n would be negative.
    warnings : list of str
        What is implausible (E_n above the clear-sky maximum of turbidity 2, say).
    info : dict
        The figures used.
    """
    d = np.asarray(sun_direction, dtype=np.float64)
    n = np.asarray(normal, dtype=np.float64)
    cos_i = float(d @ n)
    warnings = []
    info = {"measured_lux": float(measured_lux), "image_without_sun_lux":
            float(image_without_sun_lux), "cos_incidence": cos_i}
    if cos_i <= 0.02:
        warnings.append("clipped sun: the computed sun is behind or grazing the sensor "
                        f"(cos incidence {cos_i:.3f}); its strength cannot be derived from the "
                        "measured illuminance")
        return None, warnings, info
    e_n = (float(measured_lux) - float(image_without_sun_lux)) / cos_i
    info["normal_illuminance_lux"] = e_n
    zen = float(angles_from_direction(d)[0])
    limit = clear_sky_max_normal_lux(zen, day_of_year)
    info["clear_sky_max_normal_lux"] = limit
    if e_n < 0:
        warnings.append(f"clipped sun: measured {measured_lux:.0f} lx is below the picture's "
                        f"{image_without_sun_lux:.0f} lx without the sun, giving a negative sun "
                        f"({e_n:.0f} lx); check the calibration and the meter; no sun lamp added")
        return None, warnings, info
    if e_n > limit:
        warnings.append(f"clipped sun: derived normal illuminance {e_n:.0f} lx is above the "
                        f"clear-sky maximum {limit:.0f} lx for a sun at {90 - zen:.1f} deg "
                        "altitude; implausible: check the meter reading, the time and the site")
    return SunLamp("sun (clipped, from measurement)", d, e_n), warnings, info


def orientation_check(model, source_direction, sun_direction):
    """Compare an extracted source with the computed sun.

    Parameters
    ----------
    model : FisheyeModel
        The picture's lens geometry (to try its mirror image).
    source_direction : array_like (3,)
        The extracted source's unit direction (world axes).
    sun_direction : array_like (3,)
        The computed sun's unit direction (SPA).

    Returns
    -------
    warning : str or None
        None within ``ORIENTATION_TOLERANCE_DEG``; else the angle and what would fit (a mirror,
        a rotation of the north setting, or another projection or clock).
    info : dict
        The zenith angles and azimuths [deg] of both and their difference [deg].
    """
    src = np.asarray(source_direction, dtype=np.float64)
    sun = np.asarray(sun_direction, dtype=np.float64)
    angle = math.degrees(math.acos(float(np.clip(src @ sun, -1, 1))))
    z_src, a_src = angles_from_direction(src)
    z_sun, a_sun = angles_from_direction(sun)
    info = {"extracted_zenith_deg": float(z_src), "extracted_azimuth_deg": float(a_src),
            "computed_zenith_deg": float(z_sun), "computed_azimuth_deg": float(a_sun),
            "difference_deg": angle}
    if angle <= ORIENTATION_TOLERANCE_DEG:
        return None, info
    hints = []
    # would the mirrored picture put the sun where it belongs?
    a, b = model.coords_from_directions(src)
    flipped = model.with_orientation(mirrored=not model.mirrored)
    d_m, _ = flipped.directions_from_coords(a, b)
    angle_m = math.degrees(math.acos(float(np.clip(d_m @ sun, -1, 1))))
    if angle_m <= ORIENTATION_TOLERANCE_DEG:
        hints.append(f"the picture looks mirrored (flipping it leaves {angle_m:.1f} deg)")
    if abs(float(z_src) - float(z_sun)) <= ORIENTATION_TOLERANCE_DEG:
        turn = (float(a_sun) - float(a_src) + 180.0) % 360.0 - 180.0
        hints.append(f"the zenith angles agree: a rotation of {turn:+.1f} deg (north setting) "
                     "would fit")
    else:
        hints.append(f"zenith angles differ ({float(z_src):.1f} vs {float(z_sun):.1f} deg): "
                     "wrong projection, field of view or clock?")
    info["mirrored_difference_deg"] = angle_m
    warning = (f"orientation check: the extracted sun (zenith {float(z_src):.1f}, azimuth "
               f"{float(a_src):.1f} deg) is {angle:.1f} deg from the computed sun position "
               f"(zenith {float(z_sun):.1f}, azimuth {float(a_sun):.1f} deg); likely a wrong "
               "rotation, mirror, projection or clock; " + "; ".join(hints))
    return warning, info
