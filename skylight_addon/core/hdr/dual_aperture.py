"""Sequences shot at two apertures (the seed paper's f/4 + f/16 with ND procedure).

Frames are grouped by f-number and each group is merged on its own into a partial HDR; each
partial is corrected for its own aperture's vignetting (the fall-off differs strongly between
f/4 and f/16) and, for the group shot through the ND filter, for the filter's colour shift; then
the partials are combined per pixel by inverse-variance weights (the merge's weight sums, which
are in absolute units so that the partials compare, divided by the square of the vignetting
filter that multiplied the partial's values). Where no partial carries weight the value
comes from the narrowest aperture's partial (whose saturated pixels hold the shortest exposure:
a lower bound); a pixel is flagged saturated when it is saturated in every frame of every
aperture.

References
----------
1. Stumpf, J., Tchou, C., Jones, A., Hawkins, T., Wenger, A., Debevec, P. (2004). Direct HDR
   capture of the sun and sky. AFRIGRAPH 2004.
2. Inanici, M. (2010). Evaluation of high dynamic range image-based sky models in lighting
   simulation. LEUKOS 7(2), 69-84.
"""

from pathlib import Path

import numpy as np

from ..constants import LUMINANCE_WEIGHTS
from ..errors import SkylightError
from .colorchecker import apply_matrix
from .merge import MergeResult, merge_bracket


def _aperture_text(n):
    return "an unknown f-number" if n is None else f"f/{n:g}"


def _frame_names(frames, most=4):
    names = [Path(f.path).name for f in frames]
    return ", ".join(names[:most]) + (f" and {len(names) - most} more" if len(names) > most else "")


def check_frames_per_aperture(bracket):
    """Refuse a bracket with an aperture of a single frame.

    Each aperture is merged on its own and needs at least two exposures.

    Parameters
    ----------
    bracket : Bracket
        The frames and their f-numbers.

    Raises
    ------
    SkylightError
        Naming the lone frames, their apertures, the others' and what to do.
    """
    groups = bracket.by_aperture()
    alone = [g for g in groups if len(g.frames) < 2]
    if not alone:
        return
    if len(groups) == 1:
        raise SkylightError(f"HDR assembly needs at least two exposures; only "
                            f"{_frame_names(bracket.frames)} was given: add the bracket's "
                            "other frames")
    lone = "; ".join(f"{_frame_names(g.frames)} at {_aperture_text(g.frames[0].f_number)}"
                     for g in alone)
    rest = "; ".join(f"{len(g.frames)} at {_aperture_text(g.frames[0].f_number)} "
                     f"({_frame_names(g.frames, 2)})" for g in groups if len(g.frames) >= 2)
    raise SkylightError(f"frames at {len(groups)} apertures are merged per aperture, and "
                        f"{lone} stands alone (the others: {rest or 'none'}); each aperture "
                        "needs at least two exposures: check the f-number in that frame's "
                        "EXIF (or its line in --exposures), leave the frame out, or add "
                        "another at its aperture")


def merge_apertures(bracket, response, vignetting=None, angle_deg=None, nd_colour_matrix=None,
                    progress=None, model=None, **merge_options):
    """Merge a bracket at one or more apertures into one radiance map.

    Parameters
    ----------
    bracket : frames.Bracket
    response : response.ResponseCurve
    vignetting : vignetting.VignettingModel or vignetting.CalVignetting, optional
        Fall-off per aperture; needs ``model`` (or, for a VignettingModel, ``angle_deg``).
    angle_deg : ndarray (H, W), optional
        Angle of each pixel from the optical axis [deg] (``FisheyeModel.angle_from_axis_deg``).
    nd_colour_matrix : ndarray (3, 3), optional
        ND colour correction (:func:`colorchecker.fit_correction`) for frames shot through the filter.
    progress : callable, optional
        Fraction done [0..1].
    model : core.fisheye.FisheyeModel, optional
        The frames' lens geometry: the vignetting filter is computed from it a block of rows
        at a time (no full-size map of angles).
    **merge_options
        Passed to :func:`merge.merge_bracket` (deghost, align, ...).

    Returns
    -------
    merge.MergeResult
    """
    check_frames_per_aperture(bracket)
    groups = bracket.by_aperture()
    partials = []
    for k, group in enumerate(groups):
        sub = None if progress is None else (lambda f, k=k: progress((k + f) / len(groups)))
        part = merge_bracket(group, response, progress=sub, **merge_options)
        n = group.frames[0].f_number
        part.metadata["f_number"] = n
        if vignetting is not None:
            correct_vignetting(part, vignetting, n, angle_deg, model)
            part.metadata["vignetting"] = {"f_number": vignetting.for_f_number(n).f_number,
                                           "source": vignetting.source}
        if nd_colour_matrix is not None and group.frames[0].nd_transmittance < 1.0:
            apply_matrix(part.rgb, nd_colour_matrix)
            part.metadata["nd_colour_matrix"] = np.asarray(nd_colour_matrix).tolist()
        partials.append(part)
    if len(partials) == 1:
        return partials[0]
    total = np.zeros_like(partials[0].weight)
    rgb = np.zeros_like(partials[0].rgb)
    for part in partials:
        rgb += part.rgb * part.weight[..., None]
        total += part.weight
    empty = total <= 0
    np.divide(rgb, total[..., None], out=rgb, where=~empty[..., None])
    fallback = partials[-1].rgb
    rgb[empty] = fallback[empty]
    saturated = np.logical_and.reduce([p.saturated for p in partials])
    ghost = np.logical_or.reduce([p.ghost for p in partials])
    metadata = {
        "apertures": [p.metadata for p in partials],
        "combination": "inverse-variance weights of the partial HDRs after per-aperture "
                       "vignetting correction",
        "saturated_fraction": float(saturated.mean()),
        "frames": [f for p in partials for f in p.metadata["frames"]],
        "response": partials[0].metadata["response"],
        "notes": list(bracket.notes),
    }
    return MergeResult(rgb, saturated, total, ghost, metadata)


def correct_vignetting(part, vignetting, f_number, angle_deg=None, model=None, rows=128):
    """Correct a partial merge for its aperture's vignetting, in place, a block of rows at a time.

    The pixels are multiplied by the filter 1 / V; the weights are divided by the filter's square
    (the variance of the corrected value grows by it), of the luminance for a filter per channel.

    Parameters
    ----------
    part : MergeResult
        One aperture's merge (``rgb`` and ``weight`` are changed).
    vignetting : VignettingProfile
        The lens's vignetting.
    f_number : float
        The aperture's f-number [-].
    angle_deg : ndarray (H, W) or None
        Each pixel's angle from the optical axis [deg], where no ``model`` is given.
    model : FisheyeModel or None
        The picture's lens geometry, from which the profile computes the gain per row block.
    rows : int
        Rows per block.
    """
    height = part.rgb.shape[0]
    y = np.asarray(LUMINANCE_WEIGHTS, dtype=np.float32)
    for r0 in range(0, height, rows):
        r1 = min(height, r0 + rows)
        if model is not None:
            gain = vignetting.gain_rows(f_number, model, r0, r1)
        else:
            gain = vignetting.filter(f_number, angle_deg[r0:r1])[..., None]
        part.rgb[r0:r1] *= gain
        g = gain @ y if gain.shape[-1] == 3 else gain[..., 0]
        part.weight[r0:r1] /= g * g
