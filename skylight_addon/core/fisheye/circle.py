"""Finding the image circle of a fisheye picture from its lit pixels."""

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SkylightError
from ..photometry import relative_luminance
from ..optional import require


@dataclass
class Circle:
    """An image circle found in a picture [pixels] and how well it fits."""

    cx: float
    cy: float
    radius: float
    residual_px: float
    snapped: bool = False


def _otsu_log_level(y):
    """Threshold between the dark surround and the lit circle: Otsu's split of log luminance."""
    logs = np.log10(y[y > 0])
    hist, edges = np.histogram(logs, bins=256)
    centres = (edges[:-1] + edges[1:]) / 2
    w0 = np.cumsum(hist)
    w1 = w0[-1] - w0
    m0 = np.cumsum(hist * centres)
    mu0 = m0 / np.maximum(w0, 1)
    mu1 = (m0[-1] - m0) / np.maximum(w1, 1)
    between = w0 * w1 * (mu0 - mu1) ** 2
    return 10.0 ** centres[int(np.argmax(between[:-1]))]


def _fit_circle(x, y):
    """Least-squares (Kasa) circle through points: (cx, cy, r, rms residual)."""
    a = np.column_stack([x, y, np.ones_like(x)])
    rhs = -(x * x + y * y)
    (d, e, f), *_ = np.linalg.lstsq(a, rhs, rcond=None)
    cx, cy = -d / 2, -e / 2
    r = math.sqrt(max(cx * cx + cy * cy - f, 0.0))
    return cx, cy, r, float(np.sqrt(np.mean((np.hypot(x - cx, y - cy) - r) ** 2)))


def detect_circle(rgb, relative_threshold=1e-3):
    """Find the image circle of a fisheye picture from its lit pixels.

    The lit region: luminance above ``relative_threshold`` times the median of the lit pixels
    when the surround is black (renders, masked photographs), else above Otsu's split of the log
    luminance or four times the darkest 5 % (a photograph's dark, noisy surround); its largest
    connected part, holes filled. A least-squares circle is fitted to its boundary (points on the
    frame's edge left out); the area gives the radius where the circle lies wholly in the frame.
    Within 1.5 pixels of the circle inscribed in the frame, the inscribed circle is returned
    (``snapped``).

    Parameters
    ----------
    rgb : ndarray (H, W, 3)
        The picture, scene-linear [any unit of radiance].
    relative_threshold : float
        The lit level over the lit pixels' median, for a black surround [-].

    Returns
    -------
    Circle
        Centre (``cx``, ``cy``) [px from the left and top edges], ``radius`` [px], the fit's rms
        ``residual_px`` [px] and whether it was ``snapped`` to the inscribed circle.

    Raises
    ------
    SkylightError
        When no dark surround is found (not a circular fisheye), the lit region is not round, or
        the circle runs off the frame (the message gives the fitted circle to pass explicitly).

    References
    ----------
    .. [1] N. Otsu, "A threshold selection method from gray-level histograms", IEEE Trans. SMC 9
       (1979) 62-66.
    .. [2] I. Kasa, "A circle fitting procedure and its error analysis", IEEE Trans. Instrum. Meas.
       25 (1976) 8-14.

    Examples
    --------
    A disc of radius 24 px centred at (36, 44) px in an 80 x 80 black frame:

    >>> yy, xx = np.mgrid[0:80, 0:80] + 0.5
    >>> rgb = np.zeros((80, 80, 3))
    >>> rgb[np.hypot(xx - 36, yy - 44) <= 24] = 1.0
    >>> c = detect_circle(rgb)
    >>> print(f"{c.cx:.1f} {c.cy:.1f} {c.radius:.1f}")
    36.0 44.0 24.0
    """
    require("scipy", "Image circle detection")
    from scipy import ndimage  # optional wheel (core.optional)

    y = relative_luminance(rgb)
    height, width = y.shape
    region = _lit_region(y, relative_threshold)
    area = float(region.sum())
    edge = region & ~ndimage.binary_erosion(region)
    er, ec = np.nonzero(edge)
    inner = (er > 0) & (er < height - 1) & (ec > 0) & (ec < width - 1)
    if inner.sum() < 16:
        raise SkylightError("circle detection: the lit region has no boundary inside the frame; "
                            "give --centre and --radius")
    ex, ey = ec[inner] + 0.5, er[inner] + 0.5
    cx, cy, r_fit, residual = _fit_circle(ex, ey)
    if residual > max(2.0, 0.02 * r_fit):
        raise SkylightError(f"circle detection: the lit region is not round (boundary deviates "
                            f"{residual:.1f} px rms from a circle); not a circular fisheye, or "
                            "obstructions at the circle's edge? Give the circle with --centre "
                            "and --radius")
    off = (cx - r_fit < -1.5 or cy - r_fit < -1.5 or cx + r_fit > width + 1.5
           or cy + r_fit > height + 1.5)
    if off:
        raise SkylightError(f"circle detection: the image circle runs off the frame (cropped "
                            f"fisheye): fitted centre {cx:.1f},{cy:.1f} px, radius {r_fit:.1f} "
                            "px; if that is the lens's circle pass it as --centre X,Y --radius R")
    rows, cols = np.nonzero(region)
    cy_a, cx_a = rows.mean() + 0.5, cols.mean() + 0.5
    radius = math.sqrt(area / math.pi)
    circle = Circle(cx_a, cy_a, radius, residual)
    inscribed = min(width, height) / 2.0
    if (abs(cx_a - width / 2) < 1.5 and abs(cy_a - height / 2) < 1.5
            and abs(radius - inscribed) < 1.5):
        circle = Circle(width / 2.0, height / 2.0, inscribed, residual, snapped=True)
    return circle


def _lit_region(y, relative_threshold):
    """The lit region of a picture's relative luminance ``y`` (H, W) (``detect_circle``): its
    largest connected part over the level, holes filled, opened where it is large; refused
    when it fills the frame or is empty."""
    from scipy import ndimage  # optional wheel (core.optional), required by detect_circle

    height, width = y.shape
    lit = y > 0
    if not np.any(lit):
        raise SkylightError("circle detection: the picture is black; nothing to find; check "
                            "the file (its EXPOSURE=, or the merge that made it)")
    if (~lit).mean() > 0.05:
        level = relative_threshold * float(np.median(y[lit]))
    else:
        # a photograph: the surround is the darkest tenth (corners) plus noise and flare; the
        # lit circle starts well above it (Otsu's split when the surround is not that dark)
        level = min(4.0 * float(np.percentile(y, 5)), _otsu_log_level(y))
    mask = y > level
    labels, count = ndimage.label(mask)
    if count == 0:
        raise SkylightError("circle detection: no lit region found; give the image circle "
                            "(--centre X,Y and --radius R in pixels) or the lens calibration "
                            "(--lens)")
    sizes = ndimage.sum(mask, labels, index=np.arange(1, count + 1))
    region = ndimage.binary_fill_holes(labels == (int(np.argmax(sizes)) + 1))
    region = ndimage.binary_opening(region, iterations=2) if region.sum() > 400 else region
    area = float(region.sum())
    if area > 0.97 * width * height or area == 0:
        raise SkylightError("circle detection: no dark surround around an image circle (a "
                            "full-frame or cropped picture?); give --centre and --radius, or a "
                            "picture with the whole circle")
    return region
