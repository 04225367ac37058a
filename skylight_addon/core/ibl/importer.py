"""Fisheye HDR -> WorldLighting: the whole import (the CLI, the operator and ``hdr:`` specs).

Steps: read the picture; check its pixels (NaN, infinite, negative, all zero); find its geometry
(VIEW=/FISHEYE= header, detected circle, user overrides; what is assumed is said and recorded);
cut out its image circle and reduce a large one to the texture's resolution (``working``);
calibrate (measured illuminance or a gray card); decide whether it is a sky (``kind``: given,
or found by :func:`core.ibl.kind.classify_view`); for a sky, extract concentrated sources and
handle a clipped sun (merge's saturation mask or a saturated plateau, with a measurement, site
and time) and check the orientation against the computed sun; for an interior, the illuminance
and luminance statistics and no lamps; resample the rest into the world texture with the
chosen fill.
"""

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..atomic import (
    check_new_folder,
    check_writable,
    output_folder,
    staging_folder,
    write_failure,
    write_json,
)
from ..calibration import CalibrationRequest, apply_calibration, calibrate, region_from_rows_columns
from ..deprecation import warn_deprecated
from ..errors import SkylightError
from ..fisheye import (
    LENS_SPEC_KEYS,
    LensGeometry,
    check_pixels,
    default_normal,
    illuminance_lux,
    picture_model,
)
from ..fisheye.lens_geometry import spec_value
from ..fisheye.working import working_picture
from ..image_limits import check_texture_width
from ..imageio import read_image, write_exr
from ..imageio.png import write_png
from ..optional import require
from ..pictures.statistics import luminance_statistics
from ..pictures.tonemap import log_tone_map
from ..photometry import luminance_cd_m2, relative_luminance
from ..provenance import Provenance
from ..solar import sun_position
from ..world import WorldLighting
from .kind import KINDS, classify_view
from .resample import Fill, texture_illuminance_lux, to_equirect
from .sources import (
    DEFAULT_MAX_DIAMETER_DEG,
    DEFAULT_MIN_SHARE,
    DEFAULT_PERCENTILE,
    extract_sources,
)
from .sun import clipped_sun_lamp, load_saturation_mask, orientation_check, saturated_plateau


@dataclass
class ImportOptions:
    """Everything a user can set on import (None: from the header or the default).

    ``lens`` is the picture's lens geometry as the user states it
    (``core.fisheye.LensGeometry``; the picture's header adds the rest) and ``calibration``
    the calibration asked for (``core.calibration.CalibrationRequest``: a measured
    illuminance, a gray target's luminance in its region, or nothing). Units:
    ``threshold_cd_m2`` [cd/m2]; ``north_offset_deg`` [deg]; ``texture_width`` [texels];
    ``kind`` 'sky' (the default, as before), 'interior' (statistics, no lamps) or 'auto'
    (found by :func:`core.ibl.kind.classify_view`; ``skylight import-hdr``'s default).

    ``lens`` given as a file name, ``gray_card_region`` (row0, row1, col0, col1) and
    ``gray_card_cd_m2`` are the deprecated spellings of ``lens=LensGeometry(
    lens_calibration=...)`` and ``calibration=CalibrationRequest(region=...,
    luminance_cd_m2=...)`` (accepted for one release).
    """

    lens: LensGeometry = field(default_factory=LensGeometry)
    calibration: CalibrationRequest = field(default_factory=CalibrationRequest)
    site: object = None
    when: object = None
    extract: bool = True
    threshold_cd_m2: float = None
    percentile: float = DEFAULT_PERCENTILE
    max_diameter_deg: float = DEFAULT_MAX_DIAMETER_DEG
    keep: str = "threshold"
    min_share: float = DEFAULT_MIN_SHARE
    fill: str = "auto"
    ground_reflectance: float = 0.2
    fill_image: str = None
    texture_width: int = 2048
    saturation_mask: object = None
    north_offset_deg: float = 0.0
    kind: str = "sky"
    gray_card_region: tuple = None
    gray_card_cd_m2: float = None
    #: Deprecation notes of the options given, reported with the import's warnings.
    notes: list = field(default_factory=list)

    def __post_init__(self):
        if isinstance(self.lens, str):
            self.notes.append(warn_deprecated("the import option lens=FILE",
                                              "lens=LensGeometry(lens_calibration=FILE)",
                                              stacklevel=4))
            self.lens = LensGeometry(lens_calibration=self.lens)
        card = {}
        for old, new, convert, spelled in (
                ("gray_card_region", "region", region_from_rows_columns,
                 "calibration=CalibrationRequest(region=(X, Y, W, H [px]))"),
                ("gray_card_cd_m2", "luminance_cd_m2", float,
                 "calibration=CalibrationRequest(luminance_cd_m2=...)")):
            value = getattr(self, old)
            if value is None:
                continue
            self.notes.append(warn_deprecated(f"the import option {old}", spelled,
                                              stacklevel=4))
            card[new] = convert(value)
            setattr(self, old, None)
        if card:
            self.calibration = replace(self.calibration, **card)


@dataclass
class ImportResult:
    """The lighting and the facts of the import (for sources.json, the preview and the report)."""

    lighting: WorldLighting
    model: object
    rgb: np.ndarray
    extraction: object
    calibration: object = None
    warnings: list = field(default_factory=list)
    report: dict = field(default_factory=dict)
    provenance: Provenance = field(default_factory=Provenance)
    #: The geometry of ``rgb``, the working picture (``core.fisheye.working``): ``model`` is the
    #: picture's own.
    working_model: object = None


def _read(image):
    if isinstance(image, (str, Path)):
        return read_image(image)
    return image


def import_fisheye(image, options=None):
    """Import a fisheye HDR picture as world lighting: a calibrated texture and its sun lamps.

    The steps are the module's: pixels checked, lens geometry read, the working picture cut
    out, calibration (:func:`core.calibration.calibrate` on the whole picture), sky or
    interior, concentrated sources and a clipped sun, the texture resampled.

    Parameters
    ----------
    image : str, pathlib.Path or core.imageio.HdrImage
        The picture (a Radiance .hdr/.pic or an OpenEXR file), scene-linear [W/(sr m2)].
    options : ImportOptions, optional
        The lens, calibration, site and time, extraction, fill and texture settings (default:
        ``ImportOptions()``).

    Returns
    -------
    ImportResult
        The ``WorldLighting`` (texture [W/(sr m2)] and lamps), the picture's and the working
        picture's lens models, the calibrated working picture [W/(sr m2)], the extraction, the
        calibration record, the warnings, the report (illuminances [lx], energy balance [-]) and
        the provenance.

    Raises
    ------
    SkylightError
        For a texture width out of range, bad pixels, a black image circle, an unknown kind, a
        fill picture without an orientation, a texture or lamps that are not finite, and what
        the lens geometry and the calibration refuse.

    References
    ----------
    .. [1] M. Inanici, "Evaluation of high dynamic range image-based sky models in lighting
       simulation", LEUKOS 7 (2010) 69-84 (a calibrated 180-degree sky picture as the light
       source; Eq. 1, the illuminance it gives).
    .. [2] P. Debevec, "Image-based lighting", IEEE Computer Graphics and Applications 22(2)
       (2002) 26-34.

    Examples
    --------
    A uniform angular-fisheye sky calibrated to a horizontal reading of 10,000 lx: the factor is
    10000 / (179 pi) = 17.783 (a uniform sky of luminance L gives pi L), and the texture gives
    the reading back:

    >>> from skylight_addon.core.calibration import CalibrationRequest
    >>> from skylight_addon.core.imageio import HdrImage
    >>> sky = HdrImage(np.ones((64, 64, 3), np.float32),
    ...                view="-vta -vd 0 0 1 -vu 0 1 0 -vh 180 -vv 180")
    >>> options = ImportOptions(calibration=CalibrationRequest(lux=10000.0), texture_width=64,
    ...                         extract=False)
    >>> result = import_fisheye(sky, options)
    >>> print(f"{result.calibration.factor:.3f} {10000 / (179 * math.pi):.3f}")
    17.783 17.783
    >>> print(f"{result.report['texture_illuminance_lux']:.1f}")
    10000.0
    """
    opts = options or ImportOptions()
    check_texture_width(opts.texture_width, "texture width")
    img = _read(image)
    check_pixels(img.rgb)
    request = opts.calibration
    request.check_picture(np.shape(img.rgb))
    lens_model = picture_model(img, opts.lens)
    work, full_sat, work_sat = _working(img, lens_model, opts)
    warnings = list(opts.notes)
    if lens_model.assumed:
        warnings.append(lens_model.assumption_note())
    kind, found = _import_kind(opts.kind, work, warnings)
    interior = kind == "interior"
    # a clipped sun? (a sky's only: an interior gets no lamps)
    sat, sat_source = (None, None) if interior else _clipped_region(work, work_sat)
    sun_pos = _sun_direction(opts.site, opts.when)
    clipped_with_measure = sat is not None and request.lux is not None and sun_pos is not None
    calibration = None  # a measurement with a clipped sun sets the sun lamp instead
    if not clipped_with_measure:
        calibration = _calibrate_working(work, lens_model, img.rgb, request, full_sat)
    e_image = illuminance_lux(work.model, work.rgb, work.normal)
    e_h = illuminance_lux(work.model, work.rgb, (0.0, 0.0, 1.0))
    fill = _fill(opts, work.model, interior)
    extraction = None if interior else _extraction(opts, work, fill, e_h)
    report = _first_report(img, lens_model, work, kind, found, e_image, e_h)
    if interior:
        report["statistics"] = interior_statistics(work.model, work.rgb, work.lum, work.omega)
    measurement = (sun_pos, request.lux, _day_of_year(opts.when)) if clipped_with_measure \
        else None
    sources, lamps, residual = _clipped_sun(work, (sat, sat_source), extraction, measurement,
                                            warnings, report)
    _check_orientation(work.model, sources, sun_pos, warnings, report)
    resampled, e_tex = _texture(work, residual, opts.texture_width, fill, e_h, lamps)
    report.update(_energy_balance(e_image, e_tex, lamps, work.normal))
    report.update(_closing_report(sources, resampled, calibration, extraction, warnings))
    metadata = {"sky": f"hdr:{getattr(img, 'path', '')}", "projection": work.model.projection.name,
                "fov_deg": work.model.projection.fov_deg, "kind": kind, "sources": len(lamps),
                "image_illuminance_lux": e_image,
                "calibration_factor": calibration.factor if calibration else 1.0,
                **_measurement_metadata(opts, calibration, clipped_with_measure)}
    lighting, provenance = _lighting(opts, img, resampled.texture, lamps, metadata)
    return ImportResult(lighting, lens_model, work.rgb.astype(np.float32), extraction,
                        calibration, warnings, report, provenance, work.model)


@dataclass
class _Working:
    """The working picture of an import (``core.fisheye.working``): its lens model, pixels
    (H, W, 3) float64 [W/(sr m2)], the pixels' solid angles [sr], the sensor normal of its
    view (``default_normal``), its luminance [cd/m2] and how it was made."""

    model: object
    rgb: np.ndarray
    omega: np.ndarray
    normal: np.ndarray
    lum: np.ndarray
    #: How it was cut out and reduced (``core.fisheye.working.working_picture``).
    info: object = None


def _working(img, lens_model, opts):
    """The working picture (``_Working``: the circle cut out and reduced to the texture's
    resolution), the picture's saturation mask (the options', the merge's mask file beside it,
    or None) and the working picture's."""
    full_sat = opts.saturation_mask if opts.saturation_mask is not None else \
        load_saturation_mask(img, np.shape(img.rgb)[:2])
    if full_sat is not None:
        full_sat = np.asarray(full_sat, dtype=bool)
    rgb, model, work_sat, info = working_picture(img.rgb, lens_model, opts.texture_width,
                                                 full_sat)
    rgb = rgb.astype(np.float64)
    omega, _ = model.geometry()
    if not np.any((relative_luminance(rgb) > 0) & (omega > 0)):
        raise SkylightError("pixel check: the image circle is all black; wrong circle or an "
                            "empty picture")
    work = _Working(model, rgb, omega, default_normal(model), luminance_cd_m2(rgb), info)
    return work, full_sat, work_sat


def _import_kind(kind, work, warnings):
    """The picture's kind, 'sky' or 'interior' (``kind`` given, or found for 'auto' by
    :func:`core.ibl.kind.classify_view`, then said in ``warnings`` for an interior), and what
    was found (or None)."""
    if kind not in KINDS:
        raise SkylightError(f"import kind {kind!r}: use sky, interior or auto")
    if kind != "auto":
        return kind, None
    found = classify_view(work.model, work.rgb)
    if found.kind == "interior":
        warnings.append(f"the picture looks like an interior, not a sky ({found.reason}): "
                        "imported as --kind interior, with its statistics and no sun lamps; "
                        "give --kind sky to extract lamps from it")
    return found.kind, found


def _clipped_region(work, work_sat):
    """A sky's clipped sun: the saturated pixels inside the circle (the merge's mask, else a
    saturated plateau of the luminance) and how they were found; (None, None) if none."""
    if work_sat is not None:
        sat = np.asarray(work_sat, dtype=bool) & (work.omega > 0)
        if sat.any():
            return sat, "merge mask"
    sat = saturated_plateau(work.lum, work.omega)
    return sat, ("saturated plateau" if sat is not None else None)


def _sun_direction(site, when):
    """The sun's unit direction (3,) at the site and time, or None without both."""
    if site is None or when is None:
        return None
    pos = sun_position(when, site.latitude, site.longitude, getattr(site, "elevation", 0.0))
    return np.asarray(pos.direction, dtype=np.float64).reshape(3)


def _fill(opts, model, interior):
    """What fills the directions the picture does not see (``resample.Fill``): the options'
    kind, 'auto' meaning the fill picture if given, else the ground below an upward sky, else
    black."""
    fill_kind = opts.fill
    if fill_kind == "auto":
        fill_kind = "image" if opts.fill_image else ("ground" if model.axis[2] > 0.999
                                                     and not interior else "black")
    if fill_kind != "image":
        return Fill(fill_kind, opts.ground_reflectance)
    if not opts.fill_image:
        raise SkylightError("fill 'image' needs a second picture (--fill-image)")
    second = _read(opts.fill_image)
    check_pixels(second.rgb)
    m2 = picture_model(second)
    if not m2.source.endswith("header"):
        # without one its orientation would silently be a sky dome's, the same directions
        raise SkylightError(f"the fill picture {opts.fill_image} has no VIEW= or FISHEYE= "
                            "header giving its orientation; write it with one (rpict -vd, "
                            "skylight sky --format fisheye) or use --fill ground or black")
    return Fill("image", opts.ground_reflectance, m2, second.rgb)


def _calibrate_working(work, lens_model, rgb, request, saturated):
    """Calibrate the whole picture ``rgb`` (:func:`core.calibration.calibrate`, as the merge
    does) and apply the factor to the working picture; returns the calibration (or None).

    A measured illuminance calibrates the picture unless the sun is clipped: then the
    measurement sets the sun lamp instead, and this is not called."""
    calibration = calibrate(lens_model, rgb, request, saturated)
    if calibration is not None:
        apply_calibration(work.rgb, calibration)
        work.lum = luminance_cd_m2(work.rgb)
    return calibration


def _extraction(opts, work, fill, e_h):
    """A sky's concentrated sources (``sources.extract_sources``) above the fill's luminance
    (a ground fill's, from the horizontal illuminance ``e_h`` [lx]), or None if not asked."""
    if not opts.extract:
        return None
    fill_lum = fill.ground_reflectance * e_h / math.pi if fill.kind == "ground" else 0.0
    return extract_sources(work.model, work.rgb, opts.threshold_cd_m2, opts.percentile,
                           opts.max_diameter_deg, fill_lum, opts.keep, work.normal,
                           opts.min_share)


def _first_report(img, lens_model, work, kind, found, e_image, e_h):
    """The import's report before the lamps: the geometries, the kind, the illuminances [lx]."""
    return {"image": str(getattr(img, "path", "")), "geometry": lens_model.describe(),
            "working": {**work.info.as_dict(), "geometry": work.model.describe()},
            "kind": kind, "kind_found": (None if found is None else
                                         {"reason": found.reason, **found.figures}),
            "image_illuminance_lux": e_image, "image_horizontal_illuminance_lux": e_h,
            "sensor_normal": [float(v) for v in work.normal]}


def _extracted(extraction, rgb):
    """(sources, lamps, residual picture) of an extraction, or none and the whole picture."""
    if extraction is None:
        return [], [], rgb
    return list(extraction.sources), extraction.lamps(), extraction.residual


def _clipped_sun(work, clipped, extraction, measurement, warnings, report):
    """(sources, lamps, residual) of the extraction with a clipped sun handled: ``clipped`` is
    (the saturated pixels or None, how they were found); with a ``measurement`` the sun's
    sources become one lamp (:func:`_measured_sun`), without one a warning says the picture
    under-reports the sun."""
    sat, sat_source = clipped
    extracted = _extracted(extraction, work.rgb)
    if sat is None:
        return extracted
    report["clipped_sun"] = {"found_by": sat_source, "pixels": int(sat.sum())}
    if measurement is not None:
        return _measured_sun(work, sat, extraction, extracted, measurement, warnings,
                             report["clipped_sun"])
    warnings.append("clipped sun: the sun's region is saturated ("
                    f"{sat_source}), so the picture under-reports it; give the measured "
                    "illuminance (--calibrate-lux) with --site and --time to set the sun "
                    "lamp from the measurement")
    return extracted


def _measured_sun(work, sat, extraction, extracted, measurement, warnings, info):
    """Replace the clipped sun's sources by one lamp at the computed sun, set from the measured
    illuminance less what the rest gives (``sun.clipped_sun_lamp``).

    ``measurement`` is (sun direction (3,), measured illuminance [lx], day of year); the lamp's
    notes go into ``warnings`` and its figures into ``info``. Returns (sources, lamps,
    residual) without the clipped sun.
    """
    sources, lamps, residual = extracted
    sun_pos, lux, day = measurement
    model, rgb, normal = work.model, work.rgb, work.normal
    hit = []
    if extraction is not None:
        labels = np.unique(extraction.labels[sat])
        hit = [int(k) for k in labels[labels > 0]]
    keep_idx = [i for i, s in enumerate(sources) if s.mask_index not in hit]
    e_others = sum(lamps[i].normal_illuminance_lux * max(0.0, float(lamps[i].direction @ normal))
                   for i in keep_idx)
    e_res = illuminance_lux(model, residual, normal)
    if extraction is None:
        e_res -= illuminance_lux(model, rgb * sat[..., None], normal)
    lamp, notes, figures = clipped_sun_lamp(sun_pos, lux, e_res + e_others, normal, day)
    warnings += notes
    info.update(figures)
    sources = [sources[i] for i in keep_idx]
    lamps = [lamps[i] for i in keep_idx]
    if lamp is not None:
        lamps.insert(0, lamp)
    if extraction is None:
        residual = rgb * (~sat)[..., None]
    return sources, lamps, residual


def _check_orientation(model, sources, sun_pos, warnings, report):
    """Compare the brightest source, if it is sun-like, with the computed sun
    (``sun.orientation_check``): its figures into ``report``, a warning into ``warnings``."""
    if sun_pos is None or not sources:
        return
    brightest = max(sources, key=lambda s: s.normal_illuminance_lux)
    if brightest.peak_luminance_cd_m2 > 1e5 or brightest.share_of_illuminance > 0.2:
        warning, info = orientation_check(model, brightest.direction, sun_pos)
        report["orientation_check"] = info
        if warning:
            warnings.append(warning)


def _texture(work, residual, width, fill, e_h, lamps):
    """The residual resampled into the world texture (``resample.to_equirect``) and the
    texture's illuminance at the sensor normal [lx], checked finite with the lamps."""
    resampled = to_equirect(work.model, residual, width, fill, horizontal_lux=e_h)
    e_tex = texture_illuminance_lux(resampled.texture, work.normal)
    if not (np.all(np.isfinite(resampled.texture)) and math.isfinite(e_tex)
            and all(math.isfinite(lamp.normal_illuminance_lux) for lamp in lamps)):
        raise SkylightError("the imported texture or lamps are not finite (the picture's pixels "
                            "or the calibration overflow); scale the picture down, or check the "
                            "meter reading")
    return resampled, e_tex


def _closing_report(sources, resampled, calibration, extraction, warnings):
    """The report's last entries: the sources, the fill, the calibration, the extraction's
    settings and the warnings."""
    return {"sources": [s.as_dict() for s in sources], "fill": resampled.info,
            "calibration": calibration.as_dict() if calibration else None,
            "extraction": extraction.settings if extraction is not None else None,
            "warnings": warnings}


def _energy_balance(e_image, e_tex, lamps, normal):
    """The texture's and the lamps' illuminance at ``normal`` [lx] and their sum's balance
    against the picture's ``e_image`` [lx] (-)."""
    e_lamps = sum(lamp.normal_illuminance_lux
                  * max(0.0, float(np.asarray(lamp.direction) @ normal)) for lamp in lamps)
    return {"texture_illuminance_lux": e_tex, "lamps_illuminance_lux": e_lamps,
            "energy_balance": (e_tex + e_lamps) / e_image - 1.0 if e_image > 0 else None}


def _lighting(opts, img, texture, lamps, metadata):
    """The ``WorldLighting`` of the import and its provenance."""
    image_path = str(getattr(img, "path", ""))
    lighting = WorldLighting(texture=texture, suns=lamps, metadata=metadata,
                             north_offset_deg=float(opts.north_offset_deg))
    provenance = Provenance.of(sky=metadata["sky"], site=opts.site, when=opts.when,
                               inputs=[image_path] if image_path else [],
                               settings={k: v for k, v in metadata.items()
                                         if k not in ("sky", "site", "time")})
    return lighting, provenance


def interior_statistics(model, rgb, lum, omega):
    """An interior view's figures: its luminance statistics and the illuminance at the lens.

    The luminance statistics over the image circle [cd/m2] (per pixel, and the
    solid-angle-weighted mean) and the illuminance at the lens [lx] on the planes facing the
    optical axis, up and down (the seed paper's Eq. 1).

    Parameters
    ----------
    model : core.fisheye.FisheyeModel
        The working picture's geometry.
    rgb : ndarray (H, W, 3)
        The working picture, calibrated [W/(sr m2)].
    lum : ndarray (H, W)
        Its luminance K Y [cd/m2].
    omega : ndarray (H, W)
        Its pixels' solid angles [sr] (``model.geometry()``).

    Returns
    -------
    dict
        ``luminance_statistics``'s figures [cd/m2], ``solid_angle_mean_cd_m2`` [cd/m2],
        ``solid_angle_sr`` [sr] and ``illuminance_lux`` {'optical_axis', 'horizontal_up',
        'horizontal_down'} [lx].

    References
    ----------
    .. [1] M. Inanici, "Evaluation of high dynamic range image-based sky models in lighting
       simulation", LEUKOS 7 (2010) 69-84, Eq. 1.

    Examples
    --------
    A uniform upward view of 179 cd/m2: the hemisphere's 2 pi sr and pi x 179 = 562.35 lx:

    >>> from skylight_addon.core.fisheye import FisheyeModel
    >>> model = FisheyeModel(32, 32)
    >>> omega, _ = model.geometry()
    >>> rgb = np.ones((32, 32, 3))
    >>> stats = interior_statistics(model, rgb, np.full((32, 32), 179.0), omega)
    >>> print(f"{stats['solid_angle_mean_cd_m2']:.1f} {stats['solid_angle_sr'] / math.pi:.4f}")
    179.0 2.0000
    >>> print(f"{stats['illuminance_lux']['horizontal_up']:.2f}")
    562.35
    """
    inside = omega > 0
    stats = luminance_statistics(lum, inside)
    stats["solid_angle_mean_cd_m2"] = float(np.sum(lum * omega) / np.sum(omega))
    stats["solid_angle_sr"] = float(np.sum(omega))
    axis = np.asarray(model.axis, dtype=np.float64)
    stats["illuminance_lux"] = {
        "optical_axis": illuminance_lux(model, rgb, axis),
        "horizontal_up": illuminance_lux(model, rgb, (0.0, 0.0, 1.0)),
        "horizontal_down": illuminance_lux(model, rgb, (0.0, 0.0, -1.0))}
    return stats


def _day_of_year(when):
    return None if when is None else int(when.timetuple().tm_yday)


def sources_document(result):
    """The content of an import's sources.json: each source and lamp, and the import's facts.

    Parameters
    ----------
    result : ImportResult
        The import.

    Returns
    -------
    dict
        The picture, its illuminances [lx], the extraction threshold [cd/m2], the sources, the
        lamps (direction, normal illuminance [lx], angular diameter [deg], strength [W/m2],
        colour), the energy balance [-], calibration, clipped sun, orientation check, geometry and
        warnings; plain data for JSON.
    """
    rep = result.report
    return {"image": rep.get("image"),
            "image_illuminance_lux": rep.get("image_illuminance_lux"),
            "image_horizontal_illuminance_lux": rep.get("image_horizontal_illuminance_lux"),
            "threshold_cd_m2": (result.extraction.threshold_cd_m2 if result.extraction else None),
            "sources": rep.get("sources", []),
            "lamps": [{"name": l.name, "direction": [float(v) for v in l.direction],
                       "normal_illuminance_lux": float(l.normal_illuminance_lux),
                       "angular_diameter_deg": float(l.angular_diameter_deg),
                       "strength_w_m2": float(l.strength_w_m2),
                       "color": [float(c) for c in l.color]} for l in result.lighting.suns],
            "energy_balance": rep.get("energy_balance"),
            "calibration": rep.get("calibration"), "clipped_sun": rep.get("clipped_sun"),
            "orientation_check": rep.get("orientation_check"), "geometry": rep.get("geometry"),
            "warnings": result.warnings}


def preview_image(result, size=512):
    """An 8-bit preview of the imported picture: log tone map, the image circle and the sources.

    Parameters
    ----------
    result : ImportResult
        The import.
    size : int
        The preview's longer side [px].

    Returns
    -------
    ndarray uint8 (h, w, 3)
        The preview; the circle drawn in green, the nine strongest lamps in red and numbered,
        the others in orange.

    Raises
    ------
    SkylightError
        When Pillow, which draws it, is not installed.
    """
    require("PIL", "The import preview")
    from PIL import Image, ImageDraw  # optional wheel (core.optional): only previews need it

    m = result.working_model or result.model
    rgb = result.rgb
    step = max(1, -(-max(m.width, m.height) // (2 * size)))  # tone-map at about twice its size
    if step > 1:
        h, w = rgb.shape[0] // step * step, rgb.shape[1] // step * step
        rgb = rgb[:h, :w].reshape(h // step, step, w // step, step, 3).mean(axis=(1, 3))
    im = Image.fromarray(log_tone_map(rgb))
    scale = size / max(m.width, m.height)
    im = im.resize((max(1, int(m.width * scale)), max(1, int(m.height * scale))))
    draw = ImageDraw.Draw(im)
    cx, cy, rx, ry = m.cx * scale, m.cy * scale, m.rx * scale, m.ry * scale
    draw.ellipse([cx - rx, cy - ry, cx + rx, cy + ry], outline=(0, 255, 0), width=2)
    for i, lamp in enumerate(result.lighting.suns):
        row, col = m.pixel_of_directions(np.asarray(lamp.direction))
        if not np.isfinite(row):
            continue
        r = max(4.0, lamp.angular_diameter_deg / m.projection.fov_deg * 2 * rx / 2)
        x, yv = float(col) * scale, float(row) * scale
        strong = i < 9
        draw.ellipse([x - r, yv - r, x + r, yv + r], outline=(255, 0, 0) if strong else
                     (255, 160, 0), width=2 if strong else 1)
        if strong:
            draw.text((x + r + 2, yv - 6), str(i + 1), fill=(255, 64, 64))
    return np.asarray(im)


def _measurement_metadata(opts, calibration, clipped_with_measure):
    """Site, time and the measured reading of an import, as flat strings and numbers."""
    meta = {}
    if opts.site is not None:
        meta["site"] = opts.site.as_text()
    if opts.when is not None:
        meta["time"] = opts.when.isoformat()
    request = opts.calibration
    if request.lux is not None:
        meta["measured_illuminance_lux"] = float(request.lux)
        meta["measured_illuminance_used_for"] = ("the clipped sun's lamp" if clipped_with_measure
                                                 else "calibration")
    if request.luminance_cd_m2 is not None:
        meta["measured_luminance_cd_m2"] = float(request.luminance_cd_m2)
    if calibration is not None:
        meta["calibration_method"] = calibration.method
    return meta


#: The files an import writes into its output folder (the texture's name is the default one).
IMPORT_FILES = ("sky_texture.exr", "sources.json", "preview.png", "import.json")


def import_output_paths(out_dir, overwrite=False, texture_name="sky_texture.exr"):
    """The four outputs of an import in ``out_dir``, checked writable all together.

    Texture, sources, preview and report; so a caller can check before the import's work. The
    folder is made when the outputs are written.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        The output folder (made by :func:`write_import` if it does not exist; its parent must).
    overwrite : bool
        Replace outputs that exist already.
    texture_name : str
        The texture's file name.

    Returns
    -------
    dict of str to pathlib.Path
        'texture', 'sources', 'preview' and 'report' paths.

    Raises
    ------
    SkylightError
        When the folder can be neither found nor made, or an output exists already (unless
        ``overwrite``) or cannot be written.
    """
    out = check_new_folder(out_dir)
    paths = {"texture": out / texture_name, "sources": out / "sources.json",
             "preview": out / "preview.png", "report": out / "import.json"}
    for path in paths.values():   # all four or none: no half-written import
        check_writable(path, overwrite, new_folder=True)
    return paths


def write_import(result, out_dir, overwrite=False, texture_name="sky_texture.exr"):
    """Write an import's texture (float EXR), sources.json, preview.png and import.json.

    All four are written in a staging folder and moved into ``out_dir`` together: nothing is
    written when any of them exists already (unless ``overwrite``), and a failed write leaves
    none.

    Parameters
    ----------
    result : ImportResult
        The import.
    out_dir : str or pathlib.Path
        The output folder.
    overwrite : bool
        Replace outputs that exist already.
    texture_name : str
        The texture's file name.

    Returns
    -------
    dict of str to pathlib.Path
        The paths written (:func:`import_output_paths`).

    Raises
    ------
    SkylightError
        When an output exists or cannot be written, a write fails (a full disk, a read-only
        folder), or Pillow is not installed.
    """
    require("PIL", "The import preview")
    from PIL import Image  # optional wheel (core.optional): only previews need it

    paths = import_output_paths(out_dir, overwrite, texture_name)
    tex = result.lighting.texture
    provenance = result.provenance
    names = [path.name for path in paths.values()]
    # all four written in a staging folder and moved together; a folder made here is removed
    # again when the writes fail
    with output_folder(out_dir) as out, staging_folder(out, ".skylight-import-") as folder:
        staged = {key: folder.path / path.name for key, path in paths.items()}
        try:
            write_exr(staged["texture"], {"R": tex[..., 0], "G": tex[..., 1],
                                          "B": tex[..., 2]}, provenance=provenance)
            write_json(staged["sources"], sources_document(result), provenance=provenance)
            write_png(staged["preview"], Image.fromarray(preview_image(result)),
                      provenance.with_settings(geometry=result.model.describe()))
            write_json(staged["report"], result.report, provenance=provenance)
            folder.move_into(out, names, overwrite)
        except OSError as err:  # a full disk, a folder made read-only
            raise write_failure(err, out, "the import's outputs") from None
    return paths


#: Options of an ``hdr:IMAGE[,key=value...]`` sky spec besides the lens's
#: (``core.fisheye.LENS_SPEC_KEYS``): the field each sets, of the ``CalibrationRequest``
#: ("calibration") or of the ``ImportOptions`` themselves ("import"), and its type.
HDR_SPEC_KEYS = {"lux": ("calibration", "lux", float),
                 "threshold": ("import", "threshold_cd_m2", float),
                 "percentile": ("import", "percentile", float),
                 "diameter": ("import", "max_diameter_deg", float),
                 "fill": ("import", "fill", str),
                 "ground": ("import", "ground_reflectance", float),
                 "fill_image": ("import", "fill_image", str),
                 "extract": ("import", "extract", bool),
                 "min_share": ("import", "min_share", float), "kind": ("import", "kind", str),
                 "lens": ("lens", "lens_calibration", str)}  # deprecated: lens_calibration


def parse_hdr_spec(argument):
    """An ``hdr:`` sky spec ``IMAGE[,key=value,...]`` read as a picture path and its import options.

    Keys in ``core.fisheye.LENS_SPEC_KEYS`` and ``HDR_SPEC_KEYS``; ``mirror`` alone means
    mirror=1, ``centre=X:Y`` sets the circle centre [px].

    Parameters
    ----------
    argument : str
        The spec (without its ``hdr:`` prefix).

    Returns
    -------
    path : str
        The picture.
    options : ImportOptions
        Its lens (``LensGeometry``), calibration (``CalibrationRequest``, ``lux`` [lx]) and
        import settings.

    Raises
    ------
    SkylightError
        For a spec without a picture, an unknown key, a value that does not read, or a
        calibration or lens the options refuse.

    Examples
    --------
    >>> path, options = parse_hdr_spec("sky.hdr,view=up,fov=186,lux=102000,extract=0")
    >>> path, options.lens.view, options.lens.fov_deg, options.calibration.lux, options.extract
    ('sky.hdr', 'up', 186.0, 102000.0, False)
    """
    parts = [p.strip() for p in str(argument).split(",")]
    path = parts[0]
    given = {"lens": {}, "calibration": {}, "import": {}}
    notes = []
    if not path:
        raise SkylightError("hdr: sky spec needs an image path, e.g. hdr:sky.hdr,view=up")
    for part in parts[1:]:
        key, sep, value = part.partition("=")
        key = key.strip().lower().replace("-", "_")
        if key in LENS_SPEC_KEYS:
            (where, name), kind = ("lens", LENS_SPEC_KEYS[key][0]), LENS_SPEC_KEYS[key][1]
        elif key in HDR_SPEC_KEYS:
            where, name, kind = HDR_SPEC_KEYS[key]
        else:
            raise SkylightError(f"hdr: unknown option {key!r}; valid: "
                                + ", ".join([*LENS_SPEC_KEYS, *HDR_SPEC_KEYS]))
        if key == "lens":
            notes.append(warn_deprecated("the hdr: option lens=FILE", "lens_calibration=FILE",
                                         stacklevel=3))
        given[where][name] = spec_value(key, kind, sep, value)
    return path, ImportOptions(lens=LensGeometry(**given["lens"]),
                               calibration=CalibrationRequest(**given["calibration"]),
                               notes=notes, **given["import"])


def hdr_lighting(argument, site, when, diffuse_horizontal_lux, zenith_luminance, width,
                 north_offset_deg):
    """The world lighting of an ``hdr:IMAGE[,options]`` sky spec, as ``core.lighting`` builds skies.

    Parameters
    ----------
    argument : str
        The spec (:func:`parse_hdr_spec`).
    site : core.site.Site or None
        Where the picture was taken (for the sun's position and a clipped sun's lamp).
    when : datetime.datetime or None
        When it was taken (timezone-aware).
    diffuse_horizontal_lux : float or None
        Must be None: an hdr: sky takes its level from the picture [lx].
    zenith_luminance : float or None
        Must be None [cd/m2].
    width : int
        The texture's width [texels].
    north_offset_deg : float
        The scene's north offset [deg clockwise].

    Returns
    -------
    core.world.WorldLighting
        The imported texture and lamps; the import's warnings and energy balance in its
        metadata.

    Raises
    ------
    SkylightError
        For a diffuse illuminance or zenith luminance given, and what :func:`import_fisheye`
        refuses.
    """
    if diffuse_horizontal_lux is not None or zenith_luminance is not None:
        raise SkylightError("an hdr: sky takes its level from the picture; calibrate it with "
                            "lux=E (measured illuminance) instead of Dv or Lz")
    path, opts = parse_hdr_spec(argument)
    opts.site, opts.when = site, when
    opts.texture_width = int(width)
    opts.north_offset_deg = float(north_offset_deg)
    result = import_fisheye(path, opts)
    lighting = result.lighting
    lighting.metadata["warnings"] = list(result.warnings)
    lighting.metadata["energy_balance"] = result.report.get("energy_balance")
    return lighting
