"""One capture sequence for ``skylight capture`` and the Capture panel.

:func:`run_capture` does, for a new session: the meter opened first (a wrong port leaves no
session folder behind), the camera connected, the bracket planned on the camera's own shutter
speeds (:class:`PlanSettings`), the session created, the frames and readings taken; for an
interrupted session: the session opened (its manifest checked by ``devices.manifest``), its own
meter opened again unless another is given (a port the manifest names must be a serial device),
the missing frames and readings taken. Camera and meter are closed however it ends. A failure keeps
every frame and reading already taken (``devices.session``).

The caller sees it through three callbacks, the same for the command line and the panel:

- ``progress(event)``: a dict with ``kind`` ("log", "frame", "meter", "done") and ``message``
  (``CaptureSession.run`` documents the frame and meter events);
- ``prompt(message)``: asks the operator to act (mount or remove the ND filter) and returns when
  done; it may raise ``SessionCancelled``;
- ``cancel``: a ``threading.Event``, checked before every exposure.

No bpy here: the Capture panel runs this in a worker thread.
"""

from dataclasses import dataclass, field
from pathlib import Path

from ..core.errors import SkylightError
from ..core.limits import require_number
from . import bracket_plan as bp
from .bracket_plan import require_shutter
from .camera import Camera
from .manifest import MANIFEST_NAME, ManifestError
from .meters import MeterError, MeterSettings, require_device_port
from .session import CaptureSession, check_new_folder

#: The plans a capture offers.
PLAN_KINDS = ("dual-aperture", "single-aperture")


@dataclass(frozen=True)
class PlanSettings:
    """The settings of a bracket plan (shutter times as typed: '1/30', '0.5', '15').

    ``names`` maps each shutter setting to the name the user knows it by (``--long-range`` on
    the command line, "Long from" in the panel), for the error messages.
    """
    kind: str = "dual-aperture"
    step_stops: float = 3.0
    aperture: float = 5.6
    longest: str = "15"
    shortest: str = "1/8000"
    long_aperture: float = 4.0
    long_range: tuple = ("15", "1/30")
    short_aperture: float = 16.0
    short_range: tuple = ("1/15", "1/8000")
    nd_density: float = 3.0
    names: dict = field(default_factory=dict, compare=False)

    def _seconds(self, setting, index=None):
        value = getattr(self, setting)
        name = self.names.get(setting, setting.replace("_", " "))
        if index is None:
            return require_shutter(value, name)
        return require_shutter(value[index], self.names.get(f"{setting}[{index}]", name))

    def _number(self, setting, limits, unit=""):
        name = self.names.get(setting, setting.replace("_", " "))
        return require_number(getattr(self, setting), name, *limits, unit)

    def check(self):
        """SkylightError naming the first setting that is not usable (before any camera): the
        shutter times, the step, the f-numbers and the filter density, each inside its range
        (``devices.bracket_plan``'s ``*_RANGE*``)."""
        if self.kind not in PLAN_KINDS:
            raise SkylightError(f"plan {self.kind!r}: choose one of {', '.join(PLAN_KINDS)}")
        self._number("step_stops", bp.STEP_RANGE_STOPS, "stops")
        for setting in ("aperture", "long_aperture", "short_aperture"):
            self._number(setting, bp.F_NUMBER_RANGE)
        self._number("nd_density", bp.ND_DENSITY_RANGE)
        for setting in ("longest", "shortest"):
            self._seconds(setting)
        for setting in ("long_range", "short_range"):
            for index in (0, 1):
                self._seconds(setting, index)
        return self

    def plan(self, shutter_labels):
        """The BracketPlan on the camera's ``shutter_labels``."""
        if self.kind == "single-aperture":
            return bp.single_aperture_plan(shutter_labels, self.aperture,
                                           self._seconds("longest"), self._seconds("shortest"),
                                           self.step_stops)
        return bp.dual_aperture_plan(
            shutter_labels, self.long_aperture,
            (self._seconds("long_range", 0), self._seconds("long_range", 1)),
            self.short_aperture,
            (self._seconds("short_range", 0), self._seconds("short_range", 1)),
            self.nd_density, self.step_stops)


@dataclass(frozen=True)
class NewSession:
    """What a new session is made of (``CaptureSession.create``'s arguments) and its plan."""

    plan: PlanSettings
    site: object = None
    when: object = None
    lens: str = ""
    camera_profile: str = ""
    camera_settings: dict = field(default_factory=dict)
    auto_range: bool = False
    delete_from_camera: bool = False


@dataclass(frozen=True)
class CaptureRequest:
    """A capture to run: into ``folder``, a ``new`` session or (None) the interrupted one there;
    the ``meter`` (no model and port: none, or a resumed session's own); the camera's retries
    when it answers busy."""

    folder: Path
    new: NewSession = None
    meter: MeterSettings = field(default_factory=MeterSettings)
    busy_retries: int = 5


def run_capture(request, progress=None, cancel=None, prompt=None, camera=None):
    """Run the capture sequence (module doc); returns the CaptureSession, complete.

    ``camera`` is a ``devices.camera.Camera`` (default: one with ``request.busy_retries``).

    Raises
    ------
    SkylightError
        Any failure (``SessionCancelled`` for a cancel); the session, where one was made, keeps
        everything taken and can be resumed.
    """
    notify = progress or (lambda event: None)
    folder = Path(request.folder)
    camera = camera if camera is not None else Camera(busy_retries=request.busy_retries)
    meter = None
    try:
        if request.new is None:
            session = CaptureSession.open(folder)
            if session.complete:
                notify({"kind": "done", "message": f"session {folder} is already complete"})
                return session
            settings = request.meter
            device = session.manifest["meter"]["device"]
            if not settings.chosen and device:  # the manifest's port: a serial device only
                try:
                    port = require_device_port(device["port"], session.folder / MANIFEST_NAME)
                except MeterError as err:
                    raise ManifestError(str(err)) from None
                settings = settings.on(device["model"], port)
            notify({"kind": "log", "message": f"resuming {folder}: {len(session.missing)} "
                                              "frame(s) missing"})
            meter = settings.open() if settings.chosen else None
        else:
            check_new_folder(folder)
            meter = request.meter.open() if request.meter.chosen else None
            camera.connect()
            plan = request.new.plan.plan(camera.choices("shutter"))
            new = request.new
            session = CaptureSession.create(
                folder, plan, site=new.site, when=new.when, lens=new.lens,
                camera_profile=new.camera_profile, camera_settings=new.camera_settings,
                auto_range=new.auto_range, delete_from_camera=new.delete_from_camera,
                meter_device=meter.describe() if meter is not None else None)
            for line in plan.summary():
                notify({"kind": "log", "message": f"plan: {line}"})
        session.run(camera, meter, progress=notify, cancel=cancel, prompt=prompt)
    finally:
        camera.close()
        if meter is not None:
            meter.close()
    warning = session.manifest["meter"].get("warning")
    if warning:
        notify({"kind": "log", "message": f"warning: {warning}"})
    return session
