"""What a calibrated fisheye sky photograph says about its sky: the 145 Tregenza patches' mean
luminances, with the sun, the obstructions and the saturated pixels masked.

Steps: read the picture; its lens geometry from its header (a fisheye ``VIEW=`` or skylight's
``FISHEYE=`` line), as the import does, or from the lens options given
(``core.fisheye.picture_model``); refuse a picture that is no upward fisheye, that is uncalibrated (its
header says so and no illuminance is given to calibrate it) or whose pixels are bad; cut out the
image circle and reduce it to about ``FIT_DIAMETER_PX`` pixels across (block means keep the
flux); find the sun (given, from the site and time, or the brightest concentrated source that
the import would extract, or the centre of a clipped plateau); mask the pixels within
``sun_mask_deg`` of the sun, below ``min_altitude_deg``, those of the mask picture (obstructions)
and the saturated ones (the merge's mask or a clipped plateau); then every Tregenza patch [1] with
at least ``min_coverage`` of its solid angle left gets the solid-angle-weighted mean luminance of
its pixels left [cd/m2].

The pixels left are kept with their directions and solid angles, so that a model sky's patch
means are taken over exactly the same pixels (``core.skyfit.fit``).

References
----------
.. [1] P. R. Tregenza, "Subdivision of the sky hemisphere for luminance measurements",
   Lighting Research and Technology 19(1), 13-14, 1987 (``core.annual.reinhart`` with MF 1).
"""

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..annual.reinhart import (patch_altitudes_azimuths_deg, patch_of_direction,
                               patch_solid_angles_sr)
from ..equirect import angles_from_direction, direction_from_angles
from ..errors import SkylightError
from ..calibration import CalibrationRequest, calibrate
from ..fisheye import LensGeometry, check_pixels, describes_lens, illuminance_lux, picture_model
from ..fisheye.working import circle_box, working_picture
from ..ibl.sources import extract_sources
from ..ibl.sun import load_saturation_mask, saturated_plateau
from ..imageio import read_image
from ..limits import require_number
from ..optional import require
from ..photometry import luminance_cd_m2
from ..solar import sun_position

#: The picture is reduced to about this many pixels across its image circle.
FIT_DIAMETER_PX = 256
#: Number of Tregenza patches (MF 1 without the ground).
PATCHES = 145
#: A concentrated source is taken as the sun when its peak is this many times the median sky.
SUN_CONTRAST = 50.0
#: Below this median sky luminance [cd/m2] a picture is taken as uncalibrated (a daylit sky is
#: some 10^3 to 10^4 cd/m2; an 8-bit picture read as radiance holds 179 cd/m2 at most).
MIN_SKY_LUMINANCE_CD_M2 = 30.0


@dataclass
class FitOptions:
    """What a user sets for a fit (None: from the header or the default).

    Units: ``sun`` (altitude, azimuth clockwise from north) [deg]; ``sun_mask_deg``,
    ``min_altitude_deg``, ``north_deg`` [deg]; ``calibrate_lux`` the measured horizontal
    illuminance at the lens [lx]; ``min_coverage`` the share of a patch's solid angle that must
    be left unmasked [-]; ``mask`` a picture of the picture's size whose light pixels (>= 128)
    are obstructions; ``lens`` the picture's ``core.fisheye.LensGeometry``: what it states (a
    projection, field of view or lens calibration where the header gives none; north [deg],
    which overrides the header's) is used, the rest read from the header.
    """

    sun: tuple = None
    site: object = None
    when: object = None
    sun_mask_deg: float = 10.0
    min_altitude_deg: float = 0.0
    mask: str = None
    calibrate_lux: float = None
    min_coverage: float = 0.5
    lens: LensGeometry = field(default_factory=LensGeometry)

    def checked(self):
        """The options with their numbers checked (``core.limits``); a SkylightError else."""
        self.sun_mask_deg = require_number(self.sun_mask_deg, "sun mask radius [deg]", 0.0, 45.0)
        self.min_altitude_deg = require_number(self.min_altitude_deg, "minimum altitude [deg]",
                                               0.0, 60.0)
        self.min_coverage = require_number(self.min_coverage, "minimum patch coverage", 0.01, 1.0)
        if self.lens.north_deg is not None:
            self.lens = replace(self.lens, north_deg=require_number(
                self.lens.north_deg, "north [deg]", -360.0, 360.0))
        if self.calibrate_lux is not None:
            self.calibrate_lux = require_number(self.calibrate_lux, "measured illuminance [lx]",
                                                1e-3, 1e7)
        if self.sun is not None:
            alt, az = (float(v) for v in self.sun)
            require_number(alt, "sun altitude [deg]", 0.0, 90.0)
            require_number(az, "sun azimuth [deg]", -360.0, 720.0)
            self.sun = (alt, az % 360.0)
        return self


@dataclass
class SunEstimate:
    """Where the sun is and what the picture holds of it.

    ``direction`` world unit vector; ``found_by`` 'given', 'site and time', 'extracted source'
    (centred on its saturated pixels where it has some: 'extracted source, clipped plateau's
    centre'), 'clipped plateau' or None (no sun found); ``direct_normal_lux`` the extracted
    source's normal illuminance [lx] (None when none was extracted); ``clipped`` True when
    saturated pixels lie at the sun (its illuminance then a lower bound).
    """

    direction: np.ndarray = None
    found_by: str = None
    direct_normal_lux: float = None
    clipped: bool = False
    extracted_offset_deg: float = None

    @property
    def zenith_azimuth_deg(self):
        if self.direction is None:
            return None, None
        zen, az = angles_from_direction(self.direction)
        return float(zen), float(az)

    def as_dict(self):
        zen, az = self.zenith_azimuth_deg
        return {"found_by": self.found_by,
                "altitude_deg": None if zen is None else 90.0 - zen, "azimuth_deg": az,
                "direct_normal_lux": self.direct_normal_lux,
                "direct_horizontal_lux": (None if self.direct_normal_lux is None or zen is None
                                          else self.direct_normal_lux
                                          * max(0.0, math.cos(math.radians(zen)))),
                "clipped": self.clipped,
                "extracted_offset_deg": self.extracted_offset_deg}


@dataclass
class Observation:
    """The photograph's patches and the pixels they were taken over.

    ``patch_lum`` (145,) mean luminance of each patch [cd/m2] (NaN where not valid),
    ``valid`` (145,) bool, ``coverage`` (145,) unmasked share of each patch's solid angle;
    ``pixel_dir`` (N, 3), ``pixel_omega`` (N,) [sr] and ``pixel_patch`` (N,) 0..144 of the
    pixels in valid patches; ``sun`` a SunEstimate; ``model`` the working picture's geometry.
    """

    patch_lum: np.ndarray
    valid: np.ndarray
    coverage: np.ndarray
    pixel_dir: np.ndarray
    pixel_omega: np.ndarray
    pixel_patch: np.ndarray
    sun: SunEstimate
    model: object
    picture_model: object
    calibration_factor: float = 1.0
    counts: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    image: str = ""
    horizontal_illuminance_lux: float = None

    @property
    def patch_altitude_azimuth_deg(self):
        """Centre altitude and azimuth of the 145 patches [deg]."""
        alt, az = patch_altitudes_azimuths_deg(1)
        return alt[1:], az[1:]


def _read(image):
    if isinstance(image, (str, Path)):
        return read_image(image)
    return image


def _check_calibrated(img, options):
    """Refuse a picture whose header says its pixels are relative (an uncalibrated merge)."""
    if options.calibrate_lux is not None:
        return
    lines = [str(line) for line in getattr(img, "header", ()) or ()]
    lines += [f"{key} {value}" for key, value in (getattr(img, "metadata", {}) or {}).items()]
    for line in lines:      # a Radiance header's line, or an EXR's attribute
        text = line.lower()
        if "pixel_units" in text and ("uncalibrated" in text or "calibrate for cd/m2" in text):
            raise SkylightError(f"{getattr(img, 'path', 'the picture')} is not calibrated (its "
                                "header says its pixels are relative radiance); calibrate the "
                                "merge to a meter reading, or give the measured horizontal "
                                "illuminance (--calibrate-lux LUX)")


def _geometry(img, options):
    lens = options.lens
    given = lens.projection or lens.fov_deg or lens.lens_calibration
    if not given and not describes_lens(getattr(img, "header", ()), getattr(img, "view", None)):
        raise SkylightError(f"{getattr(img, 'path', '') or 'the picture'} has no fisheye VIEW= "
                            "or FISHEYE= header, so it is not known to be a fisheye sky picture; "
                            "give its lens (--projection and --fov, or --lens-calibration)")
    if lens.north_deg is not None:   # north is an upward picture's
        lens = replace(lens, view="up")
    model = picture_model(img, lens)
    if model.projection.name == "perspective":
        raise SkylightError("the picture is a perspective view, not a fisheye; give an "
                            "upward fisheye picture of the whole sky")
    if model.axis[2] < 0.999:
        raise SkylightError("the picture's lens does not look up at the zenith (axis "
                            f"{', '.join(f'{v:.3g}' for v in model.axis)}); give an upward "
                            "fisheye picture of the sky (or --north with an upward picture)")
    return model


def _reduce_mask(mask, working, shape):
    """A full-picture boolean mask reduced as the working picture: a block is masked when any of
    its pixels is."""
    x0, y0, x1, y1 = working.box
    f = working.factor
    h, w = shape
    out = np.zeros((h * f, w * f), dtype=bool)
    part = mask[y0:y1, x0:x1]
    out[:part.shape[0], :part.shape[1]] = part
    return out.reshape(h, f, w, f).any(axis=(1, 3))


def _read_mask(path, shape):
    require("PIL", "Reading the obstruction mask")
    from PIL import Image  # optional wheel (core.optional)

    if not Path(path).is_file():
        raise SkylightError(f"mask picture {path} does not exist; check the path")
    try:
        mask = np.asarray(Image.open(path).convert("L")) >= 128
    except OSError as err:
        raise SkylightError(f"mask picture {path} cannot be read ({err}); give a PNG") from None
    if mask.shape != tuple(shape):
        raise SkylightError(f"mask picture {path} is {mask.shape[1]}x{mask.shape[0]}, the sky "
                            f"picture {shape[1]}x{shape[0]}; give a mask of the picture's size "
                            "(white = obstructed)")
    return mask


def _find_sun(model, rgb, lum, omega, sky, options, saturated):
    """The sun's direction and its extracted source (SunEstimate)."""
    sun = SunEstimate()
    if options.sun is not None:
        sun.direction = direction_from_angles(90.0 - options.sun[0], options.sun[1])
        sun.found_by = "given"
    elif options.site is not None and options.when is not None:
        pos = sun_position(options.when, options.site.latitude, options.site.longitude,
                           getattr(options.site, "elevation", 0.0))
        sun.direction = np.asarray(pos.direction, dtype=np.float64).reshape(3)
        sun.found_by = "site and time"
    median = float(np.median(lum[sky])) if np.any(sky) else 0.0
    extraction = extract_sources(model, rgb)
    candidates = [s for s in extraction.sources if s.direction[2] > 0.0
                  and s.peak_luminance_cd_m2 >= SUN_CONTRAST * median]
    if sun.direction is not None and candidates:
        near = min(candidates, key=lambda s: float(np.arccos(np.clip(s.direction @ sun.direction,
                                                                     -1, 1))))
        offset = math.degrees(math.acos(float(np.clip(near.direction @ sun.direction, -1, 1))))
        if offset <= 5.0:
            sun.direct_normal_lux = float(near.normal_illuminance_lux)
            sun.extracted_offset_deg = offset
    elif candidates:
        best = max(candidates, key=lambda s: s.normal_illuminance_lux)
        sun.direction = np.asarray(best.direction, dtype=np.float64)
        sun.found_by = "extracted source"
        sun.direct_normal_lux = float(best.normal_illuminance_lux)
    if saturated is not None and np.any(saturated):
        d, _ = model.pixel_directions()
        clipped = saturated & (omega > 0)
        if sun.found_by == "extracted source":
            # a clipped sun's centre is its plateau's, not the centroid of the source, which
            # weighs the glare around it: the saturated pixels within 5 deg of the source
            clipped &= d @ sun.direction >= math.cos(math.radians(5.0))
        if sun.found_by in (None, "extracted source") and np.any(clipped):
            v = np.sum(d[clipped] * omega[clipped, None], axis=0)
            if v[2] > 0:
                sun.direction = v / np.linalg.norm(v)
                sun.found_by = ("clipped plateau" if sun.found_by is None
                                else "extracted source, clipped plateau's centre")
        if sun.direction is not None:    # saturated pixels at the sun: its E_n a lower bound
            near = d @ sun.direction >= math.cos(math.radians(5.0))
            sun.clipped = bool(np.any(saturated & near))
    return sun


def observe(image, options=None):
    """The Tregenza patches of a fisheye sky picture and the pixels they were taken over.

    Parameters
    ----------
    image : str, path-like or HdrImage
        A fisheye picture of the sky, calibrated (its header's factor, or ``calibrate_lux``).
    options : FitOptions or None
        The sun, masks, calibration and lens where the header gives none; None: the defaults.

    Returns
    -------
    Observation
        Each patch's mean luminance [cd/m2] and validity, the pixels' directions, solid angles
        [sr] and patches, and the sun found or given (module docstring).

    Raises
    ------
    SkylightError
        For an option out of range, a picture that cannot be read or is not calibrated, a lens
        geometry that does not fit it, or a mask of another size.

    References
    ----------
    .. [1] P. R. Tregenza, "Subdivision of the sky hemisphere for luminance measurements",
       Lighting Research and Technology 19(1), 13-14, 1987.
    """
    opts = (options or FitOptions()).checked()
    img = _read(image)
    check_pixels(img.rgb)
    _check_calibrated(img, opts)
    lens_model = _geometry(img, opts)
    shape = np.shape(img.rgb)[:2]
    merge_sat = load_saturation_mask(img, shape)
    user_mask = _read_mask(opts.mask, shape) if opts.mask else None
    rgb, model, sat, working = _working_sky(img.rgb, lens_model, merge_sat)
    notes = []
    if lens_model.assumed:
        notes.append(lens_model.assumption_note())
    omega, _ = model.geometry()
    calibration_factor = 1.0
    if opts.calibrate_lux is not None:   # the one driver: the whole picture, the merge's mask
        cal = calibrate(lens_model, img.rgb, CalibrationRequest(
            lux=opts.calibrate_lux, meter_orientation="horizontal"), merge_sat)
        calibration_factor = float(cal.factor)
        rgb = rgb * calibration_factor
    lum = luminance_cd_m2(rgb)
    directions, _ = model.pixel_directions()
    altitude = np.degrees(np.arcsin(np.clip(directions[..., 2], -1.0, 1.0)))
    sky = (omega > 0) & (altitude >= 0.0)
    if not np.any(sky & (lum > 0)):
        raise SkylightError("the picture's image circle holds no sky above the horizon; give an "
                            "upward fisheye picture of the sky")
    if sat is None:
        sat = saturated_plateau(lum, omega)
    sun = _find_sun(model, rgb, lum, omega, sky, opts, sat)
    masked = {"below_min_altitude": sky & (altitude < opts.min_altitude_deg)}
    if user_mask is not None:
        masked["obstruction"] = sky & _reduce_mask(user_mask, working, omega.shape)
    if sat is not None:
        masked["saturated"] = sky & sat
    if sun.direction is not None and opts.sun_mask_deg > 0:
        cos_sun = directions @ sun.direction
        masked["circumsolar"] = sky & (cos_sun >= math.cos(math.radians(opts.sun_mask_deg)))
    keep = sky.copy()
    for m in masked.values():
        keep &= ~m
    patch = np.where(keep, patch_of_direction(directions, 1) - 1, -1)  # 0..144, -1: not used
    _check_sky_left(lum[keep], opts)
    inside = patch >= 0
    p, w = patch[inside], omega[inside]
    patch_lum, valid, coverage = _patch_means(p, w, lum[inside], opts.min_coverage)
    in_valid = valid[p]
    counts = {name: int(m.sum()) for name, m in masked.items()}
    counts.update({"sky_pixels": int(sky.sum()), "pixels_used": int(in_valid.sum()),
                   "patches_used": int(valid.sum())})
    return Observation(
        patch_lum=patch_lum, valid=valid, coverage=coverage,
        pixel_dir=directions[inside][in_valid], pixel_omega=w[in_valid],
        pixel_patch=p[in_valid], sun=sun, model=model, picture_model=lens_model,
        calibration_factor=calibration_factor, counts=counts, notes=notes,
        image=str(getattr(img, "path", "")),
        horizontal_illuminance_lux=float(illuminance_lux(model, rgb, (0.0, 0.0, 1.0))))


def _working_sky(rgb, lens_model, merge_sat):
    """The working picture of the fit (``core.fisheye.working``): the circle cut out and
    reduced to about ``FIT_DIAMETER_PX`` across; (float64 pixels, its model, its saturation
    mask or None, how it was made)."""
    x0, y0, x1, y1 = circle_box(lens_model)
    factor = max(1, int(max(x1 - x0, y1 - y0) // FIT_DIAMETER_PX))
    work, model, sat, working = working_picture(
        rgb, lens_model, 2048, None if merge_sat is None else np.asarray(merge_sat, bool),
        factor=factor)
    return work.astype(np.float64), model, sat, working


def _check_sky_left(sky_lum, opts):
    """Refuse a sky with no pixel left by the masks, or one too dark to be calibrated."""
    if sky_lum.size == 0:
        raise SkylightError("every sky pixel is masked (sun mask, altitude cut, obstruction and "
                            "saturation masks); lower --sun-mask or --min-altitude, or check "
                            "the mask picture")
    median = float(np.median(sky_lum))
    if median < MIN_SKY_LUMINANCE_CD_M2 and opts.calibrate_lux is None:
        raise SkylightError(f"the sky's median luminance is {median:.3g} cd/m2, far below any "
                            "daylit sky's: the picture does not look calibrated; calibrate it "
                            "(skylight merge --calibrate-lux) or give --calibrate-lux LUX")


def _patch_means(patch, omega, lum, min_coverage):
    """Each Tregenza patch's solid-angle-weighted mean luminance [cd/m2] (NaN where the pixels
    used cover less than ``min_coverage`` of it), whether it is valid, and its coverage [-],
    from the pixels' patches (0..144), solid angles [sr] and luminances [cd/m2]."""
    solid = patch_solid_angles_sr(1)[1:]
    omega_sum = np.bincount(patch, weights=omega, minlength=PATCHES)
    flux = np.bincount(patch, weights=omega * lum, minlength=PATCHES)
    coverage = omega_sum / solid
    valid = coverage >= min_coverage
    if valid.sum() < 10:
        raise SkylightError(f"only {int(valid.sum())} of the 145 sky patches are left after "
                            "masking (10 at least are needed); lower --sun-mask, --min-altitude "
                            "or --min-coverage, or check the mask picture")
    with np.errstate(invalid="ignore", divide="ignore"):
        patch_lum = np.where(valid, flux / np.where(omega_sum > 0, omega_sum, 1.0), np.nan)
    return patch_lum, valid, coverage
