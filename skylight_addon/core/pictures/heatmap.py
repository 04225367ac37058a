"""Plan-view heat maps of illuminance sensor grids in lux (``illuminance.png``) and of their
relative standard errors in percent (``illuminance_error.png``).

Each sensor is drawn as a cell at its (x, y) position seen from above (+y up the page, +x to the
right), coloured on the same scale family as the false-colour pictures, with its value printed in
the cell where the text fits, a colour legend, axes in metres and the grid's statistics. A
sensor without a value (NaN) is a grey cell marked n/a.
"""

import numpy as np
from PIL import Image, ImageDraw

from ..imageio.png import write_png
from ..provenance import as_provenance
from .draw import Scale, auto_range, font, format_value, scale_colours


def _cell_size_m(coords):
    """Typical spacing of sorted unique coordinates [m] (the sensor pitch), or None."""
    unique = np.unique(np.round(coords, 6))
    if unique.size < 2:
        return None
    return float(np.median(np.diff(unique)))


#: Colour of a cell without a value.
_NO_VALUE = (200, 200, 200)


def heatmap_image(points_m, illuminance_lux, title=None, log=None, value_range=None,
                  pixels_per_m=None, unit="lx", quantity="Illuminance", heading=None):
    """Draw sensors as a plan-view heat map.

    Parameters
    ----------
    points_m : array_like, shape (N, 3)
        Sensor positions [m] in world axes (+x east, +y north); z is ignored in plan view.
    illuminance_lux : array_like, shape (N,)
        The sensors' illuminance [lx].
    title : str or None
        A heading line (e.g. the sky and time).
    log : bool or None
        Log colour scale; None chooses log when the values span more than a factor of 10 (sun
        patches beside shade), linear otherwise.
    value_range : (float, float) or None
        Colour scale ends [lx]; from the data when None.
    pixels_per_m : float or None
        Drawing scale; chosen so the plan is about 640 px wide when None.
    unit, quantity : str
        What the values are, for the heading and the legend (an annual metric's name and %).
    heading : str or None
        The first line; the quantity and its statistics when None.

    Returns
    -------
    PIL.Image.Image
    """
    pts = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    lux = np.asarray(illuminance_lux, dtype=np.float64).reshape(-1)
    if pts.shape[0] != lux.shape[0] or lux.size == 0:
        raise ValueError("points and illuminance values must be non-empty and of equal length")
    plan = _Plan(pts, pixels_per_m)
    scale = heatmap_scale(lux, log, value_range)
    legend_w = 150
    width = plan.plan_w + 2 * _MARGIN + legend_w
    height = plan.plan_h + 2 * _MARGIN + 2 * _TEXT_PX
    canvas = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    face = font(_TEXT_PX)
    _draw_cells(draw, plan, lux, scale)
    _draw_axes(draw, plan, face, height)
    if heading is None:
        heading = _statistics_heading(lux, quantity, unit)
    draw.text((_MARGIN, 8), heading, fill=(0, 0, 0), font=face)
    if title:
        draw.text((_MARGIN, 8 + _TEXT_PX + 4), title, fill=(0, 0, 0), font=face)
    return _draw_legend(canvas, plan, scale, unit, face)


#: Margin around the plan and height of the text [px].
_MARGIN = 60
_TEXT_PX = 14


class _Plan:
    """Where the sensors ``pts`` (N, 3) [m] go on the page: the cell pitch ``dx``, ``dy`` [m],
    the scale [px/m] (the plan about 640 px wide unless given), the plan's size [px]."""

    def __init__(self, pts, pixels_per_m):
        self.pts = pts
        x, y = pts[:, 0], pts[:, 1]
        self.x, self.y = x, y
        self.dx = _cell_size_m(x) or _cell_size_m(y) or 0.5
        self.dy = _cell_size_m(y) or self.dx
        span_x = float(x.max() - x.min()) + self.dx
        span_y = float(y.max() - y.min()) + self.dy
        if pixels_per_m is None:
            pixels_per_m = 640.0 / max(span_x, span_y)
        self.ppm = pixels_per_m
        self.plan_w = int(round(span_x * pixels_per_m))
        self.plan_h = int(round(span_y * pixels_per_m))
        self.x_left, self.y_top = float(x.min()) - self.dx / 2, float(y.max()) + self.dy / 2

    def to_px(self, xm, ym):
        """The page position [px] of a plan position [m]."""
        return (_MARGIN + (xm - self.x_left) * self.ppm,
                _MARGIN + 2 * _TEXT_PX + (self.y_top - ym) * self.ppm)


def _draw_cells(draw, plan, lux, scale):
    """A cell per sensor in its value's colour (grey without one), its value printed where the
    text fits."""
    small = font(max(9, int(min(plan.dx, plan.dy) * plan.ppm / 5.5)))
    colours = scale_colours(scale.position(lux))
    colours[~np.isfinite(lux)] = _NO_VALUE
    cell_w, cell_h = plan.dx * plan.ppm, plan.dy * plan.ppm
    for (xi, yi), colour, value in zip(plan.pts[:, :2], colours, lux):
        cx, cy = plan.to_px(xi, yi)
        box = [cx - cell_w / 2, cy - cell_h / 2, cx + cell_w / 2 - 1, cy + cell_h / 2 - 1]
        draw.rectangle(box, fill=tuple(int(c) for c in colour), outline=(255, 255, 255))
        label = format_value(value)
        text_w = draw.textlength(label, font=small)
        if text_w < cell_w - 4 and small.size < cell_h - 4:
            shade = 0 if colour.astype(float) @ [0.299, 0.587, 0.114] > 110 else 255
            draw.text((cx - text_w / 2, cy - small.size / 2), label, fill=(shade,) * 3, font=small)


def _draw_axes(draw, plan, face, height):
    """Axes in metres along the bottom and the left, and what they are."""
    x, y, dx, dy = plan.x, plan.y, plan.dx, plan.dy
    for xm in np.unique(np.round(x, 3)):
        px, py = plan.to_px(xm, y.min() - dy / 2)
        draw.text((px - 12, py + 4), f"{xm:g}", fill=(0, 0, 0), font=face)
    for ym in np.unique(np.round(y, 3)):
        px, py = plan.to_px(x.min() - dx / 2, ym)
        draw.text((px - 44, py - _TEXT_PX / 2), f"{ym:g}", fill=(0, 0, 0), font=face)
    draw.text((_MARGIN, height - _TEXT_PX - 6),
              "x [m] (east) ->    y [m] (north) ^   plan view from above",
              fill=(0, 0, 0), font=face)


def _statistics_heading(lux, quantity, unit):
    """The quantity and unit, with the known values' min, mean, max and uniformity U0."""
    heading = f"{quantity} [{unit}]"
    values = lux[np.isfinite(lux)]
    if values.size and values.mean() > 0:
        heading += (f"  min {format_value(values.min())}  mean {format_value(values.mean())}"
                    f"  max {format_value(values.max())}"
                    f"  U0 {values.min() / values.mean():.2f}")
    return heading


def _draw_legend(canvas, plan, scale, unit, face):
    """A vertical colour bar with labelled values (1-2-5 steps on a log scale, six on a linear
    one) right of the plan, the canvas made taller where the bar needs it; returns the canvas."""
    bar_x = _MARGIN * 2 + plan.plan_w - 20
    bar_top = _MARGIN + 2 * _TEXT_PX
    bar_bottom = bar_top + max(plan.plan_h, 200)
    if bar_bottom + _MARGIN > canvas.height:
        taller = Image.new("RGB", (canvas.width, bar_bottom + _MARGIN), (255, 255, 255))
        taller.paste(canvas, (0, 0))
        canvas = taller
    draw = ImageDraw.Draw(canvas)
    n_rows = bar_bottom - bar_top
    ramp = scale_colours(np.linspace(1.0, 0.0, n_rows))
    for row, colour in enumerate(ramp):
        draw.line([(bar_x, bar_top + row), (bar_x + 24, bar_top + row)],
                  fill=tuple(int(c) for c in colour))
    draw.rectangle([bar_x, bar_top, bar_x + 24, bar_bottom], outline=(0, 0, 0))
    if scale.log:
        decades = range(int(np.floor(np.log10(scale.low))), int(np.ceil(np.log10(scale.high))) + 1)
        ticks = [m * 10.0 ** d for d in decades for m in (1, 2, 5)
                 if scale.low * (1 - 1e-9) <= m * 10.0 ** d <= scale.high * (1 + 1e-9)]
        positions = [float(scale.position(v)) for v in ticks]
    else:
        positions = list(np.linspace(0.0, 1.0, 6))
    for t in positions:
        yy = bar_bottom - t * n_rows
        draw.line([(bar_x + 24, yy), (bar_x + 30, yy)], fill=(0, 0, 0))
        draw.text((bar_x + 34, yy - _TEXT_PX / 2), format_value(scale.value(t)), fill=(0, 0, 0),
                  font=face)
    draw.text((bar_x, bar_top - _TEXT_PX - 4), unit, fill=(0, 0, 0), font=face)
    return canvas


def heatmap_scale(values, log=None, value_range=None):
    """The colour scale a heat map of ``values`` uses (``core.pictures.draw.Scale``).

    Parameters
    ----------
    values : array
        The sensors' values (non-finite ones ignored).
    log : bool or None
        Log scale; None chooses log when the positive values span more than a factor of 10.
    value_range : (float, float) or None
        The scale's ends [the values' unit]; ``auto_range`` of the values when None.

    Returns
    -------
    Scale
        Log or linear, on the range.

    Raises
    ------
    SkylightError
        For a range that cannot be a colour scale.

    Examples
    --------
    Values spanning more than a factor of 10 get a log scale:

    >>> heatmap_scale([20.0, 150.0, 900.0]).log, heatmap_scale([200.0, 400.0]).log
    (True, False)
    """
    values = np.asarray(values, dtype=np.float64).reshape(-1)
    if log is None:
        positive = values[np.isfinite(values) & (values > 0)]
        log = bool(positive.size > 0 and positive.max() > 10 * positive.min())
    if value_range is None:
        value_range = auto_range(values, log)
    return Scale(*value_range, log=log)


def write_heatmap(path, points_m, illuminance_lux, title=None, log=None, value_range=None,
                  overwrite=False, provenance=None, metadata=None, unit="lx",
                  quantity="Illuminance"):
    """Write `heatmap_image` as a PNG, atomically.

    ``provenance`` (a ``core.provenance.Provenance``: sky, site, time, samples ...) goes into its
    text chunks (``core.imageio.png``). ``metadata`` (a dict) is the earlier release's spelling of
    the record, accepted for one release.

    Parameters
    ----------
    path : str or path-like
        The PNG.
    points_m : array_like (N, 3)
        Sensor positions [m] (plan view: z ignored).
    illuminance_lux : array_like (N,)
        The sensors' values [lx, or ``unit``].
    title : str or None
        A heading line.
    log : bool or None
        Log colour scale; None chooses (`heatmap_scale`).
    value_range : (float, float) or None
        Colour scale ends [``unit``]; from the data when None.
    overwrite : bool
        Allow replacing an existing file.
    provenance : core.provenance.Provenance or None
        How the picture was made.
    metadata : dict or None
        The earlier release's spelling of ``provenance``.
    unit : str
        The values' unit, for the legend.
    quantity : str
        What the values are, for the heading.

    Returns
    -------
    str or path-like
        ``path``.

    Raises
    ------
    SkylightError
        For a range that cannot be a colour scale, or a file that exists (without ``overwrite``)
        or cannot be written.
    """
    picture = heatmap_image(points_m, illuminance_lux, title=title, log=log, value_range=value_range,
                            unit=unit, quantity=quantity)
    record = as_provenance(provenance if metadata is None else metadata, "write_heatmap")
    return write_png(path, picture, record, overwrite=overwrite)


def write_error_heatmap(path, points_m, relative_error, title=None, overwrite=False,
                        provenance=None):
    """Write the plan of each sensor's relative standard error as a PNG.

    Drawn in percent on a linear scale from 0, with `write_heatmap`'s record and atomic write.

    Parameters
    ----------
    path : str or path-like
        The PNG.
    points_m : array_like (N, 3)
        Sensor positions [m].
    relative_error : array_like (N,)
        Each sensor's relative standard error [-]; NaN where unknown (fewer than 2 batches).
    title : str or None
        A heading line.
    overwrite : bool
        Allow replacing an existing file.
    provenance : core.provenance.Provenance or None
        How the picture was made.

    Returns
    -------
    str or path-like
        ``path``.

    Raises
    ------
    SkylightError
        For a file that exists (without ``overwrite``) or cannot be written.
    """
    percent = 100.0 * np.asarray(relative_error, dtype=np.float64).reshape(-1)
    known = percent[np.isfinite(percent)]
    heading = "Relative standard error [%]"
    if known.size:
        heading += f"  median {format_value(np.median(known))}  max {format_value(known.max())}"
    if known.size < percent.size:
        heading += f"  ({percent.size - known.size} unknown: fewer than 2 batches)"
    picture = heatmap_image(points_m, percent, title=title, log=False, unit="%", heading=heading)
    return write_png(path, picture, as_provenance(provenance, "write_error_heatmap"),
                     overwrite=overwrite)
