"""Render and merge faults, run as the CLI runs: a failed render, a killed render's staging
folder, a full disk and a read-only folder. Each ends in exit status 2 and one line that says
what to do, with the output folder as it was (or removed, when the job made it).

What each test compares to: the files in the output folder before and after (listed by the
operating system), a real ``kill -9`` of a render process, a real full file system (a 64 KB
tmpfs, where the tests may mount one) and the operating system's own ENOSPC raised at
``os.fsync``, where every output is flushed (``core.atomic``)."""

import errno
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import reliability_images_corpus as corpus
from skylight_addon.cli import main

pytestmark = pytest.mark.blender
pytest.importorskip("bpy")

ROOT = Path(__file__).resolve().parent.parent
OFFICE = ROOT / "sample_blends" / "office.blend"
TINY = ["--blend", str(OFFICE), "--sky", "cie:overcast", "--dv", "10000", "--width", "64",
        "--resolution", "16x16", "--samples", "1", "--sensor-samples", "16"]
OUTPUTS = {"luminance.exr", "luminance.hdr", "falsecolor.png", "illuminance.csv",
           "illuminance.png", "illuminance_error.png", "summary.json"}


def error_lines(capsys):
    """stderr's lines less the progress lines."""
    err = capsys.readouterr().err.strip().splitlines()
    return [line for line in err if not re.match(r"\[\s*\d+%\]", line)]


def dead_pid():
    """The pid of a process that has ended (and been reaped)."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


@pytest.fixture
def tmpfs(tmp_path):
    """A 64 KB tmpfs at tmp_path/tiny (skips where mounting is not allowed)."""
    mount = tmp_path / "tiny"
    mount.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)],
                          capture_output=True)
    if done.returncode:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode().strip()}")
    yield mount
    subprocess.run(["umount", str(mount)], check=False)


def test_stale_staging_removed_others_named(capsys, tmp_path):
    """Staging folders in --out: a killed render's (its lock file free, with the pid it wrote)
    is removed by the next render; a running render's (its lock held, here by this process's
    own open file) stays and is not named; one without a lock file (outputs kept after a
    clash) stays, named in one note; the render writes its seven outputs."""
    import fcntl

    from skylight_addon.core.atomic import STAGING_LOCK

    out = tmp_path / "out"
    for name in ("killed", "running", "kept"):
        folder = out / f".skylight-render-{name}"
        folder.mkdir(parents=True)
        (folder / "luminance.exr").write_bytes(b"partial")
    (out / ".skylight-render-killed" / STAGING_LOCK).write_text(f"{dead_pid()}\n")
    held = open(out / ".skylight-render-running" / STAGING_LOCK, "w")
    try:
        fcntl.flock(held.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        held.write(f"{os.getpid()}\n")
        held.flush()
        assert main(["render", *TINY, "--out", str(out)]) == 0
    finally:
        held.close()
    notes = [line for line in error_lines(capsys) if "staging folder" in line]
    left = {p.name for p in out.iterdir()}
    assert left == OUTPUTS | {".skylight-render-running", ".skylight-render-kept"}
    assert len(notes) == 1 and "kept" in notes[0] and "running" not in notes[0]


@pytest.mark.slow
def test_killed_render_staging_cleaned_by_the_next(tmp_path):
    """A render killed with SIGKILL while it renders leaves its staging folder (its lock file
    names it and is free once the process is gone); the next render into that folder removes
    it."""
    from skylight_addon.core.atomic import STAGING_LOCK

    out = tmp_path / "out"
    script = str(ROOT / "scripts" / "skylight.py")
    slow = [a if a != "16x16" else "256x256" for a in TINY]
    slow[slow.index("--samples") + 1] = "4096"
    child = subprocess.Popen([sys.executable, script, "render", *slow, "--out", str(out)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not [p for p in out.glob(f".skylight-render-*/{STAGING_LOCK}")
                                                  if p.read_text().strip()]:
            time.sleep(0.2)
        staging = list(out.glob(".skylight-render-*"))
        assert staging and child.poll() is None, "the render never started its staging"
        time.sleep(1.0)
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
    assert (staging[0] / STAGING_LOCK).read_text().split()[0] == str(child.pid)
    run = subprocess.run([sys.executable, script, "render", *TINY, "--out", str(out)],
                         capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert run.returncode == 0, run.stderr
    assert {p.name for p in out.iterdir()} == OUTPUTS
    assert "staging folder" not in run.stderr


def test_failed_render_leaves_out_as_it_was(capsys, tmp_path):
    """A render whose hdr: sky is a truncated picture fails after --out was made: the folder it
    made is removed; a folder that was there keeps exactly its files."""
    sky = corpus.fisheye_sky(tmp_path, ".hdr")
    broken = tmp_path / "broken.hdr"
    broken.write_bytes(corpus.truncated(sky.read_bytes(), 0.6))
    argv = ["render", *TINY, "--sky", f"hdr:{broken}"]
    out = tmp_path / "new"
    assert main([*argv, "--out", str(out)]) == 2
    assert len(error_lines(capsys)) == 1 and not out.exists()
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    assert main([*argv, "--out", str(mine)]) == 2
    assert len(error_lines(capsys)) == 1
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]


def _no_space(fd):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_disk_full_during_render(capsys, tmp_path, monkeypatch):
    """ENOSPC when the outputs are flushed: one line that names the disk full and says what to
    do; the folder the render made is gone, no staging folder is left."""
    monkeypatch.setattr(os, "fsync", _no_space)
    out = tmp_path / "out"
    assert main(["render", *TINY, "--out", str(out)]) == 2
    lines = error_lines(capsys)
    assert len(lines) == 1 and "No space left on device" in lines[0]
    assert "free space" in lines[0] and not out.exists()


@pytest.mark.slow
def test_disk_full_on_a_real_file_system(capsys, tmpfs):
    """A 64 KB tmpfs: the render's and the merge's outputs do not fit; one line each that says
    the disk is full and what to do; nothing is left on it."""
    assert main(["render", *TINY, "--resolution", "64x64", "--out", str(tmpfs / "r")]) == 2
    lines = error_lines(capsys)
    assert len(lines) == 1 and "No space left on device" in lines[0], lines
    frames, exposures = corpus.bracket(tmpfs.parent / "bracket", ".jpg", size=(96, 128))
    assert main(["merge", *map(str, frames), "--exposures", str(exposures), "--recover",
                 "--out", str(tmpfs / "m.exr")]) == 2
    lines = error_lines(capsys)
    assert len(lines) == 1 and "free space" in lines[0], lines
    assert "the disk is full" in lines[0] or "No space left on device" in lines[0]
    assert list(tmpfs.iterdir()) == []


@pytest.mark.slow
def test_disk_full_and_read_only_during_merge(capsys, tmp_path, monkeypatch):
    """A merge whose outputs cannot be flushed (ENOSPC) or whose folder is read-only (EROFS at
    fsync, as a file system remounted read-only gives it): one line each, nothing left."""
    frames, exposures = corpus.bracket(tmp_path / "bracket", ".jpg")
    out = tmp_path / "out" / "m.hdr"
    argv = ["merge", *map(str, frames), "--exposures", str(exposures), "--recover",
            "--out", str(out)]
    for code, advice in ((errno.ENOSPC, "free space"), (errno.EROFS, "choose a folder")):
        def refuse(fd, code=code):
            raise OSError(code, os.strerror(code))
        monkeypatch.setattr(os, "fsync", refuse)
        assert main(argv) == 2
        lines = error_lines(capsys)
        assert len(lines) == 1 and advice in lines[0] and os.strerror(code) in lines[0]
        assert not out.exists() and list(out.parent.glob("*")) == []


def test_scene_resolution_over_the_limit(capsys, tmp_path):
    """A .blend whose own render size is 20000 x 100 px (no --resolution): refused before
    anything is rendered, naming the manual's limit of 16384 px a side; no --out is made."""
    import bpy

    bpy.ops.wm.open_mainfile(filepath=str(OFFICE))
    bpy.context.scene.render.resolution_x, bpy.context.scene.render.resolution_y = 20000, 100
    wide = tmp_path / "wide.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(wide), copy=True)
    argv = [a for a in TINY if a not in ("--resolution", "16x16")]
    argv[argv.index("--blend") + 1] = str(wide)
    out = tmp_path / "out"
    assert main(["render", *argv, "--out", str(out)]) == 2
    lines = error_lines(capsys)
    assert len(lines) == 1 and "the scene's resolution 20000x100" in lines[0]
    assert "1 to 16,384 px a side" in lines[0] and not out.exists()
