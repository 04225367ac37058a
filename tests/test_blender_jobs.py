"""The modal-job mechanism of the operators (``blender.jobs``), headless.

bpy runs in background mode and has no window, so the UI path is driven here as Blender's window
timer would drive it: ``invoke`` on a stand-in context (window manager, workspace) with
``bpy.app.background`` seen as False, then one ``modal`` call per TIMER event, and ESC to cancel.
Compared with: the order and values the test's own job declares (steps run in order, each
fraction reaches the progress bar, the result reaches ``job_finish``), the thread the work ran on,
and the files on disk after a cancel of the real render and HDR jobs (nothing in the output
folder, no staging folder, no picture or sidecars).
"""

import glob
import shutil
import threading
import time
import types
from pathlib import Path

import pytest

pytestmark = pytest.mark.blender

ROOT = Path(__file__).resolve().parent.parent
OFFICE = ROOT / "sample_blends" / "office.blend"
TIMER = types.SimpleNamespace(type="TIMER", value="NOTHING")
ESC = types.SimpleNamespace(type="ESC", value="PRESS")
MOUSE = types.SimpleNamespace(type="MOUSEMOVE", value="NOTHING")


class WindowManager:
    """Records what the job does with the window manager."""

    def __init__(self):
        self.calls, self.progress = [], []

    def event_timer_add(self, interval_s, window=None):
        self.calls.append(("timer_add", interval_s))
        return "timer"

    def event_timer_remove(self, timer):
        self.calls.append(("timer_remove", timer))

    def progress_begin(self, low, high):
        self.calls.append(("progress_begin", low, high))

    def progress_update(self, value):
        self.progress.append(value)

    def progress_end(self):
        self.calls.append(("progress_end",))

    def modal_handler_add(self, operator):
        self.calls.append(("modal_handler_add",))


class Workspace:
    def __init__(self):
        self.texts = []

    def status_text_set(self, text):
        self.texts.append(text)


def _context(scene=None):
    return types.SimpleNamespace(scene=scene, window=object(), window_manager=WindowManager(),
                                 workspace=Workspace(), screen=None)


@pytest.fixture
def jobs(monkeypatch):
    """blender.jobs with bpy.app.background seen as False (the UI path)."""
    pytest.importorskip("bpy")
    from skylight_addon.blender import jobs

    monkeypatch.setattr(jobs, "bpy", types.SimpleNamespace(app=types.SimpleNamespace(
        background=False)))
    return jobs


def _operator(jobs, base=None, **methods):
    """A JobOperator with recorded reports (bpy operators exist only inside an operator call,
    so the job methods of one are borrowed as plain functions)."""
    namespace = {"bl_label": "Job", "bl_idname": "skylight.probe", "reports": None}
    if base is not None:
        namespace.update(bl_label=base.bl_label, bl_idname=base.bl_idname,
                         job_cancelled_message=base.job_cancelled_message)
        namespace.update({name: value for name, value in base.__dict__.items()
                          if isinstance(value, types.FunctionType)
                          and name not in ("invoke", "execute", "modal", "draw")})
    namespace.update(methods)
    operator = type("Probe", (jobs.JobOperator,), namespace)()
    operator.reports = []
    operator.report = lambda kind, text: operator.reports.append((set(kind).pop(), text))
    return operator


def _drive(operator, context, event=TIMER, limit_s=60.0):
    """Send ``event`` once, then TIMER events until the operator stops running."""
    outcome = operator.modal(context, event)
    deadline = time.monotonic() + limit_s
    while outcome == {"RUNNING_MODAL"} and time.monotonic() < deadline:
        time.sleep(0.01)
        outcome = operator.modal(context, TIMER)
    return outcome


def test_steps_run_in_order_one_per_timer_event(jobs):
    """Three steps: invoke runs the first, each TIMER event one more, other events none; the
    progress bar gets each fraction, the status text each message, job_finish the result, and
    the timer and progress bar are removed at the end."""
    done = []

    def steps():
        done.append("check")
        yield 0.0, "first"
        done.append("a")
        yield 0.5, "second"
        done.append("b")
        yield 1.0, "last"
        done.append("c")
        return "result"

    finished = []
    operator = _operator(jobs, job_steps=lambda self, context: steps(),
                         job_finish=lambda self, context, result: finished.append(result)
                         or {"FINISHED"})
    context = _context()
    assert operator.invoke(context, None) == {"RUNNING_MODAL"}
    assert done == ["check"]
    assert operator.modal(context, MOUSE) == {"PASS_THROUGH"} and done == ["check"]
    assert operator.modal(context, TIMER) == {"RUNNING_MODAL"} and done == ["check", "a"]
    assert operator.modal(context, TIMER) == {"RUNNING_MODAL"} and done == ["check", "a", "b"]
    assert jobs.RUNNING["skylight.probe"] == (1.0, "last")  # what the panels show
    assert operator.modal(context, ESC) == {"FINISHED"}  # at 100 %: Esc no longer cancels
    assert "skylight.probe" not in jobs.RUNNING
    assert done == ["check", "a", "b", "c"] and finished == ["result"]
    wm = context.window_manager
    assert wm.progress == [0.0, 50.0, 100.0]
    assert [t for t in context.workspace.texts if t] == [
        "Job: 0 % first (Esc cancels)", "Job: 50 % second (Esc cancels)",
        "Job: 100 % last (Esc cancels)"]
    assert context.workspace.texts[-1] is None
    assert wm.calls == [("timer_add", 0.1), ("progress_begin", 0, 100), ("modal_handler_add",),
                        ("timer_remove", "timer"), ("progress_end",)]


def test_esc_runs_the_jobs_cleanup_and_bad_input_is_reported_at_once(jobs, tmp_path):
    """Esc at a step throws into the job there: its finally runs (the half-written file is
    removed), the later steps do not; the cancel message is the warning. A SkylightError raised
    before the first yield is reported by invoke, with no timer left behind."""
    from skylight_addon.core.errors import SkylightError

    partial = tmp_path / "partial.txt"

    def steps():
        try:
            partial.write_text("half")
            yield 0.3, "writing"
            partial.write_text("whole")
            yield 0.9, "moving"
        finally:
            partial.unlink(missing_ok=True)

    operator = _operator(jobs, job_steps=lambda self, context: steps(),
                         job_cancelled_message="stopped; nothing written")
    context = _context()
    assert operator.invoke(context, None) == {"RUNNING_MODAL"} and partial.read_text() == "half"
    assert operator.modal(context, ESC) == {"CANCELLED"}
    assert not partial.exists()
    assert operator.reports == [("WARNING", "stopped; nothing written")]
    assert context.window_manager.calls[-2:] == [("timer_remove", "timer"), ("progress_end",)]

    def bad():
        raise SkylightError("choose a folder first")
        yield  # unreachable: makes this function a generator

    operator = _operator(jobs, job_steps=lambda self, context: bad())
    context = _context()
    assert operator.invoke(context, None) == {"CANCELLED"}
    assert operator.reports == [("ERROR", "choose a folder first")]
    assert context.window_manager.calls == []


def test_worker_runs_off_the_main_thread_and_in_order(jobs):
    """A worker's work runs in its own thread in the UI and in the caller's thread when blocking;
    its progress reaches the main thread in order and its result reaches job_finish."""
    seen = []

    def work(worker):
        for k in range(1, 4):
            time.sleep(0.02)
            worker.progress(k / 4, f"part {k}")
        return threading.get_ident()

    def job_steps(self, context):
        return jobs.Worker(work).steps(threaded=not self.job_blocking)

    operator = _operator(jobs, job_steps=job_steps,
                         job_finish=lambda self, context, ident: seen.append(ident) or {"FINISHED"})
    context = _context()
    assert operator.invoke(context, None) == {"RUNNING_MODAL"}
    assert _drive(operator, context) == {"FINISHED"}
    assert seen[0] != threading.get_ident()
    progress = context.window_manager.progress
    assert progress == sorted(progress) and set(progress) <= {0.0, 25.0, 50.0, 75.0}
    assert operator.execute(context) == {"FINISHED"} and seen[1] == threading.get_ident()


@pytest.mark.slow
def test_esc_cancels_the_render_with_no_outputs_left(jobs, tmp_path):
    """The Render operator's job on the sample office (sensors only, 16 samples), driven by
    timer events to its "writing outputs" step, then Esc: the output folder the job made is
    gone, staging folder and all; the warning is the render's own. Run again to the end, it writes.
    Sampling to a precision (0.5 %) reports each bake and stops between two at Esc."""
    import bpy

    from skylight_addon.blender import (passes, register_modules, render_ops, sensors, site_props,
                                        unregister_modules)

    modules = [site_props, sensors, render_ops, passes]
    bpy.ops.wm.open_mainfile(filepath=str(OFFICE))
    register_modules(modules)
    try:
        scene = bpy.context.scene
        props = scene.skylight_render
        props.out_dir = str(tmp_path / "out")
        props.images = False
        props.sensor_precision, props.sensor_samples = 0.0, 16
        scene.skylight_site.sky_kind = "CIE_OVERCAST"
        props.sky_source = "GENERATE"  # the office has no world: make the Sky panel's sky
        operator = _operator(jobs, base=render_ops.SKYLIGHT_OT_render)
        context = _context(scene)
        assert operator.invoke(context, None) == {"RUNNING_MODAL"}
        while "writing outputs" not in (context.workspace.texts[-1] or ""):
            assert operator.modal(context, TIMER) == {"RUNNING_MODAL"}
        assert len(list((tmp_path / "out").iterdir())) == 1  # the staging folder, full
        assert operator.modal(context, ESC) == {"CANCELLED"}
        assert not (tmp_path / "out").exists()
        message = render_ops.SKYLIGHT_OT_render.job_cancelled_message
        assert operator.reports == [("WARNING", message)]
        operator = _operator(jobs, base=render_ops.SKYLIGHT_OT_render)
        context = _context(scene)
        assert operator.invoke(context, None) == {"RUNNING_MODAL"}
        assert _drive(operator, context) == {"FINISHED"}
        assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
            "illuminance.csv", "illuminance.png", "illuminance_error.png", "summary.json"]
        props.out_dir, props.sensor_precision = str(tmp_path / "precise"), 0.5
        operator = _operator(jobs, base=render_ops.SKYLIGHT_OT_render)
        context = _context(scene)
        assert operator.invoke(context, None) == {"RUNNING_MODAL"}
        while "after bake 1 " not in (context.workspace.texts[-1] or ""):
            assert operator.modal(context, TIMER) == {"RUNNING_MODAL"}
        assert operator.modal(context, ESC) == {"CANCELLED"}
        assert not (tmp_path / "precise").exists()
    finally:
        unregister_modules(modules)
        bpy.ops.wm.read_factory_settings(use_empty=True)


def test_esc_cancels_hdr_assembly_before_anything_is_written(jobs, blank_blender, shared_data,
                                                             tmp_path):
    """The Assemble HDR operator's job on frobisher_001: Esc right after it starts stops the
    worker at its next frame; no picture, mask or record is written and the worker has ended."""
    from skylight_addon.blender import hdr_ops, register_modules, unregister_modules

    bpy = blank_blender
    folder = tmp_path / "capture"
    folder.mkdir()
    for p in glob.glob(str(shared_data / "brackets/frobisher_001/*.jpg")):
        shutil.copy(p, folder)
    register_modules([hdr_ops])
    try:
        settings = bpy.context.scene.skylight_hdr
        settings.frames_folder = str(folder)
        settings.output_path = str(tmp_path / "sky.hdr")
        operator = _operator(jobs, base=hdr_ops.SKYLIGHT_OT_assemble_hdr, use_folder=True,
                             files=(), directory="")
        context = _context(bpy.context.scene)
        assert operator.invoke(context, None) == {"RUNNING_MODAL"}
        assert _drive(operator, context, ESC) == {"CANCELLED"}
        assert operator.reports == [("WARNING",
                                     hdr_ops.SKYLIGHT_OT_assemble_hdr.job_cancelled_message)]
        assert not list(tmp_path.glob("sky*"))
        assert not any(t.name == "skylight hdr assembly" for t in threading.enumerate())
        assert bpy.context.window_manager.skylight_hdr_state.last_output == ""
    finally:
        unregister_modules([hdr_ops])


def test_operator_key_is_the_python_idname(jobs):
    """A registered operator's instance says "SKYLIGHT_OT_render" for "skylight.render" (as a real
    Blender showed); the panels look jobs up by the Python form, so both give the same key."""
    assert jobs.operator_key("SKYLIGHT_OT_render") == "skylight.render"
    assert jobs.operator_key("skylight.sky_from_session") == "skylight.sky_from_session"
