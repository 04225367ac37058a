"""The Capture and Meter panels' operators, headless (blocking path), driving libgphoto2's virtual
camera and a simulated T-10A over a pty: capture with readings, an interrupted capture resumed,
a meter read (blocking, and as a modal job in the UI with a silent meter and Esc), the
gphoto2-missing case, and Sky from session on a simulated Canon session."""

import json
import sys

import pytest

pytestmark = [pytest.mark.blender,
              pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are POSIX")]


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
        yield bpy, settings, sim


def test_connect_capture_and_meter_read(rig, tmp_path):
    """Connect shows the virtual camera's own shutter list; Capture blocks headless and fills
    the frames, progress and readings; the manifest on disk agrees; Read adds a reading."""
    bpy, settings, sim = rig
    assert bpy.ops.skylight.camera_connect() == {"FINISHED"}
    assert "0.0100s" in json.loads(settings.shutter_choices)
    settings.session_dir = str(tmp_path / "session")
    assert bpy.ops.skylight.capture() == {"FINISHED"}
    manifest = json.loads((tmp_path / "session" / "manifest.json").read_text())
    assert manifest["state"] == "complete"
    assert len(settings.frames) == len(manifest["frames"]) == 5
    assert [f.files for f in settings.frames] == [f["files"][0]["name"] for f in manifest["frames"]]
    assert settings.progress == pytest.approx(1.0) and not settings.running
    assert [r.value for r in settings.readings] == [32000.0, 32000.0]
    assert manifest["meter"]["before"]["value"] == 32000.0
    sim.lux = 1234.0
    assert bpy.ops.skylight.meter_read() == {"FINISHED"}
    assert settings.readings[-1].value == 1234.0 and settings.readings[-1].unit == "lx"


def test_interrupted_capture_resumes_from_the_panel(rig, tmp_path):
    """The meter silent before the bracket: Capture is cancelled with the error; Capture on the
    same folder resumes and completes."""
    bpy, settings, sim = rig
    settings.session_dir = str(tmp_path / "s2")
    sim.fault("silent", 1)  # PC mode answered, then nothing
    result, error = _run(bpy.ops.skylight.capture)
    assert result == {"CANCELLED"} and "did not answer" in error and "resume" in error
    assert "did not answer" in settings.status_text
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

    monkeypatch.setattr(module._CaptureJob, "run", broken)
    settings = bpy.context.scene.skylight_capture
    settings.use_meter = False
    settings.session_dir = str(tmp_path / "s4")
    result, error = _run(bpy.ops.skylight.capture)
    assert result == {"CANCELLED"} and "broken capture job" in error
    assert module._job is None and not settings.running
    assert module.SKYLIGHT_OT_capture.poll(bpy.context)


def test_without_gphoto2_capture_says_so_and_the_meter_works(capture_ui, monkeypatch):
    from tests.simulators.t10 import T10Simulator

    bpy, module = capture_ui
    monkeypatch.setitem(sys.modules, "gphoto2", None)
    monkeypatch.setattr(module, "_gphoto2", [])
    settings = bpy.context.scene.skylight_capture
    settings.session_dir = "/tmp/unused-session"
    result, error = _run(bpy.ops.skylight.capture)
    assert result == {"CANCELLED"} and "camera features are unavailable" in error
    assert "meter still works" in error
    with T10Simulator(lux=77.0) as sim:
        settings.meter_port, settings.meter_timeout, settings.meter_pc_wait = sim.port, 0.2, 0.0
        assert bpy.ops.skylight.meter_read() == {"FINISHED"}
    assert settings.readings[-1].value == 77.0


def test_sky_from_session_reports_each_step(capture_ui, tmp_path):
    """A complete session from the simulated Canon (real exposures of a synthetic fisheye sky):
    the operator runs the merge, then the calibration to the session's meter reading (the
    4-digit value the simulated T-10 sends), then the import, reporting each step in order."""
    from skylight_addon.devices.bracket_plan import dual_aperture_plan
    from skylight_addon.devices.camera import Camera
    from skylight_addon.devices.session import CaptureSession
    from tests.simulators.canon import SHUTTER_SPEEDS, CanonBody, FakeGphoto2
    from tests.simulators.t10 import T10Simulator
    from skylight_addon.devices.meters import T10Meter

    bpy, _ = capture_ui
    body = CanonBody(sky_luminance=4000.0, sun_luminance=0.0, size=(128, 96))
    session = CaptureSession.create(tmp_path / "s", dual_aperture_plan(
        SHUTTER_SPEEDS, 4, (2, 1 / 250), 16, (1 / 15, 1 / 1000), 0.0, 2))
    with T10Simulator(lux=12566.0) as sim:
        meter = T10Meter(sim.port, pc_mode_wait_s=0.0, timeout_s=0.2).open()
        session.run(Camera(gp=FakeGphoto2(body), event_timeout_ms=1), meter)
        meter.close()
    settings = bpy.context.scene.skylight_capture
    settings.session_dir = str(tmp_path / "s")
    settings.sky_width = 64
    result, error = _run(bpy.ops.skylight.sky_from_session)
    steps = json.loads(settings.sky_steps)
    names = [s["step"] for s in steps]
    assert result == {"FINISHED"}, error
    assert names == ["merge", "calibrate", "import", "world"]
    # the T-10 sends 4 digits: 12566 lx reads as 12570 lx
    assert steps[1]["result"].startswith("calibrated to 12570 lx")
    assert bpy.context.scene.world is not None


def test_worker_thread_queue_prompt_and_cancel(rig, tmp_path):
    """The non-blocking machinery the modal operator uses: the capture runs in a worker thread,
    events reach Blender data only through the queue drained here (as the timer does), the
    filter prompt waits for Continue, and Cancel while it waits stops the capture (resumable)."""
    import threading
    import time

    bpy, settings, _ = rig
    from skylight_addon.blender import capture_ui

    settings.session_dir = str(tmp_path / "s3")
    job = capture_ui._job_from_settings(bpy.context)
    job.interactive = True
    main_thread = threading.get_ident()
    job.start()
    kinds, deadline = [], time.monotonic() + 20
    while time.monotonic() < deadline:
        for event in job.drain():
            assert threading.get_ident() == main_thread
            kinds.append(event["kind"])
            if event["kind"] == "prompt" and "mount" not in event["message"]:
                job.proceed.set()  # what "Done, continue" does
            elif event["kind"] == "prompt":
                assert settings.frames[-1].index == 1  # the worker waits for the filter
                job.cancel.set()  # what Cancel / Esc does
            if event["kind"] != "finished":
                capture_ui.apply_event(settings, event)
        if "finished" in kinds:
            break
        time.sleep(0.02)
    job.thread.join(timeout=5)
    assert job.result == "cancelled" and "finished" in kinds
    assert kinds.count("prompt") == 2  # no filter for f/4, then the ND for f/16
    assert [f.index for f in settings.frames] == [0, 1]
    assert settings.progress == pytest.approx(2 / 5)
    stopped = json.loads((tmp_path / "s3" / "manifest.json").read_text())
    assert stopped["state"] == "cancelled"
    # cancelled while asking for the filter: frame 2 was never attempted
    assert (stopped["frames"][2]["status"], stopped["frames"][2]["attempts"]) == ("pending", 0)
    assert bpy.ops.skylight.capture() == {"FINISHED"}  # resumes the three f/16 frames
    assert [f.index for f in settings.frames] == [2, 3, 4]
    assert json.loads((tmp_path / "s3" / "manifest.json").read_text())["state"] == "complete"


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
    settings = bpy.context.scene.skylight_capture
    with T10Simulator(lux=4321.0) as sim:
        settings.meter_model, settings.meter_port = "t10a", sim.port
        settings.meter_timeout, settings.meter_pc_wait = 0.3, 0.0
        sim.delay_s = 0.2
        sim.fault("delay", 2)  # PC mode and the reading each answer 0.2 s late
        operator = _operator(jobs, base=module.SKYLIGHT_OT_meter_read)
        context = _context(bpy.context.scene)
        began = time.monotonic()
        assert operator.invoke(context, None) == {"RUNNING_MODAL"}
        assert time.monotonic() - began < 0.2
        assert not module.SKYLIGHT_OT_meter_read.poll(bpy.context)
        assert not module.SKYLIGHT_OT_capture.poll(bpy.context)  # the port is in use
        io_thread = module._meter_worker.thread
        assert io_thread.is_alive() and io_thread.ident != threading.get_ident()
        assert _drive(operator, context) == {"FINISHED"}
        assert settings.readings[-1].value == 4321.0 and settings.readings[-1].unit == "lx"
        assert operator.reports[-1][0] == "INFO" and "4321" in operator.reports[-1][1]
        count = len(settings.readings)

        time.sleep(0.1)  # idle: the simulator restores the pty's line settings for a new client
        sim.fault("silent", 0)  # no answer at all, not even to the PC connection
        operator = _operator(jobs, base=module.SKYLIGHT_OT_meter_read)
        context = _context(bpy.context.scene)
        began = time.monotonic()
        assert operator.invoke(context, None) == {"RUNNING_MODAL"}
        assert time.monotonic() - began < 0.3  # one timeout: the first attempt alone
        assert _drive(operator, context) == {"CANCELLED"}
        assert time.monotonic() - began >= 2 * 0.3  # (retries + 1) x timeout, off the UI
        kind, text = operator.reports[-1]
        assert kind == "ERROR" and "did not answer" in text and sim.port in text
        assert len(settings.readings) == count
        assert module._meter_worker is None and module.SKYLIGHT_OT_meter_read.poll(bpy.context)
        assert module.SKYLIGHT_OT_capture.poll(bpy.context)
        assert context.window_manager.calls[-2:] == [("timer_remove", "timer"), ("progress_end",)]
        assert context.workspace.texts[-1] is None

        sim.revive()
        time.sleep(0.1)
        sim.fault("delay", 1)  # PC mode answers late: Esc arrives while the meter is opened
        operator = _operator(jobs, base=module.SKYLIGHT_OT_meter_read)
        context = _context(bpy.context.scene)
        assert operator.invoke(context, None) == {"RUNNING_MODAL"}
        assert _drive(operator, context, ESC) == {"CANCELLED"}
        assert operator.reports == [("WARNING", module.SKYLIGHT_OT_meter_read
                                     .job_cancelled_message)]
        assert len(settings.readings) == count and module._meter_worker is None
        assert not any(t.name == "skylight meter read" for t in threading.enumerate())

