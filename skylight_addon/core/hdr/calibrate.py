"""Linear calibration of a merged HDR to a meter reading, giving pixels of L / K (cd/m2 = K * Y).

Two ways, as in the seed paper (section 2.1, after Inanici 2006):

- an illuminance measured at the lens [lx], horizontal for a sky dome, vertical (on the optical
  axis) for a window view: the picture's illuminance is the fisheye integral
  E = K sum_i Y_i (n . m_i) of the shared fisheye model (``core.fisheye.illuminance_lux``, the
  seed paper's Eq. 1 with exact per-pixel direction moments) and the factor is E_measured / E;
- a gray target's luminance measured from the camera position [cd/m2] and its region in the
  picture (x, y, w, h) [px]: the factor is L_measured / (K mean Y(region)).

After calibration a pixel's luminance is K * Y [cd/m2] (DESIGN.md convention). The factor, the
reading, its unit and time are kept in a :class:`CalibrationRecord`, which goes into the output's
metadata and JSON sidecar.
"""

from dataclasses import asdict, dataclass, field

import numpy as np

from ..constants import K_LM_PER_W, LUMINANCE_WEIGHTS
from ..errors import SkylightError


@dataclass
class CalibrationRecord:
    """What a calibration did.

    Attributes
    ----------
    factor : float
        Multiplier applied to every pixel [-].
    method : str
        "illuminance" or "luminance".
    reading : float
        The meter reading [lx or cd/m2].
    unit : str
        "lx" or "cd/m2".
    reading_time : str
        When the reading was taken (ISO 8601, as the user gave it; "" if unknown).
    image_value_before : float
        The picture's illuminance [lx] or region luminance [cd/m2] before calibration (K * Y).
    details : dict
        Sensor orientation, region, saturated pixels in the integral.
    """

    factor: float
    method: str
    reading: float
    unit: str
    reading_time: str = ""
    image_value_before: float = 0.0
    details: dict = field(default_factory=dict)

    def as_dict(self):
        return {**asdict(self), "K_lm_per_W": K_LM_PER_W}


def check_reading(value, unit):
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise SkylightError(f"the meter reading must be a positive number of {unit}, got {value}")
    return value


def calibrate_to_illuminance(rgb, fisheye_model, illuminance_lux, orientation="horizontal",
                             reading_time="", saturated=None):
    """Factor making the picture's illuminance on the meter's plane equal the measured one.

    Parameters
    ----------
    rgb : ndarray (H, W, 3)
        Merged relative radiance.
    fisheye_model : core.fisheye.FisheyeModel
        Geometry of the picture (projection, circle, orientation).
    illuminance_lux : float
        Reading at the lens [lx].
    orientation : {"horizontal", "vertical"}
        Horizontal meter (normal to the zenith) for a sky dome; vertical (normal along the
        optical axis) for a window view.
    saturated : ndarray bool (H, W), optional
        Saturation mask: clipped pixels make the picture's integral a lower bound, noted in the
        record.
    """
    from .. import fisheye

    e_meas = check_reading(illuminance_lux, "lx")
    if orientation == "horizontal":
        normal = np.array([0.0, 0.0, 1.0])
    elif orientation == "vertical":
        normal = np.asarray(fisheye_model.axis, dtype=np.float64)
    else:
        raise SkylightError(f"meter orientation {orientation!r}: use horizontal (sky dome) or "
                            "vertical (window view)")
    e_img = fisheye.illuminance_lux(fisheye_model, rgb, normal)
    if not e_img > 0:
        raise SkylightError("the picture gives no illuminance on the meter's plane; check the "
                            "lens view direction (--view) and the image circle")
    details = {"meter_orientation": orientation, "sensor_normal": normal.tolist(),
               "fisheye": fisheye_model.describe()}
    if saturated is not None:
        inside = fisheye_model.inside_mask()
        n_sat = int(np.count_nonzero(saturated & inside))
        details["saturated_pixels_in_integral"] = n_sat
        if n_sat:
            details["warning"] = ("saturated pixels (a clipped sun) make the picture's illuminance a "
                                  "lower bound, so the factor is too large; calibrate after the "
                                  "sun is restored, or with a reading shaded from the sun")
    return CalibrationRecord(e_meas / e_img, "illuminance", e_meas, "lx", str(reading_time or ""),
                             e_img, details)


def region_luminance_cd_m2(rgb, region):
    """Mean luminance K * Y [cd/m2] of the pixels in ``region`` = (x, y, w, h) [px]."""
    x, y, w, h = (int(v) for v in region)
    height, width = rgb.shape[:2]
    if w <= 0 or h <= 0 or x < 0 or y < 0 or x + w > width or y + h > height:
        raise SkylightError(f"region {x},{y},{w},{h} (x,y,w,h) is not inside the {width}x{height} "
                            "picture; give --region X,Y,W,H [px] inside it")
    block = np.asarray(rgb[y:y + h, x:x + w], dtype=np.float64)
    return K_LM_PER_W * float((block @ np.asarray(LUMINANCE_WEIGHTS)).mean())


def calibrate_to_luminance(rgb, luminance_cd_m2, region, reading_time="", saturated=None):
    """Factor making a gray target's mean luminance in ``region`` (x, y, w, h) equal the reading."""
    l_meas = check_reading(luminance_cd_m2, "cd/m2")
    l_img = region_luminance_cd_m2(rgb, region)  # checks that the region lies in the picture
    if saturated is not None:
        x, y, w, h = (int(v) for v in region)
        if np.any(saturated[y:y + h, x:x + w]):
            raise SkylightError(f"the gray target region {x},{y},{w},{h} is saturated in every frame; "
                                "add a shorter exposure or choose the target's pixels")
    if not l_img > 0:
        raise SkylightError("the gray target region is black; choose the target's pixels")
    return CalibrationRecord(l_meas / l_img, "luminance", l_meas, "cd/m2", str(reading_time or ""),
                             l_img, {"region_xywh": [int(v) for v in region]})


def apply_calibration(rgb, record, rows=256):
    """Multiply ``rgb`` in place by the record's factor (a block of rows at a time); returns rgb."""
    f = np.float32(record.factor)
    for r0 in range(0, rgb.shape[0], rows):
        rgb[r0:r0 + rows] *= f
    return rgb
