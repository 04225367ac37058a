"""The figures of a comparison (the seed paper's Figs. 14 and 15, and the distributions).

- :func:`falsecolor_figure`: each picture's luminance in false colour, side by side on one
  scale with one legend;
- :func:`ratio_figure`: each render over the captured picture, pixel by pixel, on a log scale
  centred on 1, the regions outlined;
- :func:`distribution_figure`: the cumulative distribution of each picture's luminance on one
  plot, beside the table of the regions' means, their ratios and the illuminance at the lens;
- :func:`regions_figure`: the captured picture with the regions outlined and named.

Pictures are drawn at most ``PANEL_PX`` wide (every n-th pixel) and small ones enlarged, pixels
kept square and unblended.
"""

import math

import numpy as np
from PIL import Image, ImageDraw

from ..pictures.draw import Scale, font, format_value
from ..pictures.falsecolor import falsecolor_pixels, legend_image
from ..pictures.plot import Axes, draw_title, log_limits
from ..pictures.tonemap import log_tone_map
from .regions import outline
from .table import table_image

#: The largest width of one picture in a figure [px].
PANEL_PX = 640
#: The smallest height of one picture in a figure [px].
MIN_PANEL_PX = 240
#: Colours of the pictures' curves: black for the captured picture, then these.
CURVE_COLOURS = ((0, 0, 0), (30, 90, 220), (220, 40, 40), (40, 160, 60), (200, 120, 0),
                 (140, 60, 180))
OUTLINE_COLOUR = (255, 255, 255)


def _display(rgb):
    """``rgb`` (H, W, 3) uint8 at its display size, and the factor applied (<1: subsampled)."""
    height, width = rgb.shape[:2]
    if width > PANEL_PX:
        step = math.ceil(width / PANEL_PX)
        return rgb[step // 2::step, step // 2::step], 1.0 / step
    zoom = max(1, -(-MIN_PANEL_PX // height))
    return np.repeat(np.repeat(rgb, zoom, axis=0), zoom, axis=1), float(zoom)


def _outlined(rgb, regions, colour=OUTLINE_COLOUR):
    """``rgb`` with every region's outline painted in ``colour``."""
    out = rgb.copy()
    for region in regions:
        out[outline(region.mask)] = colour
    return out


def _name_regions(draw, regions, factor, offset):
    """Each region's name at its centroid in a panel drawn at ``factor`` from ``offset``."""
    face = font(13)
    for region in regions:
        rows, cols = np.nonzero(region.mask)
        if rows.size:
            x = offset[0] + (cols.mean() + 0.5) * factor
            y = offset[1] + (rows.mean() + 0.5) * factor
            width = draw.textlength(region.name, font=face)
            draw.rectangle([x - width / 2 - 2, y - 8, x + width / 2 + 2, y + 8], fill=(0, 0, 0))
            draw.text((x - width / 2, y - 7), region.name, fill=(255, 255, 255), font=face)


def _panels(panels, legend, title, regions=()):
    """Pictures (label, rgb uint8) side by side, each under its label, the legend at the
    right, the title above; regions outlined and named on every panel."""
    shown = [(label, *_display(_outlined(rgb, regions))) for label, rgb in panels]
    face = font(16)
    top = 36 if title else 8
    head = 26
    width = sum(p.shape[1] for _, p, _ in shown) + 12 * (len(shown) + 1) + legend.width
    height = top + head + max(max(p.shape[0] for _, p, _ in shown), legend.height) + 12
    canvas = Image.new("RGB", (width, height), "white")
    draw = ImageDraw.Draw(canvas)
    if title:
        draw.text((12, 10), title, fill=(0, 0, 0), font=face)
    x = 12
    for label, picture, factor in shown:
        draw.text((x, top), label, fill=(0, 0, 0), font=face)
        canvas.paste(Image.fromarray(np.ascontiguousarray(picture), "RGB"), (x, top + head))
        _name_regions(draw, regions, factor, (x, top + head))
        x += picture.shape[1] + 12
    canvas.paste(legend, (x, top + head))
    return canvas


def falsecolor_figure(values, scale, steps=8, regions=(), title=None):
    """The false colour of each picture's luminance on one scale, one legend.

    Parameters
    ----------
    values : dict
        Label -> luminance (H, W) [cd/m2], NaN where the picture is not compared (drawn black).
    scale : core.pictures.draw.Scale
    steps : int
    regions : sequence of regions.Region
    title : str, optional
        The regions outlined and named on each panel, and a line above them.

    Returns
    -------
    PIL.Image.Image
        RGB: a panel per picture and the legend.
    """
    panels = [(label, falsecolor_pixels(lum, scale, steps)) for label, lum in values.items()]
    height = _display(next(iter(panels))[1])[0].shape[0]
    return _panels(panels, legend_image(scale, steps, height), title, regions)


def ratio_figure(captured, simulated, regions=(), factor=4.0, steps=9, title=None):
    """Each render over the captured picture per pixel, on a log scale, the regions outlined.

    The scale runs from 1/``factor`` to ``factor`` in an odd number of ``steps``, so that a
    ratio of 1 is a step's middle.

    Parameters
    ----------
    captured : ndarray (H, W)
        The captured luminance [cd/m2], NaN where not compared.
    simulated : dict
        Label -> luminance (H, W) [cd/m2].
    regions : sequence of regions.Region
        Outlined and named on each panel.
    factor : float
        The scale's top, and its bottom's inverse [-].
    steps : int
        Colour steps, odd.
    title : str or None
        A line above the panels.

    Returns
    -------
    PIL.Image.Image
        RGB: a panel per render and the legend (unit "ratio").
    """
    scale = Scale(1.0 / factor, factor, log=True)
    panels = []
    for label, lum in simulated.items():
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where((captured > 0) & (lum > 0), lum / captured, np.nan)
        panels.append((f"{label} / captured", falsecolor_pixels(ratio, scale, steps)))
    height = _display(panels[0][1])[0].shape[0]
    return _panels(panels, legend_image(scale, steps, height, unit="ratio"), title, regions)


def regions_figure(rgb, regions, title=None):
    """The captured picture (log tone map) with each region outlined and named.

    Parameters
    ----------
    rgb : ndarray (H, W, 3)
        The captured picture, scene-linear.
    regions : sequence of regions.Region
        The regions.
    title : str or None
        A line above the picture.

    Returns
    -------
    PIL.Image.Image
        RGB.
    """
    return _panels([("regions", log_tone_map(rgb))], Image.new("RGB", (1, 1), "white"), title,
                   regions)


def distribution_figure(values, rows, title=None):
    """Cumulative distributions of each picture's luminance on one plot, and a table.

    Parameters
    ----------
    values : dict
        Label -> luminance values compared [cd/m2] (1-D), the captured picture's first.
    rows : list of list of str
        The table beside the plot (regions' means, ratios, illuminance), first row headings.
    title : str, optional
        The plot's title.

    Returns
    -------
    PIL.Image.Image
        RGB: the plot (log luminance, fraction of pixels at or below) and the table.
    """
    plot = Image.new("RGB", (820, 620), "white")
    draw = ImageDraw.Draw(plot)
    draw_title(draw, [title or "Cumulative distribution of luminance (pixels of the image "
                      "circle)"])
    positive = np.concatenate([v[v > 0] for v in values.values()])
    limits = log_limits(positive if positive.size else np.array([1.0, 10.0]))
    axes = Axes(draw, (90, 90, 790, 540), limits, (0.0, 1.0), xlog=True)
    axes.frame("luminance [cd/m2]", "fraction of pixels at or below")
    axes.line(np.array(limits), np.array([0.5, 0.5]), (170, 170, 170))
    for k, (label, lum) in enumerate(values.items()):
        colour = CURVE_COLOURS[k % len(CURVE_COLOURS)]
        lum = np.sort(lum[lum > 0])
        if lum.size == 0:
            continue
        keep = np.unique(np.linspace(0, lum.size - 1, 2000).astype(int))
        axes.line(np.clip(lum[keep], *limits), (keep + 1) / lum.size, colour, width=2)
        axes.legend(k, f"{label}: median {format_value(float(np.median(lum)))} cd/m2", colour)
    table = table_image(rows, "Means by region [cd/m2], their ratio to the captured picture, "
                              "and the illuminance at the lens [lx]")
    canvas = Image.new("RGB", (plot.width + table.width + 16, max(plot.height, table.height)),
                       "white")
    canvas.paste(plot, (0, 0))
    canvas.paste(table, (plot.width + 8, 60))
    return canvas
