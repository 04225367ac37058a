"""The Capture and Meter panels' operators: connect, capture (a ``blender.jobs`` job around
``devices.capture.run_capture`` in a worker thread), cancel and continue, find ports, read the
meter, and make the sky from a session."""

import datetime as _dt
import json
import queue
import threading
from pathlib import Path

import bpy

from ...core.errors import SkylightError
from ...devices.bracket_plan import STANDARD_SHUTTER_SPEEDS
from ...devices.camera import Camera
from ...devices.capture import PlanSettings, CaptureRequest, NewSession, run_capture
from ...devices.meters import MeterSettings, list_ports
from ...devices.session import has_session, SessionCancelled
from ...devices.session_sky import sky_from_session
from ..jobs import JobCancelled, JobOperator, Worker
from ..lens import lens_of_settings
from ..reporting import reports_errors
from ..site_settings import site_from_settings
from ..world import apply_world
from .properties import add_reading, apply_event
from .runtime import RUNTIME, capture_state

#: The panel's names of the plan's shutter settings, for its error messages.
_PLAN_NAMES = {"longest": "Longest (s)", "shortest": "Shortest (s)",
               "long_range[0]": "Long From (s)", "long_range[1]": "Long To (s)",
               "short_range[0]": "Short From (s)", "short_range[1]": "Short To (s)"}


def shutter_labels(state):
    """The connected camera's shutter labels, or the standard series before connecting; and
    whether they are the camera's own."""
    if state.shutter_choices:
        return json.loads(state.shutter_choices), True
    return list(STANDARD_SHUTTER_SPEEDS), False


def plan_settings(settings):
    """The ``devices.capture.PlanSettings`` of the panel's settings (plain data: a worker thread
    may use them)."""
    return PlanSettings(
        "single-aperture" if settings.plan == "SINGLE" else "dual-aperture",
        settings.step_stops, settings.aperture, settings.longest, settings.shortest,
        settings.long_aperture, (settings.long_longest, settings.long_shortest),
        settings.short_aperture, (settings.short_longest, settings.short_shortest),
        settings.nd_density, names=_PLAN_NAMES)


def meter_settings(settings, chosen=True):
    """The ``devices.meters.MeterSettings`` of the panel (without model and port unless
    ``chosen``)."""
    reply = {"timeout_s": settings.meter_timeout, "retries": settings.meter_retries,
             "pc_mode_wait_s": settings.meter_pc_wait}
    if not chosen:
        return MeterSettings(**reply)
    port = settings.meter_port.strip()
    if not port:
        raise SkylightError("choose the meter's serial port (or turn off Use meter)")
    return MeterSettings(settings.meter_model, port, **reply)


def _site(scene):
    """The site of the scene's sky settings (Scene.skylight_site), when they exist."""
    settings = getattr(scene, "skylight_site", None)
    if settings is None:
        return None
    try:
        return site_from_settings(settings)
    except SkylightError:
        return None


def capture_request(context):
    """The ``devices.capture.CaptureRequest`` of the panel: a new session, or the interrupted
    one when the folder holds a session; checked before anything is connected."""
    settings = context.scene.skylight_capture
    if not settings.session_dir.strip():
        raise SkylightError("choose a session folder first")
    folder = Path(bpy.path.abspath(settings.session_dir)).resolve()
    meter = meter_settings(settings, chosen=settings.use_meter)
    if has_session(folder):
        return CaptureRequest(folder, None, meter, settings.busy_retries)
    plan = plan_settings(settings).check()
    plan.plan(shutter_labels(capture_state())[0])  # fail early on values the camera cannot take
    new = NewSession(plan, site=_site(context.scene), when=_dt.datetime.now(_dt.timezone.utc),
                     lens=settings.lens, camera_profile=settings.camera_profile,
                     camera_settings={"iso": settings.iso or None,
                                      "whitebalance": settings.white_balance or None,
                                      "capturetarget": settings.target,
                                      "imageformat": settings.image_format},
                     auto_range=settings.auto_range,
                     delete_from_camera=settings.delete_from_card and settings.target == "card")
    return CaptureRequest(folder, new, meter, settings.busy_retries)


class CaptureJob:
    """One capture (new or resumed): ``devices.capture.run_capture`` in a worker thread (or
    blocking), its events posted on a queue that the operator drains on the main thread."""

    def __init__(self, request, interactive):
        self.request = request
        self.interactive = interactive
        self.events = queue.Queue()
        self.cancel = threading.Event()
        self.proceed = threading.Event()
        self.result = None  # "complete", "cancelled" or "failed"
        self.worker = Worker(lambda _: self.run(), cancel=self.cancel, name="skylight capture")

    @property
    def thread(self):
        """The worker thread once :meth:`start` was called, else None."""
        return self.worker.thread

    def prompt(self, message):
        """Ask for the filter change and wait for Continue (or Cancel)."""
        self.events.put({"kind": "prompt", "message": message})
        if not self.interactive:
            self.events.put({"kind": "prompt_done"})
            return
        self.proceed.clear()
        while not self.proceed.wait(0.1):
            if self.cancel.is_set():
                raise SessionCancelled("capture cancelled while waiting for the operator")
        self.events.put({"kind": "prompt_done"})

    def run(self):
        """The capture, never raising: its outcome in ``result`` and the last event."""
        try:
            run_capture(self.request, progress=self.events.put, cancel=self.cancel,
                        prompt=self.prompt)
            self.result = "complete"
        except SessionCancelled as err:
            self.result = "cancelled"
            self.events.put({"kind": "error", "message": str(err)})
        except SkylightError as err:
            self.result = "failed"
            self.events.put({"kind": "error", "message": f"{err}; resume with Capture on the same "
                             "session folder"})
        except Exception as err:  # a bug must not kill the worker silently
            self.result = "failed"
            self.events.put({"kind": "error", "message": f"unexpected error: {err!r}"})
        finally:
            self.events.put({"kind": "finished", "message": ""})

    def start(self):
        """Run the capture in the worker thread."""
        self.worker.start()

    def drain(self):
        """Events posted so far (non-blocking)."""
        out = []
        while True:
            try:
                out.append(self.events.get_nowait())
            except queue.Empty:
                return out


class SKYLIGHT_OT_camera_connect(bpy.types.Operator):
    """Detect the tethered camera and read its settings and shutter speeds"""

    bl_idname = "skylight.camera_connect"
    bl_label = "Connect Camera"

    @reports_errors
    def execute(self, context):
        state = capture_state()
        try:
            with Camera() as camera:
                model = camera.model()
                labels = camera.choices("shutter")
                current = camera.settings()
        except SkylightError as err:
            state.camera_connected = False
            state.camera_status = f"none found ({err})"
            raise
        state.camera_connected = True
        state.shutter_choices = json.dumps(labels)
        shown = ", ".join(f"{k} {v}" for k, v in current.items() if k in ("shutter", "aperture",
                                                                           "iso"))
        state.camera_status = f"{model}: {shown}" if shown else model
        self.report({"INFO"}, f"connected: {state.camera_status}")
        return {"FINISHED"}


class SKYLIGHT_OT_capture(JobOperator, bpy.types.Operator):
    """Capture the bracket with meter readings into the session folder (resumes an interrupted
    session); Esc or Cancel stops after the current frame"""

    bl_idname = "skylight.capture"
    bl_label = "Capture"

    @classmethod
    def poll(cls, context):  # one job at a time on the meter's port
        if RUNTIME.busy:
            cls.poll_message_set("A capture or meter reading is running")
            return False
        if not RUNTIME.gphoto2_status()[0]:
            cls.poll_message_set("No camera control: camera features are unavailable here "
                                 "(the Capture panel says why); the meter still works")
            return False
        if not capture_state().camera_connected:
            cls.poll_message_set("No camera connected: press Connect Camera first")
            return False
        return context.scene is not None

    def job_steps(self, context):
        """The capture in its worker thread (blocking: in this thread, without prompts); its
        events reach the panels' state here, on the main thread."""
        available, message = RUNTIME.gphoto2_status()
        if not available:
            raise SkylightError(message)
        job = CaptureJob(capture_request(context), interactive=not self.job_blocking)
        state = capture_state()
        state.frames.clear()
        state.progress = 0.0
        state.prompt_text = ""
        state.status_text = "resuming" if job.request.new is None else "starting"
        RUNTIME.capture = job
        state.running = True
        return self._steps(job)

    def _steps(self, job):
        state = capture_state()
        try:
            for _ in job.worker.steps(threaded=not self.job_blocking):
                self._apply(job)
                try:
                    yield state.progress, state.status_text
                except JobCancelled:  # Esc: stop after the current frame, keep polling
                    request_cancel(job)
        finally:
            try:
                self._apply(job)
            finally:  # however the job ends, Capture can be started again
                state.running = False
                state.prompt_text = ""
                RUNTIME.capture = None
        return job

    def _apply(self, job):
        state = capture_state()
        for event in job.drain():
            if self.job_blocking and event.get("message"):
                print(f"skylight capture: {event['message']}", flush=True)
            if event["kind"] != "finished":
                apply_event(state, event)

    def job_finish(self, context, job):
        state = capture_state()
        if job.result == "complete":
            self.report({"INFO"}, state.status_text or "capture complete")
            return {"FINISHED"}
        self.report({"WARNING"} if job.result == "cancelled" else {"ERROR"},
                    state.status_text or "capture failed")
        return {"CANCELLED"}


def request_cancel(job):
    """Ask the running capture to stop after the current frame (Cancel button and Esc)."""
    job.cancel.set()
    capture_state().status_text = "cancelling after the current frame"


class SKYLIGHT_OT_capture_cancel(bpy.types.Operator):
    """Stop the running capture after the current frame (the session can be resumed)"""

    bl_idname = "skylight.capture_cancel"
    bl_label = "Cancel Capture"

    @classmethod
    def poll(cls, context):
        return RUNTIME.capture is not None

    def execute(self, context):
        request_cancel(RUNTIME.capture)
        return {"FINISHED"}


class SKYLIGHT_OT_capture_continue(bpy.types.Operator):
    """Confirm that the filter change asked for is done"""

    bl_idname = "skylight.capture_continue"
    bl_label = "Continue"

    @classmethod
    def poll(cls, context):
        return RUNTIME.capture is not None

    def execute(self, context):
        RUNTIME.capture.proceed.set()
        return {"FINISHED"}


class SKYLIGHT_OT_meter_refresh_ports(bpy.types.Operator):
    """List the serial ports found on this computer"""

    bl_idname = "skylight.meter_refresh_ports"
    bl_label = "Find Ports"

    def execute(self, context):
        RUNTIME.ports = list_ports()
        settings = context.scene.skylight_capture
        if RUNTIME.ports and not settings.meter_port:
            settings.meter_port = RUNTIME.ports[0]["device"]
        self.report({"INFO"}, f"{len(RUNTIME.ports)} serial port(s): "
                    + ", ".join(p["device"] for p in RUNTIME.ports))
        return {"FINISHED"}


class SKYLIGHT_OT_meter_read(JobOperator, bpy.types.Operator):
    """Take one reading from the light meter (one per receptor head); Esc cancels before the
    next exchange with the meter"""

    bl_idname = "skylight.meter_read"
    bl_label = "Read"
    job_cancelled_message = "meter read cancelled; no reading taken"

    @classmethod
    def poll(cls, context):
        if RUNTIME.busy:
            cls.poll_message_set("A capture or meter reading is running")
            return False
        if not context.scene.skylight_capture.meter_port.strip():
            cls.poll_message_set("Choose the meter's serial port (Find Ports fills it)")
            return False
        return True

    def job_steps(self, context):
        """The serial I/O in a worker thread (blocking: in this thread) on a snapshot of the
        panel's settings; the readings reach the panel's list in ``job_finish``."""
        settings = context.scene.skylight_capture
        if not settings.meter_port.strip():
            raise SkylightError("choose the meter's serial port first")
        meter = meter_settings(settings)

        def work(worker):
            with meter.open() as driver:
                worker.progress(0.5, f"reading the meter on {meter.port}")  # Esc stops here
                return [reading.to_dict() for reading in driver.read_all()]

        return self._steps(Worker(work, message=f"opening {meter.port}",
                                  name="skylight meter read"))

    def _steps(self, worker):
        RUNTIME.meter = worker
        try:
            return (yield from worker.steps(threaded=not self.job_blocking))
        finally:  # however the read ends, Read (and Capture) can be started again
            RUNTIME.meter = None

    def job_finish(self, context, readings):
        state = capture_state()
        for reading in readings:
            add_reading(state, reading)
        text = "; ".join(f"{r['value']} {r['unit']} ({r['status']})" for r in readings)
        self.report({"INFO"}, f"meter: {text}")
        return {"FINISHED"}


#: How far the sky from a session has come when each of its steps is done [0..1].
_SKY_STEPS = {"merge": 0.6, "calibrate": 0.7, "import": 0.95}


class SKYLIGHT_OT_sky_from_session(JobOperator, bpy.types.Operator):
    """Merge the session's bracket into an HDR, calibrate it with the session's meter reading and
    make it the world's sky (sun as a lamp); Esc cancels between the steps"""

    bl_idname = "skylight.sky_from_session"
    bl_label = "Sky from Session"
    bl_options = {"REGISTER", "UNDO"}

    job_cancelled_message = "sky from session cancelled; the scene is unchanged"

    @classmethod
    def poll(cls, context):
        return RUNTIME.capture is None and context.scene is not None

    def job_steps(self, context):
        """``devices.session_sky.sky_from_session`` in a worker thread (it reads the session and
        writes its sky.hdr only), the world set on the main thread afterwards."""
        settings = context.scene.skylight_capture
        if not settings.session_dir.strip():
            raise SkylightError("choose the session folder first")
        folder = Path(bpy.path.abspath(settings.session_dir)).resolve()
        notes = []
        lens = lens_of_settings(settings, "Capture", "lens_projection", notes, circle=False,
                                orientation=False)
        for note in notes:
            self.report({"WARNING"}, note)
        steps = []

        def work(worker):
            def report(step, text):
                steps.append({"step": step, "result": text})
                worker.progress(_SKY_STEPS.get(step, worker.fraction), f"{step}: {text}")

            lighting, _ = sky_from_session(folder, lens.projection, lens.fov_deg,
                                           width=settings.sky_width,
                                           overwrite=True, report=report)
            return lighting

        worker = Worker(work, message=f"merging {folder.name}", name="skylight session sky")
        return self._steps(context, worker, folder, steps)

    def _steps(self, context, worker, folder, steps):
        state = capture_state()
        try:
            lighting = yield from worker.steps(threaded=not self.job_blocking)
        except SkylightError as err:
            steps.append({"step": "error", "result": str(err)})
            raise
        finally:
            state.sky_steps = json.dumps(steps)
        if worker.cancel.is_set():
            raise JobCancelled("cancelled before the scene was changed")
        apply_world(context.scene, lighting)
        steps.append({"step": "world", "result": f"'{context.scene.world.name}' set from "
                      f"{folder.name}"})
        state.sky_steps = json.dumps(steps)
        return lighting

    def job_finish(self, context, lighting):
        for step in json.loads(capture_state().sky_steps):
            self.report({"INFO"}, f"{step['step']}: {step['result']}")
        return {"FINISHED"}


classes = (SKYLIGHT_OT_camera_connect, SKYLIGHT_OT_capture, SKYLIGHT_OT_capture_cancel,
           SKYLIGHT_OT_capture_continue, SKYLIGHT_OT_meter_refresh_ports, SKYLIGHT_OT_meter_read,
           SKYLIGHT_OT_sky_from_session)
