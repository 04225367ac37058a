"""Linear calibration of an HDR picture to a meter reading, giving pixels of L / K.

Two readings, as in the seed paper (section 2.1, after Inanici 2006), with one way to weigh the
picture's pixels for each:

- an illuminance measured at the lens [lx] on a plane facing ``normal`` (horizontal for a sky
  dome, the optical axis for a window view): the picture's illuminance is the fisheye integral
  E = K sum_i Y_i max(0, n . m_i) with the exact direction moment m_i of every pixel
  (:func:`core.fisheye.illuminance_lux`, the seed paper's Eq. 1), and the factor is
  E_measured / E;
- the luminance of a gray target measured from the camera position [cd/m2], and the target's
  region in the picture, ``X,Y,W,H`` [px]: X and Y the region's left and top edges counted from
  the picture's top-left corner, W and H its width and height. The picture's luminance there is
  the mean of K * Y weighted by each pixel's exact solid angle,
  L = K sum_i Y_i omega_i / sum_i omega_i, which is what a luminance meter aimed at the target
  reads (its reading is a mean over solid angle). A picture without a lens geometry (merged
  without a lens, not a fisheye) has no solid angles to weigh with: every pixel weighs the
  same, the limit of that mean over a target small against the field of view.

A third way is a plain factor the user gives (:func:`calibrate_by_factor`). A merged picture is
already in absolute units from its frames' EXIF (``core.hdr.absolute``, meter constant
K_m = 12.5 cd s/m2), close to but not on the scale hdrgen writes: on an 18-frame bracket of one
camera skylight's EXIF scale came out 11 to 12 % above hdrgen's, as if hdrgen's constant were
``HDRGEN_METER_K`` = 11.2 (docs/file-compatibility.md). A factor found by calibrating an
hdrgen-based pipeline's picture to a meter therefore does not apply as it is: given with
``made_for="hdrgen"`` (``--scale-from hdrgen``) it is converted to skylight's scale, times
HDRGEN_METER_K / K_m = 0.896.

What a user asks is one :class:`CalibrationRequest` (a reading or a factor, the meter's plane,
the reading's time), and :func:`calibrate` is the one driver the merge and the import call with
it (its docstring gives the order both follow, and how the saturation mask counts).

After calibration a pixel's luminance is K * Y [cd/m2] (DESIGN.md convention). What was done goes
into a :class:`CalibrationRecord`, kept in each output's metadata.

References
----------
1. M. Inanici, "Evaluation of high dynamic range image-based sky models in lighting simulation",
   LEUKOS 7 (2010) 69-84, section 2.1 and Eq. 1.
2. M. Inanici, "Evaluation of high dynamic range photography as a luminance data acquisition
   system", Lighting Res. Technol. 38 (2006) 123-136 (calibration to a gray target).
"""

from dataclasses import asdict, dataclass, field

import numpy as np

from .constants import K_LM_PER_W, METER_CALIBRATION_K
from .errors import SkylightError
from .fisheye import default_normal, illuminance_lux
from .fisheye.model import normalise
from .fisheye.working import calibration_factor, working_picture
from .limits import require_positive
from .image_limits import (MAX_CALIBRATION_FACTOR, MAX_ILLUMINANCE_LUX, MAX_LUMINANCE_CD_M2,
                           MAX_PIXEL_RADIANCE)
from .photometry import relative_luminance
from .site import parse_time

#: How a gray target's region is written, on the command line and in the panels.
REGION_SYNTAX = "X,Y,W,H"

#: Whose picture a plain calibration factor was made for (module doc).
SCALE_SOURCES = ("skylight", "hdrgen")
#: The meter constant [cd s/m2] that puts skylight's EXIF scale on an hdrgen-based pipeline's
#: for the same frames (module doc; measured on one camera, 11 to 12 % below K_m = 12.5).
HDRGEN_METER_K = 11.2

#: Meter orientations a calibration to illuminance takes: the plane the reading was made on.
METER_ORIENTATIONS = ("horizontal", "vertical")


@dataclass
class CalibrationRecord:
    """What a calibration did.

    Attributes
    ----------
    factor : float
        Multiplier applied to every pixel [-].
    method : str
        "illuminance", "luminance" or "factor" (a plain factor the user gave).
    reading : float
        The meter reading [lx or cd/m2], or the factor itself.
    unit : str
        "lx", "cd/m2", or "-" for a factor.
    reading_time : str
        When the reading was taken (ISO 8601 time or START/END interval, as the user gave it;
        "" if unknown: :func:`check_reading_time`).
    image_value_before : float
        The picture's illuminance [lx] or region luminance [cd/m2] before calibration.
    details : dict
        Sensor normal, region, weighting, saturated pixels in the integral.
    """
    factor: float
    method: str
    reading: float
    unit: str
    reading_time: str = ""
    image_value_before: float = 0.0
    details: dict = field(default_factory=dict)

    def as_dict(self):
        """Plain data for the metadata and JSON records, with K."""
        return {**asdict(self), "K_lm_per_W": K_LM_PER_W}


#: The largest meter reading that calibrates a picture, per unit: 10^6 lx (about seven times
#: the sun and sky at noon) and 10^10 cd/m2 (about six times the sun's disk).
MAX_READING = {"lx": MAX_ILLUMINANCE_LUX, "cd/m2": MAX_LUMINANCE_CD_M2}


def check_reading(value, unit):
    """``value`` as a float when it is a positive, finite meter reading in ``unit``.

    Parameters
    ----------
    value : float or str
        The reading [``unit``].
    unit : str
        'lx' or 'cd/m2' (capped by ``MAX_READING``), or another unit (not capped).

    Returns
    -------
    float
        The reading [``unit``].

    Raises
    ------
    SkylightError
        For a reading that is not positive and finite, or over ``MAX_READING[unit]``.

    Examples
    --------
    The seed paper's clear-sky reading (July 8, 14:15):

    >>> check_reading("102000", "lx")
    102000.0
    >>> check_reading(2e6, "lx")
    Traceback (most recent call last):
    ...
    skylight_addon.core.errors.SkylightError: the meter reading 2e+06 lx is over 1e+06 lx, ...
    """
    value = require_positive(value, f"the meter reading (in {unit})")
    most = MAX_READING.get(unit)
    if most is not None and value > most:
        raise SkylightError(f"the meter reading {value:g} {unit} is over {most:g} {unit}, more "
                            "than daylight gives (skylight's limit); check the reading and its "
                            "unit")
    return value


def check_reading_time(text):
    """``text`` when it says when a reading was taken: empty, an ISO 8601 time, or an interval.

    Empty (unknown), an ISO 8601 time with a UTC offset (``2026-06-21T12:00-07:00``), or an ISO
    8601 interval ``START/END`` of two such times (the readings before and after a bracket).

    Parameters
    ----------
    text : str or None
        The time as the user gave it (None: unknown).

    Returns
    -------
    str
        ``text`` stripped ('' when unknown).

    Raises
    ------
    SkylightError
        For another text, or an interval that ends before it starts.

    References
    ----------
    .. [1] ISO 8601-1:2019, "Date and time - Representations for information interchange"
       (times with a UTC offset, intervals START/END).

    Examples
    --------
    >>> check_reading_time(" 2026-06-21T12:00-07:00/2026-06-21T12:05-07:00 ")
    '2026-06-21T12:00-07:00/2026-06-21T12:05-07:00'
    >>> check_reading_time(None)
    ''
    """
    text = "" if text is None else str(text).strip()
    if not text:
        return text
    parts = text.split("/")
    try:
        if len(parts) > 2:
            raise SkylightError(text)
        times = [parse_time(part) for part in parts]
    except SkylightError:
        shown = text if len(text) <= 60 else text[:57] + "..."
        raise SkylightError(f"reading time {shown!r} is not an ISO 8601 time with a UTC offset "
                            "(2026-06-21T12:00-07:00) or an interval START/END of two; give "
                            "one, or leave it empty when unknown") from None
    if len(times) == 2 and times[1] < times[0]:
        raise SkylightError(f"reading time {text!r}: the interval ends before it starts; give "
                            "START/END in that order")
    return text


def parse_region(text):
    """A gray target's region from its text ``'X,Y,W,H'`` [px] (module doc).

    Parameters
    ----------
    text : str
        Four whole numbers: the left and top edges from the picture's top-left corner, the width
        and the height [px].

    Returns
    -------
    tuple of 4 int
        (x, y, w, h) [px].

    Raises
    ------
    SkylightError
        For text that is not four whole numbers.

    Examples
    --------
    >>> parse_region("120,80,16,12")
    (120, 80, 16, 12)
    """
    try:
        values = tuple(int(v) for v in str(text).split(","))
    except ValueError:
        values = ()
    if len(values) != 4:
        raise SkylightError(f"region {text!r}: expected {REGION_SYNTAX} [px], whole numbers: the "
                            "left and top edges from the picture's top-left corner, the width "
                            "and the height")
    return values


def region_from_rows_columns(bounds):
    """The (x, y, w, h) region [px] of an earlier release's (row0, row1, col0, col1) bounds.

    The ends are exclusive; for the spellings still accepted.

    Parameters
    ----------
    bounds : sequence of 4 int
        Rows row0 to row1 and columns col0 to col1 [px], ends excluded.

    Returns
    -------
    tuple of 4 int
        (x, y, w, h) [px].

    Raises
    ------
    SkylightError
        For other than 4 numbers.

    Examples
    --------
    >>> region_from_rows_columns((10, 20, 30, 60))
    (30, 10, 30, 10)
    """
    values = tuple(bounds)
    if len(values) != 4:
        raise SkylightError(f"gray-card region needs 4 numbers ROW0,ROW1,COL0,COL1 [pixels], "
                            f"got {len(values)}")
    r0, r1, c0, c1 = (int(v) for v in values)
    return c0, r0, c1 - c0, r1 - r0


def region_mask(region, shape):
    """The (H, W) boolean mask of ``region`` (x, y, w, h) [px] in a picture of ``shape``.

    Parameters
    ----------
    region : sequence of 4 int
        (x, y, w, h) [px] (module doc).
    shape : tuple
        The picture's (height, width[, channels]) [px].

    Returns
    -------
    ndarray bool (H, W)
        True inside the region.

    Raises
    ------
    SkylightError
        For a region that is not four whole numbers, is empty, or leaves the picture.

    Examples
    --------
    >>> region_mask((1, 0, 2, 1), (2, 4)).astype(int).tolist()
    [[0, 1, 1, 0], [0, 0, 0, 0]]
    """
    height, width = shape[:2]
    try:
        x, y, w, h = (int(v) for v in region)
    except (TypeError, ValueError):
        raise SkylightError(f"region {region!r}: expected {REGION_SYNTAX} [px]") from None
    if w <= 0 or h <= 0 or x < 0 or y < 0 or x + w > width or y + h > height:
        raise SkylightError(f"region {x},{y},{w},{h} ({REGION_SYNTAX}) is not inside the "
                            f"{width}x{height} picture; give --region {REGION_SYNTAX} [px] inside it")
    mask = np.zeros((height, width), dtype=bool)
    mask[y:y + h, x:x + w] = True
    return mask


def check_meter_orientation(orientation):
    """``orientation`` when it is one of METER_ORIENTATIONS.

    Parameters
    ----------
    orientation : str
        'horizontal' (a sky dome's meter) or 'vertical' (a window view's).

    Returns
    -------
    str
        ``orientation``.

    Raises
    ------
    SkylightError
        For any other value.

    Examples
    --------
    >>> check_meter_orientation("vertical")
    'vertical'
    """
    if orientation not in METER_ORIENTATIONS:
        raise SkylightError(f"meter orientation {orientation!r}: use horizontal (sky dome) or "
                            "vertical (window view)")
    return orientation


def meter_normal(model, orientation="horizontal"):
    """The normal of a meter's plane: the zenith when horizontal, the optical axis when vertical.

    Parameters
    ----------
    model : core.fisheye.FisheyeModel
        The picture's geometry (its ``axis`` for a vertical reading, a window view).
    orientation : str
        'horizontal' or 'vertical' (METER_ORIENTATIONS).

    Returns
    -------
    ndarray (3,)
        The normal in world axes (+X east, +Y north, +Z up).

    Raises
    ------
    SkylightError
        For another orientation.

    Examples
    --------
    A window view looking east: the vertical meter faces east.

    >>> from skylight_addon.core.fisheye import FisheyeModel
    >>> view = FisheyeModel(16, 16, axis=(1.0, 0.0, 0.0), up_hint=(0.0, 0.0, 1.0))
    >>> [float(v) for v in meter_normal(view, "vertical")]
    [1.0, 0.0, 0.0]
    >>> [float(v) for v in meter_normal(view, "horizontal")]
    [0.0, 0.0, 1.0]
    """
    if check_meter_orientation(orientation) == "horizontal":
        return np.array([0.0, 0.0, 1.0])
    return np.asarray(model.axis, dtype=np.float64)


def calibrate_to_illuminance(model, rgb, reading_lux, normal=None, reading_time="",
                             saturated=None):
    """Factor making the picture's illuminance on the meter's plane equal the reading.

    Parameters
    ----------
    model : core.fisheye.FisheyeModel
        Geometry of the picture (projection, circle, orientation).
    rgb : ndarray (H, W, 3)
        Relative radiance.
    reading_lux : float
        Illuminance measured at the lens [lx].
    normal : (3,) array, optional
        The meter plane's normal in world axes; default :func:`core.fisheye.default_normal`
        (the zenith for an upward view, else the optical axis).
    reading_time : str
        When the reading was taken (:func:`check_reading_time`), for the record.
    saturated : ndarray bool (H, W), optional
        Saturation mask: clipped pixels make the picture's integral a lower bound, noted in the
        record.

    Returns
    -------
    CalibrationRecord
        ``factor`` = reading / the picture's illuminance [-].

    Raises
    ------
    SkylightError
        For a reading out of range, a bad reading time, a normal of zero length, or a picture
        that gives no illuminance on the meter's plane.

    References
    ----------
    .. [1] M. Inanici, "Evaluation of high dynamic range image-based sky models in lighting
       simulation", LEUKOS 7 (2010) 69-84, section 2.1 (a horizontal illuminance measured at
       the camera calibrates a sky picture linearly) and Eq. 1.

    Examples
    --------
    A uniform sky of 1 W/(sr m2) gives the horizontal plane pi x 179 = 562.35 lx; the seed
    paper's clear-sky reading of 102,000 lx then calls for 102000 / 562.35 = 181.383:

    >>> from skylight_addon.core.fisheye import FisheyeModel, Projection
    >>> model = FisheyeModel(64, 64, Projection("equidistant", 180.0))
    >>> record = calibrate_to_illuminance(model, np.ones((64, 64, 3)), 102000.0)
    >>> print(f"{record.image_value_before:.2f} {record.factor:.3f}")
    562.35 181.383
    """
    e_meas = check_reading(reading_lux, "lx")
    reading_time = check_reading_time(reading_time)
    n = default_normal(model) if normal is None else normalise(normal)
    e_img = illuminance_lux(model, rgb, n)
    if not e_img > 0:
        raise SkylightError("the picture gives no illuminance on the meter's plane; check the "
                            "lens view direction (--view) and the image circle")
    details = {"sensor_normal": [float(v) for v in n], "fisheye": model.describe()}
    if saturated is not None:
        n_sat = int(np.count_nonzero(saturated & model.inside_mask()))
        details["saturated_pixels_in_integral"] = n_sat
        if n_sat:
            details["warning"] = ("saturated pixels (a clipped sun) make the picture's illuminance a "
                                  "lower bound, so the factor is too large; calibrate after the "
                                  "sun is restored, or with a reading shaded from the sun")
    return CalibrationRecord(e_meas / e_img, "illuminance", e_meas, "lx", reading_time, e_img,
                             details)


def region_luminance_cd_m2(model, rgb, region):
    """The solid-angle-weighted mean luminance K * Y [cd/m2] of ``region`` (module doc).

    Parameters
    ----------
    model : core.fisheye.FisheyeModel or None
        The picture's geometry, giving each pixel's solid angle; None for a picture without a
        lens geometry (equal weights).
    rgb : ndarray (H, W, 3)
        The picture [relative radiance, W/(sr m2) once calibrated].
    region : sequence of 4 int or ndarray bool (H, W)
        (x, y, w, h) [px], or a mask of the target's pixels.

    Returns
    -------
    float
        L = K sum_i Y_i omega_i / sum_i omega_i [cd/m2], K = 179 lm/W.

    Raises
    ------
    SkylightError
        For a region outside the image circle, empty, or outside the picture.

    References
    ----------
    .. [1] M. Inanici, "Evaluation of high dynamic range photography as a luminance data
       acquisition system", Lighting Res. Technol. 38 (2006) 123-136.

    Examples
    --------
    A gray of 0.5 in every channel is L = 179 x 0.5 = 89.5 cd/m2:

    >>> gray = np.full((8, 8, 3), 0.5)
    >>> print(f"{region_luminance_cd_m2(None, gray, (2, 2, 4, 4)):.3f}")
    89.500
    """
    rgb = np.asarray(rgb)
    if isinstance(region, np.ndarray) and region.dtype == bool:
        mask = region
    else:
        mask = region_mask(region, rgb.shape)
    weight = mask.astype(np.float64)
    if model is not None:
        omega, _ = model.geometry()
        weight = weight * omega
    if not weight.sum() > 0:
        raise SkylightError(f"the gray target's region lies outside the image circle or is "
                            f"empty; give the target's pixels as {REGION_SYNTAX} inside the circle")
    rows, cols = np.nonzero(weight)
    block = (slice(rows.min(), rows.max() + 1), slice(cols.min(), cols.max() + 1))
    w = weight[block]
    return K_LM_PER_W * float(np.sum(relative_luminance(rgb[block]) * w) / w.sum())


def calibrate_to_luminance(model, rgb, reading_cd_m2, region, reading_time="", saturated=None):
    """Factor making a gray target's luminance in ``region`` equal the reading.

    Parameters
    ----------
    model : core.fisheye.FisheyeModel or None
        Geometry of the picture, giving each pixel's solid angle; None without one.
    rgb : ndarray (H, W, 3)
        Relative radiance.
    reading_cd_m2 : float
        The target's luminance measured from the camera position [cd/m2].
    region : (x, y, w, h) [px] or ndarray bool (H, W)
        The target's pixels (module doc).
    reading_time : str
        When the reading was taken (:func:`check_reading_time`), for the record.
    saturated : ndarray bool (H, W), optional
        Saturation mask: the target's clipped pixels (their values lower bounds) are left out
        of its mean; a target saturated in every pixel cannot calibrate.

    Returns
    -------
    CalibrationRecord
        ``factor`` = reading / the target's solid-angle-weighted mean luminance [-].

    Raises
    ------
    SkylightError
        For a reading out of range, a bad reading time or region, or a target that is black or
        saturated in every pixel.

    References
    ----------
    .. [1] M. Inanici, "Evaluation of high dynamic range photography as a luminance data
       acquisition system", Lighting Res. Technol. 38 (2006) 123-136 (a gray target's
       luminance measured from the camera position).

    Examples
    --------
    A gray of 0.5 reads 179 x 0.5 = 89.5 cd/m2; a meter's 100 cd/m2 calls for
    100 / 89.5 = 1.11732:

    >>> gray = np.full((8, 8, 3), 0.5)
    >>> print(f"{calibrate_to_luminance(None, gray, 100.0, (2, 2, 4, 4)).factor:.5f}")
    1.11732

    A clipped pixel of the target is left out of its mean:

    >>> gray[3, 3] = 0.25
    >>> clipped = np.zeros((8, 8), dtype=bool)
    >>> clipped[3, 3] = True
    >>> record = calibrate_to_luminance(None, gray, 100.0, (2, 2, 4, 4), saturated=clipped)
    >>> print(f"{record.factor:.5f}", record.details["saturated_pixels_left_out"])
    1.11732 1
    """
    l_meas = check_reading(reading_cd_m2, "cd/m2")
    reading_time = check_reading_time(reading_time)
    mask = region if isinstance(region, np.ndarray) else region_mask(region, np.shape(rgb))
    left_out = 0
    if saturated is not None:
        clipped = np.asarray(saturated, dtype=bool) & mask
        left_out = int(np.count_nonzero(clipped))
        if left_out == int(np.count_nonzero(mask)):
            raise SkylightError(f"the gray target's region{_described(region)} is saturated in "
                                "every frame; add a shorter exposure or choose the target's "
                                "pixels")
        mask = mask & ~clipped
    l_img = region_luminance_cd_m2(model, rgb, mask)
    if not l_img > 0:
        raise SkylightError("the gray target's region is black; choose the target's pixels")
    details = {"weighting": "solid angle" if model is not None else "equal (no lens geometry)",
               "region_pixels": int(mask.sum())}
    if left_out:
        details["saturated_pixels_left_out"] = left_out
    if not isinstance(region, np.ndarray):
        details["region_xywh"] = [int(v) for v in region]
    return CalibrationRecord(l_meas / l_img, "luminance", l_meas, "cd/m2", reading_time, l_img,
                             details)


def _described(region):
    return "" if isinstance(region, np.ndarray) else " " + ",".join(str(int(v)) for v in region)


def calibrate_by_factor(factor, reading_time="", made_for="skylight"):
    """A plain calibration factor [-] given by the user, as a CalibrationRecord.

    Parameters
    ----------
    factor : float
        The factor [-], positive, at most ``MAX_CALIBRATION_FACTOR``.
    reading_time : str
        When the reading behind it was taken (:func:`check_reading_time`), for the record.
    made_for : str
        Whose picture the factor was found for (``SCALE_SOURCES``): 'skylight' (applied as it
        is) or 'hdrgen' (an hdrgen-based pipeline's, converted to skylight's scale by
        ``HDRGEN_METER_K / K_m``, module doc).

    Returns
    -------
    CalibrationRecord
        Method 'factor', the factor to apply.

    Raises
    ------
    SkylightError
        For a factor out of range or an unknown ``made_for``.

    Examples
    --------
    A factor found for an hdrgen pipeline's picture, times 11.2 / 12.5 = 0.896:

    >>> print(f"{calibrate_by_factor(1.25, made_for='hdrgen').factor:.4f}")
    1.1200
    """
    value = require_positive(factor, "the calibration factor (--scale)",
                             MAX_CALIBRATION_FACTOR)
    if made_for not in SCALE_SOURCES:
        raise SkylightError(f"--scale-from {made_for}: give one of {', '.join(SCALE_SOURCES)} "
                            "(whose picture the factor was found for)")
    details = {"note": "a plain factor given by the user", "made_for": made_for,
               "given_factor": value}
    if made_for == "hdrgen":
        conversion = HDRGEN_METER_K / METER_CALIBRATION_K
        details.update(note=(f"a factor found for an hdrgen-based pipeline's picture, times "
                             f"{HDRGEN_METER_K:g} / {METER_CALIBRATION_K:g} = {conversion:.4f} "
                             "(skylight's EXIF scale is that much above hdrgen's)"),
                       conversion=conversion)
        value *= conversion
    return CalibrationRecord(value, "factor", value, "-", check_reading_time(reading_time), 1.0,
                             details)


def apply_factor(rgb, factor, rows=256):
    """Multiply ``rgb`` in place by ``factor`` [-], a block of rows at a time.

    Parameters
    ----------
    rgb : ndarray float32 (H, W, 3)
        The picture [relative radiance]; changed in place.
    factor : float
        The multiplier [-].
    rows : int
        Rows multiplied at a time (bounds the temporaries).

    Returns
    -------
    ndarray (H, W, 3)
        ``rgb`` itself [W/(sr m2) once calibrated].

    Raises
    ------
    SkylightError
        When a pixel would leave ``MAX_PIXEL_RADIANCE`` (or float32's range); ``rgb`` is then
        partly multiplied.

    Examples
    --------
    >>> apply_factor(np.ones((2, 2, 3), np.float32), 2.5)[0, 0].tolist()
    [2.5, 2.5, 2.5]
    """
    f = np.float32(factor)
    for r0 in range(0, rgb.shape[0], rows):
        block = rgb[r0:r0 + rows]
        block *= f
        if not np.all(block <= MAX_PIXEL_RADIANCE):  # NaN and Inf fail too
            raise SkylightError(f"the calibration factor {factor:g} makes pixels over "
                                f"{MAX_PIXEL_RADIANCE:.0e} W/(sr m2) (skylight's limit); check "
                                "the meter reading or the factor")
    return rgb


def apply_calibration(rgb, record, rows=256):
    """Multiply ``rgb`` in place by the record's factor, a block of rows at a time.

    Parameters
    ----------
    rgb : ndarray float32 (H, W, 3)
        The picture [relative radiance]; changed in place.
    record : CalibrationRecord
        The calibration (its ``factor`` [-]).
    rows : int
        Rows multiplied at a time.

    Returns
    -------
    ndarray (H, W, 3)
        ``rgb`` itself, now K * Y = luminance [cd/m2] per pixel.

    Raises
    ------
    SkylightError
        When a pixel would leave ``MAX_PIXEL_RADIANCE`` (:func:`apply_factor`).
    """
    return apply_factor(rgb, record.factor, rows)


@dataclass(frozen=True)
class CalibrationRequest:
    """How a user asks a picture to be calibrated: one meter's illuminance, one gray target's
    luminance in a region, or one plain factor (or nothing).

    Parameters
    ----------
    lux : float, optional
        Illuminance measured at the lens [lx].
    luminance_cd_m2 : float, optional
        A gray target's luminance measured from the camera position [cd/m2].
    region : (int, int, int, int), optional
        The target's region (x, y, w, h) [px] in the picture (module doc).
    factor : float, optional
        A plain calibration factor [-] (:func:`calibrate_by_factor`).
    factor_from : str
        Whose picture ``factor`` was found for (``SCALE_SOURCES``).
    meter_orientation : str, optional
        The plane the illuminance was read on (``METER_ORIENTATIONS``): 'horizontal' (the
        zenith), 'vertical' (the optical axis, a window view), or None for the lens's natural
        plane (:func:`core.fisheye.default_normal`).
    reading_time : str
        When the reading was taken (:func:`check_reading_time`).

    Raises
    ------
    SkylightError
        For two ways at once, a luminance without its region, a reading out of range, a bad
        time or orientation, or ``factor_from`` without a factor: before any work.
    """

    lux: float = None
    luminance_cd_m2: float = None
    region: tuple = None
    factor: float = None
    factor_from: str = "skylight"
    meter_orientation: str = None
    reading_time: str = ""

    def __post_init__(self):
        given = [name for name, value in (("--calibrate-lux", self.lux),
                                          ("--calibrate-luminance", self.luminance_cd_m2),
                                          ("--scale", self.factor)) if value is not None]
        if len(given) > 1:
            raise SkylightError(f"calibrate one way only, not with {' and '.join(given)}: a "
                                "meter's illuminance, a gray target's luminance or a plain "
                                "factor")
        if self.factor_from != "skylight" and self.factor is None:
            raise SkylightError(f"--scale-from {self.factor_from} says whose picture a --scale "
                                "factor was found for: give the factor with --scale")
        if self.luminance_cd_m2 is not None and self.region is None:
            raise SkylightError("--calibrate-luminance needs the gray target's --region "
                                f"{REGION_SYNTAX} [px]")
        if self.lux is not None:
            object.__setattr__(self, "lux", check_reading(self.lux, "lx"))
        if self.luminance_cd_m2 is not None:
            object.__setattr__(self, "luminance_cd_m2",
                               check_reading(self.luminance_cd_m2, "cd/m2"))
        if self.region is not None:
            object.__setattr__(self, "region", tuple(int(v) for v in self.region))
        if self.meter_orientation is not None:
            check_meter_orientation(self.meter_orientation)
        if self.factor is not None:  # checked (and converted) as the record is made
            calibrate_by_factor(self.factor, "", self.factor_from)
        object.__setattr__(self, "reading_time", check_reading_time(self.reading_time))

    @property
    def method(self):
        """'illuminance', 'luminance', 'factor', or None when nothing is asked."""
        if self.lux is not None:
            return "illuminance"
        if self.luminance_cd_m2 is not None:
            return "luminance"
        return "factor" if self.factor is not None else None

    def check_picture(self, shape):
        """SkylightError when the region does not lie inside a picture of ``shape``
        (height, width[, channels]), before the work that makes the picture."""
        if self.region is not None:
            region_mask(self.region, shape)


def calibrate(model, rgb, request, saturated=None):
    """The calibration ``request`` asks of a picture: the one driver of the merge and the import.

    Parameters
    ----------
    model : core.fisheye.FisheyeModel or None
        The picture's lens geometry (needed for an illuminance; None: a gray target's pixels
        weigh the same).
    rgb : ndarray (H, W, 3)
        The whole picture, at its own resolution [relative radiance].
    request : CalibrationRequest
        What to calibrate to.
    saturated : ndarray bool (H, W), optional
        The merge's saturation mask of ``rgb`` (True: clipped in every frame).

    Returns
    -------
    CalibrationRecord or None
        None when the request asks nothing. Apply it with :func:`apply_calibration` to the
        picture the caller keeps (the merge its picture, the import its working picture).

    Raises
    ------
    SkylightError
        For an illuminance without a lens geometry, and what the ways' own functions refuse
        (:func:`calibrate_to_illuminance`, :func:`calibrate_to_luminance`,
        :func:`calibrate_by_factor`).

    Notes
    -----
    One order for every caller, so that the same picture and request give the same factor:

    1. The request is checked first (one way only, readings, region, time:
       :class:`CalibrationRequest`), before any work.
    2. The factor is found on the whole picture as it is, before anything is resampled for a
       texture, so a step downstream (the import's working picture at the texture's
       resolution) cannot move it.
    3. For an illuminance the seed paper's Eq. 1 is integrated over the image circle cut out
       and, for a circle over 2048 px across, reduced by a whole factor
       (:func:`core.fisheye.working.calibration_factor`): the full picture's integral within
       1e-4, with the saturation mask reduced alike. Clipped pixels stay in the integral
       (leaving them out would drop light the meter saw) and are counted in the record, whose
       warning says the factor is then too large.
    4. For a gray target the region is read at full resolution (its pixels are the picture's)
       and its clipped pixels, whose values are lower bounds, are left out of its mean.
    5. A plain factor is taken as given (converted from an hdrgen pipeline's scale when so
       said).

    References
    ----------
    .. [1] M. Inanici, "Evaluation of high dynamic range image-based sky models in lighting
       simulation", LEUKOS 7 (2010) 69-84, section 2.1 and Eq. 1.
    .. [2] M. Inanici, "Evaluation of high dynamic range photography as a luminance data
       acquisition system", Lighting Res. Technol. 38 (2006) 123-136.

    Examples
    --------
    The seed paper's cloudy-sky reading, 17,976 lx, against a uniform sky of 1 W/(sr m2)
    (pi x 179 = 562.35 lx on the horizontal plane): 17976 / 562.35 = 31.966:

    >>> from skylight_addon.core.fisheye import FisheyeModel, Projection
    >>> model = FisheyeModel(64, 64, Projection("equidistant", 180.0))
    >>> sky = np.ones((64, 64, 3), np.float32)
    >>> record = calibrate(model, sky, CalibrationRequest(lux=17976.0))
    >>> print(record.method, f"{record.factor:.3f}")
    illuminance 31.966
    >>> calibrate(model, sky, CalibrationRequest()) is None
    True
    """
    method = request.method
    if method is None:
        return None
    if method == "factor":
        return calibrate_by_factor(request.factor, request.reading_time, request.factor_from)
    sat = None if saturated is None else np.asarray(saturated, dtype=bool)
    if method == "luminance":
        return calibrate_to_luminance(model, rgb, request.luminance_cd_m2, request.region,
                                      request.reading_time, sat)
    if model is None:
        raise SkylightError("calibration to an illuminance needs the picture's lens geometry")
    if request.meter_orientation is None:
        normal = default_normal(model)
    else:
        normal = meter_normal(model, request.meter_orientation)
    work_rgb, work_model, work_sat, working = working_picture(
        rgb, model, 0, sat, factor=calibration_factor(model))
    record = calibrate_to_illuminance(work_model, work_rgb, request.lux, normal,
                                      request.reading_time, work_sat)
    if request.meter_orientation is not None:
        record.details["meter_orientation"] = request.meter_orientation
    record.details["fisheye"] = model.describe()
    record.details["working"] = working.as_dict()
    return record
