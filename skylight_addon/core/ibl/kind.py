"""Is a fisheye picture a sky? The test ``import-hdr`` makes before extracting sun lamps.

A sky dome (or the sky seen through a window from the glazing) fills most of the field above
the horizon with bright luminance: its brightest region is a dome over the view, and the median
luminance there is a sizeable fraction of its brightest. An interior photographed from inside a
room has a few bright patches (windows) in a much darker surround; its bright pixels are not a
sky and must not become sun lamps.

The test, on the picture's pixels above the horizon (by their world directions), each weighted
by its solid angle (on a grid of at most about ``SAMPLES`` pixel centres): the picture is a sky
when the median luminance of that field is at least ``SKY_MEDIAN_RATIO`` of the luminance
exceeded by its brightest 5 % (which a clipped or extracted sun, far smaller, does not set).
Measured: 0.10 to 0.69 on gensky's clear, intermediate and overcast skies and on three real
all-sky photographs (the partly cloudy one with blue sky between bright clouds is the lowest),
0.017 to 0.020 on a real daylit room with a window. A room lit by lamps alone, with no dark
surround, can pass for a sky: ``import-hdr --kind interior`` says what the picture is.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from ..fisheye import solid_angle_density
from ..photometry import relative_luminance

KINDS = ("auto", "sky", "interior")
#: Pixel centres sampled for the test.
SAMPLES = 250_000
#: A sky's median luminance above the horizon is at least this fraction of its 95th
#: percentile (by solid angle) [-].
SKY_MEDIAN_RATIO = 0.05


@dataclass
class ViewKind:
    """What the test found: ``kind`` 'sky' or 'interior', why, and its figures."""

    kind: str
    reason: str
    figures: dict = field(default_factory=dict)


def _percentile(values, weights, fraction):
    """The value below which ``fraction`` of the total weight lies."""
    order = np.argsort(values)
    cumulative = np.cumsum(weights[order]) / weights.sum()
    return float(values[order][min(np.searchsorted(cumulative, fraction), values.size - 1)])


def classify_view(model, rgb):
    """Whether a fisheye picture is of the sky or of an interior (module docstring).

    The picture may be calibrated or relative: the test is the ratio of the solid-angle-weighted
    median luminance above the horizon to its 95th percentile.

    Parameters
    ----------
    model : FisheyeModel
        The picture's lens geometry.
    rgb : ndarray (H, W, 3)
        The picture, scene-linear.

    Returns
    -------
    ViewKind
        ``sky`` when the ratio is at least ``SKY_MEDIAN_RATIO``, else ``interior`` (also when no
        part of the field is above the horizon), with the reason and the figures.
    """
    h, w = model.height, model.width
    step = max(1, int(math.ceil(math.sqrt(h * w / SAMPLES))))
    rows = np.arange(step // 2, h, step)
    cols = np.arange(step // 2, w, step)
    a, b = np.meshgrid((cols + 0.5 - model.cx) / model.rx, (model.cy - rows - 0.5) / model.ry)
    directions, inside = model.directions_from_coords(a, b)
    weight = np.where(inside, solid_angle_density(model.projection, np.hypot(a, b)), 0.0)
    above = inside & (directions[..., 2] > 0) & (weight > 0)
    if not np.any(above):
        return ViewKind("interior", "no part of its field is above the horizon",
                        {"field_above_horizon": False})
    y = relative_luminance(rgb[rows[:, None], cols[None, :]])[above]
    median = _percentile(y, weight[above], 0.5)
    bright = _percentile(y, weight[above], 0.95)
    ratio = median / bright if bright > 0 else 0.0
    figures = {"median_to_95th_percentile": ratio, "sky_at_least": SKY_MEDIAN_RATIO,
               "samples": int(above.sum())}
    text = (f"the median luminance above the horizon is {100 * ratio:.1f} % of its 95th "
            f"percentile; a sky's is at least {100 * SKY_MEDIAN_RATIO:g} %")
    return ViewKind("sky" if ratio >= SKY_MEDIAN_RATIO else "interior", text, figures)
