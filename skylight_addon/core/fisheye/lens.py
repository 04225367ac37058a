"""Lens models from a lens calibration: OpenCV's fisheye (Kannala-Brandt) model.

References
----------
1. J. Kannala, S. S. Brandt, "A generic camera model and calibration method for conventional,
   wide-angle, and fish-eye lenses", IEEE PAMI 28 (2006) 1335-1340; OpenCV ``cv::fisheye``.
"""

import math
from pathlib import Path

from ..errors import SkylightError
from .model import FisheyeModel
from .projection import Projection


def model_from_kannala_brandt(width, height, fx, fy, cx, cy, distortion, fov_deg=180.0,
                              source="Kannala-Brandt calibration"):
    """The FisheyeModel of an OpenCV fisheye (Kannala-Brandt) calibration.

    OpenCV's model: a ray at polar angle theta lands at radius f * theta_d with
    theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8) [px], around the
    principal point (cx, cy) in OpenCV's pixel coordinates (pixel centres at integers, so
    skylight's centre is cx + 0.5). The image circle is the field ``fov_deg``; r/R is the
    polynomial scaled by theta_d at its edge.

    Parameters
    ----------
    width, height : int
        The calibrated picture's size [px].
    fx, fy : float
        Focal lengths [px] (the camera matrix K's diagonal).
    cx, cy : float
        Principal point [px, OpenCV's coordinates: the first pixel's centre at 0].
    distortion : sequence of 4 float
        k1, k2, k3, k4 (OpenCV's D) [-].
    fov_deg : float
        The full field of view across the image circle [deg].
    source : str
        The model's ``source``.

    Returns
    -------
    core.fisheye.FisheyeModel
        A polynomial projection and the circle of ``fov_deg``, looking up.

    Raises
    ------
    SkylightError
        For other than 4 distortion coefficients, or a polynomial not positive at the circle.

    References
    ----------
    .. [1] J. Kannala, S. S. Brandt, "A generic camera model and calibration method for
       conventional, wide-angle, and fish-eye lenses", IEEE PAMI 28 (2006) 1335-1340; OpenCV
       ``cv::fisheye``.

    Examples
    --------
    Without distortion the model is the equidistant lens r = f theta: with f = 500 px the
    180-degree circle has radius 500 pi / 2 = 785.398 px, and 45 degrees lies half-way out:

    >>> m = model_from_kannala_brandt(2000, 2000, 500.0, 500.0, 999.5, 999.5, (0, 0, 0, 0))
    >>> print(f"{m.rx:.3f} {m.cx:.1f} {float(m.projection.radius(math.pi / 4)):.6f}")
    785.398 1000.0 0.500000
    """
    k = [float(v) for v in distortion]
    if len(k) != 4:
        raise SkylightError(f"a Kannala-Brandt calibration has 4 coefficients, got {len(k)}; "
                            "give the D: line of OpenCV's fisheye calibration (k1 k2 k3 k4)")
    t = math.radians(fov_deg) / 2
    edge = t * (1 + k[0] * t ** 2 + k[1] * t ** 4 + k[2] * t ** 6 + k[3] * t ** 8)
    if not edge > 0:
        raise SkylightError("Kannala-Brandt polynomial is not positive at the circle's edge; "
                            "check the calibration's D: coefficients and the field of view (--fov)")
    coeffs = (1 / edge, 0.0, k[0] / edge, 0.0, k[1] / edge, 0.0, k[2] / edge, 0.0, k[3] / edge)
    return FisheyeModel(width, height, Projection("polynomial", coefficients=coeffs),
                        cx=float(cx) + 0.5, cy=float(cy) + 0.5, rx=float(fx) * edge,
                        ry=float(fy) * edge, source=source)


def read_kannala_brandt(path, fov_deg=180.0):
    """Read an OpenCV fisheye calibration text file as a FisheyeModel.

    The file holds ``image_size: W H``, ``K:`` the camera matrix's 3 rows and ``D:`` 4 values
    (:func:`model_from_kannala_brandt`).

    Parameters
    ----------
    path : str or pathlib.Path
        The calibration file.
    fov_deg : float
        The full field of view across the image circle [deg].

    Returns
    -------
    core.fisheye.FisheyeModel
        The calibration's model, its ``source`` naming the file.

    Raises
    ------
    SkylightError
        When the file cannot be read or is not such a calibration.

    References
    ----------
    .. [1] OpenCV, ``cv::fisheye::calibrate`` (K, D of the Kannala-Brandt model).
    """
    try:
        tokens = Path(path).read_text(encoding="utf-8").replace(":", " : ").split()
    except OSError as err:
        raise SkylightError(f"cannot read lens calibration {path}: {err.strerror}; check the "
                            "path given to --lens") from err
    try:
        i = tokens.index("image_size")
        width, height = int(tokens[i + 2]), int(tokens[i + 3])
        j = tokens.index("K")
        kmat = [float(v) for v in tokens[j + 2:j + 11]]
        d = tokens.index("D")
        dist = [float(v) for v in tokens[d + 2:d + 6]]
    except (ValueError, IndexError) as err:
        raise SkylightError(f"{path}: not an OpenCV fisheye calibration (image_size, K, "
                            "D)") from err
    return model_from_kannala_brandt(width, height, kmat[0], kmat[4], kmat[2], kmat[5], dist,
                                     fov_deg, source=f"Kannala-Brandt calibration {path}")
