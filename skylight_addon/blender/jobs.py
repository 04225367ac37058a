"""Long jobs of the operators: modal with a window timer in the UI, blocking in background mode.

A job is a generator of steps: it does a piece of work between two ``yield (fraction, message)``
(fraction done [0..1] and a few words on what it does next) and returns its result. It runs
on the main thread, so it may use Blender data. Work that would block the UI for long goes
into a :class:`Worker`: a thread that never touches Blender data, whose :meth:`Worker.steps`
is itself such a generator, so a job can wrap it and bring the result into Blender afterwards.

:class:`JobOperator` is the operator mix-in that runs a job (``job_steps`` makes it,
``job_finish`` reports its result). ``invoke`` runs the first step (bad input is reported at
once) and goes modal: a window timer (``window_manager.event_timer_add``; ``bpy.app.timers``
never fire in the bpy module) advances the job one step per event (:meth:`JobOperator.job_poll`),
with the progress in the status bar (``window_manager.progress_*`` and the workspace's status
text). Esc throws :class:`JobCancelled` into the job where it waits: its ``finally`` clauses
clean up, so a cancelled job leaves no half-written output; a job around a worker tells the
worker to stop and is polled until the worker has stopped (a work that reports no progress runs
to its end first). Once a job has reported 100 % Esc no longer cancels it (its outputs are in
place). ``execute``, and ``invoke`` in background mode (``bpy.app.background``) or without a
window, run the job to the end before returning.
"""

import threading

import bpy

from ..core.errors import SkylightError
from .reporting import report_error
from .text import wrapped_labels


#: The modal jobs running now, by operator idname ("skylight.render"): (fraction done [0..1],
#: message). Run-time state for the panels (``draw_progress``); never saved.
RUNNING = {}


def operator_key(idname):
    """An operator's idname as Python spells it: Blender gives a registered operator's instances
    the form "SKYLIGHT_OT_render" of "skylight.render"."""
    group, sep, name = str(idname).partition("_OT_")
    return f"{group.lower()}.{name}" if sep else str(idname)


def draw_progress(layout, idname, width_px):
    """A progress bar in ``layout`` while a job of operator ``idname`` runs, with its message
    wrapped to a panel ``width_px`` wide; True if it runs."""
    running = RUNNING.get(operator_key(idname))
    if running is None:
        return False
    fraction, message = running
    layout.progress(factor=fraction, type="BAR", text=f"{100 * fraction:.0f} %, Esc cancels")
    if message:
        wrapped_labels(layout, message, width_px)
    return True


class JobCancelled(Exception):
    """Thrown into a job when the user cancels it (Esc); not a SkylightError, so that no
    ``except SkylightError`` on the way swallows it."""


def run_steps(steps):
    """Run a job's steps to the end in this call; return the job's result."""
    while True:
        try:
            next(steps)
        except StopIteration as stop:
            return stop.value


class Worker:
    """``work(worker)`` run off the main thread; it must not touch Blender data.

    The work reports its progress with :meth:`progress`, which raises :class:`JobCancelled`
    once ``cancel`` is set. ``cancel`` (a ``threading.Event``) may be shared with a work that
    watches it itself.
    """

    def __init__(self, work, cancel=None, message="", name="skylight job"):
        self.work = work
        self.cancel = cancel if cancel is not None else threading.Event()
        self.fraction = 0.0
        self.message = message
        self.name = name
        self.thread = None
        self._outcome = (None, None)  # (result, exception)

    def progress(self, fraction, message=None):
        """For the work: ``fraction`` done [0..1]. Raises JobCancelled when a cancel was asked
        for, except at 1.0 (the work has finished then and its outputs stand)."""
        if fraction < 1.0 and self.cancel.is_set():
            raise JobCancelled("cancelled")
        self.fraction = float(fraction)
        if message is not None:
            self.message = message

    def _run(self):
        try:
            self._outcome = (self.work(self), None)
        except BaseException as err:  # handed to the main thread by steps()
            self._outcome = (None, err)

    def start(self):
        """Start the work in its thread."""
        self.thread = threading.Thread(target=self._run, name=self.name, daemon=True)
        self.thread.start()

    def steps(self, threaded=True):
        """Job steps (module doc): run the work (in its thread, or here when not ``threaded``)
        and yield its progress while it runs. Returns the work's result or raises its exception
        here. A JobCancelled thrown in sets ``cancel`` and the steps go on until the work ends."""
        if threaded:
            self.start()
        else:
            self._run()
        while self.thread is not None and self.thread.is_alive():
            try:
                yield self.fraction, self.message
            except JobCancelled:
                self.cancel.set()
        if self.thread is not None:
            self.thread.join()
        result, error = self._outcome
        if error is not None:
            raise error
        return result


class JobOperator:
    """Mix-in (before ``bpy.types.Operator``) for an operator that runs a long job.

    The operator defines ``job_steps(context)``: check the input (raise SkylightError), then
    return the job's generator; ``self.job_blocking`` says whether it will run to the end in
    this call (then a worker should run in the calling thread). ``job_finish(context, result)``
    gets the job's result on the main thread and returns the operator's result set.
    """

    #: Seconds between two timer events.
    job_interval_s = 0.1
    #: Warning reported when the job was cancelled.
    job_cancelled_message = "cancelled; nothing was written"

    job_blocking = True
    _job_gen = None
    _job_timer = None
    _job_fraction = 0.0
    _job_message = ""
    _job_cancelling = False

    def job_steps(self, context):
        """The job's generator (each operator defines it; see the class doc)."""
        raise NotImplementedError(f"{type(self).__name__} defines no job_steps")

    def job_finish(self, context, result):
        return {"FINISHED"}

    def execute(self, context):
        return self.job_run(context)

    def invoke(self, context, event):
        return self.job_invoke(context)

    def job_run(self, context):
        """Run the job to the end in this call; returns the operator's result set."""
        self.job_blocking = True
        try:
            self._job_gen = self.job_steps(context)
        except SkylightError as err:
            return report_error(self, err)
        outcome = None
        while outcome is None:
            outcome = self._job_step(context)
        return outcome

    def job_invoke(self, context):
        """Start the job modal (its first step runs here, so that bad input is reported at
        once); blocking in background mode or without a window."""
        if bpy.app.background or context.window is None:
            return self.job_run(context)
        self.job_blocking = False
        self._job_fraction, self._job_message, self._job_cancelling = 0.0, "", False
        try:
            self._job_gen = self.job_steps(context)
        except SkylightError as err:
            return report_error(self, err)
        outcome = self._job_step(context)
        if outcome is not None:
            return outcome
        wm = context.window_manager
        self._job_timer = wm.event_timer_add(self.job_interval_s, window=context.window)
        wm.progress_begin(0, 100)
        wm.modal_handler_add(self)
        self._job_show(context)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type == "ESC" and event.value == "PRESS":
            return self.job_poll(context, cancel=True)
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        return self.job_poll(context)

    def job_poll(self, context, cancel=False):
        """What a timer event does: advance the job one step (with ``cancel``: throw
        JobCancelled into it) and show the progress; returns the modal operator's result."""
        try:
            outcome = self._job_step(context, cancel)
        except BaseException:
            self._job_end(context)
            raise
        if outcome is not None:
            self._job_end(context)
            return outcome
        self._job_show(context)
        return {"RUNNING_MODAL"}

    def _job_step(self, context, cancel=False):
        """One step of the job; None while it runs, else the operator's result set."""
        try:
            if cancel and self._job_fraction < 1.0:
                self._job_cancelling = True
                step = self._job_gen.throw(JobCancelled("cancelled"))
            else:
                step = next(self._job_gen)
        except StopIteration as stop:
            self._job_gen = None
            return self.job_finish(context, stop.value)
        except JobCancelled:
            self._job_gen = None
            self.report({"WARNING"}, self.job_cancelled_message)
            return {"CANCELLED"}
        except SkylightError as err:
            self._job_gen = None
            return report_error(self, err)
        self._job_fraction, self._job_message = step
        return None

    def _job_show(self, context):
        RUNNING[operator_key(self.bl_idname)] = (self._job_fraction, self._job_message)
        context.window_manager.progress_update(100.0 * self._job_fraction)
        state = "cancelling" if self._job_cancelling else "Esc cancels"
        context.workspace.status_text_set(
            f"{self.bl_label}: {100 * self._job_fraction:.0f} % {self._job_message} ({state})")
        for area in context.screen.areas if context.screen is not None else ():
            area.tag_redraw()

    def _job_end(self, context):
        RUNNING.pop(operator_key(self.bl_idname), None)
        wm = context.window_manager
        if self._job_timer is not None:
            wm.event_timer_remove(self._job_timer)
            self._job_timer = None
        wm.progress_end()
        context.workspace.status_text_set(None)
        self._job_gen = None
