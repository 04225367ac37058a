"""Writing a merged HDR with its saturation mask and its record of how it was made.

For an output ``sky.hdr`` (Radiance RGBE) or ``sky.exr`` (OpenEXR float) three files are written:

- the picture: Radiance with ``EXPOSURE=1`` (the pixels are stored as they are, L / K, so that
  a reader dividing by the product of the ``EXPOSURE=`` lines, as Radiance's do, and one that
  ignores them, as Blender does, read the same values), ``PRIMARIES=`` (Rec.709), ``CAPDATE=``
  (the first frame's EXIF time), the lens geometry where it is known (``VIEW=``, and
  skylight's ``FISHEYE=`` line where Radiance has no view type or the circle is narrower than
  the picture: ``core.fisheye.geometry_header``) and the header lines of its record
  (``core.provenance``: ``SOFTWARE=``, ``SKYLIGHT_K=``, ``SKYLIGHT_COMMAND=`` ...); OpenEXR
  with channels R, G, B and ``saturated`` (1.0 where the pixel is saturated in every frame),
  the geometry as ``skylight:view`` and ``skylight:header`` and the record as ``skylight:*``
  header attributes;
- ``sky.saturated.png``: the saturation mask as an 8-bit grey PNG (255 = saturated in every
  frame: the value there is a lower bound, e.g. a clipped sun), same size as the picture, with
  the record in its text chunks (``Software`` and ``skylight``, see ``core.imageio.png``);
- ``sky.merge.json``: frames, response, settings, calibration (factor, reading, time), K.

All targets are checked before anything is written, each is written atomically, and when one
fails the ones already written are removed: no partial output.
"""

import contextlib
from pathlib import Path

import numpy as np

from ..atomic import check_writable, make_folder, write_json
from ..errors import SkylightError
from ..imageio import write_exr, write_hdr
from ..imageio.png import write_png
from ..provenance import Provenance

#: Name of the saturation channel in EXR outputs and suffix of the mask sidecar.
SATURATION_CHANNEL = "saturated"
MASK_SUFFIX = ".saturated.png"
RECORD_SUFFIX = ".merge.json"
HDR_SUFFIXES = (".hdr", ".pic")
EXR_SUFFIXES = (".exr",)


def sidecar_paths(out):
    """The mask PNG and JSON record paths beside an output picture.

    Parameters
    ----------
    out : str or path-like
        The merged picture.

    Returns
    -------
    mask : pathlib.Path
        ``STEM.saturated.png``.
    record : pathlib.Path
        ``STEM.merge.json``.

    Examples
    --------
    >>> [p.name for p in sidecar_paths("out/sky.hdr")]
    ['sky.saturated.png', 'sky.merge.json']
    """
    out = Path(out)
    return out.with_name(out.stem + MASK_SUFFIX), out.with_name(out.stem + RECORD_SUFFIX)


def _capdate(metadata):
    for frame in metadata.get("frames", []):
        t = frame.get("capture_time")
        if t and len(t) >= 19:
            return t[:10].replace("-", ":") + " " + t[11:19]
    return None


def _write_mask_png(path, mask, overwrite, provenance):
    """The saturation mask as an 8-bit grey PNG (255 = saturated in every frame, its value a
    lower bound) with the merge's record in its text chunks (core/imageio/png.py)."""
    from PIL import Image  # optional wheel (core.optional)

    picture = Image.fromarray(np.where(mask, 255, 0).astype(np.uint8))  # 2-D uint8: grey "L"
    write_png(path, picture, provenance.with_settings(
        description="skylight saturation mask: 255 = saturated in every frame (value is a "
                    "lower bound)"), overwrite=overwrite)


#: Parts of a merge's record too bulky for a Radiance header (kept in the JSON, PNG and EXR).
DETAIL_KEYS = ("merge", "frames", "response_details", "notes")


def write_merged(out, rgb, saturated, record, view=None, command="", overwrite=False,
                 header_lines=()):
    """Write the picture, the mask sidecar and the JSON record.

    Parameters
    ----------
    out : path-like
        ``.hdr``/``.pic`` or ``.exr``.
    rgb : ndarray float32 (H, W, 3)
        Pixels (L / K after calibration, relative radiance before).
    saturated : ndarray bool (H, W)
        Pixels saturated in every frame (their value a lower bound).
    record : dict
        How it was made (merge metadata, calibration); written into every output as its
        ``core.provenance.Provenance`` (the frames are its inputs, DETAIL_KEYS its details).
    view : str, optional
        Radiance view options of the lens geometry.
    command : str
        The command line or operator that made it.
    overwrite : bool
        Allow replacing existing files.
    header_lines : sequence of str
        Further geometry lines (skylight's ``FISHEYE=``).

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    SkylightError
        For another suffix, an output that exists (without ``overwrite``) or cannot be written.
    """
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in HDR_SUFFIXES + EXR_SUFFIXES:
        raise SkylightError(f"{out}: output must be .hdr, .pic or .exr")
    mask_path, json_path = sidecar_paths(out)
    for p in (out, mask_path, json_path):
        check_writable(p, overwrite, new_folder=True)
    make_folder(out.parent if str(out.parent) else Path("."))
    calibrated = bool(record.get("calibration"))
    absolute = (record.get("absolute_scale") or {}).get("absolute")
    if calibrated:
        units = "L/K [W/(sr m2)], calibrated: luminance = K * Y in cd/m2"
    elif absolute:
        units = ("L/K [W/(sr m2)] from the frames' EXIF exposure (core.hdr.absolute): "
                 "luminance = K * Y in cd/m2")
    elif absolute is False:
        units = ("L/K [W/(sr m2)] from exposures lacking ISO or f-number (see absolute_scale"
                 ".assumed): calibrate for cd/m2")
    else:
        units = "relative radiance (uncalibrated: response / (t * ISO/100 / N^2 * T_nd))"
    settings = {k: v for k, v in record.items() if k not in DETAIL_KEYS}
    settings.update({"picture": out.name, "pixel_units": units, "saturation_mask": mask_path.name,
                     "saturation_channel": SATURATION_CHANNEL if suffix in EXR_SUFFIXES else None,
                     "view": view, "record": json_path.name})
    provenance = Provenance(command=command or "",
                            inputs=tuple(f.get("file", "") for f in record.get("frames", [])),
                            settings=settings,
                            details={k: record[k] for k in DETAIL_KEYS if k in record})
    capdate = _capdate(record)
    written = []
    try:
        if suffix in HDR_SUFFIXES:
            lines = ([f"CAPDATE= {capdate}"] if capdate else []) + list(header_lines)
            write_hdr(out, rgb, header_lines=lines, view=view, exposure=1.0, overwrite=overwrite,
                      provenance=provenance)
        else:
            meta = {"skylight:view": view} if view else {}
            if header_lines:
                meta["skylight:header"] = " | ".join(header_lines)
            if capdate:
                meta["DateTime"] = capdate
            write_exr(out, {"R": rgb[..., 0], "G": rgb[..., 1], "B": rgb[..., 2],
                            SATURATION_CHANNEL: saturated.astype(np.float32)}, meta,
                      overwrite=overwrite, provenance=provenance)
        written.append(out)
        _write_mask_png(mask_path, saturated, overwrite, provenance)
        written.append(mask_path)
        write_json(json_path, {}, overwrite=overwrite, provenance=provenance)
        written.append(json_path)
    except BaseException:
        for p in written:
            with contextlib.suppress(OSError):
                p.unlink()
        raise
    return written
