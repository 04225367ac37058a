"""Render a sky model into a fisheye picture whose pixels hold their footprint's mean luminance.

What Radiance's ``rpict -vta`` of a gensky sky gives, without its point sampling: each pixel is
the solid-angle-weighted mean of the sky's luminance over the pixel's footprint (``s x s``
sub-samples weighted by their exact share of solid angle), plus the sun disk's flux spread over
the pixels it overlaps (the disk sampled with equal-solid-angle points), so that the picture's
horizontal illuminance equals the sky's diffuse plus direct horizontal illuminance.
"""

import math
from pathlib import Path

import numpy as np

from ..constants import K_LM_PER_W
from ..errors import SkylightError
from ..fisheye import (FisheyeModel, Projection, default_normal, geometry_header, oriented,
                       solid_angle_density, illuminance_lux)
from ..imageio import write_exr, write_hdr
from ..provenance import Provenance
from ..sky.model import summary_levels
from ..sky_specs import sky_model


def _disk_samples(direction, diameter_deg, n_rings=48, n_phi=96):
    """Equal-solid-angle directions over a disk around ``direction``, their weight [sr], the
    disk's solid angle [sr]."""
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    helper = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(d, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    half = math.radians(diameter_deg) / 2
    omega = 2 * math.pi * (1 - math.cos(half))
    # rings equally spaced in (1 - cos): equal solid angle per ring
    u = (np.arange(n_rings) + 0.5) / n_rings
    cos_t = 1 - u * (1 - math.cos(half))
    sin_t = np.sqrt(1 - cos_t ** 2)
    phi = 2 * math.pi * (np.arange(n_phi) + 0.5) / n_phi
    dirs = (cos_t[:, None, None] * d + sin_t[:, None, None]
            * (np.cos(phi)[None, :, None] * e1 + np.sin(phi)[None, :, None] * e2))
    return dirs.reshape(-1, 3), omega / (n_rings * n_phi), omega


def render_sky_fisheye(sky, width=1024, projection="equidistant", fov_deg=180.0,
                       view="up", north_deg=0.0, mirrored=False, supersample=4):
    """A fisheye picture of a sky with footprint-mean pixels, and the header lines to write it.

    `fisheye_picture` with its record as Radiance header lines.

    Parameters
    ----------
    sky : core.sky model
        The sky (``luminance_cd_m2``, ``sun``).
    width : int
        Picture width and height [pixels].
    projection : str
        Lens projection.
    fov_deg : float
        Field of view [deg].
    view, north_deg, mirrored
        Orientation as in ``core.fisheye.oriented``.
    supersample : int
        Sub-samples per pixel along each axis.

    Returns
    -------
    rgb, model
        As :func:`fisheye_picture`.
    header_lines : list of str
        How it was made (``core.provenance``) and, where Radiance has no view type, a
        ``FISHEYE=`` line.
    """
    rgb, model, settings = fisheye_picture(sky, width, projection, fov_deg, view, north_deg,
                                           mirrored, supersample)
    provenance = Provenance(sky=getattr(sky, "description", type(sky).__name__),
                            settings=settings)
    return rgb, model, provenance.radiance_lines() + geometry_header(model)[1]


def fisheye_picture(sky, width=1024, projection="equidistant", fov_deg=180.0,
                    view="up", north_deg=0.0, mirrored=False, supersample=4):
    """A fisheye picture of ``sky`` (any core.sky model) with footprint-mean pixels.

    Parameters
    ----------
    sky : core.sky model
        Offers ``luminance_cd_m2(directions)`` (sky and ground, no sun disk) and ``sun``
        (a SunLamp or None).
    width : int
        Picture width and height [pixels]; the image circle is inscribed.
    projection, fov_deg : str, float
        Lens projection and field of view [degrees].
    view, north_deg, mirrored
        Orientation as in ``core.fisheye.oriented`` (default: looking up, north at the top, east
        on the left, as rpict -vta -vd 0 0 1 -vu 0 1 0).
    supersample : int
        Sub-samples per pixel along each axis for the sky part.

    Returns
    -------
    rgb : ndarray float32 (W, W, 3)
        Scene-linear radiance L / K [W/(sr m2)] (grey).
    model : FisheyeModel
    settings : dict
        How the pixels were made, for the picture's record: the sun and the sampling.

    Raises
    ------
    SkylightError
        For a width under 16 pixels, or a projection or orientation ``core.fisheye`` refuses.
    """
    width = int(width)
    if width < 16:
        raise SkylightError("fisheye width must be at least 16 pixels")
    model = oriented(FisheyeModel(width, width, Projection(projection, fov_deg)), view,
                     north_deg, mirrored, source="rendered")
    omega, _ = model.geometry()
    s = int(supersample)
    offsets = (np.arange(s) + 0.5) / s
    lum_sum = np.zeros((width, width))
    weight = np.zeros((width, width))
    proj = model.projection
    rows = np.arange(width)
    for oy in offsets:
        for ox in offsets:
            a = (np.arange(width)[None, :] + ox - model.cx) / model.rx
            b = (model.cy - rows[:, None] - oy) / model.ry
            a, b = np.broadcast_arrays(a, b)
            d, inside = model.directions_from_coords(a, b)
            rho = np.hypot(a, b)
            # density of solid angle per image-plane area: sin(theta) dtheta/drho / rho
            w = solid_angle_density(proj, rho) * inside
            lum = np.where(inside, sky.luminance_cd_m2(np.where(inside[..., None], d, 1.0)), 0.0)
            lum_sum += w * lum
            weight += w
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(weight > 0, lum_sum / np.where(weight > 0, weight, 1), 0.0)
    mean = np.where(omega > 0, mean, 0.0)
    sun = getattr(sky, "sun", None)
    sun_info = "none"
    if sun is not None and sun.normal_illuminance_lux > 0:
        dirs, w_sr, sun_omega = _disk_samples(sun.direction, sun.angular_diameter_deg)
        row, col = model.pixel_of_directions(dirs)
        ok = np.isfinite(row)
        r_i = np.clip(np.floor(row[ok]).astype(int), 0, width - 1)
        c_i = np.clip(np.floor(col[ok]).astype(int), 0, width - 1)
        sun_lum = sun.normal_illuminance_lux / sun_omega     # uniform disk [cd/m2]
        # each pixel gets the disk's flux on the reference sensor (horizontal for a sky dome)
        # divided by its own cosine-weighted solid angle: the picture's illuminance on that
        # sensor is then the sun's exactly, although the disk is smaller than a pixel
        normal = default_normal(model)
        _, moment = model.geometry()
        cos_k = np.clip(dirs[ok] @ normal, 0.0, None)
        flux = np.zeros(width * width)
        np.add.at(flux, r_i * width + c_i, sun_lum * w_sr * cos_k)
        flux = flux.reshape(width, width)
        proj_omega = np.clip(moment @ normal, 0.0, None)
        hit = (flux > 0) & (proj_omega > 0)
        mean[hit] += flux[hit] / proj_omega[hit]
        sun_info = (f"{sun.normal_illuminance_lux:.6g} lx normal, diameter "
                    f"{sun.angular_diameter_deg:g} deg")
    rgb = np.repeat((mean / K_LM_PER_W)[..., None], 3, axis=-1).astype(np.float32)
    settings = {"sun": sun_info,
                "sampling": f"footprint mean, {s}x{s} sub-samples per pixel"}
    return rgb, model, settings


def sky_model_from_spec(spec, site, when, diffuse_horizontal_lux=None, zenith_luminance=None):
    """The ``core.sky`` model of an analytic sky spec, for a fisheye picture of it.

    Parameters
    ----------
    spec : str
        A ``cie:``, ``gensky:``, ``perez:``, ``epw:`` or ``wea:`` sky spec
        (``core.sky_specs``).
    site : core.site.Site or None
        Where the sun is computed.
    when : datetime or None
        The instant (aware).
    diffuse_horizontal_lux : float, optional
        The sky's level as its diffuse horizontal illuminance Dv [lx], where the spec takes
        one.
    zenith_luminance : float, optional
        The sky's level as its zenith luminance Lz [cd/m2], where the spec takes one.

    Returns
    -------
    core.sky model
        The sky (``core.sky_specs.sky_model``): luminance [cd/m2] by direction, and its sun.

    Raises
    ------
    SkylightError
        For a spec of another kind (``hdr:``, ``fit:`` or unknown), and from
        ``core.sky_specs.sky_model`` for what the spec's maker refuses.
    """
    model = sky_model(spec, site, when, diffuse_horizontal_lux, zenith_luminance)
    if model is None:
        raise SkylightError(f"a fisheye picture can be made of cie:, gensky:, perez:, epw: and "
                            f"wea: skies, not {spec!r}")
    return model


def write_sky_fisheye(path, spec, site, when, diffuse_horizontal_lux=None,
                      zenith_luminance=None, width=1024, projection="equidistant",
                      fov_deg=180.0, overwrite=False, command="", north_deg=0.0, view="up"):
    """Render a sky spec as a fisheye picture (.hdr with VIEW=, or .exr) and return a summary.

    ``north_deg`` is the compass azimuth [deg, clockwise from north] at the top of the upward
    picture (0: north at the top), as ``import-hdr --north`` reads it; ``view`` the lens
    direction (``core.fisheye.oriented``: 'up', 'down' or an azimuth). The summary holds the
    sky's sun position, Lz, Dv, E_n and ground luminance (``core.sky.model.SUMMARY_KEYS``) and the
    picture's horizontal illuminance (Eq. 1) beside the sky's own (diffuse + direct) so the
    footprint-mean claim can be read off.

    Parameters
    ----------
    path : str or path-like
        The picture (.hdr, .pic or .exr).
    spec : str
        A ``cie:``, ``gensky:``, ``perez:``, ``epw:`` or ``wea:`` sky spec.
    site : Site or None
        Where the sun is computed.
    when : datetime or None
        The instant.
    diffuse_horizontal_lux : float or None
        The sky's Dv [lx], where the spec takes one.
    zenith_luminance : float or None
        The sky's Lz [cd/m2], where the spec takes one.
    width : int
        Picture width and height [pixels].
    projection : str
        Lens projection.
    fov_deg : float
        Field of view [deg].
    overwrite : bool
        Allow replacing an existing file.
    command : str
        The command line, for the record.
    north_deg : float
        Compass azimuth at the top of the upward picture [deg].
    view : str or float
        The lens direction.

    Returns
    -------
    dict
        The summary: the sky's levels [cd/m2, lx], the picture's and the sky's horizontal
        illuminance [lx] and their relative difference [-].

    Raises
    ------
    SkylightError
        For another suffix, a spec that is no analytic sky, or a file that exists (without
        ``overwrite``) or cannot be written.
    """
    sky = sky_model_from_spec(spec, site, when, diffuse_horizontal_lux, zenith_luminance)
    rgb, model, settings = fisheye_picture(sky, width, projection, fov_deg, view, north_deg)
    provenance = Provenance.of(command, spec, site, when, settings={
        "description": getattr(sky, "description", type(sky).__name__), **settings})
    view, geometry = geometry_header(model)
    suffix = Path(path).suffix.lower()
    if suffix in (".hdr", ".pic"):
        write_hdr(path, rgb, geometry, view=view, overwrite=overwrite, provenance=provenance)
    elif suffix == ".exr":
        meta = {"skylight:header": " | ".join(geometry)} if geometry else {}
        if view:
            meta["skylight:view"] = view
        write_exr(path, {"R": rgb[..., 0], "G": rgb[..., 1], "B": rgb[..., 2]}, meta,
                  overwrite=overwrite, provenance=provenance)
    else:
        raise SkylightError(f"fisheye sky output {path}: name it .hdr, .pic or .exr")
    e_img = illuminance_lux(model, rgb, (0.0, 0.0, 1.0))
    e_sky = float(sky.diffuse_horizontal_lux + sky.direct_horizontal_lux)
    levels = sky.metadata
    summary = {"sky": spec, "out": str(path), "format": "fisheye",
               "projection": model.projection.name, "width": int(width), "view": view,
               "north_deg": float(north_deg)}
    summary.update(summary_levels(levels))
    summary.update({"image_horizontal_lux": e_img, "sky_horizontal_lux": e_sky,
                    "relative_difference": e_img / e_sky - 1 if e_sky else None,
                    "K_lm_per_W": K_LM_PER_W})
    return summary
