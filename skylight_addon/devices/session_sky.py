"""From a finished capture session to world lighting: merge, calibrate, import.

The three steps of the seed paper's method after capture (section 2.1): fuse the bracket into
an HDR picture (``core.hdr``), calibrate it linearly to the horizontal illuminance measured at
the camera during the bracket, and turn the calibrated fisheye picture into world lighting with
the sun as a lamp (``core.lighting``'s ``hdr:`` sky from the image-based-skies package). Each
step's result is reported through ``report(step, text)``. No bpy here: the Blender operator
applies the returned lighting to the scene.
"""

import datetime as _dt
import math
from pathlib import Path

from ..core import lighting
from ..core.atomic import write_text
from ..core.calibration import CalibrationRequest
from ..core.deprecation import warn_deprecated
from ..core.errors import SkylightError
from ..core.fisheye import LensGeometry
from ..core.fisheye import parse_lens_text as parse_lens
from ..core.hdr.pipeline import AssembleOptions, assemble_hdr
from ..core.site import Site
from .session import CaptureSession

_MERGE_SUFFIXES = (".jpg", ".jpeg", ".tif", ".tiff", ".png")


def session_frames(session):
    """The frame files to merge, one per frame (JPEG/TIFF/PNG where taken, else the raw file)."""
    frames = []
    for record in session.frames:
        if record["status"] != "done":
            raise SkylightError(f"frame {record['index']} of the session is missing; resume the "
                                "capture first")
        names = [x["name"] for x in record["files"]]
        ldr = [n for n in names if Path(n).suffix.lower() in _MERGE_SUFFIXES]
        frames.append(session.folder / (ldr[0] if ldr else names[0]))
    return frames


def calibration_reading(session):
    """The meter reading to calibrate with: ``(value, unit, time)`` (mean of before and after
    when both are usable, its time then the ISO 8601 interval ``BEFORE/AFTER``), or None without
    a usable reading."""
    meter = session.manifest.get("meter") or {}
    usable = [r for r in (meter.get("before"), meter.get("after"))
              if r and r.get("value") is not None and r.get("status") in ("ok", "low battery")]
    if not usable:
        return None
    value = sum(r["value"] for r in usable) / len(usable)
    return value, usable[0]["unit"], "/".join(r["time"] for r in usable)


def write_exposure_list(session, frames):
    """``exposures.txt`` beside the frames: FILE EXPOSURE_S F_NUMBER ISO from the plan, for frames
    whose EXIF lacks them (the merge prefers EXIF)."""
    iso = session.manifest.get("camera_settings", {}).get("iso") or 100
    lines = ["# exposures requested by the capture session (file, time [s], f-number, ISO)"]
    for record, path in zip(session.frames, frames):
        req = record["requested"]
        lines.append(f"{path.name} {req['shutter_s']:.9g} {req['aperture']:g} {iso}")
    return write_text(session.folder / "exposures.txt", "\n".join(lines) + "\n", overwrite=True)


def _hdr_spec(path, fisheye):
    """The ``hdr:`` sky spec of the merged picture, with the circle the merge found (so the
    import uses the same geometry the calibration used)."""
    if "," in str(path):
        raise SkylightError(f"the session path {path} contains a comma, which an hdr: sky spec "
                            "cannot hold; move the session to a folder without commas")
    spec = f"hdr:{path},view=up"
    if fisheye:
        cx, cy = fisheye["centre_px"]
        spec += (f",projection={fisheye['projection']},fov={fisheye['fov_deg']:g},"
                 f"centre={cx:.6g}:{cy:.6g},radius={fisheye['radius_px'][0]:.6g}")
    return spec


def sky_from_session(folder, projection="equidistant", fov_deg=180.0, width=1024,
                     overwrite=False, report=None, lens=None):
    """Merge, calibrate and import a finished session.

    Parameters
    ----------
    folder : path
        The session folder.
    projection : str
        The fisheye's projection (``core.fisheye.PROJECTIONS``).
    fov_deg : float
        Its field of view across the image circle [deg].
    width : int
        World texture width [px].
    overwrite : bool
        Replace an earlier ``sky.hdr`` of the session.
    report : callable, optional
        ``report(step, text)`` with step in ``"merge"``, ``"calibrate"``, ``"import"``.
    lens : str, optional
        Deprecated spelling of ``projection`` and ``fov_deg``: ``PROJECTION:FOV_DEG``.

    Returns
    -------
    (core.world.WorldLighting, dict)
        The lighting and a summary (hdr path, calibration, steps).
    """
    report = report or (lambda step, text: None)
    if lens is not None:
        warn_deprecated("sky_from_session(lens='PROJECTION:FOV')",
                        "sky_from_session(projection=..., fov_deg=...)")
        projection, fov_deg = parse_lens(lens)
    session = CaptureSession.open(folder)
    if not session.complete:
        raise SkylightError(f"the session in {folder} is not complete ({len(session.missing)} "
                            "frame(s) missing); resume the capture first")
    frames = session_frames(session)
    exposures = write_exposure_list(session, frames)
    reading = calibration_reading(session)
    plan = session.plan
    filtered = [f for f in plan.frames if f.nd_density]
    nd_transmittance = 10.0 ** (-filtered[0].nd_density) if filtered else 1.0
    nd_f_number = filtered[0].aperture if filtered else None
    if filtered and len({f.aperture for f in plan.frames}) == 1:
        nd_f_number = None
    out = session.folder / "sky.hdr"
    calibrate_lux = reading[0] if reading and reading[1] == "lx" else None
    options = AssembleOptions(
        frames=[str(p) for p in frames], out=str(out), exposure_list=str(exposures),
        lens=LensGeometry(projection=projection, fov_deg=fov_deg, view="up"),
        nd_transmittance=nd_transmittance, nd_f_number=nd_f_number,
        calibration=CalibrationRequest(lux=calibrate_lux, meter_orientation="horizontal",
                                       reading_time=reading[2] if reading else ""),
        overwrite=overwrite,
        command=f"sky from session {session.folder}")
    result = assemble_hdr(options)
    report("merge", f"merged {len(frames)} frames into {out.name} "
                    f"(response: {result.record.get('response')})")
    calibration = result.record.get("calibration")
    if calibration and not math.isfinite(calibration["factor"]):
        raise SkylightError("calibration gave a non-finite factor; check the meter reading")
    if calibration:
        report("calibrate", f"calibrated to {calibration['reading']:g} {calibration['unit']} "
                            f"(factor {calibration['factor']:.4g}, picture gave "
                            f"{calibration['image_value_before']:.4g})")
    elif reading:
        report("calibrate", f"not calibrated: the session's meter reads {reading[1]}, a horizontal "
                            "illuminance in lx is needed for a sky")
    else:
        report("calibrate", "not calibrated: the session has no usable meter reading")
    site = session.manifest.get("site")
    site_obj = Site(site["latitude_deg"], site["longitude_deg"], site.get("elevation_m", 0.0),
                    site.get("name", "")) if site else None
    when = _dt.datetime.fromisoformat(session.manifest["time"])
    world = lighting.world_from_spec(_hdr_spec(out, result.record.get("fisheye")), site_obj,
                                     when, width=width)
    suns = len(world.suns)
    report("import", f"imported {out.name} as a {world.texture.shape[1]}x"
                     f"{world.texture.shape[0]} sky with {suns} sun lamp(s)")
    summary = {"hdr": str(out), "calibration": calibration, "frames": [str(p) for p in frames],
               "meter": reading, "suns": suns}
    return world, summary
