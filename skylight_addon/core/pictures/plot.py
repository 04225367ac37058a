"""Plots drawn into PIL pictures: axes with linear or log scales, ticks, curves and legends,
and pictures tiled on one canvas, for the figures the validations and ``skylight compare``
write."""

import math

import numpy as np
from PIL import Image, ImageDraw

from .draw import font, format_value


class Axes:
    """A plot box in a PIL drawing: linear or log axes, grid, ticks and labels.

    Parameters
    ----------
    draw : PIL.ImageDraw.ImageDraw
    box : (x0, y0, x1, y1)
        The plot area in the picture [px].
    xlim, ylim : (float, float)
        The axes' ends [units of the data].
    xlog, ylog : bool
        Logarithmic axes.
    """

    def __init__(self, draw, box, xlim, ylim, xlog=False, ylog=False):
        self.draw, self.box = draw, box
        self.xlim, self.ylim, self.xlog, self.ylog = xlim, ylim, xlog, ylog

    @staticmethod
    def _t(v, lim, log):
        v = np.asarray(v, dtype=np.float64)
        if log:
            return (np.log10(v) - math.log10(lim[0])) / (math.log10(lim[1]) - math.log10(lim[0]))
        return (v - lim[0]) / (lim[1] - lim[0])

    def xy(self, x, y):
        """Picture positions [px] of data points (x, y)."""
        x0, y0, x1, y1 = self.box
        return (x0 + self._t(x, self.xlim, self.xlog) * (x1 - x0),
                y1 - self._t(y, self.ylim, self.ylog) * (y1 - y0))

    def frame(self, xlabel, ylabel):
        """The box, its grid, ticks with their values and the two axis labels."""
        face = font(13)
        x0, y0, x1, y1 = self.box
        for v in ticks(self.xlim, self.xlog):
            px = float(self.xy(v, self.ylim[0])[0])
            self.draw.line([(px, y0), (px, y1)], fill=(225, 225, 225))
            self.draw.line([(px, y1), (px, y1 + 5)], fill=(0, 0, 0))
            self.draw.text((px - 14, y1 + 8), tick_label(v, self.xlog), fill=(0, 0, 0),
                           font=face)
        for v in ticks(self.ylim, self.ylog):
            py = float(self.xy(self.xlim[0], v)[1])
            self.draw.line([(x0, py), (x1, py)], fill=(225, 225, 225))
            self.draw.line([(x0 - 5, py), (x0, py)], fill=(0, 0, 0))
            self.draw.text((x0 - 58, py - 7), tick_label(v, self.ylog), fill=(0, 0, 0),
                           font=face)
        self.draw.rectangle(self.box, outline=(0, 0, 0))
        self.draw.text(((x0 + x1) / 2 - 4 * len(xlabel), y1 + 28), xlabel, fill=(0, 0, 0),
                       font=face)
        self.draw.text((x0 - 58, y0 - 24), ylabel, fill=(0, 0, 0), font=face)

    def points(self, x, y, colour, radius=3.5, marker="o"):
        """Markers at the points: circles ("o") or filled squares."""
        for px, py in zip(*self.xy(x, y)):
            box = [px - radius, py - radius, px + radius, py + radius]
            if marker == "o":
                self.draw.ellipse(box, outline=colour, width=2)
            else:
                self.draw.rectangle(box, fill=colour)

    def line(self, x, y, colour, width=1):
        """A polyline through the points."""
        px, py = self.xy(x, y)
        self.draw.line([(float(a), float(b)) for a, b in zip(px, py)], fill=colour, width=width)

    def legend(self, row, label, colour, above=False):
        """Legend entry number ``row``: a swatch and its label, inside the box's top left
        corner (or above the box)."""
        x0 = self.box[0] + (160 if above else 12)
        y0 = self.box[1] - 64 + 20 * row if above else self.box[1] + 8 + 20 * row
        self.draw.rectangle([x0, y0 + 3, x0 + 10, y0 + 13], fill=colour)
        self.draw.text((x0 + 16, y0), label, fill=(0, 0, 0), font=font(15))


def tick_label(value, log):
    """A tick's text: a photometric value on log axes, the plain number on linear ones.

    Parameters
    ----------
    value : float
        The tick's value.
    log : bool
        A log axis (``format_value``) or a linear one (``%g``).

    Returns
    -------
    str
        The text.
    """
    return format_value(value) if log else f"{value:g}"


def ticks(lim, log):
    """Tick values inside an axis' limits.

    1-2-5 per decade on log axes (decades only when more than 9 would show), 1-2-5 steps on
    linear ones.

    Parameters
    ----------
    lim : tuple of float
        (low, high) of the axis; positive on a log axis.
    log : bool
        A log axis.

    Returns
    -------
    list of float
        The ticks, ascending.

    Examples
    --------
    >>> [float(t) for t in ticks((1.0, 1000.0), True)]
    [1.0, 10.0, 100.0, 1000.0]
    >>> [float(t) for t in ticks((0.0, 7.0), False)]
    [0.0, 2.0, 4.0, 6.0]
    """
    lo, hi = lim
    if log:
        values = [m * 10.0 ** e for e in range(math.floor(math.log10(lo)) - 1,
                                               math.ceil(math.log10(hi)) + 1) for m in (1, 2, 5)]
        values = [t for t in values if lo <= t <= hi]
        return values if len(values) <= 9 else [t for t in values if str(t).startswith("1")]
    raw = (hi - lo) / 6
    decade = 10.0 ** math.floor(math.log10(raw))
    step = min(s * decade for s in (1, 2, 5, 10) if s * decade >= raw)
    return list(np.arange(math.ceil(lo / step) * step, hi + 1e-9 * step, step))


def log_limits(values):
    """Log-axis ends around positive values, on quarter decades.

    Parameters
    ----------
    values : array_like
        Positive values.

    Returns
    -------
    low, high : float
        10^(k / 4) below the smallest and above the largest.

    Examples
    --------
    >>> [round(v, 4) for v in log_limits([3.0, 700.0])]
    [1.7783, 1000.0]
    """
    v = np.asarray(values, dtype=np.float64)
    return (10 ** (math.floor(math.log10(v.min()) * 4) / 4),
            10 ** (math.ceil(math.log10(v.max()) * 4) / 4))


def draw_title(draw, lines, size=15):
    """Draw lines of text at the top left of a figure.

    Parameters
    ----------
    draw : PIL.ImageDraw.ImageDraw
        The figure's drawing context.
    lines : iterable of str
        The lines, top first.
    size : int
        Text size [px].
    """
    for k, line in enumerate(lines):
        draw.text((20, 10 + (size + 5) * k), line, fill=(0, 0, 0), font=font(size))


def tile(rows, header=None, gap=8):
    """PIL pictures pasted row by row onto white, with a header line above them.

    Each picture is in a cell of the largest one's size.

    Parameters
    ----------
    rows : sequence of sequence of PIL.Image.Image
        The pictures, row by row.
    header : str or None
        The line above them.
    gap : int
        Space between and around the cells [px].

    Returns
    -------
    PIL.Image.Image
        RGB.
    """
    cols = max(len(r) for r in rows)
    cell_w = max(im.width for r in rows for im in r)
    cell_h = max(im.height for r in rows for im in r)
    top = 34 if header else 0
    canvas = Image.new("RGB", (cols * cell_w + (cols + 1) * gap,
                               top + len(rows) * cell_h + (len(rows) + 1) * gap), "white")
    draw = ImageDraw.Draw(canvas)
    if header:
        draw.text((gap, 8), header, fill=(0, 0, 0), font=font(18))
    for r, row in enumerate(rows):
        for c, im in enumerate(row):
            canvas.paste(im, (gap + c * (cell_w + gap), top + gap + r * (cell_h + gap)))
    return canvas
