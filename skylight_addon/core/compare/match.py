"""A camera matched to a photograph: the photograph's lens, where it was taken, and the Cycles
camera that renders onto its pixels.

A calibrated fisheye photograph says in its header how its pixels see (``VIEW=`` or skylight's
``FISHEYE=`` line: projection, field of view, image circle, orientation and, for a Radiance
picture, the position ``-vp``). :func:`read_photograph_lens` reads that (or the lens options
given), :func:`matched_view` places it in the scene, and :func:`cycles_lens` finds the Cycles
camera settings whose pixels look where the photograph's do.

Cycles' cameras, as its kernel computes a camera ray (``kernel/camera/projection.h``; checked
by renders in ``tests/test_compare_match.py``), for a picture of W x H pixels:

- a panoramic camera's raster position is ``u = x / W + shift_x`` and ``v = y / H + shift_y``
  (x from the left, y from the bottom, pixel centres at +0.5): its shift counts in fractions of
  the picture's width and of its height;
- the Fisheye Lens Polynomial and Fisheye Equisolid cameras put it on the sensor at
  ``((u - 0.5) s_w, (v - 0.5) s_h)`` [mm], with the sensor width over the larger dimension of
  the picture (sensor fit Auto), so one millimetre is the same number of pixels both ways, and
  ``r`` its distance from the centre [mm];
- Fisheye Lens Polynomial: ``theta = -(k0 + k1 r + k2 r^2 + k3 r^3 + k4 r^4)``;
  Fisheye Equisolid: ``r = 2 f sin(theta / 2)``, cut at half the field of view;
- a perspective camera of horizontal sensor fit: the horizontal field of view over the width,
  the shift in fractions of the width both ways.

An equidistant lens is Fisheye Lens Polynomial with k1 alone, an equisolid one Fisheye
Equisolid, a perspective one a perspective camera: their pixels are the photograph's. Cycles has
no camera of the other projections (orthographic, stereographic, a calibrated polynomial) or of
an elliptic image circle: there the camera is the polynomial fitted to the lens (least maximum
error) and the render is resampled onto the photograph's pixels, each at its own direction
(bilinear), which :func:`onto_photograph` does.

References
----------
1. Blender, Cycles ``intern/cycles/kernel/camera/projection.h`` (``fisheye_to_direction``,
   ``fisheye_equisolid_to_direction``, ``fisheye_lens_polynomial_to_direction``) and
   ``intern/cycles/blender/camera.cpp`` (panorama view plane and shift, sensor fit).
"""

import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from ..camera_view import camera_model
from ..errors import SkylightError
from ..fisheye import (
    FisheyeModel,
    LensGeometry,
    describes_lens,
    fisheye_header_line,
    header_position,
    parse_lens_spec,
    picture_model,
)
from ..fisheye.model import normalise
from ..imageio import read_image

#: Cycles' default sensor width [mm]; the matched camera sets it.
SENSOR_WIDTH_MM = 36.0
#: Circle radii closer than this are one radius [px] (the picture then is at most 0.01 px off).
ROUND_CIRCLE_PX = 0.02
#: A fitted polynomial lens is sampled at this many radii from the centre to the circle.
FIT_SAMPLES = 2001


@dataclass(frozen=True)
class PhotoMatch:
    """What a camera is to match: a photograph and, where given, its pose.

    Parameters
    ----------
    photograph : str
        The calibrated fisheye picture (.hdr, .exr, .tif).
    geometry : core.fisheye.LensGeometry, optional
        Lens options overriding or replacing its header (``lens_calibration``, ``projection``,
        ``centre_px`` ...), as ``--match PHOTO,KEY=VALUE`` gives them.
    position_m : (3,) float, optional
        Where the photograph was taken [m], scene axes.
    direction, up : (3,) float, optional
        The optical axis and a direction toward the top of the picture, scene axes.
    """
    photograph: str
    geometry: object = None
    position_m: tuple = None
    direction: tuple = None
    up: tuple = None


def parse_match_spec(text):
    """The photograph and its lens options of a ``--match`` spec, ``PHOTO[,KEY=VALUE...]``.

    Parameters
    ----------
    text : str
        The spec; keys in ``core.fisheye.LENS_SPEC_KEYS`` (``centre=X:Y`` [px], ``fov`` [deg],
        ``north`` [deg], ``radius`` [px], ``lens_calibration``, ``projection``, ``mirror``
        alone for 1).

    Returns
    -------
    photograph : str
        The photograph's path.
    geometry : core.fisheye.LensGeometry
        The lens the keys state (nothing set where none is given).

    Raises
    ------
    SkylightError
        From ``core.fisheye.parse_lens_spec``: for a key that is no lens option, or a value
        that does not read.
    """
    return parse_lens_spec(text, "--match")


def read_photograph_lens(photograph, geometry=None):
    """The lens of a photograph and where its header says it was taken.

    Parameters
    ----------
    photograph : str or path-like
        The calibrated fisheye picture (.hdr, .exr, .tif).
    geometry : core.fisheye.LensGeometry, optional
        Lens options overriding or replacing its header (``parse_match_spec``'s); None reads
        the header alone.

    Returns
    -------
    model : core.fisheye.FisheyeModel
        From its ``VIEW=`` or ``FISHEYE=`` header line, or from ``geometry``'s options
        (``core.fisheye.picture_model``).
    position_m : (3,) float or None
        The header's ``-vp`` or ``position=`` [m].

    Raises
    ------
    SkylightError
        When neither the header nor the options describe the lens, or the picture is
        mirrored.
    """
    picture = read_image(photograph)
    geometry = geometry or LensGeometry()
    described = describes_lens(picture.header, picture.view)
    given = geometry.lens_calibration or geometry.projection or geometry.centre_px is not None
    if not (described or given):
        raise SkylightError(f"{photograph} has no VIEW= or FISHEYE= header line describing its "
                            "lens; give the lens with it: --match PHOTO,lens_calibration=FILE "
                            "(an OpenCV fisheye calibration) or PHOTO,projection=P,fov=F,"
                            "centre=X:Y,radius=R")
    model = picture_model(picture, geometry)
    if model.mirrored:
        raise SkylightError(f"{photograph} is mirrored, which no camera renders; flip the "
                            "picture left to right first and give its geometry unmirrored")
    return model, header_position(picture.header, picture.view)


@dataclass(frozen=True)
class MatchedView:
    """A photograph's lens placed in the scene: the picture a matched camera makes.

    ``model`` is the photograph's geometry oriented as the camera looks (scene axes),
    ``position_m`` the camera's position [m]; ``pose`` says where they came from.
    """
    photograph: str
    model: FisheyeModel
    position_m: tuple
    pose: str = "given"

    def record(self):
        """Plain data for outputs: the photograph, its lens as a ``FISHEYE=`` line (with the
        position), the pose's source."""
        return {"photograph": str(self.photograph),
                "fisheye": fisheye_header_line(self.model, self.position_m),
                "position_m": [float(v) for v in self.position_m], "pose": self.pose}


def matched_view(photograph, model, position_m, direction=None, up=None, pose="given"):
    """A photograph's lens geometry seen from where it was taken: a `MatchedView`.

    Parameters
    ----------
    photograph : str or path-like
        The photograph, for the record and the messages.
    model : FisheyeModel
        Its lens geometry.
    position_m : sequence of float or None
        Where it was taken, X, Y, Z [m] (world axes).
    direction : sequence of float or None
        The lens axis; None keeps the model's own.
    up : sequence of float or None
        Toward the top of the picture; default the zenith, or north when looking up or down.
    pose : str
        How the position and direction were found (``given``, say).

    Returns
    -------
    MatchedView
        The photograph, the oriented model, the position [m] and the pose.

    Raises
    ------
    SkylightError
        Without a position, or with one that is not three finite numbers.
    """
    if position_m is None:
        raise SkylightError(f"where was {photograph} taken? Its header gives no position: give "
                            "--camera-position X,Y,Z [m] (or --camera NAME to take a camera's)")
    position = tuple(float(v) for v in position_m)
    if len(position) != 3 or not all(math.isfinite(v) for v in position):
        raise SkylightError(f"a camera position needs three finite numbers X,Y,Z [m], got "
                            f"{position_m!r}")
    if direction is not None:
        axis = normalise(direction)
        if up is None:
            up = (0.0, 1.0, 0.0) if abs(axis[2]) > 0.999 else (0.0, 0.0, 1.0)
        model = model.with_orientation(axis=tuple(axis), up_hint=tuple(up))
    elif up is not None:
        model = model.with_orientation(up_hint=tuple(up))
    return MatchedView(str(photograph), model, position, pose)


@dataclass
class CyclesLens:
    """The Cycles camera settings of a matched view (module doc).

    Attributes
    ----------
    camera_type : {"PANO", "PERSP"}
    panorama_type : str or None
        "FISHEYE_LENS_POLYNOMIAL" or "FISHEYE_EQUISOLID" for a panoramic camera.
    polynomial : tuple of 5 float
        k0 .. k4 of Fisheye Lens Polynomial [rad, rad/mm^n].
    fisheye_lens_mm, fisheye_fov_rad : float
        Fisheye Equisolid's focal length [mm] and field of view [rad].
    angle_rad : float
        A perspective camera's horizontal field of view [rad].
    shift_x, shift_y : float
        Lens shift [Blender's units: module doc].
    sensor_width_mm : float
    width, height : int
        The picture [px].
    resample : bool
        True when the render is resampled onto the photograph's pixels.
    deviation_px : float
        Largest distance between a pixel of the camera and the photograph's pixel of the same
        direction, inside the circle [px] (0 when ``resample`` is False).
    """
    camera_type: str
    width: int
    height: int
    panorama_type: str = None
    polynomial: tuple = (0.0, 0.0, 0.0, 0.0, 0.0)
    fisheye_lens_mm: float = 10.5
    fisheye_fov_rad: float = math.pi
    angle_rad: float = math.radians(50.0)
    shift_x: float = 0.0
    shift_y: float = 0.0
    sensor_width_mm: float = SENSOR_WIDTH_MM
    resample: bool = False
    deviation_px: float = 0.0
    notes: list = field(default_factory=list)

    @property
    def mm_per_px(self):
        """Sensor millimetres per pixel, both ways (sensor fit Auto)."""
        return self.sensor_width_mm / max(self.width, self.height)

    def as_dict(self):
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, values):
        values = dict(values)
        values["polynomial"] = tuple(values.get("polynomial", (0.0,) * 5))
        return cls(**values)

    # ----------------------------------------------------------------- the camera's pixels
    def theta_of_radius(self, r_mm):
        """Angle from the axis [rad] of a point at ``r_mm`` from the sensor's centre [mm]."""
        r = np.asarray(r_mm, dtype=np.float64)
        if self.panorama_type == "FISHEYE_EQUISOLID":
            return 2 * np.arcsin(np.clip(r / (2 * self.fisheye_lens_mm), -1.0, 1.0))
        k = self.polynomial
        return -(k[0] + k[1] * r + k[2] * r ** 2 + k[3] * r ** 3 + k[4] * r ** 4)

    def radius_of_theta(self, theta_rad, theta_max_rad):
        """Sensor radius [mm] at angles ``theta_rad`` from the axis, up to ``theta_max_rad``
        (the inverse of :meth:`theta_of_radius`, by interpolation where it has no form)."""
        theta = np.asarray(theta_rad, dtype=np.float64)
        if self.panorama_type == "FISHEYE_EQUISOLID":
            return 2 * self.fisheye_lens_mm * np.sin(theta / 2)
        r = np.linspace(0.0, 1.1 * self._radius_at(theta_max_rad), 20001)
        t = self.theta_of_radius(r)
        end = int(np.argmax(np.diff(t) <= 0)) + 1 if np.any(np.diff(t) <= 0) else t.size
        return np.interp(theta, t[:end], r[:end])

    def _radius_at(self, theta_rad):
        k = self.polynomial
        if not any(k[2:]):
            return -theta_rad / k[1]
        r = np.linspace(0.0, 2 * self.sensor_width_mm, 200001)
        t = self.theta_of_radius(r)
        rising = np.flatnonzero(np.diff(t) <= 0)
        end = int(rising[0]) + 1 if rising.size else t.size
        if t[end - 1] < theta_rad:
            raise SkylightError("the fitted Cycles lens does not reach the picture's field of "
                                "view; the lens cannot be matched")
        return float(np.interp(theta_rad, t[:end], r[:end]))

    def positions_of(self, model):
        """Where each of ``model``'s pixel centres lies in this camera's render: (row, column)
        [px from the top / left edges, pixel centres at +0.5], NaN outside the circle."""
        directions, inside = model.pixel_directions()
        right, up, axis = model.frame
        x, y, z = directions @ right, directions @ up, directions @ axis
        theta = np.arctan2(np.hypot(x, y), z)
        psi = np.arctan2(y, x)
        r_px = self.radius_of_theta(theta, model.projection.theta_max_rad) / self.mm_per_px
        centre_x = self.width * (0.5 - self.shift_x)
        centre_y = self.height * (0.5 + self.shift_y)
        col = centre_x + r_px * np.cos(psi)
        row = centre_y - r_px * np.sin(psi)
        return np.where(inside, row, np.nan), np.where(inside, col, np.nan)


def cycles_lens(model, sensor_width_mm=SENSOR_WIDTH_MM):
    """The Cycles camera whose render lands on a lens geometry's pixels (module docstring).

    Or whose render `onto_photograph` resamples onto them, where Cycles has no such lens.

    Parameters
    ----------
    model : FisheyeModel
        The photograph's lens geometry.
    sensor_width_mm : float
        The Cycles camera's sensor width [mm].

    Returns
    -------
    CyclesLens
        ``PERSP`` for a perspective picture; ``PANO`` with Cycles' equisolid fisheye for a round
        equisolid circle, else its fisheye lens polynomial, with the shifts and the sensor size.

    References
    ----------
    .. [1] Blender manual, "Cameras": panoramic cameras (fisheye equisolid, fisheye lens
       polynomial).
    """
    width, height = model.width, model.height
    name = model.projection.name
    if name == "perspective":
        return _perspective_lens(model, sensor_width_mm)
    lens = CyclesLens("PANO", width, height, sensor_width_mm=sensor_width_mm,
                      shift_x=0.5 - model.cx / width, shift_y=model.cy / height - 0.5)
    radius_mm = 0.5 * (model.rx + model.ry) * lens.mm_per_px
    theta_max = model.projection.theta_max_rad
    round_circle = abs(model.rx - model.ry) < ROUND_CIRCLE_PX
    if name == "equisolid" and round_circle:
        lens.panorama_type = "FISHEYE_EQUISOLID"
        lens.fisheye_fov_rad = 2 * theta_max
        lens.fisheye_lens_mm = radius_mm / (2 * math.sin(theta_max / 2))
        return lens
    lens.panorama_type = "FISHEYE_LENS_POLYNOMIAL"
    if name == "equidistant" and round_circle:
        lens.polynomial = (0.0, -theta_max / radius_mm, 0.0, 0.0, 0.0)
        return lens
    lens.polynomial = _fitted_polynomial(model.projection, radius_mm)
    lens.resample = True
    row, col = lens.positions_of(model)
    rows, cols = np.mgrid[0:height, 0:width] + 0.5
    lens.deviation_px = float(np.nanmax(np.hypot(row - rows, col - cols)))
    lens.notes.append(f"Cycles has no camera of this lens ({name}"
                      f"{'' if round_circle else ', elliptic circle'}): rendered through the "
                      f"nearest polynomial lens (at most {lens.deviation_px:.2f} px off) and "
                      "resampled onto the photograph's pixels")
    return lens


def _fitted_polynomial(projection, radius_mm):
    """k0 .. k4 of the quartic theta(r) [r in mm] nearest ``projection``'s over its circle of
    ``radius_mm``, in the largest error (iteratively reweighted least squares), k0 = 0."""
    rho = np.linspace(0.0, 1.0, FIT_SAMPLES)
    theta = projection.theta(rho)
    slope = np.gradient(theta, rho)
    basis = np.stack([(rho * radius_mm) ** n for n in range(1, 5)], axis=1)
    weight = 1.0 / np.maximum(slope, 1e-9)    # theta errors as radius errors
    for _ in range(40):
        coeffs, *_ = np.linalg.lstsq(basis * weight[:, None], theta * weight, rcond=None)
        error = np.abs(basis @ coeffs - theta) / np.maximum(slope, 1e-9)
        weight = weight * (1.0 + 3.0 * error / max(error.max(), 1e-30))
    return (0.0,) + tuple(float(-c) for c in coeffs)


def _perspective_lens(model, sensor_width_mm):
    if abs(model.rx - model.ry) > ROUND_CIRCLE_PX:
        raise SkylightError("the photograph's perspective view has pixels that are not square "
                            "(its -vh and -vv disagree with its size); no camera renders it")
    tan_max = math.tan(model.projection.theta_max_rad)
    half_width = math.atan(tan_max * model.width / 2 / model.rx)
    return CyclesLens("PERSP", model.width, model.height, sensor_width_mm=sensor_width_mm,
                      angle_rad=2 * half_width, shift_x=0.5 - model.cx / model.width,
                      shift_y=(model.cy / model.height - 0.5) * model.height / model.width)


def onto_photograph(rgb, lens, model):
    """A render through ``lens`` (:func:`cycles_lens`) resampled onto ``model``'s pixels.

    Parameters
    ----------
    rgb : ndarray (H, W, C) or (H, W)
        The render, row 0 at the top.
    lens : CyclesLens
    model : core.fisheye.FisheyeModel
        The photograph's geometry (the matched view's).

    Returns
    -------
    ndarray
        ``rgb`` itself when the lens needs no resampling; else each of the photograph's pixels
        takes the render's bilinear value at its own direction, and 0 outside the circle.
    """
    if not lens.resample:
        return rgb
    from scipy.ndimage import map_coordinates  # optional wheel (core.optional)

    row, col = lens.positions_of(model)
    inside = np.isfinite(row)
    coords = np.stack([np.where(inside, row, 0.5) - 0.5, np.where(inside, col, 0.5) - 0.5])
    data = np.asarray(rgb, dtype=np.float64)
    planes = data[..., None] if data.ndim == 2 else data
    out = np.stack([map_coordinates(planes[..., c], coords, order=1, mode="nearest")
                    for c in range(planes.shape[-1])], axis=-1)
    out = np.where(inside[..., None], out, 0.0).astype(np.asarray(rgb).dtype)
    return out[..., 0] if data.ndim == 2 else out


def matched_image(image):
    """A matched camera's render on the photograph's pixels (module doc).

    Parameters
    ----------
    image : core.outputs.render.CameraImage
        A render job's picture [W/(sr m2)] and its view; a matched camera's view has its
        ``match`` record (the photograph's geometry and the Cycles lens).

    Returns
    -------
    core.outputs.render.CameraImage
        For a lens that needs resampling, the picture and its Illuminance pass [lx]
        resampled (bilinear, :func:`onto_photograph`) onto the photograph's pixels, 0 outside
        its image circle; ``image`` itself for other cameras or a lens whose pixels are the
        photograph's.
    """
    match = image.view.get("match")
    if not match:
        return image
    lens = CyclesLens.from_dict(match["cycles"])
    if not lens.resample:
        return image
    model = camera_model(image.view, lens.width, lens.height)
    aov = image.illuminance_pass
    return replace(image, rgb=onto_photograph(image.rgb, lens, model),
                   illuminance_pass=None if aov is None else onto_photograph(aov, lens, model))
