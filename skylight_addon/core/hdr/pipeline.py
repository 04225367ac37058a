"""The whole assembly, used alike by ``skylight merge`` and the "Assemble HDR" operator.

frames -> response (profile, .rsp, recovery, or linear for RAW) -> merge per aperture (streaming,
deghosting, saturation mask) -> vignetting per aperture -> ND colour correction -> combination ->
absolute units from EXIF (``absolute``) -> calibration -> picture + mask + record. Everything is
checked and computed before the first file is written; inputs are only read. The lens geometry
the options give (or assume, which the result's notes say) goes into the picture's header, so
later steps read it from the file.
"""

from dataclasses import dataclass, field, replace
from pathlib import Path

from .. import calibration as cal
from ..atomic import check_writable, write_failure
from ..calibration import CalibrationRequest
from ..deprecation import warn_deprecated
from ..errors import SkylightError
from ..fisheye import LensGeometry, geometry_header, model_for_image, parse_lens_text, read_lens
from ..imageio import read_image
from .absolute import exif_scale
from .colorchecker import fit_correction, read_patches, sample_patches
from .dual_aperture import check_frames_per_aperture, merge_apertures
from .frames import LDR_SUFFIXES, RAW_SUFFIXES, load_bracket
from .output import EXR_SUFFIXES, HDR_SUFFIXES, sidecar_paths, write_merged
from .response import load_response, recover_response
from .vignetting import VignettingPicture, load_vignetting


@dataclass
class AssembleOptions:
    """Settings of one assembly (the CLI's options and the operator's properties).

    Units: ``nd_transmittance`` [0..1]; ``chart_corners`` (x1, y1, ..., x4, y4) [px] of the
    ColorChecker grid in ``nd_chart_image``; ``vignetting_projection``,
    ``vignetting_fov_deg`` and ``vignetting_size_px`` the picture a Radiance ``.cal``
    vignetting file or a table of normalised radii was written for (``vignetting``).
    ``lens`` is the lens geometry (``core.fisheye.LensGeometry``: projection, field of view,
    circle, view, north) and ``calibration`` the calibration asked for
    (``core.calibration.CalibrationRequest``).

    ``lens`` given as text ('PROJECTION:FOV'), ``centre`` and ``radius`` are the deprecated
    spellings of ``lens=LensGeometry(projection=..., fov_deg=..., centre_px=...,
    radius_px=...)`` (accepted for one release).
    """

    frames: list
    out: str
    exposure_list: str = None
    profile: str = None
    recover: str = None
    save_profile: str = None
    vignetting: str = None
    lens: LensGeometry = field(default_factory=LensGeometry)
    nd_transmittance: float = 1.0
    nd_f_number: float = None
    nd_colour_patches: str = None
    nd_chart_image: str = None
    chart_corners: tuple = None
    calibration: CalibrationRequest = field(default_factory=CalibrationRequest)
    vignetting_projection: str = None
    vignetting_fov_deg: float = None
    vignetting_size_px: int = None
    deghost: bool = True
    align: bool = False
    white_balance: str = "camera"
    overwrite: bool = False
    command: str = ""
    centre: tuple = None
    radius: float = None

    def __post_init__(self):
        if isinstance(self.lens, str):
            warn_deprecated("AssembleOptions(lens='PROJECTION:FOV')",
                            "AssembleOptions(lens=LensGeometry(projection=..., fov_deg=...))")
            projection, fov_deg = parse_lens_text(self.lens)
            self.lens = LensGeometry(projection=projection, fov_deg=fov_deg)
        for old, new in (("centre", "centre_px"), ("radius", "radius_px")):
            if getattr(self, old) is not None:
                warn_deprecated(f"AssembleOptions({old}=...)",
                                f"AssembleOptions(lens=LensGeometry({new}=...))")
                self.lens = replace(self.lens, **{new: getattr(self, old)})
                setattr(self, old, None)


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


def fisheye_for(bracket, lens, read):
    """The FisheyeModel of the bracket's pictures under the options ``lens`` (a
    ``LensGeometry``): equidistant and 180 degrees unless given, the circle found in the middle
    frame unless given; what it assumes is in its ``assumed``."""
    frame = bracket.frames[len(bracket.frames) // 2]
    if not lens.circle_given:
        lens = read_lens(read(frame).astype("float32"), lens, relative_threshold=0.05,
                         found_in=frame.path.name)
    return model_for_image(bracket.shape, lens)


def assemble_hdr(options, progress=None):
    """Run the assembly; returns AssembleResult. Raises SkylightError before writing anything."""
    out = Path(options.out)
    if out.suffix.lower() not in HDR_SUFFIXES + EXR_SUFFIXES:
        raise SkylightError(f"{out}: output must be .hdr, .pic or .exr")
    targets = [out, *sidecar_paths(out)] + ([Path(options.save_profile)] if options.save_profile else [])
    for p in targets:
        check_writable(p, options.overwrite, new_folder=True)
    request = options.calibration  # checked when made: one way only, readings, time
    if options.profile and options.recover:
        raise SkylightError("give a camera profile or ask for recovery, not both")
    bracket = load_bracket(expand_frames(options.frames), options.exposure_list,
                           options.nd_transmittance, options.nd_f_number, options.white_balance)
    request.check_picture(bracket.shape)  # the region inside the picture, before the work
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
    need_lens = options.vignetting or request.lux is not None or options.lens.given
    model = fisheye_for(bracket, options.lens, read) if need_lens else None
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
    calibration = cal.calibrate(model, result.rgb, request, result.saturated)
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
