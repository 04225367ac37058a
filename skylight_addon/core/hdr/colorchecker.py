"""ND filter colour shift: a 3 x 3 correction from a ColorChecker photographed under the same light.

The seed paper (section 2.1) found that the neutral density filter shifts colours, most in the
blue channel, and corrected it with a linear transformation from the measured colour space to the
standard one, computed from a Macbeth chart photographed under the prevailing light. Here the 24
patch values of the chart as merged through the filter (given directly, or sampled from the
picture with the chart's four corners) are fitted by least squares to the chart's reference
values from colour-science (``colour.CCS_COLOURCHECKERS``: xyY under the chart's illuminant,
converted to linear Rec.709 / D65 with Bradford adaptation). The reference is first scaled to the
measured neutral patches' mean luminance, so the correction changes colour, not level (absolute
level is the calibration's job).

Patch order is the chart's: 1 dark skin ... 6 bluish green (top row), ..., 19 white ... 24 black
(bottom row). Corners are (x, y) picture positions [px] of the grid's outer corners: top-left
(at patch 1), top-right (patch 6), bottom-right (patch 24), bottom-left (patch 19).

References
----------
1. McCamy, C. S., Marcus, H., Davidson, J. G. (1976). A color-rendition chart. J. Applied
   Photographic Engineering 2(3), 95-99.
2. colour-science 0.4: ``colour.CCS_COLOURCHECKERS``, ``colour.XYZ_to_RGB``.
"""

import json
from pathlib import Path

import numpy as np

from ..constants import LUMINANCE_WEIGHTS
from ..errors import SkylightError
from ..optional import require

DEFAULT_CHART = "ColorChecker24 - After November 2014"
NEUTRAL_PATCHES = slice(18, 23)  # white .. neutral 3.5 (black excluded: noisy)


def reference_rgb(chart=DEFAULT_CHART):
    """The chart's 24 reference patches as linear Rec.709 (D65) RGB [-].

    From colour-science's ``CCS_COLOURCHECKERS`` xyY, adapted from the chart's illuminant to D65
    by Bradford.

    Parameters
    ----------
    chart : str
        The chart's name in ``colour.CCS_COLOURCHECKERS``.

    Returns
    -------
    ndarray (24, 3)
        Chart order; the white patch's Y is the chart's published 0.88.

    Raises
    ------
    SkylightError
        For an unknown chart, or without colour-science.

    References
    ----------
    .. [1] C. S. McCamy, H. Marcus, J. G. Davidson, J. Applied Photographic Engineering 2(3),
       95-99, 1976; X-Rite's post-November-2014 values, as colour-science carries them.

    Examples
    --------
    The white patch (19) keeps the chart's Y = 0.88 in Rec.709:

    >>> from skylight_addon.core.photometry import relative_luminance
    >>> round(float(relative_luminance(reference_rgb()[18])), 3)
    0.88
    """
    colour = require("colour", "ND colour correction from a ColorChecker")

    if chart not in colour.CCS_COLOURCHECKERS:
        raise SkylightError(f"unknown colour chart {chart!r}; known: "
                            f"{', '.join(sorted(colour.CCS_COLOURCHECKERS))}")
    data = colour.CCS_COLOURCHECKERS[chart]
    xyy = np.array(list(data.data.values()))
    xyz = colour.xyY_to_XYZ(xyy)
    return np.asarray(colour.XYZ_to_RGB(xyz, "sRGB", illuminant=data.illuminant,
                                        chromatic_adaptation_transform="Bradford",
                                        apply_cctf_encoding=False), dtype=np.float64)


def _homography(src, dst):
    """3 x 3 projective map taking the four ``src`` points to ``dst`` (direct linear transform)."""
    rows = []
    for (u, v), (x, y) in zip(src, dst):
        rows.append([u, v, 1, 0, 0, 0, -x * u, -x * v, -x])
        rows.append([0, 0, 0, u, v, 1, -y * u, -y * v, -y])
    _, _, vt = np.linalg.svd(np.asarray(rows, dtype=np.float64))
    return vt[-1].reshape(3, 3) / vt[-1, -1]


def patch_centres(corners):
    """Picture positions of the 24 patch centres, from the grid's corners.

    Parameters
    ----------
    corners : array_like (4, 2)
        (x, y) [px] of the grid's outer corners: top-left (at patch 1), top-right (patch 6),
        bottom-right (patch 24), bottom-left (patch 19).

    Returns
    -------
    ndarray (24, 2)
        (x, y) [px], chart order, through the projective map of the corners.

    Examples
    --------
    >>> centres = patch_centres([(0, 0), (60, 0), (60, 40), (0, 40)])
    >>> [round(float(v), 6) for v in centres[0]], [round(float(v), 6) for v in centres[23]]
    ([5.0, 5.0], [55.0, 35.0])
    """
    corners = np.asarray(corners, dtype=np.float64).reshape(4, 2)
    hmat = _homography([(0, 0), (6, 0), (6, 4), (0, 4)], corners)
    u, v = np.meshgrid(np.arange(6) + 0.5, np.arange(4) + 0.5)
    p = hmat @ np.stack([u.ravel(), v.ravel(), np.ones(24)])
    return (p[:2] / p[2]).T


def sample_patches(rgb, corners, fraction=0.4):
    """Median RGB of each patch's central square.

    Parameters
    ----------
    rgb : array_like (H, W, 3)
        The picture of the chart, linear.
    corners : array_like (4, 2)
        The grid's outer corners [px] (`patch_centres`).
    fraction : float
        The square's side as a share of the patch pitch [-].

    Returns
    -------
    ndarray (24, 3)
        Chart order.

    Raises
    ------
    SkylightError
        For a patch outside the picture.
    """
    rgb = np.asarray(rgb)
    h, w = rgb.shape[:2]
    centres = patch_centres(corners)
    c = np.asarray(corners, dtype=np.float64).reshape(4, 2)
    pitch = 0.25 * (np.linalg.norm(c[1] - c[0]) / 6 + np.linalg.norm(c[2] - c[3]) / 6
                    + np.linalg.norm(c[3] - c[0]) / 4 + np.linalg.norm(c[2] - c[1]) / 4)
    half = max(1, int(round(0.5 * fraction * pitch)))
    out = np.empty((24, 3))
    for i, (x, y) in enumerate(centres):
        x0, y0 = int(round(x)) - half, int(round(y)) - half
        if x0 < 0 or y0 < 0 or x0 + 2 * half > w or y0 + 2 * half > h:
            raise SkylightError(f"colour chart patch {i + 1} at ({x:.0f}, {y:.0f}) lies outside the "
                                f"{w}x{h} picture; check the corner positions")
        out[i] = np.median(rgb[y0:y0 + 2 * half, x0:x0 + 2 * half].reshape(-1, 3), axis=0)
    return out


def fit_correction(measured, chart=DEFAULT_CHART):
    """The 3 x 3 matrix M with corrected = M @ measured, fitted to the chart's reference.

    Least squares, after the reference is scaled to the measured neutral patches' mean
    luminance (module docstring).

    Parameters
    ----------
    measured : array_like, shape (24, 3)
        Linear RGB of the patches as photographed (through the filter), chart order.
    chart : str
        The chart's name in ``colour.CCS_COLOURCHECKERS``.

    Returns
    -------
    matrix : ndarray (3, 3)
        M.
    rms : float
        Residual RMS relative to the scaled reference white [-].

    Raises
    ------
    SkylightError
        For values that are not 24 finite RGB triples, black neutral patches, an unknown chart,
        or no colour-science.

    References
    ----------
    .. [1] C. S. McCamy, H. Marcus, J. G. Davidson, "A color-rendition chart", J. Applied
       Photographic Engineering 2(3), 95-99, 1976.

    Examples
    --------
    The reference itself needs no correction:

    >>> import numpy as np
    >>> matrix, rms = fit_correction(reference_rgb())
    >>> bool(np.allclose(matrix, np.eye(3))), rms < 1e-12
    (True, True)
    """
    meas = np.asarray(measured, dtype=np.float64)
    if meas.shape != (24, 3) or not np.all(np.isfinite(meas)):
        raise SkylightError(f"a ColorChecker correction needs 24 finite RGB patch values, got shape "
                            f"{meas.shape}")
    ref = reference_rgb(chart)
    y = np.asarray(LUMINANCE_WEIGHTS)
    level = (meas[NEUTRAL_PATCHES] @ y).mean()
    if not level > 0:
        raise SkylightError("the chart's neutral patches are black; measure the chart again")
    ref = ref * (level / (ref[NEUTRAL_PATCHES] @ y).mean())
    mt, *_ = np.linalg.lstsq(meas, ref, rcond=None)
    matrix = mt.T
    rms = float(np.sqrt(np.mean((meas @ mt - ref) ** 2)) / (ref[18] @ y))
    return matrix, rms


def read_patches(path):
    """Read 24 patch RGB values from a CSV or JSON file.

    Parameters
    ----------
    path : str or path-like
        CSV (``r,g,b`` per line, the last three cells, optional header) or JSON (a list, or
        ``{"patches": [...]}``).

    Returns
    -------
    ndarray (24, 3)
        Chart order.

    Raises
    ------
    SkylightError
        For a missing file, text that does not parse, or not 24 x 3 values.
    """
    path = Path(path)
    if not path.is_file():
        raise SkylightError(f"patch file {path} not found; check the path")
    text = path.read_text(encoding="utf-8", errors="replace")
    try:
        if path.suffix.lower() == ".json":
            data = json.loads(text)
            values = np.asarray(data["patches"] if isinstance(data, dict) else data, dtype=np.float64)
        else:
            rows = [ln.replace(";", ",").split(",") for ln in text.splitlines() if ln.strip()]
            if rows and not rows[0][0].strip().lstrip("-").replace(".", "", 1).isdigit():
                rows = rows[1:]
            values = np.asarray([[float(v) for v in r[-3:]] for r in rows], dtype=np.float64)
    except (ValueError, KeyError, TypeError, json.JSONDecodeError) as err:
        raise SkylightError(f"{path}: expected 24 lines of r,g,b patch values ({err})") from err
    if values.shape != (24, 3):
        raise SkylightError(f"{path}: expected 24 patches of 3 values, got shape {values.shape}")
    return values


def apply_matrix(rgb, matrix, rows=256):
    """Apply a 3 x 3 colour matrix to a picture in place, a block of rows at a time.

    Parameters
    ----------
    rgb : ndarray (H, W, 3)
        The picture; overwritten with rgb @ matrix.T.
    matrix : array_like (3, 3)
        M (`fit_correction`).
    rows : int
        Rows per block (the float32 temporary's size).

    Returns
    -------
    ndarray
        ``rgb``.
    """
    mt = np.asarray(matrix, dtype=np.float32).T
    for r0 in range(0, rgb.shape[0], rows):
        block = rgb[r0:r0 + rows]
        block[...] = block @ mt
    return rgb
