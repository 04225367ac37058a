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
    """Frame paths from files and folders, a folder giving its JPEG/TIFF/PNG/RAW files by name.

    Parameters
    ----------
    items : iterable of str or pathlib.Path
        Frame files and capture folders, in the order given.

    Returns
    -------
    list of pathlib.Path
        The frames: files as given, each folder's frames sorted by name in its place.

    Raises
    ------
    SkylightError
        For a folder that holds no frame.

    Examples
    --------
    >>> [p.name for p in expand_frames(["bracket/IMG_0001.JPG", "bracket/IMG_0002.JPG"])]
    ['IMG_0001.JPG', 'IMG_0002.JPG']
    """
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
    """``n`` comma-separated numbers from ``text``, as a tuple of floats.

    The CLI and the operator parse their option strings with it, e.g. the chart corners
    'x1,y1,...,x4,y4' [px].

    Parameters
    ----------
    text : str
        The numbers, comma-separated [the setting's unit].
    n : int
        How many there must be.
    what : str
        The setting's name, for the message.

    Returns
    -------
    tuple of float
        The ``n`` numbers.

    Raises
    ------
    SkylightError
        For text that is not ``n`` numbers.

    Examples
    --------
    >>> parse_numbers("10,20,310,22,305,220,12,218", 8, "chart corners")
    (10.0, 20.0, 310.0, 22.0, 305.0, 220.0, 12.0, 218.0)
    """
    try:
        values = tuple(float(v) for v in str(text).split(","))
    except ValueError:
        values = ()
    if len(values) != n:
        raise SkylightError(f"{what} {text!r}: expected {n} comma-separated numbers")
    return values


def fisheye_for(bracket, lens, read):
    """The FisheyeModel of a bracket's pictures under the lens options ``lens``.

    Equidistant and 180 degrees unless given, the circle found in the middle frame unless given;
    what it assumes is in its ``assumed``.

    Parameters
    ----------
    bracket : core.hdr.frames.Bracket
        The loaded frames (their common size [px]).
    lens : core.fisheye.LensGeometry
        The user's lens options.
    read : callable
        Reads a frame's codes (``Frame -> ndarray (H, W, 3)``), for finding the circle.

    Returns
    -------
    core.fisheye.FisheyeModel
        The frames' geometry.

    Raises
    ------
    SkylightError
        When the circle is to be found and is not, or the options are refused
        (:func:`core.fisheye.model_for_image`).
    """
    frame = bracket.frames[len(bracket.frames) // 2]
    if not lens.circle_given:
        lens = read_lens(read(frame).astype("float32"), lens, relative_threshold=0.05,
                         found_in=frame.path.name)
    return model_for_image(bracket.shape, lens)


def assemble_hdr(options, progress=None):
    """Run the whole assembly of a bracket into one calibrated HDR picture (module doc).

    Every input and option is checked, and every output's place, before anything is written;
    inputs are only read.

    Parameters
    ----------
    options : AssembleOptions
        The frames, the output (.hdr, .pic or .exr), the response, vignetting, ND filter, lens
        and calibration settings.
    progress : callable, optional
        Called with the share done [0..1] as the steps go.

    Returns
    -------
    AssembleResult
        The files written (picture, saturation mask, record, profile), the record of how the
        picture was made, and the notes to tell the user.

    Raises
    ------
    SkylightError
        For an output of another kind or not writable, a profile with recovery, a ColorChecker
        given twice or without its corners, and what each step refuses (frames, response,
        vignetting, lens, calibration), all before writing anything; and for a failed write
        (each file is written atomically; the ones this call wrote are removed).

    References
    ----------
    .. [1] P. E. Debevec, J. Malik, "Recovering high dynamic range radiance maps from
       photographs", SIGGRAPH 1997 (the response and the weighted merge).
    .. [2] M. A. Robertson, S. Borman, R. L. Stevenson, "Estimation-theoretic approach to dynamic
       range enhancement using multiple exposures", J. Electronic Imaging 12(2) (2003) 219-228.
    .. [3] M. Inanici, "Evaluation of high dynamic range image-based sky models in lighting
       simulation", LEUKOS 7 (2010) 69-84, section 2.1 (vignetting per aperture, calibration to
       the horizontal illuminance).
    .. [4] ISO 2720:1974, the reflected-light meter equation (the absolute scale from EXIF).
    """
    out = _checked_outputs(options)
    request = options.calibration  # checked when made: one way only, readings, time
    if options.profile and options.recover:
        raise SkylightError("give a camera profile or ask for recovery, not both")
    bracket = load_bracket(expand_frames(options.frames), options.exposure_list,
                           options.nd_transmittance, options.nd_f_number, options.white_balance)
    request.check_picture(bracket.shape)  # the region inside the picture, before the work
    # the user's files (vignetting, colour chart) before the slow steps (recovery, circle)
    vignetting = _checked_vignetting(options, bracket)
    chart = _colour_correction(options)
    step = (lambda a, b: (lambda f: progress(a + (b - a) * f))) if progress else (lambda a, b: None)
    check_frames_per_aperture(bracket)  # before a response is recovered from them
    response = _response(options, bracket, step(0.0, 0.2))
    model = _lens_model(options, bracket)
    notes = list(bracket.notes)
    if model is not None and model.assumed:
        notes.append(model.assumption_note())
    if vignetting is not None:
        notes.extend(vignetting.notes)
    result = merge_apertures(bracket, response, vignetting,
                             nd_colour_matrix=chart[0] if chart else None,
                             progress=step(0.2, 0.9), model=model, deghost=options.deghost,
                             align=options.align)
    absolute = _absolute_scale(bracket, response, result.rgb, notes)
    record = _assembly_record(options, result, response, absolute, notes, vignetting, chart)
    calibration = cal.calibrate(model, result.rgb, request, result.saturated)
    if calibration is not None:
        cal.apply_calibration(result.rgb, calibration)
        record["calibration"] = calibration.as_dict()
    written = _write_outputs(out, options, result, record, model, response)
    if progress:
        progress(1.0)
    return AssembleResult(written, record, notes)


def _checked_outputs(options):
    """The output picture's path, once it and its side files (mask, record, the profile to
    save) are known to be writable."""
    out = Path(options.out)
    if out.suffix.lower() not in HDR_SUFFIXES + EXR_SUFFIXES:
        raise SkylightError(f"{out}: output must be .hdr, .pic or .exr")
    targets = [out, *sidecar_paths(out)]
    if options.save_profile:
        targets.append(Path(options.save_profile))
    for p in targets:
        check_writable(p, options.overwrite, new_folder=True)
    return out


def _checked_vignetting(options, bracket):
    """The vignetting file's correction, checked for every aperture of the bracket (or None)."""
    if not options.vignetting:
        return None
    vignetting = load_vignetting(options.vignetting, picture=_vignetting_picture(options))
    for n in bracket.f_numbers:
        vignetting.for_f_number(n)  # fails early for an unmeasured aperture
    return vignetting


def _colour_correction(options):
    """The ND filter's colour correction from the ColorChecker, as (matrix (3, 3), rms [-],
    the chart's file name); None without a chart."""
    if options.nd_colour_patches and options.nd_chart_image:
        raise SkylightError("give the ColorChecker as patch values or as a picture with corners, "
                            "not both")
    if options.nd_colour_patches:
        patches = read_patches(options.nd_colour_patches)
        chart_source = Path(options.nd_colour_patches).name
    elif options.nd_chart_image:
        if options.chart_corners is None or len(options.chart_corners) != 8:
            raise SkylightError("the ColorChecker picture needs the grid's four corners "
                                "x1,y1,...,x4,y4 (top-left, top-right, bottom-right, bottom-left)")
        patches = sample_patches(read_image(options.nd_chart_image).rgb, options.chart_corners)
        chart_source = Path(options.nd_chart_image).name
    else:
        return None
    matrix, rms = fit_correction(patches)
    return matrix, rms, chart_source


def _response(options, bracket, progress):
    """The camera response: linear for RAW, the profile given, or recovered from the largest
    one-aperture group of frames (vignetting and the ND's colour cast differ between them)."""
    if bracket.is_raw:
        response = recover_response(bracket)  # linear: RAW is read without a tone curve
        if options.profile:
            bracket.notes.append(f"RAW frames are read linearly; the response in "
                                 f"{Path(options.profile).name} was not used")
        return response
    if options.profile:
        return load_response(options.profile)
    groups = bracket.by_aperture()
    source = max(groups, key=lambda g: len(g.frames))
    return recover_response(source, options.recover or "debevec", progress=progress)


def _lens_model(options, bracket):
    """The frames' FisheyeModel (:func:`fisheye_for`) where vignetting, a calibration to a
    measured illuminance (a gray target is weighed by solid angle where the lens is known,
    ``core.calibration``) or the lens options need it; else None."""
    need_lens = options.vignetting or options.calibration.lux is not None or options.lens.given
    if not need_lens:
        return None
    return fisheye_for(bracket, options.lens, lambda f: f.read_codes())


def _absolute_scale(bracket, response, rgb, notes):
    """Scale ``rgb`` in place to absolute units from EXIF (``absolute.exif_scale``); what it
    assumes goes into ``notes``. Returns the scale."""
    absolute = exif_scale(bracket, response)
    cal.apply_factor(rgb, absolute.factor)
    if absolute.assumed:
        notes.append("absolute scale assumes " + "; ".join(absolute.assumed) + "; calibrate "
                     "to a meter reading (--calibrate-lux, --calibrate-luminance) or give "
                     "--scale")
    return absolute


def _assembly_record(options, result, response, absolute, notes, vignetting, chart):
    """How the picture was made (the record written beside it)."""
    record = {"merge": result.metadata, "frames": result.metadata["frames"],
              "response": response.method, "response_details": response.details,
              "deghost": options.deghost, "aligned": options.align,
              "nd_transmittance": options.nd_transmittance, "absolute_scale": absolute.as_dict(),
              "notes": notes}
    if vignetting is not None:
        record["vignetting"] = vignetting.describe()
    if chart is not None:
        matrix, rms, chart_source = chart
        record["nd_colour_correction"] = {"matrix": matrix.tolist(), "rms": rms,
                                          "chart": chart_source}
    return record


def _write_outputs(out, options, result, record, model, response):
    """Write the picture (its lens geometry in the header), its mask and record, and the
    profile to save; returns the files written (none left behind on a failure)."""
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
    return written


def _vignetting_picture(options):
    """The picture a vignetting file's radii refer to (``vignetting.VignettingPicture``)."""
    return VignettingPicture(options.vignetting_projection, options.vignetting_fov_deg,
                             options.vignetting_size_px)
