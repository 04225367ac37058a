"""A capture session's ``manifest.json`` read as untrusted input.

A manifest comes from disk, where anything may have changed it: a damaged disk, a hand edit, a
folder from someone else. :func:`read_manifest` refuses, with one line that names the file and
says what to do, anything the session code could not use as it stands: bytes that are not UTF-8
JSON, a document too large or nested too deep, a value of the wrong type, a number that is not
finite or outside the plan's ranges, and every name of a file that would not resolve inside
the session folder (an absolute path, ``..``, a separator in a frame's stem, a symbolic link
out of the folder). A meter port it names is checked where it is opened
(``devices.meters.require_device_port``).
"""

import json
import math
import os
import re
from pathlib import Path, PurePosixPath, PureWindowsPath

from ..core.errors import SkylightError
from ..core.site import Site, parse_time
from . import bracket_plan as bp
from .meters import MODELS

#: The manifest's name in the session folder, and the format and version
#: :class:`devices.session.CaptureSession` writes.
MANIFEST_NAME = "manifest.json"
MANIFEST_FORMAT = "skylight-capture-session"
MANIFEST_VERSION = 1

#: Sub-folders of a session: the auto-range test shots, and the files a resume found unrecorded.
TEST_SHOTS = "test_shots"
ORPHANS = "orphans"

#: Largest manifest read [bytes]: a session of 100 frames with its log is about 200 KB.
MAX_MANIFEST_BYTES = 16 * 1024 * 1024

#: Session states and frame states the session code writes.
SESSION_STATES = ("created", "capturing", "interrupted", "cancelled", "complete")
FRAME_STATES = ("pending", "capturing", "failed", "done")

#: ``Camera.configure``'s settings, the only ones a manifest may ask the camera for.
CAMERA_SETTINGS = ("iso", "whitebalance", "capturetarget", "imageformat", "aperture")

#: A frame's file stem as ``devices.session.frame_stem`` makes it (no dots, no separators) and a
#: file name in the session folder (the stem plus extensions).
_STEM = re.compile(r"[A-Za-z0-9][A-Za-z0-9_+-]{0,99}")
_FILE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_+-]{0,99}(\.[A-Za-z0-9]{1,10}){1,3}")

_WHAT_TO_DO = ("restore the session's manifest.json (or capture a new session; the frames in "
               "the folder stay usable with `skylight merge`)")


class ManifestError(SkylightError):
    """A manifest that cannot be used as it stands."""


def read_manifest(folder):
    """The checked manifest (a dict) of the session in ``folder``.

    Raises
    ------
    FileNotFoundError
        There is no manifest (the caller says what the folder is).
    ManifestError
        Anything in the module doc: one line naming the file and what to do.
    """
    folder = Path(folder)
    path = folder / MANIFEST_NAME
    if path.is_symlink() and not _inside(folder, path):
        raise ManifestError(f"{path} is a link to a file outside the session folder; "
                            f"{_WHAT_TO_DO}")
    with open(path, "rb") as handle:  # FileNotFoundError for the caller
        data = handle.read(MAX_MANIFEST_BYTES + 1)
    if len(data) > MAX_MANIFEST_BYTES:
        raise ManifestError(f"{path} is larger than {MAX_MANIFEST_BYTES // 2**20} MiB, which no "
                            f"capture session writes; {_WHAT_TO_DO}")
    manifest = _parse(path, data)
    check_manifest(manifest, folder, path)
    return manifest


def _parse(path, data):
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ManifestError(f"{path} is not UTF-8 text (byte {err.start}); "
                            f"{_WHAT_TO_DO}") from None

    def refuse_constant(name):
        raise ValueError(f"{name} is not a JSON number")

    try:
        return json.loads(text, parse_constant=refuse_constant)
    except RecursionError:
        raise ManifestError(f"{path} is nested too deeply to be a capture session's manifest; "
                            f"{_WHAT_TO_DO}") from None
    except ValueError as err:  # json.JSONDecodeError, NaN/Infinity, too many digits
        message = str(err).replace("\n", " ")[:120]
        raise ManifestError(f"{path} is damaged ({message}); {_WHAT_TO_DO}") from None


def check_manifest(manifest, folder, path):
    """Raise ManifestError unless ``manifest`` (parsed JSON) is a session manifest whose every
    value the session code reads has its type and range, and whose every file name resolves
    inside ``folder``. ``path`` names the file in the messages."""
    check = _Checker(Path(folder), path)
    top = check.dict(manifest, "the document")
    if top.get("format") != MANIFEST_FORMAT:
        raise ManifestError(f"{path} is not a skylight capture session manifest; give the "
                            "folder `skylight capture --out` made")
    version = top.get("version")
    if isinstance(version, bool) or not isinstance(version, int) or \
            not 1 <= version <= MANIFEST_VERSION:
        raise ManifestError(f"{path}: version {_shown(version)} is not one this skylight reads "
                            f"(1 to {MANIFEST_VERSION}); open the session with the skylight "
                            "that made it")
    check.choice(top.get("state"), "state", SESSION_STATES)
    check.text(top.get("time"), "time")
    check.iso_time(top["time"], "time")
    check.site(top.get("site"))
    for key in ("lens", "camera_profile"):
        check.text(top.get(key, ""), key)
    check.dict(top.get("camera", {}), "camera")
    settings = check.dict(top.get("camera_settings", {}), "camera_settings")
    for key, value in settings.items():
        check.choice(key, "a camera_settings key", CAMERA_SETTINGS)
        if not isinstance(value, str) and value is not None:
            check.number(value, f"camera_settings.{key}")
    check.flag(top.get("delete_from_camera", False), "delete_from_camera")
    check.auto_range(top.get("auto_range"))
    plan = check.plan(top.get("plan"))
    check.frames(top.get("frames"), plan)
    check.meter(top.get("meter"))
    for key in ("readings", "warnings", "events"):
        check.list(top.get(key), key)
    for i, reading in enumerate(top["readings"]):
        check.reading(reading, f"readings[{i}]")
    for i, warning in enumerate(top["warnings"]):
        check.text(warning, f"warnings[{i}]")
    for i, event in enumerate(top["events"]):
        event = check.dict(event, f"events[{i}]")
        check.text(event.get("event"), f"events[{i}].event")
    check.folder_links()
    return manifest


def _inside(folder, path):
    """True when ``path`` resolves (links followed) inside ``folder``."""
    try:
        return Path(os.path.realpath(path)).is_relative_to(os.path.realpath(folder))
    except (OSError, ValueError):
        return False


class _Checker:
    """The checks of one manifest; every failure names the file and the field."""

    def __init__(self, folder, path):
        self.folder = folder
        self.path = path

    def fail(self, where, problem):
        raise ManifestError(f"{self.path}: {where} {problem}; {_WHAT_TO_DO}")

    # -- types -------------------------------------------------------------------------------
    def typed(self, value, where, kind, noun):
        """``value`` when it is a ``kind``; else the failure naming it ``noun``."""
        if not isinstance(value, kind):
            self.fail(where, f"is {_kind(value)}, not {noun}")
        return value

    def dict(self, value, where):
        return self.typed(value, where, dict, "an object")

    def list(self, value, where):
        return self.typed(value, where, list, "a list")

    def text(self, value, where, optional=False):
        if optional and value is None:
            return value
        return self.typed(value, where, str, "a text")

    def flag(self, value, where):
        return self.typed(value, where, bool, "true or false")

    def choice(self, value, where, choices):
        if not isinstance(value, str) or value not in choices:
            self.fail(where, f"is {_shown(value)}, not one of {', '.join(choices)}")
        return value

    def number(self, value, where, low=-math.inf, high=math.inf, optional=False):
        if optional and value is None:
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(where, f"is {_kind(value)}, not a number")
        if not (math.isfinite(value) and low <= value <= high):
            self.fail(where, f"is {_shown(value)}, outside {low:g} to {high:g}")
        return value

    def whole(self, value, where, low, high):
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(where, f"is {_kind(value)}, not a whole number")
        if not low <= value <= high:
            self.fail(where, f"is {value}, outside {low} to {high}")
        return value

    def iso_time(self, value, where):
        try:
            parse_time(value)
        except SkylightError:
            self.fail(where, f"is {_shown(value)}, not an ISO 8601 time with a UTC offset")

    # -- paths -------------------------------------------------------------------------------
    def name_inside(self, name, where, pattern, sub=""):
        """``name`` (a file name, in the sub-folder ``sub``) when it matches ``pattern`` and the
        file, where it exists, resolves inside the session folder."""
        self.text(name, where)
        if not pattern.fullmatch(name):
            self.fail(where, f"{_shown(name)} is not a file name of the session folder (a "
                      "name without separators, '..' or a leading dot)")
        path = self.folder / sub / name
        if (path.exists() or path.is_symlink()) and not _inside(self.folder, path):
            self.fail(where, f"{_shown(name)} is a link out of the session folder")
        return name

    def folder_links(self):
        """The sub-folders the session writes into are real folders inside it."""
        for sub in (TEST_SHOTS, ORPHANS):
            path = self.folder / sub
            if path.is_symlink() or (path.exists() and not path.is_dir()):
                self.fail(f"the session's {sub}/", "is a link or a file, not a folder of the "
                          "session")

    # -- the parts of a manifest -------------------------------------------------------------
    def site(self, site):
        if site is None:
            return
        site = self.dict(site, "site")
        values = [self.number(site.get(key, 0.0 if key == "elevation_m" else None), f"site.{key}")
                  for key in ("latitude_deg", "longitude_deg", "elevation_m")]
        self.text(site.get("name", ""), "site.name")
        try:
            Site(*values)
        except SkylightError as err:
            self.fail("site", f"is not a place on Earth ({err})")

    def auto_range(self, state):
        state = self.dict(state, "auto_range")
        self.flag(state.get("requested"), "auto_range.requested")
        self.flag(state.get("done"), "auto_range.done")
        for i, shot in enumerate(self.list(state.get("test_shots"), "auto_range.test_shots")):
            where = f"auto_range.test_shots[{i}].file"
            shot = self.dict(shot, f"auto_range.test_shots[{i}]")
            file = self.text(shot.get("file"), where)
            parts = PurePosixPath(file).parts
            if len(parts) != 2 or parts[0] != TEST_SHOTS or PureWindowsPath(file).drive:
                self.fail(where, f"{_shown(file)} is not a file in {TEST_SHOTS}/")
            self.name_inside(parts[1], where, _FILE_NAME, TEST_SHOTS)

    def plan(self, plan):
        plan = self.dict(plan, "plan")
        self.text(plan.get("name"), "plan.name")
        self.number(plan.get("step_stops"), "plan.step_stops", *bp.STEP_RANGE_STOPS)
        self.dict(plan.get("settings", {}), "plan.settings")
        for i, decision in enumerate(self.list(plan.get("decisions", []), "plan.decisions")):
            self.text(decision, f"plan.decisions[{i}]")
        frames = self.list(plan.get("frames"), "plan.frames")
        if not frames:
            self.fail("plan.frames", "is empty")
        fields = ("index", "shutter", "shutter_s", "aperture", "nd_density", "group")
        for i, frame in enumerate(frames):
            where = f"plan.frames[{i}]"
            frame = self.dict(frame, where)
            if set(frame) != set(fields):
                self.fail(where, f"has the fields {', '.join(sorted(map(str, frame)))}, not "
                          f"{', '.join(fields)}")
            self.exposure(frame, where)
            if frame["index"] != i:
                self.fail(f"{where}.index", f"is {frame['index']}, not {i}")
        return frames

    def exposure(self, frame, where):
        """The settings of one planned or requested frame."""
        if "index" in frame:
            self.whole(frame["index"], f"{where}.index", 0, 10_000)
        self.text(frame.get("shutter"), f"{where}.shutter")
        self.number(frame.get("shutter_s"), f"{where}.shutter_s", *bp.SHUTTER_RANGE_S)
        self.number(frame.get("aperture"), f"{where}.aperture", *bp.F_NUMBER_RANGE)
        self.number(frame.get("nd_density"), f"{where}.nd_density", *bp.ND_DENSITY_RANGE)
        self.text(frame.get("group"), f"{where}.group")

    def frames(self, frames, plan):
        frames = self.list(frames, "frames")
        if len(frames) != len(plan):
            self.fail("frames", f"lists {len(frames)} frames and plan.frames {len(plan)}")
        stems, names = set(), set()
        for i, frame in enumerate(frames):
            where = f"frames[{i}]"
            frame = self.dict(frame, where)
            if self.whole(frame.get("index"), f"{where}.index", 0, 10_000) != i:
                self.fail(f"{where}.index", f"is {frame['index']}, not {i}")
            self.choice(frame.get("status"), f"{where}.status", FRAME_STATES)
            stem = self.name_inside(frame.get("stem"), f"{where}.stem", _STEM)
            if stem in stems or stem == "manifest":
                self.fail(f"{where}.stem", f"{stem!r} is another frame's stem")
            stems.add(stem)
            self.exposure(self.dict(frame.get("requested"), f"{where}.requested"),
                          f"{where}.requested")
            self.whole(frame.get("attempts"), f"{where}.attempts", 0, 1_000_000)
            for key in ("camera_labels", "exif"):
                if frame.get(key) is not None:
                    self.dict(frame[key], f"{where}.{key}")
            for key in ("mismatch", "time_start", "time_end", "error"):
                self.text(frame.get(key), f"{where}.{key}", optional=True)
            files = self.list(frame.get("files"), f"{where}.files")
            for j, entry in enumerate(files):
                at = f"{where}.files[{j}]"
                entry = self.dict(entry, at)
                name = self.name_inside(entry.get("name"), f"{at}.name", _FILE_NAME)
                if name.split(".")[0] != stem:
                    self.fail(f"{at}.name", f"{name!r} is not a file of the frame {stem!r}")
                if name in names:
                    self.fail(f"{at}.name", f"{name!r} is listed twice")
                names.add(name)
                self.whole(entry.get("bytes"), f"{at}.bytes", 0, 2**40)
            if frame["status"] == "done" and not files:
                self.fail(where, "is done but lists no file")

    def meter(self, meter):
        meter = self.dict(meter, "meter")
        device = meter.get("device")
        if device is not None:
            device = self.dict(device, "meter.device")
            model = self.text(device.get("model"), "meter.device.model")
            self.choice(model.lower(), "meter.device.model", tuple(MODELS))
            self.text(device.get("port"), "meter.device.port")
            self.text(device.get("unit", ""), "meter.device.unit")
        for which in ("before", "after"):
            if meter.get(which) is not None:
                self.reading(meter[which], f"meter.{which}")
        self.number(meter.get("change_percent"), "meter.change_percent", optional=True)
        self.text(meter.get("warning"), "meter.warning", optional=True)

    def reading(self, reading, where):
        reading = self.dict(reading, where)
        self.number(reading.get("value"), f"{where}.value", optional=True)
        for key in ("unit", "status", "time"):
            self.text(reading.get(key), f"{where}.{key}")
        self.iso_time(reading["time"], f"{where}.time")  # a calibration's reading time


def _kind(value):
    """The JSON kind of ``value`` as the messages name it."""
    if value is None:
        return "null"
    return {bool: "true or false", int: "a number", float: "a number", str: "a text",
            list: "a list", dict: "an object"}.get(type(value), type(value).__name__)


def _shown(value):
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
