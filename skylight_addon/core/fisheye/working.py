"""The picture an import (or a calibration) works on: the image circle cut out, and reduced.

A full-frame camera's circular fisheye fills a third of its 21 Mpixel frame with black, and its
circle (some 3600 pixels across 186 degrees, 19 pixels a degree) resolves far more than the
world texture keeps (2048 texels around 360 degrees, 5.7 a degree). The import therefore first
cuts out the circle's bounding box, then averages blocks of ``factor`` x ``factor`` pixels, the
largest whole factor that leaves at least ``OVERSAMPLE`` working pixels per texel across the
field of view and ``MIN_DIAMETER_PX`` across the circle (so a picture of up to twice that is
only cut out). A block's value is the mean of its pixels that reach into the circle (the solid
angle varies by a fraction of a per mille across a block: the block keeps the flux);
the saturation mask of a merge is reduced with it (a block with a clipped pixel is clipped).
The exact per-pixel solid angles are then computed for the working picture, whose lens model is
the picture's, scaled and shifted. A merge calibrated to a meter's illuminance integrates a
large picture's Eq. 1 on such a working picture too (``calibration_factor``): its illuminance
is the full picture's within 1e-4 (tests/test_import_kind.py).
"""

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import SkylightError

#: Working pixels per texel across the field of view, at least.
OVERSAMPLE = 1.5
#: Pictures whose circle is at most twice this many pixels across are not reduced.
MIN_DIAMETER_PX = 1024
#: Picture rows reduced at a time (in whole blocks).
ROWS = 256


@dataclass(frozen=True)
class Working:
    """How the working picture was cut and reduced: ``box`` (x0, y0, x1, y1) [px] of the
    picture, ``factor`` [-]."""

    box: tuple
    factor: int

    def as_dict(self):
        return {"box_px": list(self.box), "factor": self.factor,
                "note": "worked on the image circle's box, reduced by the factor"}


def reduction_factor(model, texture_width):
    """The largest whole reduction keeping OVERSAMPLE working pixels per texel (module doc).

    Parameters
    ----------
    model : core.fisheye.FisheyeModel
        The picture's geometry.
    texture_width : int
        The world texture's width [texels across 360 degrees].

    Returns
    -------
    int
        The factor [-], at least 1, leaving at least ``MIN_DIAMETER_PX`` across the circle.

    Examples
    --------
    A 3600 px circle of 180 degrees for a 2048-texel texture: 1024 texels across the field,
    floor(3600 / (1.5 x 1024)) = 2, and floor(3600 / 1024) = 3 keeps the circle wide enough:

    >>> from skylight_addon.core.fisheye import FisheyeModel
    >>> reduction_factor(FisheyeModel(4000, 3000, rx=1800, ry=1800), 2048)
    2
    """
    diameter = 2.0 * max(model.rx, model.ry)
    texels = texture_width * model.projection.fov_deg / 360.0
    return max(1, min(int(math.floor(diameter / (OVERSAMPLE * texels))),
                      int(math.floor(diameter / MIN_DIAMETER_PX))))


def calibration_factor(model):
    """The reduction for integrating a picture's illuminance: its circle to at most 2048 px across.

    At most ``2 * MIN_DIAMETER_PX`` pixels across; 1 for a picture of up to that, which is only
    cut out.

    Parameters
    ----------
    model : core.fisheye.FisheyeModel
        The picture's geometry.

    Returns
    -------
    int
        The factor [-], ceil(diameter / (2 MIN_DIAMETER_PX)).

    Examples
    --------
    >>> from skylight_addon.core.fisheye import FisheyeModel
    >>> calibration_factor(FisheyeModel(4000, 3000, rx=1800, ry=1800))   # ceil(3600 / 2048)
    2
    """
    return max(1, int(math.ceil(2.0 * max(model.rx, model.ry) / (2 * MIN_DIAMETER_PX))))


def circle_box(model):
    """The image circle's bounding box (x0, y0, x1, y1) in whole pixels, within the picture.

    Parameters
    ----------
    model : core.fisheye.FisheyeModel
        The picture's geometry.

    Returns
    -------
    tuple of 4 int
        Columns x0 to x1 and rows y0 to y1 (ends excluded) [px], at least 2 pixels each way.

    Raises
    ------
    SkylightError
        When the circle does not reach into the picture.

    Examples
    --------
    >>> from skylight_addon.core.fisheye import FisheyeModel
    >>> circle_box(FisheyeModel(4000, 3000, cx=2000, cy=1500, rx=1400, ry=1400))
    (600, 100, 3400, 2900)
    """
    if not (model.cx + model.rx > 0 and model.cx - model.rx < model.width
            and model.cy + model.ry > 0 and model.cy - model.ry < model.height):
        raise SkylightError(f"the image circle (centre {model.cx:g},{model.cy:g}, radius "
                            f"{model.rx:g} px) lies outside the {model.width} x {model.height} "
                            "picture; check --centre and --radius (leave them out to detect "
                            "the circle)")
    x0 = max(0, int(math.floor(model.cx - model.rx)))
    y0 = max(0, int(math.floor(model.cy - model.ry)))
    x1 = min(model.width, int(math.ceil(model.cx + model.rx)))
    y1 = min(model.height, int(math.ceil(model.cy + model.ry)))
    return x0, y0, max(x0 + 2, x1), max(y0 + 2, y1)


def _block_sums(values, f):
    """Sums over the f x f blocks of ``values`` (rows and columns multiples of f), by f^2
    strided slices (faster than a reduction over small axes)."""
    total = values[0::f, 0::f].copy()
    for i in range(f):
        for j in range(f):
            if i or j:
                total += values[i::f, j::f]
    return total


def working_picture(rgb, model, texture_width, saturation=None, factor=None):
    """(rgb, model, saturation, Working) of the working picture (module doc).

    Parameters
    ----------
    rgb : ndarray (H, W, 3)
        The picture [W/(sr m2)].
    model : core.fisheye.FisheyeModel
        Its lens geometry.
    texture_width : int
        The world texture's width [texels].
    saturation : ndarray bool (H, W), optional
        The merge's saturation mask.
    factor : int, optional
        The reduction (default :func:`reduction_factor`); 1 cuts the circle out only.

    Returns
    -------
    rgb : ndarray float32 (h, w, 3)
        The working picture [W/(sr m2)]: each block's mean over its pixels reaching into the
        circle.
    model : core.fisheye.FisheyeModel
        Its geometry: the picture's, shifted to the box and scaled by 1 / factor.
    saturation : ndarray bool (h, w) or None
        The reduced mask (a block with a clipped pixel is clipped); None without a mask.
    working : Working
        The box and factor.

    Raises
    ------
    SkylightError
        When the circle does not reach into the picture (:func:`circle_box`).

    Examples
    --------
    A circle of radius 12 px centred at (20, 15) px, halved: the box is 24 px square, the
    working circle has radius 6 px in a 12 x 12 picture:

    >>> from skylight_addon.core.fisheye import FisheyeModel
    >>> model = FisheyeModel(40, 30, cx=20, cy=15, rx=12, ry=12)
    >>> rgb, small, _, how = working_picture(np.ones((30, 40, 3)), model, 64, factor=2)
    >>> rgb.shape, (small.cx, small.cy, small.rx), how.box
    ((12, 12, 3), (6.0, 6.0, 6.0), (8, 3, 32, 27))
    """
    f = reduction_factor(model, texture_width) if factor is None else max(1, int(factor))
    x0, y0, x1, y1 = circle_box(model)
    wb, hb = -(-(x1 - x0) // f), -(-(y1 - y0) // f)
    out = np.zeros((hb, wb, 3), dtype=np.float32)
    sat = np.zeros((hb, wb), dtype=bool) if saturation is not None else None
    cols = np.arange(x0, x0 + wb * f)
    a = (cols + 0.5 - model.cx) / model.rx
    valid_cols = cols < x1
    step = max(f, ROWS // f * f)
    for r0 in range(y0, y0 + hb * f, step):
        r1 = min(r0 + step, y0 + hb * f)
        rows = np.arange(r0, r1)
        b = (model.cy - rows - 0.5) / model.ry
        # the pixels that reach into the circle (centre within half a diagonal of it); all of
        # them when the picture is only cut out
        reach = 1.0 + (0.0 if f == 1 else 0.71 / min(model.rx, model.ry))
        inside = ((a[None, :] ** 2 + b[:, None] ** 2 <= reach * reach) | (f == 1)) & \
            valid_cols[None, :] & (rows < y1)[:, None]
        block = np.zeros((r1 - r0, wb * f, 3), dtype=np.float32)
        have_r, have_c = min(r1, y1) - r0, x1 - x0
        if have_r > 0:
            block[:have_r, :have_c] = rgb[r0:r0 + have_r, x0:x1]
        block *= inside[..., None]
        nb = (r1 - r0) // f
        total = _block_sums(block, f)
        count = _block_sums(inside.astype(np.float32), f)
        o0 = (r0 - y0) // f
        out[o0:o0 + nb] = np.where(count[..., None] > 0,
                                   total / np.maximum(count, 1)[..., None], 0.0)
        if sat is not None:
            clipped = np.zeros((r1 - r0, wb * f), dtype=bool)
            if have_r > 0:
                clipped[:have_r, :have_c] = saturation[r0:r0 + have_r, x0:x1]
            sat[o0:o0 + nb] = clipped.reshape(nb, f, wb, f).any(axis=(1, 3))
    reduced = replace(model, width=wb, height=hb, cx=(model.cx - x0) / f,
                      cy=(model.cy - y0) / f, rx=model.rx / f, ry=model.ry / f)
    return out, reduced, sat, Working((x0, y0, x1, y1), f)
