"""The whole assembly, used alike by ``skylight merge`` and the "Assemble HDR" operator.

frames -> response (profile, .rsp, recovery, or linear for RAW) -> merge per aperture (streaming,
deghosting, saturation mask) -> vignetting per aperture -> ND colour correction -> combination ->
absolute units from EXIF (``absolute``) -> calibration -> picture + mask + record. Everything is
checked and computed before the first file is written; inputs are only read. The lens geometry
the options give (or assume, which the result's notes say) goes into the picture's header, so
later steps read it from the file.
"""

from dataclasses import dataclass, field
from pathlib import Path

from .. import calibration as cal, fisheye
from ..atomic import check_writable, write_failure
from ..deprecation import warn_deprecated
from ..errors import SkylightError
from .absolute import exif_scale
from .dual_aperture import check_frames_per_aperture, merge_apertures
from .frames import LDR_SUFFIXES, RAW_SUFFIXES, load_bracket
from .output import EXR_SUFFIXES, HDR_SUFFIXES, sidecar_paths, write_merged
from .response import load_response, recover_response
from ..fisheye import canonical_projection, geometry_header
from ..fisheye.working import calibration_factor, working_picture
from ..imageio import read_image
from .colorchecker import fit_correction, read_patches, sample_patches
from .vignetting import load_vignetting, VignettingPicture


@dataclass
class AssembleOptions:
    """Settings of one assembly (the CLI's options and the operator's properties).

    Units: ``nd_transmittance`` [0..1]; ``calibrate_lux`` [lx]; ``calibrate_luminance`` [cd/m2];
    ``region`` (x, y, w, h) [px] (``core.calibration``); ``scale`` a plain calibration factor
    [-]; ``projection`` a fisheye projection and ``fov_deg`` its field of view [deg];
    ``centre_px`` (x, y) and ``radius_px`` of the image circle [px]; ``north_deg`` [deg];
    ``chart_corners`` (x1, y1, ..., x4, y4) [px] of the ColorChecker grid in
    ``nd_chart_image``; ``vignetting_projection``, ``vignetting_fov_deg`` and
    ``vignetting_size_px`` the picture a Radiance ``.cal`` vignetting file or a table of
    normalised radii was written for (``vignetting``).

    ``lens`` ('PROJECTION:FOV'), ``centre`` and ``radius`` are the deprecated spellings of
    ``projection`` and ``fov_deg``, ``centre_px`` and ``radius_px`` (accepted for one release).
    """

    frames: list
    out: str
    exposure_list: str = None
    profile: str = None
    recover: str = None
    save_profile: str = None
    vignetting: str = None
    projection: str = None
    fov_deg: float = None
    centre_px: tuple = None
    radius_px: float = None
    view: str = "up"
    north_deg: float = 0.0
    nd_transmittance: float = 1.0
    nd_f_number: float = None
    nd_colour_patches: str = None
    nd_chart_image: str = None
    chart_corners: tuple = None
    calibrate_lux: float = None
    meter_orientation: str = "horizontal"
    calibrate_luminance: float = None
    region: tuple = None
    scale: float = None
    #: Whose picture ``scale`` was found for: "skylight" or "hdrgen" (core.calibration).
    scale_from: str = "skylight"
    vignetting_projection: str = None
    vignetting_fov_deg: float = None
    vignetting_size_px: int = None
    reading_time: str = ""
    deghost: bool = True
    align: bool = False
    white_balance: str = "camera"
    overwrite: bool = False
    command: str = ""
    lens: str = None
    centre: tuple = None
    radius: float = None

    def __post_init__(self):
        if self.lens is not None:
            warn_deprecated("AssembleOptions(lens='PROJECTION:FOV')",
                            "AssembleOptions(projection=..., fov_deg=...)")
            self.projection, self.fov_deg = parse_lens(self.lens)
            self.lens = None
        for old, new in (("centre", "centre_px"), ("radius", "radius_px")):
            if getattr(self, old) is not None:
                warn_deprecated(f"AssembleOptions({old}=...)", f"AssembleOptions({new}=...)")
                setattr(self, new, getattr(self, old))
                setattr(self, old, None)

    @property
    def lens_given(self):
        """True when the options describe the lens (projection, field of view or circle)."""
        return any(v is not None for v in (self.projection, self.fov_deg, self.centre_px,
                                           self.radius_px))


@dataclass
class AssembleResult:
    """Files written and the record of how the picture was made."""

    written: list
    record: dict
    notes: list = field(default_factory=list)

    @property
    def warnings(self):
        """The notes and the calibration's warning, if any: what to tell the user."""
        details = (self.record.get("calibration") or {}).get("details") or {}
        return self.notes + ([details["warning"]] if details.get("warning") else [])


def expand_frames(items):
    """Frame paths from files and folders (a folder gives its JPEG/TIFF/PNG/RAW files by name)."""
    paths = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(q for q in p.iterdir()
                           if q.is_file() and q.suffix.lower() in LDR_SUFFIXES + RAW_SUFFIXES)
            if not found:
                raise SkylightError(f"{p}: folder holds no JPEG, TIFF, PNG or RAW frames; give "
                                    "the capture session's folder or the frame files")
            paths.extend(found)
        else:
            paths.append(p)
    return paths


def parse_numbers(text, n, what):
    """``n`` comma-separated numbers from ``text`` as a tuple of floats (``what`` names the
    setting in the error), e.g. chart corners 'x1,y1,...,x4,y4' [px]; the CLI and the operator
    parse their option strings with it."""
    try:
        values = tuple(float(v) for v in str(text).split(","))
    except ValueError:
        values = ()
    if len(values) != n:
        raise SkylightError(f"{what} {text!r}: expected {n} comma-separated numbers")
    return values


def parse_lens(text):
    """The deprecated 'PROJECTION[:FOV_DEG]' lens text -> (projection, fov_deg)."""
    name, _, fov = str(text).partition(":")
    try:
        return canonical_projection(name.strip()), float(fov) if fov else 180.0
    except ValueError as err:
        raise SkylightError(f"lens {text!r}: expected PROJECTION[:FOV_DEG], e.g. "
                            "equidistant:180") from err


def fisheye_for(bracket, options, read):
    """The FisheyeModel of the bracket's pictures, oriented as the options say (equidistant
    and 180 degrees unless given; the circle detected in the middle frame unless given); what
    it assumes is in its ``assumed``."""
    h, w = bracket.shape
    assumed = []
    if options.projection is None:
        assumed.append("equidistant projection (no --projection)")
    if options.fov_deg is None:
        assumed.append("180-degree field of view (no --fov)")
    projection = fisheye.Projection(options.projection or "equidistant",
                                    180.0 if options.fov_deg is None else options.fov_deg)
    if options.centre_px is not None or options.radius_px is not None:
        cx, cy = options.centre_px if options.centre_px is not None else (w / 2.0, h / 2.0)
        r = options.radius_px if options.radius_px is not None else min(w, h) / 2.0
        source = "given"
        if options.centre_px is None:
            assumed.append(f"circle centre at the picture's centre {cx:g},{cy:g} px "
                           "(no --centre)")
        if options.radius_px is None:
            assumed.append(f"circle radius {r:g} px, half the picture's height (no --radius)")
    else:
        frame = bracket.frames[len(bracket.frames) // 2]
        circle = fisheye.detect_circle(read(frame).astype("float32"), relative_threshold=0.05)
        cx, cy, r = circle.cx, circle.cy, circle.radius
        source = f"circle detected in {frame.path.name}"
        assumed.append(f"image circle detected in {frame.path.name}: centre {cx:.1f},{cy:.1f} "
                       f"px, radius {r:.1f} px (no --centre, --radius)")
    model = fisheye.FisheyeModel(w, h, projection, cx=cx, cy=cy, rx=r, ry=r, source=source,
                                 assumed=tuple(assumed))
    return fisheye.oriented(model, options.view, options.north_deg)


def assemble_hdr(options, progress=None):
    """Run the assembly; returns AssembleResult. Raises SkylightError before writing anything."""
    out = Path(options.out)
    if out.suffix.lower() not in HDR_SUFFIXES + EXR_SUFFIXES:
        raise SkylightError(f"{out}: output must be .hdr, .pic or .exr")
    targets = [out, *sidecar_paths(out)] + ([Path(options.save_profile)] if options.save_profile else [])
    for p in targets:
        check_writable(p, options.overwrite, new_folder=True)
    given = [name for name, value in (("--calibrate-lux", options.calibrate_lux),
                                      ("--calibrate-luminance", options.calibrate_luminance),
                                      ("--scale", options.scale)) if value is not None]
    if len(given) > 1:
        raise SkylightError(f"calibrate one way only, not with {' and '.join(given)}: a meter's "
                            "illuminance, a gray target's luminance or a plain factor")
    if options.scale_from != "skylight" and options.scale is None:
        raise SkylightError(f"--scale-from {options.scale_from} says whose picture a --scale "
                            "factor was found for: give the factor with --scale")
    if options.scale is not None:
        scale_record = cal.calibrate_by_factor(options.scale, options.reading_time,
                                                options.scale_from)
    if options.calibrate_luminance is not None and options.region is None:
        raise SkylightError("--calibrate-luminance needs the gray target's --region "
                            f"{cal.REGION_SYNTAX} [px]")
    if options.profile and options.recover:
        raise SkylightError("give a camera profile or ask for recovery, not both")
    for reading, unit in ((options.calibrate_lux, "lx"), (options.calibrate_luminance, "cd/m2")):
        if reading is not None:
            cal.check_reading(reading, unit)
    cal.check_reading_time(options.reading_time)  # a time, or a capture's START/END
    bracket = load_bracket(expand_frames(options.frames), options.exposure_list,
                           options.nd_transmittance, options.nd_f_number, options.white_balance)
    if options.region is not None:
        cal.region_mask(options.region, bracket.shape)  # inside the picture, before the work
    if options.calibrate_lux is not None:
        cal.check_meter_orientation(options.meter_orientation)
    # the user's files (vignetting, colour chart) before the slow steps (recovery, circle)
    vignetting = None
    if options.vignetting:
        vignetting = load_vignetting(options.vignetting, picture=_vignetting_picture(options))
        for n in bracket.f_numbers:
            vignetting.for_f_number(n)  # fails early for an unmeasured aperture
    matrix = None
    if options.nd_colour_patches and options.nd_chart_image:
        raise SkylightError("give the ColorChecker as patch values or as a picture with corners, "
                            "not both")
    if options.nd_colour_patches or options.nd_chart_image:
        if options.nd_colour_patches:
            patches = read_patches(options.nd_colour_patches)
            chart_source = Path(options.nd_colour_patches).name
        else:
            if options.chart_corners is None or len(options.chart_corners) != 8:
                raise SkylightError("the ColorChecker picture needs the grid's four corners "
                                    "x1,y1,...,x4,y4 (top-left, top-right, bottom-right, bottom-left)")
            patches = sample_patches(read_image(options.nd_chart_image).rgb, options.chart_corners)
            chart_source = Path(options.nd_chart_image).name
        matrix, rms = fit_correction(patches)
    step = (lambda a, b: (lambda f: progress(a + (b - a) * f))) if progress else (lambda a, b: None)
    check_frames_per_aperture(bracket)  # before a response is recovered from them
    if bracket.is_raw:
        response = recover_response(bracket)  # linear: RAW is read without a tone curve
        if options.profile:
            bracket.notes.append(f"RAW frames are read linearly; the response in "
                                 f"{Path(options.profile).name} was not used")
    elif options.profile:
        response = load_response(options.profile)
    else:
        # one aperture's frames only: vignetting and the ND's colour cast differ between apertures
        groups = bracket.by_aperture()
        source = max(groups, key=lambda g: len(g.frames))
        response = recover_response(source, options.recover or "debevec", progress=step(0.0, 0.2))
    read = lambda f: f.read_codes()  # noqa: E731
    # a gray target is weighed by solid angle where the lens is known (core.calibration)
    need_lens = options.vignetting or options.calibrate_lux is not None or options.lens_given
    model = fisheye_for(bracket, options, read) if need_lens else None
    notes = list(bracket.notes)
    if model is not None and model.assumed:
        notes.append(model.assumption_note())
    if vignetting is not None:
        notes.extend(vignetting.notes)
    result = merge_apertures(bracket, response, vignetting, nd_colour_matrix=matrix,
                             progress=step(0.2, 0.9), model=model, deghost=options.deghost,
                             align=options.align)
    absolute = exif_scale(bracket, response)
    cal.apply_factor(result.rgb, absolute.factor)
    if absolute.assumed:
        notes.append("absolute scale assumes " + "; ".join(absolute.assumed) + "; calibrate "
                     "to a meter reading (--calibrate-lux, --calibrate-luminance) or give "
                     "--scale")
    record = {"merge": result.metadata, "frames": result.metadata["frames"],
              "response": response.method, "response_details": response.details,
              "deghost": options.deghost, "aligned": options.align,
              "nd_transmittance": options.nd_transmittance, "absolute_scale": absolute.as_dict(),
              "notes": notes}
    if vignetting is not None:
        record["vignetting"] = vignetting.describe()
    if matrix is not None:
        record["nd_colour_correction"] = {"matrix": matrix.tolist(), "rms": rms,
                                          "chart": chart_source}
    calibration = None
    if options.calibrate_lux is not None:
        # Eq. 1 on the circle cut out and, for a large one, reduced (core.fisheye.working)
        work_rgb, work_model, work_sat, working = working_picture(
            result.rgb, model, 0, result.saturated, factor=calibration_factor(model))
        calibration = cal.calibrate_to_illuminance(
            work_model, work_rgb, options.calibrate_lux,
            cal.meter_normal(model, options.meter_orientation), options.reading_time, work_sat)
        del work_rgb, work_sat
        calibration.details["meter_orientation"] = options.meter_orientation
        calibration.details["fisheye"] = model.describe()
        calibration.details["working"] = working.as_dict()
    elif options.calibrate_luminance is not None:
        calibration = cal.calibrate_to_luminance(model, result.rgb, options.calibrate_luminance,
                                                 options.region, options.reading_time,
                                                 result.saturated)
    elif options.scale is not None:
        calibration = scale_record
    if calibration is not None:
        cal.apply_calibration(result.rgb, calibration)
        record["calibration"] = calibration.as_dict()
    view, geometry_lines = None, []
    if model is not None:
        record["fisheye"] = model.describe()
        view, geometry_lines = geometry_header(model)
    try:
        written = write_merged(out, result.rgb, result.saturated, record, view=view,
                               header_lines=geometry_lines, command=options.command,
                               overwrite=options.overwrite)
    except OSError as err:
        raise write_failure(err, out.parent, "the merged picture") from None
    if options.save_profile:
        try:
            written.append(response.save(options.save_profile, overwrite=options.overwrite,
                                         command=options.command))
        except BaseException as err:
            for p in written:
                Path(p).unlink(missing_ok=True)
            if isinstance(err, OSError):
                raise write_failure(err, Path(options.save_profile).parent,
                                    "the camera profile") from None
            raise
    if progress:
        progress(1.0)
    return AssembleResult(written, record, notes)


def _vignetting_picture(options):
    """The picture a vignetting file's radii refer to (``vignetting.VignettingPicture``)."""
    return VignettingPicture(options.vignetting_projection, options.vignetting_fov_deg,
                             options.vignetting_size_px)
