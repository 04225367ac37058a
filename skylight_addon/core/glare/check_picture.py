"""The glare-source check picture: which pixels were taken as glare sources.

Like evalglare's check file (-c), the picture is shown in grey (the logarithmic tone map of
``core.pictures.tonemap``) with each source's pixels in a colour of its own, shaded by the grey
below so that the source keeps its texture; each source carries its number (1 is the source with
the largest glare term), the task area is outlined in blue, the line of sight is marked with a
cross, and a band below gives the indices. Small pictures are enlarged (nearest neighbour, pixels
stay whole) so that the text fits. Written as a PNG by ``core.imageio.png`` with the result and
the settings in its text chunks.
"""

import numpy as np

from ..atomic import write_problem
from ..errors import SkylightError
from ..imageio.png import write_png
from ..photometry import relative_luminance
from ..pictures.draw import font, format_value
from ..pictures.tonemap import log_tone_map
from ..provenance import as_provenance

#: Source colours (sRGB), repeated for more sources: distinct hues, all readable on grey.
PALETTE = ((230, 40, 40), (40, 200, 60), (255, 215, 0), (30, 120, 255), (255, 130, 20),
           (170, 50, 220), (0, 220, 220), (240, 60, 200))
#: Colour of the task area's outline.
TASK_COLOUR = (60, 110, 255)


def _outline(mask):
    from scipy import ndimage  # optional wheel (core.optional)

    return mask & ~ndimage.binary_erosion(mask, border_value=0)


def check_picture(rgb, result):
    """The check picture (a PIL RGB image) of a picture and its ``GlareResult``.

    Parameters
    ----------
    rgb : array_like (H, W, 3)
        The picture evaluated (scene-linear).
    result : core.glare.GlareResult
        Its evaluation: sources, labels, task area, indices.

    Returns
    -------
    PIL.Image.Image
        RGB: the picture in log-tone-mapped grey, each source's pixels in its colour and
        number, the line of sight as a cross, the task area outlined, and two lines of the
        indices below.
    """
    from PIL import Image, ImageDraw  # optional wheel (core.optional)

    grey = log_tone_map(np.repeat(relative_luminance(rgb)[..., None], 3, axis=-1))[..., 0]
    # the darkest lit level stays visible (dark grey), the surround of the image circle black
    grey = np.where(result.model.inside_mask(), 48.0 + grey * (207.0 / 255.0), 0.0)
    shade = (0.35 + 0.65 * grey / 255.0)[..., None]
    picture = np.repeat(grey[..., None], 3, axis=-1)
    labels = result.labels
    palette = np.array(PALETTE, dtype=np.float64)
    hit = labels > 0
    picture[hit] = palette[(labels[hit] - 1) % len(PALETTE)] * shade[hit]
    if result.task_mask is not None:
        picture[_outline(result.task_mask)] = TASK_COLOUR
    picture = np.clip(picture, 0, 255).astype(np.uint8)
    height, width = labels.shape
    zoom = max(1, -(-360 // min(height, width)))
    picture = np.repeat(np.repeat(picture, zoom, axis=0), zoom, axis=1)
    text_px = max(11, min(48, picture.shape[0] // 40))
    face = font(text_px)
    band = 2 * text_px + text_px // 2
    canvas = Image.new("RGB", (picture.shape[1], picture.shape[0] + band), (255, 255, 255))
    canvas.paste(Image.fromarray(picture, "RGB"), (0, 0))
    draw = ImageDraw.Draw(canvas)
    row, col = result.model.pixel_of_directions(np.asarray(result.line_of_sight))
    if np.isfinite(row):
        x, y, r = float(col) * zoom, float(row) * zoom, text_px / 2
        draw.line([(x - r, y), (x + r, y)], fill=(255, 255, 255), width=2)
        draw.line([(x, y - r), (x, y + r)], fill=(255, 255, 255), width=2)
    placed = []
    for source in result.sources:
        x, y = (v * zoom for v in source.centre_px)
        if not (np.isfinite(x) and np.isfinite(y)):
            continue
        # the number beside the centre (upper right), so that a small source stays visible,
        # moved down past the numbers already drawn (a peak shares its window's centre)
        offset = max(2, text_px // 4) + zoom
        at = [x + offset, y - offset]
        for _ in range(len(placed) + 1):
            box = draw.textbbox(at, str(source.number), font=face, anchor="lb")
            if not any(box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3]
                       for b in placed):
                break
            at[1] += box[3] - box[1] + 2
        placed.append(box)
        draw.text(at, str(source.number), fill=(255, 255, 255), font=face, anchor="lb",
                  stroke_width=max(1, text_px // 8), stroke_fill=(0, 0, 0))
    values = [f"DGP {result.dgp:.3f}", f"DGPs {result.dgps:.3f}",
              f"DGI {format_value(result.dgi) if result.dgi is not None else 'n/a'}",
              f"UGR {format_value(result.ugr) if result.ugr is not None else 'n/a'}",
              f"VCP {format_value(result.vcp)}", f"CGI {format_value(result.cgi)}",
              f"Ev {format_value(result.ev_lux)} lx"]
    line2 = (f"{len(result.sources)} sources above {format_value(result.threshold_cd_m2)} cd/m2;"
             f" Edir {format_value(result.ev_direct_lux)} lx, "
             f"Lb {format_value(result.background_luminance_cd_m2)} cd/m2")
    draw.text((text_px // 2, picture.shape[0] + text_px // 4), "  ".join(values),
              fill=(0, 0, 0), font=face)
    draw.text((text_px // 2, picture.shape[0] + text_px + text_px // 3), line2, fill=(0, 0, 0),
              font=face)
    return canvas


def write_check_picture(path, rgb, result, provenance=None, overwrite=False):
    """Write the check picture of a glare evaluation as a PNG, atomically.

    Parameters
    ----------
    path : str or path-like
        The PNG to write.
    rgb : array_like (H, W, 3)
        The picture evaluated (scene-linear).
    result : core.glare.GlareResult
        Its evaluation.
    provenance : core.provenance.Provenance or None
        The picture and the command, kept in the PNG's text chunks with the result as its
        ``glare`` setting.
    overwrite : bool
        Allow replacing an existing file.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    SkylightError
        When the file exists (without ``overwrite``) or cannot be written.
    """
    record = as_provenance(provenance, "write_check_picture").with_settings(
        glare=result.as_dict())
    try:
        return write_png(path, check_picture(rgb, result), record, overwrite=overwrite)
    except OSError as err:  # a full disk, a folder made read-only (PIL's write)
        raise SkylightError(write_problem(err, path)) from None
