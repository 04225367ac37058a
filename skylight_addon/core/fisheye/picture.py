"""The geometry of a fisheye picture: its :class:`LensGeometry` read from its header and
pixels, and the ``FisheyeModel`` that geometry gives a picture of a given size."""

from dataclasses import replace

import numpy as np

from ..errors import SkylightError
from ..image_limits import MAX_PIXEL_RADIANCE
from .circle import detect_circle
from .headers import FISHEYE_HEADER, parse_fisheye_header
from .lens import read_kannala_brandt
from .lens_geometry import LensGeometry
from .model import FisheyeModel
from .orientation import oriented
from .projection import RADIANCE_VIEW_TYPES, Projection
from .radiance_view import model_from_view, parse_radiance_view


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


def read_lens(picture, lens=None, relative_threshold=None, found_in=""):
    """The lens geometry of a picture: ``lens``'s options with the picture's header, and the
    image circle found in its pixels where nothing else fixes it.

    Parameters
    ----------
    picture : core.imageio.HdrImage or ndarray (H, W, 3)
        The picture (its ``rgb``, ``header`` and ``view``), or bare pixels without a header
        (a bracket's frame).
    lens : LensGeometry, optional
        The user's options (default: none given).
    relative_threshold : float, optional
        The circle finder's lit-pixel threshold (``core.fisheye.detect_circle``; its default
        when None).
    found_in : str
        Where the pixels come from, for the record ('' for the picture itself).

    Returns
    -------
    LensGeometry
        ``lens`` with the picture's header lines and ``VIEW=`` options, and the circle found
        in the pixels when neither a lens calibration, the header nor both ``centre_px`` and
        ``radius_px`` fix it.

    Notes
    -----
    The circle is looked for once, here; :func:`model_for_image` then needs no pixels.
    """
    lens = LensGeometry() if lens is None else lens
    if isinstance(picture, np.ndarray):
        rgb = picture
    else:
        rgb = picture.rgb
        lens = lens.with_picture(picture.header or (), picture.view)
    if lens.lens_calibration or lens.circle_given or describes_lens(lens.header,
                                                                    lens.radiance_view):
        return lens
    kwargs = {} if relative_threshold is None else {"relative_threshold": relative_threshold}
    circle = detect_circle(np.asarray(rgb), **kwargs)
    return lens.with_found_circle(circle.cx, circle.cy, circle.radius, found_in,
                                  circle.snapped)


def picture_model(picture, lens=None):
    """The geometry of a picture under the user's lens options, read in one call.

    Parameters
    ----------
    picture : core.imageio.HdrImage
        The picture (its ``rgb``, ``header`` and ``view``).
    lens : LensGeometry, optional
        The user's options (default: none given).

    Returns
    -------
    FisheyeModel
        :func:`model_for_image` of the picture's shape and :func:`read_lens`.
    """
    return model_for_image(np.shape(picture.rgb), read_lens(picture, lens))


def model_for_image(image_shape, lens):
    """The geometry of a picture of ``image_shape`` that ``lens`` describes.

    Parameters
    ----------
    image_shape : tuple
        The picture's (height, width[, channels]) [px].
    lens : LensGeometry
        The lens geometry (:func:`read_lens` adds a picture's header and found circle).

    Returns
    -------
    FisheyeModel
        What it assumes rather than knows (a default projection or field of view, a found
        circle) is in its ``assumed``, one phrase each.

    Notes
    -----
    Order: an OpenCV lens calibration (``lens_calibration``) gives projection and circle;
    otherwise skylight's ``FISHEYE=`` line or a fisheye ``VIEW=`` (Radiance ``-vta/-vth/-vts/
    -vtv``) fixes projection, circle and orientation (the ``FISHEYE=`` line first: beside a
    ``VIEW=`` it gives the exact circle); otherwise the circle is the options' (or the one
    found in the pixels) and the projection is ``projection`` (equidistant, the seed paper's
    lens, when not given). Every option given overrides what the header says; ``north_deg``
    alone (without ``view``) is refused for a header whose axis is not the zenith.
    """
    height, width = (int(v) for v in tuple(image_shape)[:2])
    if lens.lens_calibration:
        return _calibrated_model(lens, height, width)
    model = None
    lines = [ln for ln in lens.header if ln.startswith(FISHEYE_HEADER)]
    if lines:  # skylight's line is exact where a VIEW= beside it only encloses the picture
        model = parse_fisheye_header(lines[-1], width, height)
    if model is None and lens.radiance_view:
        parsed = parse_radiance_view(lens.radiance_view)
        if parsed.type in RADIANCE_VIEW_TYPES:
            model = model_from_view(parsed, width, height)
    view = lens.view
    if model is None:
        model = _stated_model(lens, height, width)
        view = "up" if view is None else view
    else:
        model = _overridden(model, lens)
        if view is None and lens.north_deg is not None and model.axis[2] < 0.999:
            raise SkylightError(f"the {model.source} gives an optical axis of "
                                f"{', '.join(f'{v:.3g}' for v in model.axis)}, not the zenith; "
                                "--north turns upward pictures only: give --view up with it "
                                "(or --view with the azimuth the lens faces, without --north)")
    if view is not None or lens.north_deg is not None:
        return oriented(model, view or "up", lens.north_deg or 0.0,
                        model.mirrored if lens.mirrored is None else lens.mirrored,
                        source=model.source)
    if lens.mirrored is not None:
        return model.with_orientation(mirrored=lens.mirrored)
    return model


def _stated_model(lens, height, width):
    """The model of a picture without a lens header: the options' projection and circle,
    completed by the found circle, and what that assumes."""
    assumed = []
    projection = lens.projection
    if projection is None:
        projection = "equidistant"
        assumed.append("equidistant projection (no VIEW= or FISHEYE= header, no --projection)")
    if lens.fov_deg is None and projection != "polynomial":
        assumed.append("180-degree field of view (no header, no --fov)")
    proj = Projection(projection, 180.0 if lens.fov_deg is None else lens.fov_deg,
                      lens.coefficients)
    if lens.circle_given:
        (cx, cy), r = lens.centre_px, lens.radius_px
        source = "given circle"
    else:
        if lens.found_circle is None:
            raise SkylightError("the image circle of a picture without a lens header is not "
                                "known; give its centre and radius (--centre, --radius)")
        cx, cy, r = lens.found_circle
        where = f" in {lens.found_in}" if lens.found_in else ""
        source = "detected circle" + where + (" (inscribed)" if lens.found_snapped else "")
        if lens.centre_px is not None:
            cx, cy = lens.centre_px
        if lens.radius_px is not None:
            r = lens.radius_px
        found = "detected" if lens.centre_px is None and lens.radius_px is None else \
            "partly detected"
        assumed.append(f"image circle {found}{where}: centre {cx:.1f},{cy:.1f} px, "
                       f"radius {r:.1f} px")
    return FisheyeModel(width, height, proj, cx=cx, cy=cy, rx=r, ry=r, source=source,
                        assumed=tuple(assumed))


def _overridden(model, lens):
    """A header's ``model`` with the projection and circle the options give."""
    if lens.projection is not None or lens.fov_deg is not None or lens.coefficients:
        proj = Projection(lens.projection or model.projection.name,
                          model.projection.fov_deg if lens.fov_deg is None else lens.fov_deg,
                          lens.coefficients or model.projection.coefficients)
        model = replace(model, projection=proj, source=model.source + " + options")
    if lens.centre_px is not None:
        model = replace(model, cx=lens.centre_px[0], cy=lens.centre_px[1])
    if lens.radius_px is not None:
        model = replace(model, rx=lens.radius_px, ry=lens.radius_px)
    if lens.centre_px is not None or lens.radius_px is not None:
        model = replace(model, source=model.source + " + given circle")
    return model


def _calibrated_model(lens, height, width):
    """The model of an OpenCV fisheye (Kannala-Brandt) calibration, oriented by the options."""
    model = read_kannala_brandt(lens.lens_calibration, lens.fov_deg or 180.0)
    if (model.height, model.width) != (height, width):
        raise SkylightError(f"lens calibration {lens.lens_calibration} is for {model.width}x"
                            f"{model.height} pictures, this one is {width}x{height}; give the "
                            "calibration of this camera at this resolution")
    return oriented(model, lens.view or "up", lens.north_deg or 0.0, bool(lens.mirrored),
                    source=model.source)
