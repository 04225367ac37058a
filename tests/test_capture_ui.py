"""The Capture and Meter panels' operators, headless (blocking path), driving libgphoto2's virtual
camera and a simulated T-10A over a pty: capture with readings, an interrupted capture resumed,
a meter read (blocking, and as a modal job in the UI with a silent meter and Esc), the
gphoto2-missing case, and Sky from session on a simulated Canon session."""

import json
import sys

import pytest

pytestmark = [pytest.mark.blender,
              pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are POSIX")]


def _state(bpy):
    """The panels' run-time state (on the window manager, never saved in the .blend)."""
    return bpy.context.window_manager.skylight_capture_state


def _run(operator):
    """Call an operator; returns (result, error text): bpy.ops raises where it reports an ERROR."""
    try:
        return operator(), ""
    except RuntimeError as err:
        return {"CANCELLED"}, str(err)


@pytest.fixture
def capture_ui(blank_blender):
    from skylight_addon.blender import capture_ui, register_modules, unregister_modules

    register_modules([capture_ui])
    yield blank_blender, capture_ui
    unregister_modules([capture_ui])


@pytest.fixture
def rig(tmp_path, capture_ui):
    pytest.importorskip("gphoto2")
    from tests.simulators.t10 import T10Simulator
    from tests.simulators.vcamera import make_jpegs, virtual_camera

    bpy, _ = capture_ui
    make_jpegs(tmp_path / "vcam")
    settings = bpy.context.scene.skylight_capture
    with T10Simulator(lux=32000.0) as sim, virtual_camera(tmp_path / "vcam"):
        settings.meter_model = "t10a"
        settings.meter_port = sim.port
        settings.meter_timeout = 0.2
        settings.meter_pc_wait = 0.0
        settings.long_longest, settings.long_shortest = "1", "0.05"
        settings.short_longest, settings.short_shortest = "0.02", "0.0001"
        assert bpy.ops.skylight.camera_connect() == {"FINISHED"}  # Capture needs the camera
        yield bpy, settings, sim


@pytest.mark.slow
def test_connect_capture_and_meter_read(rig, tmp_path):
    """Connect shows the virtual camera's own shutter list; Capture blocks headless and fills
    the frames, progress and readings; the manifest on disk agrees; Read adds a reading."""
    bpy, settings, sim = rig
    state = _state(bpy)
    assert bpy.ops.skylight.camera_connect() == {"FINISHED"}
    assert "0.0100s" in json.loads(state.shutter_choices)
    settings.session_dir = str(tmp_path / "session")
    assert bpy.ops.skylight.capture() == {"FINISHED"}
    manifest = json.loads((tmp_path / "session" / "manifest.json").read_text())
    assert manifest["state"] == "complete"
    assert len(state.frames) == len(manifest["frames"]) == 5
    assert [f.files for f in state.frames] == [f["files"][0]["name"] for f in manifest["frames"]]
    assert state.progress == pytest.approx(1.0) and not state.running
    assert [r.value for r in state.readings] == [32000.0, 32000.0]
    assert manifest["meter"]["before"]["value"] == 32000.0
    sim.lux = 1234.0
    assert bpy.ops.skylight.meter_read() == {"FINISHED"}
    assert state.readings[-1].value == 1234.0 and state.readings[-1].unit == "lx"


@pytest.mark.slow
def test_interrupted_capture_resumes_from_the_panel(rig, tmp_path):
    """The meter silent before the bracket: Capture is cancelled with the error; Capture on the
    same folder resumes and completes."""
    bpy, settings, sim = rig
    settings.session_dir = str(tmp_path / "s2")
    sim.fault("silent", 1)  # PC mode answered, then nothing
    result, error = _run(bpy.ops.skylight.capture)
    assert result == {"CANCELLED"} and "did not answer" in error and "resume" in error
    assert "did not answer" in _state(bpy).status_text
    assert json.loads((tmp_path / "s2" / "manifest.json").read_text())["state"] == "interrupted"
    sim.revive()
    assert bpy.ops.skylight.capture() == {"FINISHED"}
    assert json.loads((tmp_path / "s2" / "manifest.json").read_text())["state"] == "complete"


def test_a_meter_port_that_cannot_open_leaves_no_session(rig, tmp_path):
    """Capture with a meter port that does not exist: the error names the port and no session
    folder is made (nothing to resume)."""
    bpy, settings, _ = rig
    settings.meter_port = "/dev/nonexistent-skylight-port"
    settings.session_dir = str(tmp_path / "never")
    result, error = _run(bpy.ops.skylight.capture)
    assert result == {"CANCELLED"} and "cannot open serial port" in error
    assert not (tmp_path / "never").exists()


def test_capture_can_start_again_after_an_unexpected_error(capture_ui, tmp_path, monkeypatch):
    """An error that is not a SkylightError escapes the capture job: the operator fails, and the
    panel is not left 'running' with Capture disabled for good."""
    pytest.importorskip("gphoto2")
    bpy, module = capture_ui

    def broken(job):
        raise RuntimeError("broken capture job")

    monkeypatch.setattr(module.operators.CaptureJob, "run", broken)
    settings = bpy.context.scene.skylight_capture
    settings.use_meter = False
    settings.session_dir = str(tmp_path / "s4")
    _state(bpy).camera_connected = True  # as Connect Camera leaves it
    result, error = _run(bpy.ops.skylight.capture)
    assert result == {"CANCELLED"} and "broken capture job" in error
    assert module.RUNTIME.capture is None and not _state(bpy).running
    assert module.operators.SKYLIGHT_OT_capture.poll(bpy.context)


def test_without_gphoto2_capture_says_so_and_the_meter_works(capture_ui, monkeypatch):
    from tests.simulators.t10 import T10Simulator

    bpy, module = capture_ui
    monkeypatch.setitem(sys.modules, "gphoto2", None)
    module.RUNTIME.forget_gphoto2()
    monkeypatch.setattr(module.RUNTIME, "_gphoto2", None)
    settings = bpy.context.scene.skylight_capture
    settings.session_dir = "/tmp/unused-session"
    result, error = _run(bpy.ops.skylight.capture)
    assert result == {"CANCELLED"} and "camera features are unavailable" in error
    assert "meter still works" in error
    with T10Simulator(lux=77.0) as sim:
        settings.meter_port, settings.meter_timeout, settings.meter_pc_wait = sim.port, 0.2, 0.0
        assert bpy.ops.skylight.meter_read() == {"FINISHED"}
    assert _state(bpy).readings[-1].value == 77.0


@pytest.mark.slow
def test_sky_from_session_sets_the_world_and_reports_each_step(capture_ui, tmp_path):
    """The operator on a complete simulated session (test_session's, whose calibration and
    illuminance are checked there against the meter): the steps merge, calibrate, import and
    world in order, the scene's world holds the session's sky at the panel's texture width; a
    folder without a session is an error step, and the scene keeps its world."""
    from tests.simulators.t10 import T10Simulator
    from tests.test_session import complete_sky_session

    bpy, _ = capture_ui
    with T10Simulator() as sim:
        complete_sky_session(tmp_path / "s", sim)
    settings = bpy.context.scene.skylight_capture
    settings.session_dir = str(tmp_path / "s")
    settings.sky_width = 64
    result, error = _run(bpy.ops.skylight.sky_from_session)
    steps = json.loads(_state(bpy).sky_steps)
    assert result == {"FINISHED"}, error
    assert [s["step"] for s in steps] == ["merge", "calibrate", "import", "world"]
    world = bpy.context.scene.world
    images = [n.image for n in world.node_tree.nodes if n.type == "TEX_ENVIRONMENT"]
    assert [tuple(i.size) for i in images] == [(64, 32)]
    settings.session_dir = str(tmp_path / "none")
    result, error = _run(bpy.ops.skylight.sky_from_session)
    assert result == {"CANCELLED"} and "no capture session" in error
    assert json.loads(_state(bpy).sky_steps)[-1]["step"] == "error"
    assert bpy.context.scene.world == world


@pytest.mark.slow
def test_esc_at_the_filter_prompt_stops_after_the_frame_and_capture_resumes(rig, tmp_path,
                                                                             monkeypatch):
    """The Capture operator in the UI (stand-in window manager of test_blender_jobs, one modal
    call per timer event): the capture runs in its own thread and its events reach the panels'
    state on the main thread; the first filter prompt is answered as Continue does, Esc at the
    ND prompt asks the worker to stop; the job polls until the worker has stopped, then reports
    the cancel. The session on disk is "cancelled" with frames 0 and 1, frame 2 never attempted
    (cancelled while the filter was asked for), and Capture again resumes the three f/16
    frames."""
    import threading
    import time
    import types

    from skylight_addon.blender import capture_ui as module
    from skylight_addon.blender import jobs
    from tests.test_blender_jobs import ESC, TIMER, _context, _operator

    bpy, settings, _ = rig
    monkeypatch.setattr(jobs, "bpy", types.SimpleNamespace(app=types.SimpleNamespace(
        background=False)))  # the UI path
    state = _state(bpy)
    settings.session_dir = str(tmp_path / "s3")
    operator = _operator(jobs, base=module.operators.SKYLIGHT_OT_capture)
    context = _context(bpy.context.scene)
    assert operator.invoke(context, None) == {"RUNNING_MODAL"}
    job = module.RUNTIME.capture
    assert job is not None and state.running
    assert job.thread.ident != threading.get_ident()
    prompts, outcome, deadline, escaped = [], {"RUNNING_MODAL"}, time.monotonic() + 30, False
    while outcome == {"RUNNING_MODAL"} and time.monotonic() < deadline:
        time.sleep(0.02)
        event = TIMER
        if state.prompt_text and state.prompt_text not in prompts:
            prompts.append(state.prompt_text)
        if state.prompt_text and "mount" not in state.prompt_text:
            job.proceed.set()  # what "Done, continue" does
        elif "mount" in state.prompt_text and not job.cancel.is_set():
            assert state.frames[-1].index == 1  # the worker waits for the filter
            event = ESC
        outcome = operator.modal(context, event)
        if event is ESC:
            escaped = True
            assert outcome == {"RUNNING_MODAL"}
            assert state.status_text == "cancelling after the current frame"
    assert escaped and outcome == {"CANCELLED"}
    assert operator.reports[-1][0] == "WARNING" and "cancelled" in operator.reports[-1][1]
    assert module.RUNTIME.capture is None and not state.running
    assert len(prompts) == 2  # no filter for f/4, then the ND for f/16
    assert [f.index for f in state.frames] == [0, 1]
    assert state.progress == pytest.approx(2 / 5)
    stopped = json.loads((tmp_path / "s3" / "manifest.json").read_text())
    assert stopped["state"] == "cancelled"
    assert (stopped["frames"][2]["status"], stopped["frames"][2]["attempts"]) == ("pending", 0)
    assert bpy.ops.skylight.capture() == {"FINISHED"}  # resumes the three f/16 frames
    assert [f.index for f in state.frames] == [2, 3, 4]
    assert json.loads((tmp_path / "s3" / "manifest.json").read_text())["state"] == "complete"


@pytest.mark.slow
def test_read_runs_as_a_modal_job_off_the_main_thread(capture_ui, monkeypatch):
    """Read in the UI (stand-in window manager of test_blender_jobs, one modal call per timer
    event): invoke returns at once while the simulated T-10A's reply is delayed, the serial I/O
    runs in its own thread, and the simulator's illuminance reaches the panel's list when the
    job ends. A silent meter: invoke still returns at once (the UI is not frozen for the
    (retries + 1) x timeout of waiting), the job ends with the driver's "did not answer" error,
    no reading is added, and Read can be started again. Esc while the meter is opened cancels
    before the reading (no reading, the cancel warning)."""
    import threading
    import time
    import types

    from skylight_addon.blender import jobs
    from tests.simulators.t10 import T10Simulator
    from tests.test_blender_jobs import ESC, _context, _drive, _operator

    bpy, module = capture_ui
    monkeypatch.setattr(jobs, "bpy", types.SimpleNamespace(app=types.SimpleNamespace(
        background=False)))  # the UI path
    settings, state = bpy.context.scene.skylight_capture, _state(bpy)
    with T10Simulator(lux=4321.0) as sim:
        settings.meter_model, settings.meter_port = "t10a", sim.port
        settings.meter_timeout, settings.meter_pc_wait, settings.meter_retries = 0.3, 0.0, 1
        sim.delay_s = 0.2
        sim.fault("delay", 2)  # PC mode and the reading each answer 0.2 s late
        operator = _operator(jobs, base=module.operators.SKYLIGHT_OT_meter_read)
        context = _context(bpy.context.scene)
        began = time.monotonic()
        assert operator.invoke(context, None) == {"RUNNING_MODAL"}
        assert time.monotonic() - began < 0.2
        assert not module.operators.SKYLIGHT_OT_meter_read.poll(bpy.context)
        assert not module.operators.SKYLIGHT_OT_capture.poll(bpy.context)  # the port is in use
        io_thread = module.RUNTIME.meter.thread
        assert io_thread.is_alive() and io_thread.ident != threading.get_ident()
        assert _drive(operator, context) == {"FINISHED"}
        assert state.readings[-1].value == 4321.0 and state.readings[-1].unit == "lx"
        assert operator.reports[-1][0] == "INFO" and "4321" in operator.reports[-1][1]
        count = len(state.readings)

        time.sleep(0.1)  # idle: the simulator restores the pty's line settings for a new client
        sim.fault("silent", 0)  # no answer at all, not even to the PC connection
        operator = _operator(jobs, base=module.operators.SKYLIGHT_OT_meter_read)
        context = _context(bpy.context.scene)
        began = time.monotonic()
        assert operator.invoke(context, None) == {"RUNNING_MODAL"}
        assert time.monotonic() - began < 0.3  # one timeout: the first attempt alone
        assert _drive(operator, context) == {"CANCELLED"}
        assert time.monotonic() - began >= 2 * 0.3  # (retries + 1) x timeout, off the UI
        kind, text = operator.reports[-1]
        assert kind == "ERROR" and "did not answer" in text and sim.port in text
        assert len(state.readings) == count
        assert module.RUNTIME.meter is None and module.operators.SKYLIGHT_OT_meter_read.poll(bpy.context)
        assert not module.operators.SKYLIGHT_OT_capture.poll(bpy.context)  # no camera yet
        state.camera_connected = True  # as Connect Camera leaves it
        try:
            assert module.operators.SKYLIGHT_OT_capture.poll(bpy.context)
        finally:
            state.camera_connected = False
        assert context.window_manager.calls[-2:] == [("timer_remove", "timer"), ("progress_end",)]
        assert context.workspace.texts[-1] is None

        sim.revive()
        time.sleep(0.1)
        sim.fault("delay", 1)  # PC mode answers late: Esc arrives while the meter is opened
        operator = _operator(jobs, base=module.operators.SKYLIGHT_OT_meter_read)
        context = _context(bpy.context.scene)
        assert operator.invoke(context, None) == {"RUNNING_MODAL"}
        assert _drive(operator, context, ESC) == {"CANCELLED"}
        assert operator.reports == [("WARNING", module.operators.SKYLIGHT_OT_meter_read
                                     .job_cancelled_message)]
        assert len(state.readings) == count and module.RUNTIME.meter is None
        assert not any(t.name == "skylight meter read" for t in threading.enumerate())

