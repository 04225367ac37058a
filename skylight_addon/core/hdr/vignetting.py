"""Vignetting of a fisheye lens: per-aperture fall-off polynomials and their digital filters.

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
- CSV with the header ``f_number,angle_deg,relative_luminance`` and one row per measurement.

References
----------
1. Inanici, M. (2006). Evaluation of high dynamic range photography as a luminance data
   acquisition system. Lighting Research & Technology 38(2), 123-136.
"""

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SkylightError

FORMAT = "skylight-vignetting"
#: Relative tolerance when matching a frame's f-number to a measured aperture.
F_NUMBER_TOLERANCE = 0.03


def fit_falloff(angles_deg, relative_luminance, degree=4):
    """Fit V(theta) = sum c_k theta^k to (angle [deg], relative luminance [-]) pairs.

    The polynomial is normalised so that V(0) = 1. Returns coefficients highest power first.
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


@dataclass
class Falloff:
    """One aperture's fall-off V(theta): coefficients (highest power first, theta [deg]) and the
    laboratory pairs they were fitted to (``angles_deg``, ``relative_luminance``; empty when the
    file gave coefficients), which the output's record keeps."""

    f_number: float
    coefficients: np.ndarray
    max_angle_deg: float
    measurements: dict = field(default_factory=dict)

    def relative(self, angle_deg):
        """V(theta) [-] (held constant beyond ``max_angle_deg``)."""
        theta = np.minimum(np.asarray(angle_deg, dtype=np.float64), self.max_angle_deg)
        return np.polyval(self.coefficients, theta)


@dataclass
class VignettingModel:
    """Fall-off polynomials per aperture of one lens."""

    falloffs: list
    lens: str = ""
    source: str = ""

    def for_f_number(self, f_number):
        """The Falloff measured at ``f_number`` (within 3 %); SkylightError listing the others."""
        if f_number is None:
            if len(self.falloffs) == 1:
                return self.falloffs[0]
            raise SkylightError("the frames have no f-number, so the vignetting aperture is "
                                "ambiguous; add the f-number to the exposure list")
        for fo in self.falloffs:
            if abs(fo.f_number - f_number) <= F_NUMBER_TOLERANCE * f_number:
                return fo
        have = ", ".join(f"f/{fo.f_number:g}" for fo in self.falloffs)
        raise SkylightError(f"no vignetting measurement for f/{f_number:g} in {self.source or 'the model'}"
                            f" (it has {have}); measure that aperture or shoot at a measured one")

    def filter(self, f_number, angle_deg):
        """The digital filter 1 / V(theta) for an (H, W) map of angles [deg] (NaN: outside = 1)."""
        fo = self.for_f_number(f_number)
        angle = np.asarray(angle_deg, dtype=np.float64)
        inside = np.isfinite(angle)
        v = fo.relative(np.where(inside, angle, 0.0))
        if np.any(v[inside] <= 0):
            raise SkylightError(f"vignetting polynomial for f/{fo.f_number:g} reaches zero inside "
                                "the image circle; fit with a lower degree")
        return np.where(inside, 1.0 / v, 1.0).astype(np.float32)

    def describe(self):
        return {"lens": self.lens, "source": self.source,
                "apertures": [{"f_number": fo.f_number,
                               "coefficients_highest_first": [float(c) for c in fo.coefficients],
                               "max_angle_deg": fo.max_angle_deg,
                               "measurements": fo.measurements or None} for fo in self.falloffs]}


def _falloff_from_entry(entry, degree, where):
    try:
        n = float(entry["f_number"])
    except (KeyError, TypeError, ValueError) as err:
        raise SkylightError(f"{where}: each aperture needs an f_number") from err
    if "coefficients" in entry:
        c = np.asarray(entry["coefficients"], dtype=np.float64)
        if c.ndim != 1 or c.size < 1 or np.polyval(c, 0.0) <= 0:
            raise SkylightError(f"{where}: f/{n:g} coefficients must give V(0) > 0")
        return Falloff(n, c / np.polyval(c, 0.0), float(entry.get("max_angle_deg", 90.0)))
    angles = entry.get("angles_deg")
    rel = entry.get("relative_luminance")
    if angles is None or rel is None:
        raise SkylightError(f"{where}: f/{n:g} needs angles_deg and relative_luminance, or "
                            "coefficients")
    c = fit_falloff(angles, rel, degree)
    return Falloff(n, c, float(np.max(angles)), {"angles_deg": list(angles),
                                                 "relative_luminance": list(rel)})


def load_vignetting(path, degree=4):
    """Read a vignetting file (JSON or CSV, see the module docstring) into a VignettingModel."""
    path = Path(path)
    if not path.is_file():
        raise SkylightError(f"vignetting file {path} not found; check the path given to "
                            "--vignetting")
    text = path.read_text(encoding="utf-8", errors="replace")
    if path.suffix.lower() == ".csv":
        rows = {}
        try:
            for row in csv.DictReader(text.splitlines()):
                rows.setdefault(float(row["f_number"]), []).append(
                    (float(row["angle_deg"]), float(row["relative_luminance"])))
        except (KeyError, TypeError, ValueError) as err:
            raise SkylightError(f"{path}: expected columns f_number,angle_deg,relative_luminance "
                                f"({err})") from err
        entries = [{"f_number": n, "angles_deg": [a for a, _ in v],
                    "relative_luminance": [r for _, r in v]} for n, v in rows.items()]
        lens = ""
    else:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise SkylightError(f"{path}: not JSON ({err.msg}, line {err.lineno}); give the file of per-aperture measurements (--vignetting)") from err
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise SkylightError(f"{path}: not a vignetting file (\"format\": \"{FORMAT}\" "
                                "missing); give the file of per-aperture measurements (--vignetting)")
        entries = data.get("apertures") or []
        degree = int(data.get("degree", degree))
        lens = str(data.get("lens", ""))
    if not entries:
        raise SkylightError(f"{path}: no apertures in the vignetting file; measure at least "
                            "the aperture of the frames")
    falloffs = [_falloff_from_entry(e, degree, path) for e in entries]
    return VignettingModel(sorted(falloffs, key=lambda f: f.f_number), lens, path.name)
