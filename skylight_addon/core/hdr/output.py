"""Writing a merged HDR with its saturation mask and its record of how it was made.

For an output ``sky.hdr`` (Radiance RGBE) or ``sky.exr`` (OpenEXR float) three files are written:

- the picture: Radiance with ``EXPOSURE=``, ``PRIMARIES=`` (Rec.709), ``CAPDATE=`` (the first
  frame's EXIF time), ``VIEW=`` (where the lens geometry is known) and ``SOFTWARE=`` plus comment
  lines of how it was made; OpenEXR with channels R, G, B and ``saturated`` (1.0 where the pixel
  is saturated in every frame) and the same facts as ``skylight:*`` header attributes;
- ``sky.saturated.png``: the saturation mask as an 8-bit grey PNG (255 = saturated in every
  frame: the value there is a lower bound, e.g. a clipped sun), same size as the picture, with
  the record in its text chunks (``Software`` and ``skylight``, see ``core.imageio.png``);
- ``sky.merge.json``: frames, response, settings, calibration (factor, reading, time), K.

All targets are checked before anything is written, each is written atomically, and when one
fails the ones already written are removed: no partial output.
"""

import contextlib
import json
from pathlib import Path

import numpy as np

from ..atomic import check_writable, write_json
from ..constants import K_LM_PER_W, SKYLIGHT_VERSION
from ..errors import SkylightError

#: Name of the saturation channel in EXR outputs and suffix of the mask sidecar.
SATURATION_CHANNEL = "saturated"
MASK_SUFFIX = ".saturated.png"
RECORD_SUFFIX = ".merge.json"
HDR_SUFFIXES = (".hdr", ".pic")
EXR_SUFFIXES = (".exr",)


def sidecar_paths(out):
    """(mask PNG, JSON record) paths for the output picture ``out``."""
    out = Path(out)
    return out.with_name(out.stem + MASK_SUFFIX), out.with_name(out.stem + RECORD_SUFFIX)


def _capdate(metadata):
    for frame in metadata.get("frames", []):
        t = frame.get("capture_time")
        if t and len(t) >= 19:
            return t[:10].replace("-", ":") + " " + t[11:19]
    return None


def _write_mask_png(path, mask, overwrite, record=None):
    """The saturation mask as an 8-bit grey PNG (255 = saturated in every frame, its value a
    lower bound) with the merge record in its text chunks (core/imageio/png.py)."""
    from PIL import Image

    from ..imageio.png import write_png

    picture = Image.fromarray(np.where(mask, 255, 0).astype(np.uint8))  # 2-D uint8: grey "L"
    record = dict(record or {})
    record["description"] = ("skylight saturation mask: 255 = saturated in every frame "
                             "(value is a lower bound)")
    write_png(path, picture, record, overwrite=overwrite)


def write_merged(out, rgb, saturated, record, view=None, command="", overwrite=False):
    """Write the picture, the mask sidecar and the JSON record.

    Parameters
    ----------
    out : path-like
        ``.hdr``/``.pic`` or ``.exr``.
    rgb : ndarray float32 (H, W, 3)
        Pixels (L / K after calibration, relative radiance before).
    saturated : ndarray bool (H, W)
    record : dict
        How it was made (merge metadata, calibration); written into headers and the JSON.
    view : str, optional
        Radiance view options of the lens geometry.
    command : str
        The command line or operator that made it.

    Returns
    -------
    list of Path
        The files written.
    """
    from ..imageio import write_exr, write_hdr

    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in HDR_SUFFIXES + EXR_SUFFIXES:
        raise SkylightError(f"{out}: output must be .hdr, .pic or .exr")
    mask_path, json_path = sidecar_paths(out)
    for p in (out, mask_path, json_path):
        check_writable(p, overwrite)
    record = dict(record)
    record.update({"skylight_version": SKYLIGHT_VERSION, "K_lm_per_W": K_LM_PER_W,
                   "command": command, "picture": out.name, "saturation_mask": mask_path.name,
                   "saturation_channel": SATURATION_CHANNEL if suffix in EXR_SUFFIXES else None,
                   "view": view})
    calibrated = bool(record.get("calibration"))
    units = ("L/K [W/(sr m2)]: luminance = K * Y in cd/m2" if calibrated else
             "relative radiance (uncalibrated: response / (t * ISO/100 / N^2 * T_nd))")
    record["pixel_units"] = units
    capdate = _capdate(record)
    written = []
    try:
        if suffix in HDR_SUFFIXES:
            lines = [f"SOFTWARE= skylight {SKYLIGHT_VERSION}",
                     f"# skylight merge: {command}" if command else "# skylight merge",
                     f"# pixels: {units}; K = {K_LM_PER_W} lm/W",
                     f"# response: {record.get('response', '')}",
                     f"# saturation mask: {mask_path.name}"]
            cal = record.get("calibration")
            if cal:
                lines.append(f"# calibration: factor {cal['factor']:.6g} from {cal['method']} "
                             f"{cal['reading']:g} {cal['unit']} at {cal.get('reading_time') or 'unknown time'}")
            if capdate:
                lines.append(f"CAPDATE= {capdate}")
            write_hdr(out, rgb, header_lines=lines, view=view, exposure=1.0, overwrite=overwrite)
        else:
            meta = {"skylight:version": SKYLIGHT_VERSION, "skylight:K_lm_per_W": K_LM_PER_W,
                    "skylight:pixel_units": units, "skylight:command": command,
                    "skylight:saturation_channel": SATURATION_CHANNEL,
                    "skylight:record": json.dumps(record, default=str)}
            if view:
                meta["skylight:view"] = view
            if capdate:
                meta["DateTime"] = capdate
            write_exr(out, {"R": rgb[..., 0], "G": rgb[..., 1], "B": rgb[..., 2],
                            SATURATION_CHANNEL: saturated.astype(np.float32)}, meta,
                      overwrite=overwrite)
        written.append(out)
        _write_mask_png(mask_path, saturated, overwrite, json.loads(json.dumps(record, default=str)))
        written.append(mask_path)
        write_json(json_path, json.loads(json.dumps(record, default=str)), overwrite=overwrite)
        written.append(json_path)
    except BaseException:
        for p in written:
            with contextlib.suppress(OSError):
                p.unlink()
        raise
    return written
