"""Reliability: faults of the disk, the folder and the serial line during ``skylight capture``
and ``skylight meter``, and every number option out of its range.

The disk is made full or read-only at the boundary where skylight writes a file's bytes
(``pathlib.Path.write_bytes``, which every atomic write and every downloaded frame goes
through) raising the ``OSError`` the system raises (ENOSPC, EROFS); where the tests run as root
and may make a mount namespace, also with a real 128 KiB tmpfs that fills up and a real
read-only mount (root ignores a folder's permissions, so ``chmod`` proves nothing there; without
root the read-only cases use ``chmod``). Each ends with exit status 2 and one line saying what to
do, ``--resume`` where the session can go on; the manifest on disk is compared, as plain JSON,
with the frames listed here. The simulated Canon's record of its exposures says which frames a
resume took again.
"""

import errno
import json
import os
import pathlib
import shutil
import subprocess
import sys
import threading

import pytest

from skylight_addon.cli import main

from tests.simulators.canon import CanonBody, FakeGphoto2
from tests.simulators.ls100 import LS100Simulator
from tests.simulators.t10 import T10Simulator

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are POSIX")

ROOT = pathlib.Path(__file__).resolve().parent.parent
#: A four-frame bracket on the simulated Canon: 1/4 and 1/30 s at f/4, 1/125 and 1/1000 s at
#: f/16 behind ND 3.
PLAN = ["--long-range", "1/4:1/30", "--short-range", "1/125:1/1000", "--yes"]


@pytest.fixture
def camera_body(monkeypatch):
    """The simulated Canon that ``skylight capture`` finds."""
    from skylight_addon.devices import camera

    body = CanonBody()
    monkeypatch.setattr(camera, "import_gphoto2", lambda: FakeGphoto2(body))
    return body


def one_line(capsys):
    """The one error line on stderr, after any progress lines (a capture's "plan: ...",
    "frame k/n: ..." and "** ..." prompts, which are on stderr since stdout is the result's)."""
    out = capsys.readouterr()
    lines = [line for line in out.err.strip().splitlines() if line.startswith("skylight ")]
    assert len(lines) == 1 and "Traceback" not in out.err, out.err
    assert out.err.strip().splitlines()[-1] == lines[0], out.err
    return lines[0]


def manifest_of(folder):
    return json.loads((folder / "manifest.json").read_text())


def check_agrees(folder):
    """The frame files in the folder (listed here) are those the manifest lists as done, and
    nothing else is left there but the manifest (no temporary file)."""
    manifest = manifest_of(folder)
    listed = {x["name"] for f in manifest["frames"] if f["status"] == "done" for x in f["files"]}
    assert {p.name for p in folder.iterdir()} == listed | {"manifest.json"}
    return manifest


class FullDisk:
    """Writes into ``folder`` fail with ``error`` from the first one whose file name starts with
    ``start`` (a temporary file ``.NAME.*``); with ``stays`` every later write fails too (the
    disk stays full), else only that one (the failed write's space is given back)."""

    def __init__(self, monkeypatch, folder, start, error=errno.ENOSPC, stays=False):
        self.folder, self.start, self.error, self.stays = folder, start, error, stays
        self.failed = []
        write_bytes = pathlib.Path.write_bytes

        def write(path, data):
            if self._fails(pathlib.Path(path)):
                write_bytes(path, bytes(data)[: len(data) // 2])  # a part, then the error
                self.failed.append(pathlib.Path(path).name)
                raise OSError(self.error, os.strerror(self.error), str(path))
            return write_bytes(path, data)

        monkeypatch.setattr(pathlib.Path, "write_bytes", write)

    def _fails(self, path):
        if path.parent != self.folder:
            return False
        if self.failed:
            return self.stays
        return path.name.lstrip(".").startswith(self.start)


def test_disk_full_at_a_frame_then_resume(tmp_path, camera_body, monkeypatch, capsys):
    """ENOSPC writing the third frame: one line with the reason, what to do and --resume; the
    manifest marked interrupted with frames 0 and 1 done, no partial file left; the resume
    takes frames 2 and 3 only."""
    folder = tmp_path / "s"
    disk = FullDisk(monkeypatch, folder, "frame_02")
    assert main(["capture", "--out", str(folder), *PLAN]) == 2
    line = one_line(capsys)
    assert "No space left on device" in line and "free space" in line
    assert f"--resume {folder}" in line and disk.failed
    manifest = check_agrees(folder)
    assert manifest["state"] == "interrupted"
    assert [f["status"] for f in manifest["frames"]] == ["done", "done", "failed", "pending"]
    monkeypatch.undo()
    from skylight_addon.devices import camera

    monkeypatch.setattr(camera, "import_gphoto2", lambda: FakeGphoto2(camera_body))
    assert main(["capture", "--resume", str(folder), "--yes"]) == 0
    assert len(camera_body.captures) == 5  # 3 exposed before (the third lost), 2 again
    assert check_agrees(folder)["state"] == "complete"


def test_disk_that_stays_full_still_leaves_a_resumable_session(tmp_path, camera_body,
                                                              monkeypatch, capsys):
    """The disk full from the third frame on, the manifest's own update included: one line
    saying both (the issue's OSError raised twice), the manifest as last written (frames 0 and 1
    done, "capturing", which a resume takes like a killed capture), and a resume after space is
    freed completes."""
    folder = tmp_path / "s"
    FullDisk(monkeypatch, folder, "frame_02", stays=True)
    assert main(["capture", "--out", str(folder), *PLAN]) == 2
    line = one_line(capsys)
    assert line.count("No space left on device") == 2 and "could not record it" in line
    assert f"--resume {folder}" in line
    manifest = check_agrees(folder)
    assert manifest["state"] == "capturing"
    assert [f["status"] for f in manifest["frames"]][:2] == ["done", "done"]
    monkeypatch.undo()
    from skylight_addon.devices import camera

    monkeypatch.setattr(camera, "import_gphoto2", lambda: FakeGphoto2(camera_body))
    assert main(["capture", "--resume", str(folder), "--yes"]) == 0
    assert check_agrees(folder)["state"] == "complete"


def test_folder_turned_read_only_during_capture(tmp_path, camera_body, monkeypatch, capsys):
    """EROFS from the second frame on (the disk remounted read-only): one line naming it and
    --resume."""
    folder = tmp_path / "s"
    FullDisk(monkeypatch, folder, "frame_01", error=errno.EROFS, stays=True)
    assert main(["capture", "--out", str(folder), *PLAN]) == 2
    line = one_line(capsys)
    assert "Read-only file system" in line and "writable disk" in line and "--resume" in line
    assert manifest_of(folder)["frames"][0]["status"] == "done"


def test_out_under_a_file_or_in_a_read_only_folder(tmp_path, camera_body, capsys):
    """``--out`` below a file, or in a folder that cannot be written (chmod; as root, which
    ignores it, the real read-only mount below covers it): one line, nothing made, the camera
    never used."""
    (tmp_path / "a_file").write_text("mine")
    assert main(["capture", "--out", str(tmp_path / "a_file" / "s"), *PLAN]) == 2
    assert "is a file" in one_line(capsys)
    assert (tmp_path / "a_file").read_text() == "mine"
    if os.geteuid() != 0:
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o555)
        try:
            assert main(["capture", "--out", str(locked / "s"), *PLAN]) == 2
            assert "not writable" in one_line(capsys)
            assert list(locked.iterdir()) == []
        finally:
            locked.chmod(0o755)
    assert camera_body.captures == []


def test_a_first_manifest_write_that_was_cut(tmp_path, camera_body, capsys):
    """A folder holding only the temporary file of a cut first manifest write (what a kill
    during it leaves): --resume says so in one line; --out takes the folder again."""
    folder = tmp_path / "s"
    folder.mkdir()
    (folder / ".manifest.k2x9f1.json").write_bytes(b'{"format": "skylight-capture-ses')
    assert main(["capture", "--resume", str(folder), "--yes"]) == 2
    line = one_line(capsys)
    assert "creation was cut" in line and f"--out {folder}" in line
    assert main(["capture", "--out", str(folder), *PLAN]) == 0
    assert check_agrees(folder)["state"] == "complete"


MOUNT_SCRIPT = r"""
set -u
mnt={mnt}
mount -t tmpfs -o size=128k tmpfs "$mnt"
run() {{ "$@" > /dev/null; echo $?; }}
py="{python} {root}/scripts/skylight.py"
args="--long-range 1:0.1 --short-range 0.01:0.0012 --nd 3 --yes"
run $py capture $args --out "$mnt/s" > {out}/full.status 2> {out}/full.err
cp "$mnt/s/manifest.json" {out}/full.json
ls -a "$mnt/s" > {out}/full.ls
mount -o remount,ro "$mnt"
run $py capture --resume "$mnt/s" --yes > {out}/ro_resume.status 2> {out}/ro_resume.err
run $py capture $args --out "$mnt/new" > {out}/ro_out.status 2> {out}/ro_out.err
mount -o remount,rw,size=4m "$mnt"
run $py capture --resume "$mnt/s" --yes > {out}/resumed.status 2> {out}/resumed.err
cp -r "$mnt/s" {out}/session
umount "$mnt"
"""


def _can_mount():
    if os.geteuid() != 0 or not shutil.which("unshare"):
        return False
    probe = subprocess.run(["unshare", "-m", "true"], capture_output=True)
    return probe.returncode == 0


@pytest.mark.slow
@pytest.mark.skipif(not _can_mount(), reason="needs root and a mount namespace (unshare -m)")
def test_a_real_full_disk_and_a_real_read_only_mount(tmp_path):
    """libgphoto2's virtual camera serving a 48 KB JPEG onto a real 128 KiB tmpfs (in a mount
    namespace of its own, gone when the test ends): a frame meets the full disk -> one line with
    --resume, the manifest interrupted with the frames before it; remounted read-only, --resume
    and --out are one line each; remounted writable at 4 MiB, the resume completes with every
    frame byte for byte the camera's JPEG."""
    pytest.importorskip("gphoto2")
    import numpy as np
    from PIL import Image

    from tests.simulators.vcamera import environment, make_jpegs

    (source,) = make_jpegs(tmp_path / "vcam")
    noise = np.random.default_rng(14).integers(0, 256, (220, 220, 3), dtype=np.uint8)
    Image.fromarray(noise).save(source, quality=92)
    assert 30_000 < source.stat().st_size < 60_000
    out, mnt = tmp_path / "out", tmp_path / "mnt"
    out.mkdir()
    mnt.mkdir()
    script = MOUNT_SCRIPT.format(mnt=mnt, out=out, python=sys.executable, root=ROOT)
    subprocess.run(["unshare", "-m", "bash", "-c", script], check=True, timeout=120,
                   env=environment(tmp_path / "vcam"))

    def result(name):
        status = int((out / f"{name}.status").read_text())
        err = (out / f"{name}.err").read_text()
        lines = [line for line in err.strip().splitlines() if line.startswith("skylight ")]
        assert len(lines) == 1 and "Traceback" not in err, err  # after the progress lines
        return status, lines[0]

    status, line = result("full")
    assert status == 2 and "No space left on device" in line and "--resume" in line
    full = json.loads((out / "full.json").read_text())
    assert full["state"] == "interrupted"
    done = [f for f in full["frames"] if f["status"] == "done"]
    assert 1 <= len(done) < 4
    assert set((out / "full.ls").read_text().split()) == {
        ".", "..", "manifest.json", *(x["name"] for f in done for x in f["files"])}
    assert int((out / "resumed.status").read_text()) == 0, (out / "resumed.err").read_text()
    session = json.loads((out / "session" / "manifest.json").read_text())
    assert session["state"] == "complete"
    for frame in session["frames"]:
        for entry in frame["files"]:
            assert (out / "session" / entry["name"]).read_bytes() == source.read_bytes()
    status, line = result("ro_resume")
    assert status == 2 and "not writable" in line
    status, line = result("ro_out")
    assert status == 2 and "not writable" in line


# -- the serial line ---------------------------------------------------------------------------
class ClosingLS100(LS100Simulator):
    """An LS-100 whose line goes away (the pty closed, as an unplugged adapter) just after its
    first measurement."""

    def reply(self, request):
        data = super().reply(request)
        if request.startswith(b"MES"):
            threading.Timer(0.05, self.stop).start()
        return data


def test_the_line_closing_while_a_meter_reads(capsys):
    """The pty closed between two readings: the first is printed, then one line (exit 2)."""
    sim = ClosingLS100(luminance=100.0).start()
    status = main(["meter", "read", "--model", "ls100", "--port", sim.port, "--count", "3",
                   "--interval", "0.3", "--timeout", "1"])
    out = capsys.readouterr()
    assert status == 2 and json.loads(out.out)["value"] == 100.0
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and "failed" in lines[0] and "check the cable" in lines[0]


@pytest.mark.parametrize("luminance", [float("nan"), float("inf")])
def test_an_ls100_reading_that_is_not_a_number(luminance, capsys):
    """The simulated LS-100 sending ``nan`` or ``inf`` (the issue's NaN/Infinity printed with
    status ok): exit 2, one line, no reading printed."""
    with LS100Simulator(luminance=luminance) as sim:
        status = main(["meter", "read", "--model", "ls100", "--port", sim.port, "--timeout",
                       "2", "--retries", "0"])
    out = capsys.readouterr()
    assert status == 2 and out.out == "" and "unreadable LS-100 value" in out.err
    assert len(out.err.strip().splitlines()) == 1


def test_an_ls100_status_character_that_is_not_a_unit(capsys):
    """A garbage unit character (the issue's status character taken as the unit): refused."""
    class Garbled(LS100Simulator):
        def reply(self, request):
            data = super().reply(request)
            return data.replace(b",Cc", b",C#") if data else data

    with Garbled(luminance=80.0) as sim:
        status = main(["meter", "read", "--model", "ls100", "--port", sim.port, "--timeout",
                       "2", "--retries", "0"])
    out = capsys.readouterr()
    assert status == 2 and out.out == "" and "'#' where the manual gives the unit" in out.err


# -- numbers out of range ------------------------------------------------------------------------
@pytest.mark.parametrize("args, says", [
    (["--retries", "-1"], "--retries -1: give a whole number from 0 to 10"),
    (["--retries", "1000"], "--retries 1000: give a whole number from 0 to 10"),
    (["--pc-mode-wait", "nan"], "--pc-mode-wait nan: give a number from 0 to 5 s"),
    (["--interval", "inf"], "--interval inf: give a number from 0 to 86400 s"),
    (["--interval", "-1"], "--interval -1.0: give a number from 0 to 86400 s"),
    (["--count", "0"], "--count 0: give a whole number from 1 to 1,000,000"),
    (["--timeout", "nan"], "--timeout nan: give a number from 0.01 to 60 s"),
    (["--timeout", "1e308"], "--timeout 1e+308: give a number from 0.01 to 60 s"),
])
def test_meter_read_numbers_out_of_range(args, says, capsys):
    """One line with the range, checked before the port is opened (a port that does not exist
    would be a different error)."""
    status = main(["meter", "read", "--model", "t10a", "--port", "/dev/nonexistent-skylight",
                   *args])
    assert status == 2 and says in one_line(capsys)


@pytest.mark.parametrize("args, says", [
    (["--step", "1e-9"], "--step 1e-09: give a number from 0.3 to 6 stops"),
    (["--step", "inf"], "--step inf: give a number from 0.3 to 6 stops"),
    (["--step", "nan"], "--step nan: give a number from 0.3 to 6 stops"),
    (["--long-aperture", "inf"], "--long-aperture inf: give a number from 0.7 to 64"),
    (["--nd", "nan"], "--nd nan: give a number from 0 to 6"),
    (["--nd", "-1"], "--nd -1.0: give a number from 0 to 6"),
    (["--plan", "single-aperture", "--longest", "9" * 400],
     "is not an exposure time from 1e-05 to 3600 s"),
    (["--meter-timeout", "inf"], "--meter-timeout inf: give a number from 0.01 to 60 s"),
    (["--meter-retries", "-1"], "--meter-retries -1: give a whole number from 0 to 10"),
    (["--busy-retries", "-1"], "--busy-retries -1: give a whole number from 0 to 20"),
])
def test_capture_numbers_out_of_range(tmp_path, camera_body, args, says, capsys):
    """One line with the range, before the camera is used or the folder made (``--step 1e-9``
    looped in the plan, ``--step inf`` planned a frame outside the range)."""
    status = main(["capture", "--out", str(tmp_path / "s"), "--yes", *args])
    assert status == 2 and says in one_line(capsys)
    assert camera_body.captures == [] and not (tmp_path / "s").exists()


def test_a_t10_meter_port_from_the_command_line_is_checked_by_pyserial_not_refused(capsys):
    """The port typed for one run may be any port pyserial opens: the simulator's pty (a
    device path) reads as usual."""
    with T10Simulator(lux=777.0) as sim:
        assert main(["meter", "read", "--model", "t10a", "--port", sim.port, "--pc-mode-wait",
                     "0", "--timeout", "2"]) == 0
    assert json.loads(capsys.readouterr().out)["value"] == 777.0
