"""False-colour luminance pictures with a legend in cd/m2 (``falsecolor.png``).

The picture maps each pixel's luminance to a colour on a logarithmic (default) or linear scale
and draws the scale beside it with labelled steps, in the manner of Radiance's ``falsecolor``
tool, so that someone who never opened the EXR reads luminance levels off the PNG.

References
----------
1. G. Ward, "falsecolor - make a false color Radiance picture", Radiance manual page.
"""

import numpy as np
from PIL import Image, ImageDraw

from ..imageio.png import write_png
from ..provenance import as_provenance
from .draw import Scale, auto_range, font, format_value, scale_colours


def falsecolor_pixels(luminance_cd_m2, scale, steps=8):
    """The false colours of a luminance image on ``scale``, quantised to the legend's steps.

    Parameters
    ----------
    luminance_cd_m2 : array_like, shape (H, W)
        Luminance [cd/m2] (or any value on the scale's unit); NaN pixels are drawn black.
    scale : core.pictures.draw.Scale
    steps : int
        Number of colour steps (at least 2).

    Returns
    -------
    ndarray (H, W, 3) uint8
        sRGB colours; each pixel takes its step's colour, so it matches the legend's swatch.
    """
    lum = np.asarray(luminance_cd_m2, dtype=np.float64)
    steps = max(2, int(steps))
    t = scale.position(lum)
    t = np.minimum(np.floor(t * steps), steps - 1) / (steps - 1)
    rgb = scale_colours(t)
    rgb[~np.isfinite(lum)] = 0
    return rgb


def legend_image(scale, steps=8, height=360, unit="cd/m2", maximum=None):
    """The legend of a false-colour scale: labelled swatches from the top step down.

    Parameters
    ----------
    scale : core.pictures.draw.Scale
    steps : int
        Number of colour steps (at least 2).
    height : int
        Height of the picture it stands beside [px]; the swatches and text scale with it.
    unit : str
        The unit written on the legend.
    maximum : float, optional
        A value printed below the swatches as ``image max`` [unit].

    Returns
    -------
    PIL.Image.Image
        RGB picture on white.
    """
    steps = max(2, int(steps))
    text_px = max(11, min(22, height // 22))
    face = font(text_px)
    swatch_h = max(text_px + 4, (max(height, 240) - 3 * text_px) // steps)
    width = 10 * text_px + swatch_h
    legend = Image.new("RGB", (width, steps * swatch_h + 4 * text_px), (255, 255, 255))
    draw = ImageDraw.Draw(legend)
    x0, y0 = text_px // 2, text_px // 2
    draw.text((x0, y0), f"{'log' if scale.log else 'linear'} [{unit}]", fill=(0, 0, 0), font=face)
    y0 += int(1.6 * text_px)
    # Top swatch = highest step; each swatch is labelled with the lower bound of its band.
    for k in range(steps - 1, -1, -1):
        y = y0 + (steps - 1 - k) * swatch_h
        colour = tuple(int(c) for c in scale_colours(np.array(k / (steps - 1))))
        draw.rectangle([x0, y, x0 + swatch_h, y + swatch_h - 2], fill=colour, outline=(0, 0, 0))
        label = f"{format_value(scale.value(k / steps))} - {format_value(scale.value((k + 1) / steps))}"
        draw.text((x0 + swatch_h + 6, y + (swatch_h - text_px) // 2), label, fill=(0, 0, 0),
                  font=face)
    if maximum is not None:
        draw.text((x0, y0 + steps * swatch_h + 2), f"image max {format_value(maximum)}",
                  fill=(0, 0, 0), font=face)
    return legend


def enlarged(rgb, min_height=360):
    """A picture enlarged by a whole factor to at least a height, by nearest neighbour.

    Pixels stay honest, and a legend beside a small render stays readable.

    Parameters
    ----------
    rgb : ndarray (H, W, 3)
        The picture.
    min_height : int
        Fewest rows [px].

    Returns
    -------
    ndarray (k H, k W, 3)
        k = ceil(min_height / H), at least 1.

    Examples
    --------
    >>> import numpy as np
    >>> enlarged(np.zeros((100, 150, 3)), 360).shape
    (400, 600, 3)
    """
    zoom = max(1, -(-int(min_height) // rgb.shape[0]))
    return np.repeat(np.repeat(rgb, zoom, axis=0), zoom, axis=1)


def falsecolor_image(luminance_cd_m2, log=True, value_range=None, steps=8, title=None,
                     unit="cd/m2"):
    """Render a false-colour picture of a luminance image with a legend.

    Parameters
    ----------
    luminance_cd_m2 : array_like, shape (H, W)
        Luminance [cd/m2]; row 0 is the top of the picture. NaN pixels are drawn black.
    log : bool
        Logarithmic scale (default) or linear.
    value_range : (float, float) or None
        The legend's ends [cd/m2]; chosen from the image (robust percentiles) when None.
    steps : int
        Number of labelled colour steps in the legend.
    title : str or None
        A line drawn below the picture (e.g. the sky and time).
    unit : str
        The unit written on the legend.

    Returns
    -------
    PIL.Image.Image
        RGB picture: the false-colour image with the legend to its right.
    """
    lum = np.asarray(luminance_cd_m2, dtype=np.float64)
    if lum.ndim != 2:
        raise ValueError(f"luminance must be a 2-D image, got shape {lum.shape}")
    low, high = value_range if value_range is not None else auto_range(lum, log)
    scale = Scale(low, high, log)
    rgb = enlarged(falsecolor_pixels(lum, scale, steps))
    height, width = rgb.shape[:2]
    finite = lum[np.isfinite(lum)]
    legend = legend_image(scale, steps, height, unit, finite.max() if finite.size else None)
    text_px = max(11, min(22, height // 22))
    canvas_h = max(height, legend.height) + (2 * text_px if title else 0)
    canvas = Image.new("RGB", (width + legend.width, canvas_h), (255, 255, 255))
    canvas.paste(Image.fromarray(rgb, "RGB"), (0, 0))
    canvas.paste(legend, (width, 0))
    if title:
        ImageDraw.Draw(canvas).text((text_px // 2, canvas_h - int(1.5 * text_px)), title,
                                    fill=(0, 0, 0), font=font(text_px))
    return canvas


def write_falsecolor(path, luminance_cd_m2, log=True, value_range=None, steps=8, title=None,
                     overwrite=False, provenance=None, metadata=None):
    """Write `falsecolor_image` of a luminance image as a PNG, atomically.

    ``provenance`` (a ``core.provenance.Provenance``: sky, site, time, samples ...) goes into the
    PNG's text chunks (``core.imageio.png``) with the scale used (log or linear, range [cd/m2]).
    ``metadata`` (a dict) is the earlier release's spelling of the record, accepted for one
    release.

    Parameters
    ----------
    path : str or path-like
        The PNG.
    luminance_cd_m2 : array_like (H, W)
        Luminance [cd/m2]; NaN pixels are drawn black.
    log : bool
        Logarithmic scale (default) or linear.
    value_range : (float, float) or None
        The legend's ends [cd/m2]; chosen from the image when None (`auto_range`).
    steps : int
        Labelled colour steps in the legend.
    title : str or None
        A line drawn below the picture.
    overwrite : bool
        Allow replacing an existing file.
    provenance : core.provenance.Provenance or None
        How the picture was made.
    metadata : dict or None
        The earlier release's spelling of ``provenance``.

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
    lum = np.asarray(luminance_cd_m2, dtype=np.float64)
    if value_range is None and lum.ndim == 2:
        value_range = auto_range(lum, log)
    picture = falsecolor_image(lum, log=log, value_range=value_range, steps=steps, title=title)
    provenance = as_provenance(provenance if metadata is None else metadata,
                               "write_falsecolor").with_settings(falsecolor={
        "scale": "log" if log else "linear", "range_cd_m2": [float(v) for v in value_range],
        "steps": int(steps)})
    return write_png(path, picture, provenance, overwrite=overwrite)
