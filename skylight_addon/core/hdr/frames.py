"""Exposure brackets: the frames of a sequence, their exposure and their pixels.

A frame is an 8- or 16-bit JPEG, TIFF or PNG read through OpenImageIO, with its EXIF exposure
(``ExposureTime`` [s], ``FNumber``, ISO as ``Exif:PhotographicSensitivity``), or a camera RAW file
(CR2, NEF, ARW, DNG) read through rawpy *linearly*: libraw subtracts the black level, applies the
white balance the user asks for and no tone curve (gamma 1, no auto-brightening), so a RAW bracket
needs no response curve. Where EXIF is missing, a list file gives the exposures; where both are
present EXIF wins and every disagreement is reported in :attr:`Bracket.notes`.

The relative exposure of a frame is H = t * (S / 100) / N^2 * T_nd [s] (t exposure time [s], S ISO
speed, N f-number, T_nd the transmittance of an ND filter in front of the lens [0..1]), that is
t * S / N^2 scaled by the constant 1/100, so that ISO 100 at f/1 gives the exposure time; a
merged pixel is response(code) / H.

Pixels are read one frame at a time (:meth:`Frame.read_codes`); nothing here keeps a frame's
pixels after returning them.
"""

from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np

from ..errors import SkylightError
from ..image_limits import check_image_size
from ..imageio.exif import exif_facts
from ..imageio.exr import open_image
from ..imageio.library_output import held_library_output
from ..optional import require

#: Extensions read through rawpy (camera RAW).
RAW_SUFFIXES = (".cr2", ".cr3", ".nef", ".arw", ".dng", ".raf", ".orf", ".rw2", ".pef")
#: Extensions read through OpenImageIO (display-referred frames with a camera response).
LDR_SUFFIXES = (".jpg", ".jpeg", ".tif", ".tiff", ".png")
#: Relative difference between EXIF and a list file above which the mismatch is reported.
MISMATCH_TOLERANCE = 0.01
#: Two frames whose relative exposures differ by less than this fraction are duplicates.
DUPLICATE_TOLERANCE = 0.02
#: White-balance choices for RAW frames.
RAW_WHITE_BALANCE = ("camera", "daylight", "auto")


@dataclass(frozen=True)
class Frame:
    """One exposure of a bracket.

    Attributes
    ----------
    path : Path
    exposure_time_s : float
        Shutter time [s].
    f_number : float or None
        Aperture f-number [-]; None where unknown (all frames then share one unknown aperture).
    iso : float or None
        ISO speed [-]; None where unknown (all frames then share one unknown speed).
    nd_transmittance : float
        Transmittance of an ND filter in front of the lens [0..1] (1 without a filter).
    width, height : int
        Size [px].
    bit_depth : int
        8 or 16 for display-referred frames, 16 for RAW (rawpy's linear 16-bit output).
    is_raw : bool
        True for a camera RAW file (linear: identity response).
    camera, lens : str
        EXIF make/model and lens model where known ("" otherwise).
    capture_time : str
        EXIF DateTimeOriginal as ``YYYY-MM-DDTHH:MM:SS`` (camera clock, no zone) or "".
    white_balance : str
        RAW white balance used ("camera", "daylight", "auto" or "r,g,b,g2" multipliers).
    """

    path: Path
    exposure_time_s: float
    f_number: float | None
    iso: float | None
    width: int
    height: int
    bit_depth: int
    is_raw: bool = False
    nd_transmittance: float = 1.0
    camera: str = ""
    lens: str = ""
    capture_time: str = ""
    white_balance: str = "camera"

    @property
    def relative_exposure(self):
        """H = t * (S / 100) / N^2 * T_nd [s]; unknown S and N count as 100 and 1 (shared by all frames)."""
        iso = 100.0 if self.iso is None else self.iso
        n = 1.0 if self.f_number is None else self.f_number
        return self.exposure_time_s * iso / 100.0 / (n * n) * self.nd_transmittance

    def read_codes(self):
        """The frame's pixels as (H, W, 3) uint8 or uint16 codes (RAW: linear 16-bit).

        Raises SkylightError naming the file when it cannot be decoded (corrupt or truncated).
        """
        if self.is_raw:
            codes = _read_raw_pixels(self.path, self.white_balance)
        else:
            codes = _read_oiio_pixels(self.path, self.bit_depth)
        if codes.shape[:2] != (self.height, self.width):
            raise SkylightError(f"{self.path}: decoded size {codes.shape[1]}x{codes.shape[0]} differs "
                                f"from its header's {self.width}x{self.height}; the file is damaged: "
                                "copy it again from the camera")
        return codes

    def describe(self):
        """A JSON-ready summary of the frame (for the output's provenance)."""
        return {
            "file": self.path.name,
            "exposure_time_s": self.exposure_time_s,
            "f_number": self.f_number,
            "iso": self.iso,
            "nd_transmittance": self.nd_transmittance,
            "relative_exposure_s": self.relative_exposure,
            "raw": self.is_raw,
            "capture_time": self.capture_time,
            "camera": self.camera,
        }


@dataclass
class Bracket:
    """The frames of one sequence, sorted by increasing relative exposure.

    Attributes
    ----------
    frames : list of Frame
    notes : list of str
        Things the user should know (EXIF/list mismatches), also written into the output's metadata.
    """

    frames: list
    notes: list = field(default_factory=list)

    @property
    def shape(self):
        """(height, width) [px] shared by all frames."""
        return self.frames[0].height, self.frames[0].width

    @property
    def is_raw(self):
        return self.frames[0].is_raw

    @property
    def bit_depth(self):
        return self.frames[0].bit_depth

    @property
    def f_numbers(self):
        """Distinct f-numbers of the frames, widest first (None where unknown)."""
        values = {f.f_number for f in self.frames}
        return sorted(values, key=lambda n: 0.0 if n is None else n)

    def by_aperture(self):
        """One Bracket per f-number (for two-aperture sequences), widest aperture first."""
        return [Bracket([f for f in self.frames if f.f_number == n], list(self.notes))
                for n in self.f_numbers]


def parse_exposure_value(text):
    """An exposure time from text such as ``"0.125"``, ``"1/8"`` or ``"1/0.5"``.

    Parameters
    ----------
    text : str
        The value, a trailing ``s`` allowed.

    Returns
    -------
    float or None
        The time [s]; None when the text is not a number.

    Examples
    --------
    >>> parse_exposure_value("1/8"), parse_exposure_value("2s"), parse_exposure_value("f/8")
    (0.125, 2.0, None)
    """
    text = text.strip().rstrip("s")
    try:
        if "/" in text:
            num, den = text.split("/", 1)
            value = float(num) / float(den)
        else:
            value = float(Fraction(text)) if text else None
    except (ValueError, ZeroDivisionError):
        return None
    return value


def read_exposure_list(path):
    """Parse a list file of exposures.

    Each non-empty line not starting with ``#`` is either ``FILE EXPOSURE_S [F_NUMBER [ISO]]``
    (fields separated by white space, commas or tabs; the exposure may be a fraction like
    ``1/125``) or a bare ``EXPOSURE_S``, which then applies to the frames in the order of their
    file names.

    Parameters
    ----------
    path : str or path-like
        The list file (``--exposures``).

    Returns
    -------
    dict
        ``{"by_name": {file name: (t_s, N or None, S or None)}, "in_order": [t_s, ...]}``,
        exposure times [s], f-numbers [-] and ISO speeds [-].

    Raises
    ------
    SkylightError
        For a file that cannot be read, or a line whose values are not numbers in range.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as err:
        raise SkylightError(f"cannot read exposure list {path}: {err.strerror}; check the "
                            "path given to --exposures") from err
    by_name, in_order = {}, []
    for number, line in enumerate(lines, 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f for f in line.replace(",", " ").replace("\t", " ").split() if f]
        if len(fields) == 1:
            value = parse_exposure_value(fields[0])
            if value is None or value <= 0:
                raise SkylightError(f"{path}, line {number}: {fields[0]!r} is not an exposure time in "
                                    "seconds (write e.g. 0.125 or 1/8)")
            in_order.append(value)
            continue
        values = [parse_exposure_value(f) for f in fields[1:4]]
        if values[0] is None or values[0] <= 0:
            raise SkylightError(f"{path}, line {number}: expected 'FILE EXPOSURE_S [F_NUMBER [ISO]]', "
                                f"got {line!r}")
        by_name[Path(fields[0]).name] = (values[0], values[1] if len(values) > 1 else None,
                                         values[2] if len(values) > 2 else None)
    if by_name and in_order:
        raise SkylightError(f"{path}: mixes lines with and without file names; use one form")
    return {"by_name": by_name, "in_order": in_order}


def _probe_oiio(path):
    with held_library_output():
        return _probe_oiio_held(path)


def _probe_oiio_held(path):
    inp = open_image(path, "{path}: not a readable image, corrupt or truncated ({reason}); copy "
                     "it again from the camera or leave it out", unknown="unknown format")
    try:
        spec = inp.spec()
        check_image_size(spec.width, spec.height, path, spec.nchannels)
        if spec.nchannels < 3:
            raise SkylightError(f"{path}: has {spec.nchannels} channel(s); HDR assembly needs RGB frames")
        base = str(spec.format)
        if base in ("uint8", "int8"):
            bits = 8
        elif base in ("uint16", "int16"):
            bits = 16
        else:
            raise SkylightError(f"{path}: pixel type {base} is not an 8- or 16-bit camera frame; "
                                "give the camera's own JPEG, TIFF or RAW files")
        exif = exif_facts(spec)
        info = {
            "width": spec.width, "height": spec.height, "bit_depth": bits,
            "exposure_time_s": exif["exposure_time_s"], "f_number": exif["f_number"],
            "iso": exif["iso"],
            "camera": f"{exif['make'] or ''} {exif['model'] or ''}".strip(),
            "lens": exif["lens"] or "", "capture_time": exif["capture_time"] or "",
        }
    finally:
        inp.close()
    return info


def _read_oiio_pixels(path, bit_depth):
    with held_library_output():
        return _read_oiio_pixels_held(path, bit_depth)


def _read_oiio_pixels_held(path, bit_depth):
    import OpenImageIO as oiio  # optional: Blender ships it, a plain Python may lack it

    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise SkylightError(f"{path}: cannot be opened any more ({oiio.geterror().strip()}); "
                            "check that the file is still there and readable")
    try:
        pixels = inp.read_image(0, 0, 0, 3, "uint8" if bit_depth == 8 else "uint16")
        error = inp.geterror()
    finally:
        inp.close()
    if pixels is None or error:
        error = " ".join(error.split())
        raise SkylightError(f"{path}: the file is corrupt or truncated ({error or 'no pixels'}); "
                            "copy it again from the camera")
    return np.ascontiguousarray(pixels.reshape(pixels.shape[0], pixels.shape[1], -1)[..., :3])


def _raw_params(white_balance):
    """rawpy postprocess keywords for a linear 16-bit read with the chosen white balance."""
    rawpy = require("rawpy", "Reading camera RAW frames")

    params = dict(gamma=(1.0, 1.0), no_auto_bright=True, output_bps=16,
                  output_color=rawpy.ColorSpace.sRGB, highlight_mode=rawpy.HighlightMode.Clip,
                  user_flip=0)
    if white_balance == "camera":
        params["use_camera_wb"] = True
    elif white_balance == "auto":
        params["use_auto_wb"] = True
    elif white_balance == "daylight":
        pass  # libraw's default when neither camera nor auto white balance is asked for
    else:
        params["user_wb"] = [float(v) for v in white_balance.split(",")]
    return params


def _read_raw_pixels(path, white_balance):
    rawpy = require("rawpy", "Reading camera RAW frames")

    try:
        with rawpy.imread(str(path)) as raw:
            return raw.postprocess(**_raw_params(white_balance))
    except (rawpy.LibRawError, OSError) as err:
        raise SkylightError(f"{path}: the RAW file is corrupt, truncated or unsupported ({err}); "
                            "copy it again from the camera, or convert it to a 16-bit TIFF") from err


def _probe_raw(path):
    rawpy = require("rawpy", "Reading camera RAW frames")

    try:
        with rawpy.imread(str(path)) as raw:
            other, sizes = raw.other, raw.sizes  # postprocess(user_flip=0) keeps this size
            check_image_size(sizes.width, sizes.height, path)
            lens = getattr(raw, "lens", None)
            info = {
                "width": sizes.width, "height": sizes.height, "bit_depth": 16,
                "exposure_time_s": other.shutter_speed or None,
                "f_number": other.aperture or None,
                "iso": other.iso_speed or None,
                "camera": "",
                "lens": (lens.model if lens is not None else "") or "",
                "capture_time": "",
            }
    except (rawpy.LibRawError, OSError) as err:
        raise SkylightError(f"{path}: the RAW file is corrupt, truncated or unsupported ({err}); "
                            "copy it again from the camera, or convert it to a 16-bit TIFF") from err
    return info


def _check_white_balance(value):
    if value in RAW_WHITE_BALANCE:
        return value
    parts = value.split(",")
    try:
        if len(parts) == 4 and all(float(p) > 0 for p in parts):
            return value
    except ValueError:
        pass
    raise SkylightError(f"RAW white balance {value!r}: use camera, daylight, auto or four "
                        "multipliers r,g,b,g2")


def load_bracket(paths, exposure_list=None, nd_transmittance=1.0, nd_f_number=None,
                 white_balance="camera"):
    """Read the headers of a bracket's frames and check that they form a usable sequence.

    Parameters
    ----------
    paths : sequence of path-like
        The frames (any order; they are sorted by relative exposure).
    exposure_list : path-like, optional
        List file of exposures (:func:`read_exposure_list`) for frames without EXIF.
    nd_transmittance : float, optional
        Transmittance [0..1] of an ND filter in front of the lens.
    nd_f_number : float, optional
        Only frames at this f-number were shot through the filter (two-aperture sequences);
        None applies the filter to every frame.
    white_balance : str, optional
        For RAW frames: "camera" (as shot), "daylight", "auto" or multipliers "r,g,b,g2".

    Returns
    -------
    Bracket

    Raises
    ------
    SkylightError
        A single frame, a missing or unreadable file, mixed sizes, bit depths or RAW with
        non-RAW, missing exposure data, or duplicate exposures: the message names the file(s).
    """
    paths = _checked_paths(paths)
    if not 0.0 < nd_transmittance <= 1.0:
        raise SkylightError(f"ND transmittance {nd_transmittance} must be in (0, 1]: give e.g. 0.001 "
                            "for an ND 1000 (optical density 3.0) filter")
    white_balance = _check_white_balance(white_balance)
    listed = read_exposure_list(exposure_list) if exposure_list else {"by_name": {}, "in_order": []}
    if listed["in_order"] and len(listed["in_order"]) != len(paths):
        raise SkylightError(f"{exposure_list}: lists {len(listed['in_order'])} exposures for "
                            f"{len(paths)} frames; give one per frame or name the files")
    order = sorted(paths, key=lambda p: p.name)
    notes, frames = [], []
    for p in paths:
        raw = p.suffix.lower() in RAW_SUFFIXES
        info = _probe_raw(p) if raw else _probe_oiio(p)
        _apply_listed(info, _listed_entry(p, listed, order), p, notes)
        if info["exposure_time_s"] is None:
            raise SkylightError(f"{p}: no exposure time (no EXIF ExposureTime and no list entry); "
                                "give a list file of exposures")
        nd = nd_transmittance if (nd_f_number is None or info["f_number"] == nd_f_number) else 1.0
        frames.append(Frame(path=p, exposure_time_s=info["exposure_time_s"],
                            f_number=info["f_number"], iso=info["iso"], width=info["width"],
                            height=info["height"], bit_depth=info["bit_depth"], is_raw=raw,
                            nd_transmittance=nd, camera=info["camera"], lens=info["lens"],
                            capture_time=info["capture_time"], white_balance=white_balance))
    _check_alike(frames)
    frames.sort(key=lambda f: f.relative_exposure)
    _check_no_duplicates(frames)
    return Bracket(frames, notes)


def _checked_paths(paths):
    """The frames' paths, at least two, each an existing file of a frame type, none twice."""
    paths = [Path(p) for p in paths]
    if len(paths) < 2:
        raise SkylightError("HDR assembly needs at least two exposures of the same scene; "
                            f"got {len(paths)} frame(s)")
    seen = {}
    for p in paths:
        key = p.resolve()
        if key in seen:
            raise SkylightError(f"{p}: given twice; list each frame once")
        seen[key] = p
        if not p.is_file():
            raise SkylightError(f"{p}: no such file; check the frame's path")
        if p.suffix.lower() not in RAW_SUFFIXES + LDR_SUFFIXES:
            raise SkylightError(f"{p}: unsupported frame type {p.suffix!r}; use JPEG, TIFF, PNG or "
                                "camera RAW (CR2, NEF, ARW, DNG)")
    return paths


def _listed_entry(path, listed, order):
    """The exposure list's (exposure time [s], f-number, ISO) of a frame, by its name or by
    its place among the frames sorted by name; None without a list."""
    if listed["by_name"]:
        return listed["by_name"].get(path.name)
    if listed["in_order"]:
        return (listed["in_order"][order.index(path)], None, None)
    return None


def _apply_listed(info, entry, path, notes):
    """Fill a frame's missing EXIF values in ``info`` from its list ``entry``; where both are
    given and differ, the EXIF value stays and ``notes`` says so."""
    for key, idx in (("exposure_time_s", 0), ("f_number", 1), ("iso", 2)):
        value = None if entry is None else entry[idx]
        if value is None:
            continue
        exif = info[key]
        if exif is None:
            info[key] = value
        elif abs(exif - value) > MISMATCH_TOLERANCE * exif:
            notes.append(f"{path.name}: EXIF {key} {exif:g} differs from the list's {value:g}; "
                         "the EXIF value is used")


def _check_alike(frames):
    """Refuse frames of another size, bit depth or kind (RAW or not) than the first, and an
    f-number or ISO known for some frames only."""
    first = frames[0]
    for f in frames[1:]:
        if (f.width, f.height) != (first.width, first.height):
            raise SkylightError(f"{f.path}: {f.width}x{f.height} px, but {first.path.name} is "
                                f"{first.width}x{first.height}; all frames must have the same size")
        if f.is_raw != first.is_raw or f.bit_depth != first.bit_depth:
            raise SkylightError(f"{f.path}: {f.bit_depth}-bit{' RAW' if f.is_raw else ''} frame in a "
                                f"bracket of {first.bit_depth}-bit{' RAW' if first.is_raw else ''} "
                                "frames; merge one kind at a time")
    for key, label in (("f_number", "f-number"), ("iso", "ISO")):
        known = [getattr(f, key) is not None for f in frames]
        if any(known) and not all(known):
            missing = [f.path.name for f in frames if getattr(f, key) is None]
            raise SkylightError(f"{', '.join(missing)}: no {label} while other frames have one; "
                                "add it to the exposure list")


def _check_no_duplicates(frames):
    """Refuse two frames (sorted by relative exposure) of the same exposure at one aperture."""
    for a, b in zip(frames, frames[1:]):
        if b.relative_exposure - a.relative_exposure <= DUPLICATE_TOLERANCE * b.relative_exposure:
            same_aperture = a.f_number == b.f_number and a.nd_transmittance == b.nd_transmittance
            if same_aperture:
                raise SkylightError(f"{a.path.name} and {b.path.name} have the same exposure "
                                    f"({a.relative_exposure:.6g} s); remove the duplicate frame")
