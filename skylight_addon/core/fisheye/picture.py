"""The geometry of a fisheye picture from its header, its pixels and the user's overrides."""

from dataclasses import replace

import numpy as np

from ..deprecation import warn_deprecated
from ..errors import SkylightError
from ..image_limits import MAX_PIXEL_RADIANCE
from ..limits import require_number
from .circle import detect_circle
from .headers import FISHEYE_HEADER, parse_fisheye_header
from .model import FisheyeModel
from .orientation import oriented
from .projection import RADIANCE_VIEW_TYPES, Projection
from .radiance_view import model_from_view, parse_radiance_view

#: An image circle's radius [px]: at least a pixel, at most a picture's side (2^28 pixels).
RADIUS_RANGE_PX = (1.0, 1e6)
#: An image circle's centre [px]: within a radius's reach of the picture's corner.
CENTRE_RANGE_PX = (-RADIUS_RANGE_PX[1], RADIUS_RANGE_PX[1])


def check_pixels(rgb):
    """Raise SkylightError for NaN, infinite, negative or all-zero pictures, or pixels over
    ``core.image_limits.MAX_PIXEL_RADIANCE`` (names the check)."""
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise SkylightError(f"expected an RGB picture (H, W, 3), got shape {rgb.shape}")
    bad = ~np.isfinite(rgb)
    if np.any(bad):
        n = int(bad.any(axis=-1).sum())
        raise SkylightError(f"pixel check: {n} pixels are NaN or infinite; repair the HDR merge "
                            "(or mask them) before importing")
    neg = rgb < 0
    if np.any(neg):
        n = int(neg.any(axis=-1).sum())
        raise SkylightError(f"pixel check: {n} pixels are negative; luminance cannot be negative "
                            "(clip them or fix the colour conversion)")
    if not np.any(rgb > 0):
        raise SkylightError("pixel check: the picture is all zero; nothing to light with")
    over = rgb > MAX_PIXEL_RADIANCE
    if np.any(over):
        n = int(over.any(axis=-1).sum())
        raise SkylightError(f"pixel check: {n} pixels exceed {MAX_PIXEL_RADIANCE:.0e} W/(sr m2) "
                            "(skylight's limit, 10^8 times the sun's luminance); the picture is "
                            "damaged or not in radiance units: repair it or scale it down")


def describes_lens(header=(), radiance_view=None):
    """True when a picture's header fixes its lens: a fisheye or perspective ``VIEW=`` (Radiance
    ``-vta/-vth/-vts/-vtv``) or skylight's ``FISHEYE=`` line."""
    if any(str(line).startswith(FISHEYE_HEADER) for line in header):
        return True
    return bool(radiance_view) and parse_radiance_view(radiance_view).type in RADIANCE_VIEW_TYPES


def model_for_image(rgb, header=(), radiance_view=None, projection=None, fov_deg=None,
                    coefficients=(), centre_px=None, radius_px=None, view=None, north_deg=None,
                    mirrored=None, view_direction=None):
    """The geometry of a fisheye picture: from its header, the image, and the user's overrides.

    Parameters
    ----------
    rgb : ndarray (H, W, 3)
    header : sequence of str
        The picture's header lines (a ``FISHEYE=`` line among them).
    radiance_view : str, optional
        The picture's Radiance view options (its ``VIEW=`` lines).
    projection, fov_deg, coefficients
        The lens projection, its field of view [deg] and polynomial coefficients.
    centre_px, radius_px
        The image circle [px].
    view : str, optional
        Which way the lens looks: 'up' or a compass azimuth (``oriented``).
    north_deg : float, optional
        The compass azimuth at the top of an upward picture [deg].
    mirrored : bool, optional
        True when the picture is left-right flipped relative to a view through the lens.

    Notes
    -----
    Order: skylight's ``FISHEYE=`` line or a fisheye ``VIEW=`` (Radiance ``-vta/-vth/-vts/
    -vtv``) fixes projection, circle and orientation (the ``FISHEYE=`` line first: beside a
    ``VIEW=`` it gives the exact circle); otherwise the circle is detected in the picture and
    the projection is ``projection`` (equidistant, the seed paper's lens, when not given). What
    is assumed so (the projection, the field of view, the detected circle) is listed in the
    model's ``assumed``. Every
    argument given overrides what the header says; ``north_deg`` alone (without ``view``) is
    refused for a header whose axis is not the zenith.

    The spellings of an earlier release, ``view=`` holding the Radiance view options and
    ``view_direction=`` for the lens direction, are accepted for one release (with a
    DeprecationWarning).
    """
    if view is not None and radiance_view is None and str(view).lstrip().startswith("-v"):
        warn_deprecated("model_for_image(view=RADIANCE_VIEW_OPTIONS)",
                        "model_for_image(radiance_view=...)")
        radiance_view, view = view, None
    if view_direction is not None:
        warn_deprecated("model_for_image(view_direction=...)", "model_for_image(view=...)")
        view = view_direction if view is None else view
    height, width = np.asarray(rgb).shape[:2]
    if centre_px is not None and len(tuple(centre_px)) != 2:
        raise SkylightError(f"the image circle centre needs 2 numbers X,Y [pixels], got "
                            f"{len(tuple(centre_px))}")
    if centre_px is not None:
        centre_px = tuple(require_number(v, "image circle centre (--centre)",
                                         *CENTRE_RANGE_PX, "px") for v in centre_px)
    if radius_px is not None:
        radius_px = require_number(radius_px, "image circle radius (--radius)",
                                   *RADIUS_RANGE_PX, "px")
    model = None
    lines = [ln for ln in header if str(ln).startswith(FISHEYE_HEADER)]
    if lines:  # skylight's line is exact where a VIEW= beside it only encloses the picture
        model = parse_fisheye_header(lines[-1], width, height)
    if model is None and radiance_view:
        parsed = parse_radiance_view(radiance_view)
        if parsed.type in RADIANCE_VIEW_TYPES:
            model = model_from_view(parsed, width, height)
    if model is None:
        assumed = []
        if projection is None:
            projection = "equidistant"
            assumed.append("equidistant projection (no VIEW= or FISHEYE= header, no --projection)")
        if fov_deg is None and projection != "polynomial":
            assumed.append("180-degree field of view (no header, no --fov)")
        proj = Projection(projection, 180.0 if fov_deg is None else fov_deg, coefficients)
        if centre_px is None or radius_px is None:
            circle = detect_circle(rgb)
            cx, cy, r = circle.cx, circle.cy, circle.radius
            source = "detected circle" + (" (inscribed)" if circle.snapped else "")
        else:
            cx = cy = r = None
            source = "given circle"
        if centre_px is not None:
            cx, cy = (float(v) for v in centre_px)
        if radius_px is not None:
            r = float(radius_px)
        if centre_px is None or radius_px is None:
            found = "detected" if centre_px is None and radius_px is None else "partly detected"
            assumed.append(f"image circle {found}: centre {cx:.1f},{cy:.1f} px, radius "
                           f"{r:.1f} px")
        model = FisheyeModel(width, height, proj, cx=cx, cy=cy, rx=r, ry=r, source=source,
                             assumed=tuple(assumed))
        if view is None:
            view = "up"
    else:
        if projection is not None or fov_deg is not None or coefficients:
            proj = Projection(projection or model.projection.name,
                              model.projection.fov_deg if fov_deg is None else fov_deg,
                              coefficients or model.projection.coefficients)
            model = replace(model, projection=proj, source=model.source + " + options")
        if centre_px is not None:
            model = replace(model, cx=float(centre_px[0]), cy=float(centre_px[1]))
        if radius_px is not None:
            model = replace(model, rx=float(radius_px), ry=float(radius_px))
        if centre_px is not None or radius_px is not None:
            model = replace(model, source=model.source + " + given circle")
        if view is None and north_deg is not None and model.axis[2] < 0.999:
            raise SkylightError(f"the {model.source} gives an optical axis of "
                                f"{', '.join(f'{v:.3g}' for v in model.axis)}, not the zenith; "
                                "--north turns upward pictures only: give --view up with it "
                                "(or --view with the azimuth the lens faces, without --north)")
    if view is not None or north_deg is not None:
        model = oriented(model, view or "up", north_deg or 0.0,
                         bool(mirrored) if mirrored is not None else model.mirrored,
                         source=model.source)
    elif mirrored is not None:
        model = model.with_orientation(mirrored=mirrored)
    return model
