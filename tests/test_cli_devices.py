"""``skylight meter`` and ``skylight capture``: JSON readings from simulated meters over a pty,
the port list against pyserial's own, and a capture through libgphoto2's virtual camera in a
fresh process (no Blender imported), interrupted and resumed."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from skylight_addon.cli import main

from tests.simulators.ls100 import LS100Simulator
from tests.simulators.t10 import T10Simulator
from tests.simulators.vcamera import environment, make_jpegs

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are POSIX")
ROOT = Path(__file__).resolve().parent.parent


def _lines(capsys):
    return [json.loads(line) for line in capsys.readouterr().out.splitlines()]


def test_meter_read_t10a_prints_one_json_line_per_reading(capsys):
    """Three readings of the simulated T-10A: keys, values and units as the issue specifies."""
    with T10Simulator(lux=1234.0) as sim:
        status = main(["meter", "read", "--model", "t10a", "--port", sim.port, "--count", "3",
                       "--interval", "0", "--pc-mode-wait", "0", "--timeout", "0.2"])
    lines = _lines(capsys)
    assert status == 0 and len(lines) == 3
    assert all(list(line) == ["time", "value", "unit", "status"] for line in lines)
    assert all(line["value"] == 1234.0 and line["unit"] == "lx" and line["status"] == "ok"
               for line in lines)
    assert lines[0]["time"] <= lines[1]["time"] <= lines[2]["time"]


def test_meter_read_several_heads_and_ls100(capsys):
    with T10Simulator(lux=lambda head, t: 100.0 * (head + 1), heads=(0, 1)) as sim:
        assert main(["meter", "read", "--model", "t10a", "--port", sim.port, "--heads", "0,1",
                     "--pc-mode-wait", "0", "--timeout", "0.2"]) == 0
    assert [(r["head"], r["value"]) for r in _lines(capsys)] == [(0, 100.0), (1, 200.0)]
    with LS100Simulator(luminance=3456.0) as sim:
        assert main(["meter", "read", "--model", "ls100", "--port", sim.port, "--timeout",
                     "0.2"]) == 0
    (line,) = _lines(capsys)
    assert line["value"] == 3456.0 and line["unit"] == "cd/m2"


def test_meter_errors_are_one_line_and_exit_2(capsys):
    """A silent meter: a message saying what to check, status 2, no traceback."""
    with T10Simulator() as sim:
        sim.fault("silent", 0)
        status = main(["meter", "read", "--model", "t10a", "--port", sim.port,
                       "--pc-mode-wait", "0", "--timeout", "0.1", "--retries", "0"])
    err = capsys.readouterr().err
    assert status == 2 and "did not answer" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_meter_ports_lists_what_pyserial_finds(capsys):
    from serial.tools import list_ports

    assert main(["meter", "ports"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 1
    printed = [port["device"] for port in json.loads(lines[0])["ports"]]
    assert printed == sorted(p.device for p in list_ports.comports())


def _skylight(args, env):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), *args],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=60)


@pytest.mark.slow
def test_capture_dual_aperture_interrupted_then_resumed(tmp_path):
    """Through libgphoto2's virtual camera in a fresh process: the meter goes silent before the
    reading after the bracket -> exit 2 with the resume hint, every frame kept; --resume takes
    only the missing reading; a progress line per frame on stderr and the result as one JSON
    line on stdout; bpy never imported (a bpy that fails
    on import shadows the real one)."""
    pytest.importorskip("gphoto2")
    make_jpegs(tmp_path / "vcam")
    env = environment(tmp_path / "vcam")
    guard = tmp_path / "no_bpy"
    guard.mkdir()
    (guard / "bpy.py").write_text("raise ImportError('skylight capture must not import bpy')\n")
    env["PYTHONPATH"] = str(guard)  # any import of bpy in the process now fails
    out = tmp_path / "session"
    with T10Simulator(lux=40000.0) as sim:
        sim.fault("silent", 2)  # PC mode and the reading before; then nothing
        first = _skylight(["capture", "--plan", "dual-aperture", "--long-range", "1:0.05",
                           "--short-range", "0.02:0.0001", "--nd", "3", "--meter",
                           f"t10a:{sim.port}", "--meter-timeout", "0.2", "--site",
                           "47.65,-122.31", "--out", str(out), "--yes"], env)
        assert first.returncode == 2, first.stderr
        assert "--resume" in first.stderr and "did not answer" in first.stderr
        frames = [line for line in first.stderr.splitlines() if line.startswith("frame ")]
        assert first.stdout == ""  # progress on stderr; an interrupted capture has no result
        assert len(frames) == 5 and frames[-1].startswith("frame 5/5")
        manifest = json.loads((out / "manifest.json").read_text())
        assert manifest["state"] == "interrupted" and manifest["meter"]["after"] is None
        assert sorted(p.name for p in out.glob("frame_*")) == sorted(
            x["name"] for f in manifest["frames"] for x in f["files"])
        sim.revive()
        again = _skylight(["capture", "--resume", str(out), "--yes", "--meter-timeout", "0.2"],
                          env)
    assert again.returncode == 0, again.stderr
    assert "resuming" in again.stderr and "frame " not in again.stderr
    printed = again.stdout.splitlines()  # the result alone: one JSON line
    assert len(printed) == 1 and json.loads(printed[0])["session"] == str(out)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["state"] == "complete"
    assert manifest["meter"]["after"]["value"] == 40000.0
    assert manifest["meter"]["change_percent"] == 0.0


def test_capture_without_a_camera_says_what_to_do(tmp_path):
    """Real libgphoto2 with no camera attached (-105): one line saying to connect it, status 2,
    and no session folder left behind."""
    pytest.importorskip("gphoto2")
    env = environment(tmp_path)
    env.pop("VCAMERADIR")
    result = _skylight(["capture", "--out", str(tmp_path / "s"), "--yes"], env)
    assert result.returncode == 2
    assert "no camera found" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize("args, names", [
    (["--long-range", "abc"], "--long-range"),
    (["--short-range", "1/15"], "--short-range"),
    (["--plan", "single-aperture", "--longest", "long"], "--longest"),
    (["--meter", "t10a"], "--meter"),
    (["--meter", "lx9:/dev/ttyUSB0"], "unknown meter model"),
    (["--site", "47.6"], "site"),
    (["--time", "2026-03-21T15:00"], "offset"),
    (["--step", "0"], "--step"),
    (["--long-aperture", "-4"], "--long-aperture"),
    (["--meter", "t10a:/dev/nonexistent-skylight-port"], "cannot open serial port"),
    (["--delete-from-card"], "--target card"),
])
def test_capture_checks_arguments_before_connecting(tmp_path, monkeypatch, capsys, args, names):
    """A malformed argument (or a meter port that cannot be opened) is one error line naming it
    (exit 2), found before the camera is connected (Camera.connect is never called) and before
    the session folder is made."""
    from skylight_addon.devices import camera

    def connect(self, *a, **k):
        raise AssertionError("the camera was connected before the arguments were checked")

    monkeypatch.setattr(camera.Camera, "connect", connect)
    out = tmp_path / "session"
    status = main(["capture", "--out", str(out), "--yes", *args])
    err = capsys.readouterr().err
    assert status == 2 and names in err and "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_capture_resume_of_a_folder_without_a_session(tmp_path, capsys):
    """--resume of a folder that holds no manifest: one line saying so, exit 2, nothing made."""
    status = main(["capture", "--resume", str(tmp_path / "nothing"), "--yes"])
    err = capsys.readouterr().err
    assert status == 2 and "--resume" in err and "no capture session" in err
    assert not (tmp_path / "nothing").exists()
