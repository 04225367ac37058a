"""Vignetting of a fisheye lens: per-aperture fall-off polynomials, tables, Radiance ``.cal`` files.

Laboratory measurement (the seed paper, section 2.1, after Inanici 2006): the camera is turned
in 5-degree steps away from a uniform target and the target's luminance in the image, relative
to its value on the optical axis, is recorded for each aperture. A polynomial in the angle from
the optical axis theta [deg] is fitted per aperture, normalised to 1 on the axis, and the
digital filter 1 / V(theta(pixel)) (the angle from the shared fisheye model,
``core.fisheye.FisheyeModel.angle_from_axis_deg``) multiplies the HDR picture. Beyond the largest
measured angle V is held at its value there (no extrapolation); outside the image circle the
filter is 1.

File formats (``--vignetting FILE``):

- JSON: ``{"format": "skylight-vignetting", "lens": "...", "degree": 4, "apertures": [
  {"f_number": 4.0, "angles_deg": [0, 5, ...], "relative_luminance": [1.0, 0.99, ...]},
  {"f_number": 16.0, "coefficients": [...highest power first...], "max_angle_deg": 90}]}``
- a table (CSV, or columns separated by spaces or tabs) with a header naming its columns: the
  position, ``angle_deg`` [deg from the optical axis] or ``r`` (the radius in the picture the
  table was written for, 0 on the axis and 1 at its image circle), the value,
  ``relative_luminance`` (V) or ``correction`` (the filter 1 / V), and optionally ``f_number``
  (without it the table holds for every aperture); one row per measurement, fitted as above;
- a Radiance ``.cal`` file as pcomb applies it in an hdrgen-based pipeline
  (``pcomb -f vignetting.cal in.hdr > out.hdr``): definitions of ``ro``, ``go`` and ``bo`` from
  ``ri(1)``, ``gi(1)``, ``bi(1)`` (or ``li(1)``) and pcomb's pixel position ``x``, ``y`` (y up
  from the bottom row) and picture size ``xres``, ``yres`` (or ``xmax``, ``ymax``). It is read by
  :mod:`core.calc` (parsed and evaluated, never executed) and must be linear in the input
  pixel; the filter per channel is ``ro`` for a unit input. It holds for every aperture.

A ``.cal`` file's positions and a table's radii ``r`` belong to the picture they were written
for (:class:`VignettingPicture`): a square picture whose inscribed circle is the lens's image
circle, in a named projection and field of view, of ``size_px`` pixels (the circle's diameter
in the frames by default). hdrgen-based pipelines correct vignetting after cropping the picture
to its image circle and remapping it to an equidistant view (Pierson et al. 2021): the crop keeps
the lens's own field, so when no field is given a ``.cal`` file's picture is taken to have the
field of the merge's lens geometry (186 degrees for a 186-degree lens: a pixel 89 degrees off
the axis sits at r = 89 / 93 of that picture, not at 89 / 90 of an assumed 180-degree one,
where the correction is larger), and 180 degrees only where the merge knows no lens; the
projection is equidistant unless given. What was assumed is said in a note and recorded.
Each pixel of the frames is mapped there through its angle from the optical axis and its
direction around it; beyond that picture's field of view the filter is held at its value just
inside its circle.

References
----------
1. Inanici, M. (2006). Evaluation of high dynamic range photography as a luminance data
   acquisition system. Lighting Research & Technology 38(2), 123-136.
2. Pierson, C., Cauwerts, C., Bodart, M., Wienold, J. (2021). Tutorial: luminance maps for
   daylighting studies from high dynamic range photography. LEUKOS 17(2), 140-169 (the
   hdrgen-based pipeline: crop, projection correction, vignetting by pcomb, calibration).
"""

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..calc import Evaluator, parse
from ..errors import SkylightError
from ..fisheye import Projection

FORMAT = "skylight-vignetting"
#: Relative tolerance when matching a frame's f-number to a measured aperture.
F_NUMBER_TOLERANCE = 0.03
#: Rows of the picture whose filter is computed at a time (bounds the temporaries).
ROWS = 128
#: Pixels of a block a .cal file is evaluated on at a time (bounds the kept variables).
CAL_PIXELS = 4096
#: Largest vignetting file read [bytes] (a table of every degree at every aperture is a few KB).
MAX_VIGNETTING_FILE_BYTES = 16 * 2 ** 20
#: Most operations of a .cal file over a whole picture (its operations per pixel times the
#: pixels; ~10 s of arithmetic): a 24-Mpixel frame allows about 400 operations per pixel.
MAX_CAL_PICTURE_OPERATIONS = 1e10


def fit_falloff(angles_deg, relative_luminance, degree=4):
    """Fit a polynomial vignetting falloff V(theta) to measured pairs, normalised to V(0) = 1.

    Parameters
    ----------
    angles_deg : array_like (n,)
        Angles from the optical axis [deg], at least 0.
    relative_luminance : array_like (n,)
        The luminance measured there relative to the centre [-], positive.
    degree : int
        The polynomial's degree; at least degree + 1 pairs are needed.

    Returns
    -------
    ndarray (degree + 1,)
        Coefficients, highest power first (``numpy.polyval``), V(0) = 1.

    Raises
    ------
    SkylightError
        For too few pairs, arrays of different lengths, a negative angle or a relative luminance
        that is not positive and finite.

    References
    ----------
    .. [1] M. Inanici, "Evaluation of high dynamic range photography as a luminance data acquisition
       system", Lighting Research and Technology 38(2), 123-136, 2006 (the vignetting function of a
       fisheye lens fitted to measurements).

    Examples
    --------
    Pairs on V = 1 - 1e-4 theta^2 give its coefficients back:

    >>> import numpy as np
    >>> theta = np.linspace(0.0, 90.0, 10)
    >>> [round(float(c), 8) + 0.0 for c in fit_falloff(theta, 1.0 - 1e-4 * theta ** 2, degree=2)]
    [-0.0001, 0.0, 1.0]
    """
    theta = np.asarray(angles_deg, dtype=np.float64)
    rel = np.asarray(relative_luminance, dtype=np.float64)
    if theta.shape != rel.shape or theta.size < degree + 1:
        raise SkylightError(f"vignetting fit needs at least {degree + 1} (angle, relative "
                            f"luminance) pairs of equal length; got {theta.size}")
    if np.any(rel <= 0) or np.any(~np.isfinite(rel)) or np.any(theta < 0):
        raise SkylightError("vignetting measurements need angles >= 0 degrees and positive "
                            "relative luminances")
    coeffs = np.polyfit(theta, rel, degree)
    return coeffs / np.polyval(coeffs, 0.0)


@dataclass(frozen=True)
class VignettingPicture:
    """The picture a ``.cal`` file's pixel positions or a table's radii refer to (module doc).

    Attributes
    ----------
    projection : str or None
        Its projection (None: equidistant, assumed).
    fov_deg : float or None
        Its field of view across the image circle [deg] (None: 180, assumed).
    size_px : int or None
        Its width and height [px], the circle inscribed (None: the circle's diameter in the
        frames).
    """

    projection: str = None
    fov_deg: float = None
    size_px: int = None

    def resolved(self, lens_fov_deg=None):
        """(core.fisheye.Projection, the assumptions made, one phrase each); a field not
        given is the lens's own ``lens_fov_deg`` [deg] where known, else 180 degrees."""
        assumed = []
        if self.projection is None:
            assumed.append("equidistant projection")
        fov = self.fov_deg
        if fov is None and lens_fov_deg is not None:
            fov = float(lens_fov_deg)
            assumed.append(f"the lens's own {fov:g}-degree field of view (the merge's lens)")
        elif fov is None:
            fov = 180.0
            assumed.append("180-degree field of view")
        return Projection(self.projection or "equidistant", float(fov)), assumed

    def describe(self, lens_fov_deg=None):
        projection, assumed = self.resolved(lens_fov_deg)
        return {"projection": projection.name, "fov_deg": projection.fov_deg,
                "size_px": self.size_px, "assumed": assumed}


@dataclass
class Falloff:
    """One aperture's fall-off V(theta): coefficients (highest power first, theta [deg]) and the
    laboratory pairs they were fitted to (``angles_deg``, ``relative_luminance``; empty when the
    file gave coefficients), which the output's record keeps. ``f_number`` None: every
    aperture."""

    f_number: float
    coefficients: np.ndarray
    max_angle_deg: float
    measurements: dict = field(default_factory=dict)

    def relative(self, angle_deg):
        """V(theta) [-] (held constant beyond ``max_angle_deg``)."""
        theta = np.minimum(np.asarray(angle_deg, dtype=np.float64), self.max_angle_deg)
        return np.polyval(self.coefficients, theta)


def _rows_of(model, r0, r1):
    """Image-plane (a, b) of the pixel centres of rows r0:r1 of ``model``'s picture."""
    a = (np.arange(model.width) + 0.5 - model.cx) / model.rx
    b = (model.cy - np.arange(r0, r1) - 0.5) / model.ry
    return np.broadcast_to(a[None, :], (r1 - r0, model.width)), \
        np.broadcast_to(b[:, None], (r1 - r0, model.width))


def _angle_rows(model, r0, r1):
    """Angle from the optical axis [deg] of rows r0:r1 (NaN outside the image circle)."""
    a, b = _rows_of(model, r0, r1)
    rho = np.hypot(a, b)
    return np.where(rho <= 1.0, np.degrees(model.projection.theta(rho)), np.nan)


@dataclass
class VignettingModel:
    """Fall-off polynomials per aperture of one lens (a JSON file or a table)."""

    falloffs: list
    lens: str = ""
    source: str = ""
    #: What reading the file assumed (a table's picture), said to the user and recorded.
    notes: list = field(default_factory=list)
    picture: VignettingPicture = None

    def for_f_number(self, f_number):
        """The Falloff measured at ``f_number`` (within 3 %); SkylightError listing the others."""
        if len(self.falloffs) == 1 and self.falloffs[0].f_number is None:
            return self.falloffs[0]
        if f_number is None:
            if len(self.falloffs) == 1:
                return self.falloffs[0]
            raise SkylightError("the frames have no f-number, so the vignetting aperture is "
                                "ambiguous; add the f-number to the exposure list")
        for fo in self.falloffs:
            near = fo.f_number is not None and \
                abs(fo.f_number - f_number) <= F_NUMBER_TOLERANCE * f_number
            if near:
                return fo
        have = ", ".join(f"f/{fo.f_number:g}" for fo in self.falloffs)
        raise SkylightError(f"no vignetting measurement for f/{f_number:g} in "
                            f"{self.source or 'the model'} (it has {have}); measure that "
                            "aperture or shoot at a measured one")

    def filter(self, f_number, angle_deg):
        """The digital filter 1 / V(theta) for an (H, W) map of angles [deg] (NaN: outside = 1)."""
        fo = self.for_f_number(f_number)
        angle = np.asarray(angle_deg, dtype=np.float64)
        inside = np.isfinite(angle)
        v = fo.relative(np.where(inside, angle, 0.0))
        if np.any(v[inside] <= 0):
            raise SkylightError(f"vignetting polynomial for {_aperture(fo)} reaches zero inside "
                                "the image circle; fit with a lower degree")
        return np.where(inside, 1.0 / v, 1.0).astype(np.float32)

    def gain_rows(self, f_number, model, r0, r1):
        """The filter of rows r0:r1 of ``model``'s picture, (rows, W, 1) float32 [-]."""
        return self.filter(f_number, _angle_rows(model, r0, r1))[..., None]

    def describe(self):
        record = {"lens": self.lens, "source": self.source, "notes": list(self.notes),
                  "apertures": [{"f_number": fo.f_number,
                                 "coefficients_highest_first": [float(c) for c in fo.coefficients],
                                 "max_angle_deg": fo.max_angle_deg,
                                 "measurements": fo.measurements or None} for fo in self.falloffs]}
        if self.picture is not None:
            record["picture"] = self.picture.describe()
        return record


def _aperture(falloff):
    return "every aperture" if falloff.f_number is None else f"f/{falloff.f_number:g}"


class CalVignetting:
    """A Radiance ``.cal`` vignetting correction (module doc), for every aperture."""

    def __init__(self, definitions, picture, source, notes=()):
        self.definitions, self.picture, self.source = definitions, picture, source
        self.notes = list(notes)
        self.lens = ""
        #: The field [deg] of the lens the filter was last computed for (its picture's field
        #: when none was given), for the record.
        self.lens_fov_deg = None
        #: The most operations one block's evaluation took.
        self.operations = 0

    def for_f_number(self, f_number):
        """The file holds for every aperture: a stand-in whose ``f_number`` is None."""
        return Falloff(None, np.ones(1), 90.0)

    def _evaluate(self, x, y, size, level):
        """ro, go, bo at pixel positions ``x``, ``y`` of a unit (``level``) input picture,
        evaluated ``CAL_PIXELS`` pixels at a time (each of the file's variables is kept for a
        block while it is evaluated: the block bounds their memory)."""
        shape = np.shape(x)
        x, y = np.ravel(x), np.ravel(y)
        out = [np.empty(x.size) for _ in range(3)]
        for start in range(0, x.size, CAL_PIXELS):
            block = slice(start, start + CAL_PIXELS)
            unit = np.full(x[block].shape, float(level))
            ones = lambda n=1, *offset: self._input(n, offset, unit)  # noqa: E731
            context = {"x": x[block], "y": y[block], "xres": float(size), "yres": float(size),
                       "xmax": float(size), "ymax": float(size), "WE": 179.0,
                       "ri": ones, "gi": ones, "bi": ones, "li": ones}
            calc = Evaluator(self.definitions, context, self.source)
            for channel, name in zip(out, ("ro", "go", "bo")):
                channel[block] = np.broadcast_to(np.asarray(calc.value(name), dtype=np.float64),
                                                 unit.shape)
            self.operations = max(self.operations, calc.operations)
        return [channel.reshape(shape) for channel in out]

    def _input(self, n, offset, unit):
        """The unit input pixel for ``ri(n)`` (and gi, bi, li): n must be 1 and the offsets 0
        everywhere (a NaN, an array of inputs or a neighbouring pixel is refused)."""
        n = np.asarray(n, dtype=np.float64)
        if not np.all(n == 1.0):
            same = n.size and (np.all(n == n.flat[0]) or np.all(np.isnan(n)))
            shown = f"{float(n.flat[0]):g}" if same else "n that varies over the picture"
            raise SkylightError(f"{self.source}: uses input {shown}; a vignetting correction "
                                "reads the one input picture's own pixel, ri(1), gi(1), bi(1)")
        if any(not np.all(np.asarray(o, dtype=np.float64) == 0.0) for o in offset):
            raise SkylightError(f"{self.source}: uses a neighbouring pixel of input 1; a "
                                "vignetting correction reads the one input picture's own pixel, "
                                "ri(1), gi(1), bi(1)")
        return unit

    def gain_rows(self, f_number, model, r0, r1):
        """The filter of rows r0:r1 of ``model``'s picture per channel, (rows, W, 3) float32."""
        if self.picture.fov_deg is None and model.projection.name != "perspective":
            self.lens_fov_deg = float(model.projection.fov_deg)
        projection, _ = self.picture.resolved(self.lens_fov_deg)
        size = self.picture.size_px or max(1, int(round(2.0 * model.rx)))
        a, b = _rows_of(model, r0, r1)
        rho = np.hypot(a, b)
        inside = rho <= 1.0
        theta = model.projection.theta(np.minimum(rho, 1.0))
        # beyond its field the filter is held at its value just inside its circle
        rho_cal = np.minimum(projection.radius(np.minimum(theta, projection.theta_max_rad)),
                             1.0 - 1e-9)
        ratio = np.where(rho > 0, rho_cal / np.where(rho > 0, rho, 1.0), 0.0)
        half = size / 2.0
        x = half + a * ratio * half - 0.5
        y = half + b * ratio * half - 0.5
        ro, go, bo = self._evaluate(x, y, size, 1.0)
        gain = np.stack([ro, go, bo], axis=-1)
        if r0 == 0:
            total = float(self.operations) * model.width * model.height
            if total > MAX_CAL_PICTURE_OPERATIONS:
                raise SkylightError(f"{self.source}: {self.operations} operations per pixel, "
                                    f"{total:.2g} over the {model.width} x {model.height} "
                                    f"picture, more than {MAX_CAL_PICTURE_OPERATIONS:.0e}; "
                                    "simplify the file")
            twice = np.stack(self._evaluate(x, y, size, 2.0), axis=-1)
            if not np.allclose(twice, 2.0 * gain, rtol=1e-9, atol=0.0, equal_nan=True):
                raise SkylightError(f"{self.source}: ro, go, bo are not proportional to the "
                                    "input pixel; a vignetting correction multiplies it, e.g. "
                                    "ro = ri(1) * corr")
        inside3 = np.broadcast_to(inside[..., None], gain.shape)
        with np.errstate(over="ignore", under="ignore"):
            gain = gain.astype(np.float32)  # checked as it is applied
        bad = inside3 & ~(np.isfinite(gain) & (gain > 0))
        if np.any(bad):
            raise SkylightError(f"{self.source}: the correction is zero, negative or not a "
                                "number inside the image circle; check the file and the "
                                "picture it was written for (--vignetting-projection, "
                                "--vignetting-fov, --vignetting-size)")
        return np.where(inside3, gain, 1.0).astype(np.float32)

    def describe(self):
        return {"lens": "", "source": self.source, "format": "Radiance .cal (pcomb)",
                "notes": list(self.notes), "picture": self.picture.describe(self.lens_fov_deg),
                "definitions": sorted(self.definitions)}


def _falloff_from_entry(entry, degree, where):
    n = entry.get("f_number")
    if n is not None:
        try:
            n = float(n)
        except (TypeError, ValueError) as err:
            raise SkylightError(f"{where}: each aperture needs an f_number") from err
    label = "every aperture" if n is None else f"f/{n:g}"
    if "coefficients" in entry:
        c = np.asarray(entry["coefficients"], dtype=np.float64)
        if c.ndim != 1 or c.size < 1 or np.polyval(c, 0.0) <= 0:
            raise SkylightError(f"{where}: {label} coefficients must give V(0) > 0")
        return Falloff(n, c / np.polyval(c, 0.0), float(entry.get("max_angle_deg", 90.0)))
    angles = entry.get("angles_deg")
    rel = entry.get("relative_luminance")
    if angles is None or rel is None:
        raise SkylightError(f"{where}: {label} needs angles_deg and relative_luminance, or "
                            "coefficients")
    c = fit_falloff(angles, rel, degree)
    return Falloff(n, c, float(np.max(angles)), {"angles_deg": list(angles),
                                                 "relative_luminance": list(rel)})


#: Column names of a vignetting table: its position, its value, its aperture.
TABLE_POSITIONS = ("angle_deg", "r")
TABLE_VALUES = ("relative_luminance", "correction")


def _table_entries(path, text, picture):
    """Per-aperture (angle, relative luminance) entries of a vignetting table, its notes, and
    whether its positions are radii in ``picture``."""
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise SkylightError(f"{path}: an empty vignetting table; give a header and one row per "
                            "measurement")
    if "," in lines[0]:
        rows = list(csv.reader(lines))
    else:
        rows = [ln.split() for ln in lines]
    header = [h.strip().lower() for h in rows[0]]
    position = next((c for c in TABLE_POSITIONS if c in header), None)
    value = next((c for c in TABLE_VALUES if c in header), None)
    if position is None or value is None:
        raise SkylightError(f"{path}: a vignetting table's header names its columns: angle_deg "
                            "or r, relative_luminance or correction, optionally f_number "
                            f"(found {', '.join(header) or 'none'})")
    notes = []
    if position == "r":
        projection, assumed = picture.resolved()
        if assumed:
            notes.append(f"{path.name}: the radii r assumed in a picture of "
                         f"{' and '.join(assumed)} (give --vignetting-projection and "
                         "--vignetting-fov for the picture the table was written for)")
    grouped = {}
    try:
        for number, row in enumerate(rows[1:], 2):
            cells = dict(zip(header, (c.strip() for c in row)))
            n = float(cells["f_number"]) if cells.get("f_number") else None
            where = float(cells[position])
            v = float(cells[value])
            if position == "r":
                if not 0.0 <= where <= 1.0:
                    raise SkylightError(f"{path}, row {number}: r = {where:g} is outside the "
                                        "image circle (0 to 1)")
                where = float(np.degrees(projection.theta(np.array(where))))
            if value == "correction":
                if not v > 0:
                    raise SkylightError(f"{path}, row {number}: a correction must be positive")
                v = 1.0 / v
            grouped.setdefault(n, ([], []))
            grouped[n][0].append(where)
            grouped[n][1].append(v)
    except (KeyError, ValueError) as err:
        raise SkylightError(f"{path}: every row needs numbers in the columns "
                            f"{', '.join(header)} ({err})") from err
    if None in grouped and len(grouped) > 1:
        raise SkylightError(f"{path}: some rows give an f_number and others not; give it on "
                            "every row or on none")
    entries = [{"f_number": n, "angles_deg": a, "relative_luminance": r}
               for n, (a, r) in grouped.items()]
    return entries, notes, position == "r"


def load_vignetting(path, degree=4, picture=None):
    """Read a vignetting file (JSON, a table or a Radiance ``.cal``; module docstring).

    Parameters
    ----------
    path : str or path-like
        The file (``--vignetting``).
    degree : int
        The polynomial's degree for a table fitted by `fit_falloff`.
    picture : VignettingPicture or None
        The picture a table's radii or a ``.cal`` file's positions belong to; None: an equidistant
        180 deg circle as the frames have it.

    Returns
    -------
    VignettingModel or CalVignetting
        The falloff per aperture (a polynomial) or the ``.cal`` file's functions.

    Raises
    ------
    SkylightError
        For a missing or oversized file, a table or JSON that does not parse, or a ``.cal`` file
        without ``ro``, ``go`` and ``bo`` or whose expressions are refused (``core.calc``).

    References
    ----------
    .. [1] Radiance's pcomb(1) and rcalc(1) manual pages (``.cal`` files); M. Inanici, Lighting
       Research and Technology 38(2), 123-136, 2006.
    """
    path = Path(path)
    picture = picture or VignettingPicture()
    if not path.is_file():
        raise SkylightError(f"vignetting file {path} not found; check the path given to "
                            "--vignetting")
    if path.stat().st_size > MAX_VIGNETTING_FILE_BYTES:
        raise SkylightError(f"vignetting file {path}: {path.stat().st_size:,} bytes, more than "
                            f"a vignetting file holds ({MAX_VIGNETTING_FILE_BYTES:,}); check the "
                            "path given to --vignetting")
    text = path.read_text(encoding="utf-8", errors="replace")
    lens, notes = "", []
    if path.suffix.lower() == ".cal":
        definitions = parse(text, str(path))
        missing = [n for n in ("ro", "go", "bo") if n not in definitions]
        if missing:
            raise SkylightError(f"{path}: defines no {', '.join(missing)}; a pcomb vignetting "
                                "correction defines ro, go and bo from ri(1), gi(1), bi(1)")
        assumed = ((["equidistant projection"] if picture.projection is None else [])
                   + (["the lens's own field of view (the merge's lens geometry; 180 degrees "
                       "without one)"] if picture.fov_deg is None else []))
        if assumed:
            notes.append(f"{path.name}: its pixel positions assumed in a picture of "
                         f"{' and '.join(assumed)}, the circle inscribed, as an hdrgen-based "
                         "pipeline's crop keeps it (give --vignetting-projection and "
                         "--vignetting-fov for the picture it was written for)")
        return CalVignetting(definitions, picture, path.name, notes)
    radii = False
    if path.suffix.lower() == ".json" or text.lstrip().startswith("{"):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise SkylightError(f"{path}: not JSON ({err.msg}, line {err.lineno}); give the "
                                "file of per-aperture measurements (--vignetting)") from err
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise SkylightError(f"{path}: not a vignetting file (\"format\": \"{FORMAT}\" "
                                "missing); give the file of per-aperture measurements "
                                "(--vignetting)")
        entries = data.get("apertures") or []
        degree = int(data.get("degree", degree))
        lens = str(data.get("lens", ""))
    else:
        entries, notes, radii = _table_entries(path, text, picture)
    if not entries:
        raise SkylightError(f"{path}: no apertures in the vignetting file; measure at least "
                            "the aperture of the frames")
    falloffs = [_falloff_from_entry(e, degree, path) for e in entries]
    falloffs.sort(key=lambda f: 0.0 if f.f_number is None else f.f_number)
    return VignettingModel(falloffs, lens, path.name, notes, picture if radii else None)
