"""Reliability: hostile input on the command line (issue 23's second half), each case as a
user meets it, a subprocess through ``scripts/skylight.py``.

Every refusal is exit status 2 with exactly one line on stderr (no traceback, no warning
before it), nothing on stdout, nothing written and no input changed (the folder's files and
their SHA-256 before and after). The cases: an output that is one of the command's inputs (the
same path, a symbolic or a hard link, a file in an output folder) for every command that writes
files, with --overwrite; negative number lists as values (a southern site, whose sun is checked
against pvlib's SPA); annual's cluster addresses (a silent listener and an HTTP server on
127.0.0.1, timed), --workers beyond the machine, --samples and --seed beyond Cycles' limits;
non-finite directions and view azimuths, an image circle outside its picture, a polynomial lens
that overflows, an EXPOSURE= that overflows, --time-limit inf; a 192 KB RGBE that declares
16000 x 16000 pixels under a 1 GiB address space (its flat scanlines checked against Radiance's
``pvalue`` on a small picture); a 300-character output name; a real full disk (a 48 KiB tmpfs in
a mount namespace) under compare and import-hdr; a bracket with one frame at another f-number.
"""

import hashlib
import os
import re
import shutil
import socket
import subprocess
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, HTTPServer
from pathlib import Path

import numpy as np
import pytest

from skylight_addon.cli import build_parser
from skylight_addon.core.annual import cluster
from skylight_addon.core.atomic import check_not_inputs, protecting, write_text
from skylight_addon.core.errors import SkylightError

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "skylight.py"
EPW = ROOT.parent / "shared" / "data" / "weather" / "USA_IL_Chicago-OHare.725300_TMY3.epw"
GIB = 1 << 30
#: A progress line of a long command (``[ 42%] reading the pictures``), not an error line.
PROGRESS = re.compile(r"^\[\s*\d+%\] ")


def run(args, cwd, limit_as=None, timeout=120):
    """``skylight ARGS`` in ``cwd``: (exit status, stdout, stderr, seconds)."""
    def limit():
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (limit_as, limit_as))

    started = time.monotonic()
    done = subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout,
                          preexec_fn=limit if limit_as else None)
    return done.returncode, done.stdout, done.stderr, time.monotonic() - started


def state(folder):
    """Every file under ``folder`` (links as links) with its SHA-256."""
    found = {}
    for path in sorted(Path(folder).rglob("*")):
        if path.is_symlink():
            found[str(path)] = "-> " + os.readlink(path)
        elif path.is_file():
            found[str(path)] = hashlib.sha256(path.read_bytes()).hexdigest()
        else:
            found[str(path)] = "folder"
    return found


def refused(args, cwd, expect, **options):
    """Run ``args``: exit 2, one line naming ``expect``, nothing written or changed."""
    before = state(cwd)
    status, out, err, seconds = run(args, cwd, **options)
    lines = [line for line in err.strip().splitlines() if not PROGRESS.match(line)]
    assert status == 2 and len(lines) == 1 and "Traceback" not in err, (status, err)
    assert lines[0].startswith(f"skylight {args[0]}: error: ") and expect in lines[0], lines
    assert out == ""
    assert state(cwd) == before
    return lines[0], seconds


@pytest.fixture(scope="module")
def pictures(tmp_path_factory):
    """Two 64 x 64 fisheye skies (Radiance pictures with VIEW=, made by ``skylight sky``)."""
    folder = tmp_path_factory.mktemp("pictures")
    for name, sky in (("in.hdr", "cie:1"), ("in2.hdr", "cie:3")):
        status, _, err, _ = run(["sky", "--sky", sky, "--lz", "4000", "--format", "fisheye",
                                 "--width", "64", "--out", name], folder)
        assert status == 0, err
    return folder


@pytest.fixture
def work(tmp_path, pictures):
    for name in ("in.hdr", "in2.hdr"):
        shutil.copy(pictures / name, tmp_path / name)
    return tmp_path


# -- no output is an input ----------------------------------------------------------------------
def _frames(folder):
    """Three 8-bit TIFF frames of a ramp at 1/100, 1/25 and 1/6 s, f/4, ISO 100 (EXIF)."""
    from tests.test_hdr_inputs import _ramp_frames

    folder.mkdir()
    return _ramp_frames(folder, [1 / 100, 1 / 25, 1 / 6])


def _output_is_input_cases(work):
    """(arguments, the input they would replace) for every command that writes files."""
    out = work / "out"
    out.mkdir()
    (work / "scene.blend").write_bytes(b"BLENDER-v430" + bytes(64))
    shutil.copy(work / "in.hdr", out / "sky_texture.exr")
    (out / "illuminance.csv").write_text("x,y,z,nx,ny,nz\n0,0,0.8,0,0,1\n")
    (out / "annual.csv").write_text(EPW.read_text()[:2000] if EPW.exists() else "LOCATION\n")
    from PIL import Image

    Image.fromarray(np.full((64, 64), 255, np.uint8)).save(out / "regions.png")
    _frames(work / "frames")
    (work / "list.txt").write_text("f0.tif 1/100\nf1.tif 1/25\nf2.tif 1/6\n")
    (work / "profile.json").write_text("{}\n")
    os.link(work / "in.hdr", work / "hard.hdr")
    os.symlink("in.hdr", work / "soft.hdr")
    return [
        (["glare", "in.hdr", "--csv", "in.hdr", "--overwrite"], "in.hdr"),
        (["glare", "in.hdr", "--csv", "hard.hdr", "--overwrite"], "in.hdr"),
        (["glare", "in.hdr", "--csv", "soft.hdr", "--overwrite"], "in.hdr"),
        (["sky", "--sky", "cie:1", "--lz", "100", "--width", "64", "--blend", "scene.blend",
          "--save", "scene.blend", "--overwrite"], "scene.blend"),
        (["render", "--blend", "scene.blend", "--sensor-points", "out/illuminance.csv",
          "--out", "out", "--overwrite"], "out/illuminance.csv"),
        (["compare", "in.hdr", "in2.hdr", "--regions", "desk=out/regions.png", "--out", "out",
          "--overwrite"], "out/regions.png"),
        (["import-hdr", "out/sky_texture.exr", "--out", "out", "--overwrite"],
         "out/sky_texture.exr"),
        (["merge", "frames", "--recover", "--nd-chart", "in.hdr", "--out", "hard.hdr",
          "--overwrite"], "in.hdr"),
        (["merge", "frames", "--recover", "--exposures", "list.txt", "--save-profile",
          "list.txt", "--out", "m.hdr", "--overwrite"], "list.txt"),
        (["annual", "--blend", "scene.blend", "--epw", "out/annual.csv", "--out", "out",
          "--overwrite"], "out/annual.csv"),
        (["capture", "--out", "profile.json", "--camera-profile", "profile.json"],
         "profile.json"),
    ]


@pytest.mark.slow
def test_no_command_writes_over_its_input(work):
    """Every command that writes files (illuminance and meter write none) refuses, before any
    work, an output that resolves to one of its inputs, --overwrite or not: the same path, a
    symbolic link, a hard link (``os.path.samefile``), a file in its output folder; the
    inputs stay byte for byte."""
    cases = _output_is_input_cases(work)
    commands = {args[0] for args, _ in cases}
    assert commands == {"glare", "sky", "render", "compare", "import-hdr", "merge", "annual",
                        "capture"}
    for args, source in cases:
        line, _ = refused(args, work, "never replaces one of its command's inputs")
        assert f"the input {source}" in line, line


def test_writes_check_their_targets_against_the_inputs(tmp_path):
    """Under ``protecting`` a write that reaches an input (here a hard link to it, past the
    check at the start) is refused and the input is kept; another file is written."""
    source = tmp_path / "in.txt"
    source.write_text("mine")
    os.link(source, tmp_path / "other_name.txt")
    with pytest.raises(SkylightError, match="never replaces"):
        check_not_inputs([("--csv", tmp_path / "other_name.txt")], [source])
    with protecting([source]):
        with pytest.raises(SkylightError, match="is the input"):
            write_text(tmp_path / "other_name.txt", "lost", overwrite=True)
        write_text(tmp_path / "fresh.txt", "kept")
    assert source.read_text() == "mine" and (tmp_path / "fresh.txt").read_text() == "kept"
    write_text(tmp_path / "other_name.txt", "now allowed", overwrite=True)


# -- negative number lists ----------------------------------------------------------------------
NEGATIVE_LISTS = [
    (["sky", "--sky", "cie:12", "--site", "-33.87,151.21"], "site", "-33.87,151.21"),
    (["sky", "--sky", "cie:12", "--north", "-1e-3"], "north", -1e-3),
    (["render", "--out", "o", "--site", "-33.87,-70.6"], "site", "-33.87,-70.6"),
    (["render", "--out", "o", "--falsecolor-range", "-10,100"], "falsecolor_range",
     (-10.0, 100.0)),
    (["render", "--out", "o", "--camera-position", "-1,-2,1.5"], "camera_position",
     "-1,-2,1.5"),
    (["render", "--out", "o", "--view-direction", "-1,0,0"], "view_direction", "-1,0,0"),
    (["render", "--out", "o", "--north", "-30"], "north", -30.0),
    (["import-hdr", "a.hdr", "--out", "o", "--site", "-33.87,151.21"], "site",
     "-33.87,151.21"),
    (["import-hdr", "a.hdr", "--out", "o", "--centre", "-10,20"], "centre", "-10,20"),
    (["import-hdr", "a.hdr", "--out", "o", "--poly", "-0.5,1"], "poly", "-0.5,1"),
    (["import-hdr", "a.hdr", "--out", "o", "--region", "-1,2,3,4"], "region", "-1,2,3,4"),
    (["glare", "a.hdr", "--centre", "-1.5e1,2"], "centre", "-1.5e1,2"),
    (["glare", "a.hdr", "--view-direction", "-1,0,0"], "view_direction", "-1,0,0"),
    (["glare", "a.hdr", "--view-up", "-0,-1,0"], "view_up", "-0,-1,0"),
    (["glare", "a.hdr", "--task", "-1,2,3"], "task", "-1,2,3"),
    (["illuminance", "a.hdr", "--direction", "-1,0,0"], "direction", "-1,0,0"),
    (["illuminance", "a.hdr", "--direction", "-90"], "direction", "-90"),
    (["compare", "a.hdr", "b.hdr", "--out", "o", "--falsecolor-range", "-1,1"],
     "falsecolor_range", (-1.0, 1.0)),
    (["compare", "a.hdr", "b.hdr", "--out", "o", "--camera-position", "-4.2,2.2,1.2"],
     "camera_position", "-4.2,2.2,1.2"),
    (["compare", "a.hdr", "b.hdr", "--out", "o", "--centre", "-3,4"], "centre", "-3,4"),
    (["merge", "f", "--out", "m.hdr", "--centre", "-3,4"], "centre", "-3,4"),
    (["merge", "f", "--out", "m.hdr", "--chart-corners", "-1,2,3,4,5,6,7,-8"],
     "chart_corners", "-1,2,3,4,5,6,7,-8"),
    (["merge", "f", "--out", "m.hdr", "--north", "-inf"], "north", float("-inf")),
    (["capture", "--out", "s", "--site", "-33.87,151.21,58"], "site", "-33.87,151.21,58"),
]


@pytest.mark.parametrize("args, dest, value", NEGATIVE_LISTS,
                         ids=[f"{a[0]} {a[-2]}" for a, _, _ in NEGATIVE_LISTS])
def test_a_negative_number_list_is_a_value(args, dest, value):
    """Each option that takes numbers takes a list starting with a negative one as typed
    (``--site -33.87,151.21``), as argparse takes ``--site=-33.87,151.21``."""
    parsed = build_parser().parse_args(args)
    assert getattr(parsed, dest) == value
    spelled = args[:-2] + [f"{args[-2]}={args[-1]}"]
    assert getattr(build_parser().parse_args(spelled), dest) == value


def test_an_option_is_still_an_option():
    """A token that is no number list stays an option: ``--site --time`` is refused by argparse
    (exit 2, its own message)."""
    with pytest.raises(SystemExit) as stop:
        build_parser().parse_args(["sky", "--sky", "cie:1", "--site", "--time", "x"])
    assert stop.value.code == 2


def test_a_southern_site_as_typed(tmp_path):
    """``sky --site -33.87,151.21`` (Sydney) works as typed; its sun is pvlib's SPA sun (the
    zenith with refraction) within 0.01 degrees."""
    pvlib = pytest.importorskip("pvlib")
    import pandas as pd

    status, out, err, _ = run(["sky", "--sky", "cie:12", "--site", "-33.87,151.21", "--time",
                               "2026-03-21T15:00+10:00", "--width", "64", "--out", "s.exr"],
                              tmp_path)
    assert status == 0, err
    import json

    summary = json.loads(out)
    times = pd.DatetimeIndex([pd.Timestamp("2026-03-21T05:00:00", tz="UTC")])
    sun = pvlib.solarposition.spa_python(times, -33.87, 151.21, altitude=0.0)
    assert abs(summary["sun_zenith_deg"] - float(sun["apparent_zenith"].iloc[0])) < 0.01
    assert abs(summary["sun_azimuth_deg"] - float(sun["azimuth"].iloc[0])) < 0.01


# -- annual's cluster ---------------------------------------------------------------------------
@pytest.mark.parametrize("address, expect", [
    ("::::", "no host name"), ("gopher://127.0.0.1:8786", "scheme gopher://"),
    ("", "no address"), ("inproc://nothing", "scheme inproc://"),
    ("tcp://127.0.0.1:99999", "outside 1 to 65535"), ("tcp://127.0.0.1", "no port"),
    ("tcp://host name:8786", "no host name"), ("tcp://[::1:8786", "[ADDRESS]:PORT")])
def test_annual_refuses_an_address_that_is_none(tmp_path, address, expect):
    """Addresses of no scheduler: one line with an example, before Blender loads."""
    refused(["annual", "--blend", "x.blend", "--epw", "x.epw", "--out", "o", "--scheduler",
             address], tmp_path, expect)


@pytest.mark.slow
def test_annual_refuses_what_the_machine_cannot_run(tmp_path):
    """--workers beyond the cores (or the memory at 1 GiB a worker), --samples and --seed
    beyond Cycles' limits (as render checks them): one line each, before anything starts."""
    base = ["annual", "--blend", "x.blend", "--epw", "x.epw", "--out", "o"]
    line, _ = refused(base + ["--workers", "1000"], tmp_path, "--workers 1000")
    assert f"at most {cluster.machine_workers()}" in line
    refused(base + ["--samples", "1099511627776"], tmp_path, "Cycles' limit")
    refused(base + ["--seed", "1099511627776"], tmp_path, "Cycles' limit")
    refused(base + ["--seed", "-1"], tmp_path, "--seed -1")
    refused(base + ["--connect-timeout", "inf", "--scheduler", "tcp://127.0.0.1:1"], tmp_path,
            "--connect-timeout")


def test_the_machine_limits_the_workers():
    """One worker per core (two on one core) and per GiB available, at least one (the
    arithmetic by hand)."""
    assert cluster.machine_workers(memory_bytes=6.5 * GIB, cores=16) == 6
    assert cluster.machine_workers(memory_bytes=64 * GIB, cores=4) == 4
    assert cluster.machine_workers(memory_bytes=64 * GIB, cores=1) == 2
    assert cluster.machine_workers(memory_bytes=0.2 * GIB, cores=8) == 1


class _Silent:
    """A TCP listener on 127.0.0.1 that accepts and never says anything."""

    def __init__(self):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.port = self.sock.getsockname()[1]
        self.accepted = []
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                self.accepted.append(self.sock.accept()[0])
            except OSError:
                return

    def close(self):
        for conn in self.accepted:
            conn.close()
        self.sock.close()


class _Quiet(BaseHTTPRequestHandler):
    def do_GET(self):
        self.send_response(200)
        self.end_headers()
        self.wfile.write(b"hello")

    def log_message(self, *args):
        pass


def test_a_silent_listener_fails_within_the_timeout():
    """A listener that accepts and says nothing: refused in the connect timeout (1 s here),
    not later than 1.5 s."""
    silent = _Silent()
    try:
        started = time.monotonic()
        with pytest.raises(SkylightError, match="nothing answered as a Dask scheduler within 1 s"):
            cluster.probe_scheduler(f"tcp://127.0.0.1:{silent.port}", 1.0)
        assert 0.9 < time.monotonic() - started < 1.5
    finally:
        silent.close()


def test_a_server_of_another_protocol_is_no_scheduler():
    """An HTTP server (waits for a request: timed out) and a server that speaks first in
    another protocol (an HTTP reply, whose first 8 bytes would be a frame length of
    exabytes to Dask): refused without reading more than 8 bytes."""
    server = HTTPServer(("127.0.0.1", 0), _Quiet)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    banner = socket.socket()
    banner.bind(("127.0.0.1", 0))
    banner.listen(4)

    def talk():
        conn, _ = banner.accept()
        conn.sendall(b"HTTP/1.0 400 Bad Request\r\n\r\n")
        conn.close()

    threading.Thread(target=talk, daemon=True).start()
    try:
        with pytest.raises(SkylightError, match="within 1 s"):
            cluster.probe_scheduler(f"tcp://127.0.0.1:{server.server_port}", 1.0)
        started = time.monotonic()
        with pytest.raises(SkylightError, match="no Dask scheduler"):
            cluster.probe_scheduler(f"127.0.0.1:{banner.getsockname()[1]}", 5.0)
        assert time.monotonic() - started < 1.0
    finally:
        server.shutdown()
        banner.close()


def test_a_real_scheduler_passes_the_probe():
    """A Dask scheduler (distributed's own) answers the probe; Dask's client then connects."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp",
                                  dashboard_address=":0") as local:
        address = cluster.probe_scheduler(local.scheduler_address, 5.0)
        assert address == local.scheduler_address
        with distributed.Client(address, timeout="5s") as client:
            assert client.scheduler_info()["workers"] == {}


@pytest.mark.long
@pytest.mark.skipif(not EPW.exists(), reason="the Chicago TMY3 file lives beside the checkout")
def test_annual_against_a_silent_listener_and_an_http_server(tmp_path):
    """The whole command at the default 20 s timeout: a silent listener and an HTTP server on
    127.0.0.1 each end in one line within the timeout plus Blender's start, no output."""
    blend = ROOT / "sample_blends" / "office.blend"
    silent = _Silent()
    server = HTTPServer(("127.0.0.1", 0), _Quiet)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        for port in (silent.port, server.server_port):
            _, seconds = refused(["annual", "--blend", blend, "--epw", EPW, "--out", "o",
                                  "--scheduler", f"tcp://127.0.0.1:{port}"], tmp_path,
                                 "within 20 s", timeout=120)
            assert seconds < 20 + 30
    finally:
        silent.close()
        server.shutdown()


# -- pictures and numbers -----------------------------------------------------------------------
@pytest.mark.parametrize("args, expect", [
    (["illuminance", "in.hdr", "--direction", "inf"], "--direction 'inf'"),
    (["illuminance", "in.hdr", "--direction", "nan,0,1"], "three numbers"),
    (["illuminance", "in.hdr", "--direction", "0,0,0"], "zero length"),
    (["glare", "in.hdr", "--view-direction", "inf"], "--view-direction 'inf'"),
    (["glare", "in.hdr", "--view-direction", "1e400,0,0"], "three numbers"),
    (["glare", "in.hdr", "--poly", "1e308,1e308"], "lens coefficient c1"),
    (["import-hdr", "in.hdr", "--view", "inf", "--out", "o"], "--view 'inf'"),
    (["import-hdr", "in.hdr", "--view", "1e300", "--out", "o"], "compass azimuth"),
    (["import-hdr", "in.hdr", "--centre", "1e9,1e9", "--radius", "10", "--out", "o"],
     "give a number from -1e+06 to 1e+06 px"),
    (["glare", "in.hdr", "--centre=117241,-1e308"], "give a number from -1e+06 to 1e+06 px"),
    (["import-hdr", "in.hdr", "--centre", "nan,3", "--out", "o"], "give a finite number"),
    (["import-hdr", "in.hdr", "--centre", "-5e5,-5e5", "--radius", "10", "--out", "o"],
     "lies outside the 64 x 64 picture"),
    (["import-hdr", "in.hdr", "--radius", "inf", "--out", "o"], "--radius"),
    (["render", "--time-limit", "inf", "--out", "o"], "--time-limit inf"),
])
def test_numbers_that_break_geometry(work, args, expect):
    """Non-finite or absurd directions, azimuths, circles, lens coefficients and time limits:
    one line, no output folder, no RuntimeWarning before it."""
    refused(args, work, expect)


def test_an_exposure_that_overflows(work):
    """EXPOSURE=1e-300 in a header: one line naming it (the pixels divided by it would
    overflow), no RuntimeWarning."""
    data = (work / "in.hdr").read_bytes()
    head, rest = data.split(b"\n\n", 1)
    (work / "exp.hdr").write_bytes(head + b"\nEXPOSURE=1e-300\n\n" + rest)
    refused(["illuminance", "exp.hdr"], work, "EXPOSURE=")


def _old_style_runs(path, width, height, pixel=(128, 64, 32, 129)):
    """A flat RGBE picture whose scanlines are one pixel and old-style repeat runs (Radiance's
    ``1 1 1 count`` pixels, each run's count shifted by 8 bits more): 12 bytes a scanline."""
    first, second = (width - 1) & 0xFF, (width - 1) >> 8
    assert second < 256 and (second << 8) + first == width - 1
    row = bytes(pixel) + bytes([1, 1, 1, first]) + (bytes([1, 1, 1, second]) if second else b"")
    with open(path, "wb") as handle:
        handle.write(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n" % (height, width))
        handle.write(row * height)


def test_a_small_file_that_declares_a_huge_picture(tmp_path):
    """192 KB of old-style runs declaring 16000 x 16000 pixels, under a 1 GiB address space:
    one line (its float32 pixels would need 2.9 GiB; float64 5.7 GiB was allocated before)."""
    _old_style_runs(tmp_path / "bomb.hdr", 16000, 16000)
    assert (tmp_path / "bomb.hdr").stat().st_size < 200_000
    line, _ = refused(["illuminance", "bomb.hdr"], tmp_path, "not enough memory", limit_as=GIB)
    assert "16000 x 16000" in line


def test_old_style_runs_decode_as_radiance_does(tmp_path):
    """A 300 x 7 picture of old-style runs decoded here (float32, a scanline at a time) equals
    Radiance's ``pvalue -o -dd`` of it (its doubles, exactly: a half-integer times a power of
    two is exact in float32)."""
    pyradiance = pytest.importorskip("pyradiance")
    pvalue = shutil.which("pvalue", path=os.path.join(os.path.dirname(pyradiance.__file__),
                                                      "bin"))
    if not pvalue:
        pytest.skip("Radiance's pvalue not found")
    from skylight_addon.core.imageio.radiance_hdr import read_hdr

    _old_style_runs(tmp_path / "runs.hdr", 300, 7)
    ours = read_hdr(tmp_path / "runs.hdr").rgb
    data = subprocess.run([pvalue, "-h", "-H", "-o", "-dd", str(tmp_path / "runs.hdr")],
                          capture_output=True, check=True).stdout
    theirs = np.frombuffer(data, dtype=np.float64).reshape(7, 300, 3)
    assert ours.dtype == np.float32
    np.testing.assert_array_equal(ours.astype(np.float64), theirs)


# -- paths --------------------------------------------------------------------------------------
def test_a_name_too_long_for_the_file_system(work):
    """A 300-character output or input name: one line (it was an OSError from
    Path.exists)."""
    name = "a" * 296 + ".exr"
    refused(["sky", "--sky", "cie:1", "--lz", "100", "--width", "64", "--out", name], work,
            "too long")
    refused(["glare", "in.hdr", "--csv", "b" * 300], work, "too long")
    refused(["compare", "in.hdr", "in2.hdr", "--out", "c" * 300], work, "too long")
    for args in (["illuminance", "d" * 300 + ".hdr"], ["import-hdr", "e" * 300, "--out", "o"],
                 ["merge", "f" * 300 + ".tif", "--recover", "--out", "m.hdr"],
                 ["render", "--blend", "g" * 300, "--out", "o"]):
        refused(args, work, "too long")  # an input's name, wherever it is first looked up


def test_failed_comparisons_and_imports_leave_no_folder(work):
    """compare and import-hdr that fail after their output folder was checked (a picture that
    is no picture, a circle outside it) leave no folder behind."""
    (work / "bad.hdr").write_bytes(b"#?RADIANCE\n\nnonsense")
    refused(["compare", "in.hdr", "bad.hdr", "--out", "new/cmp"], work, "bad.hdr")
    refused(["import-hdr", "bad.hdr", "--out", "imp"], work, "bad.hdr")
    assert not (work / "new").exists() and not (work / "imp").exists()


@pytest.mark.slow
@pytest.mark.skipif(not EPW.exists(), reason="the Chicago TMY3 file lives beside the checkout")
def test_a_failed_annual_job_leaves_no_folder(tmp_path):
    """annual with a sensor grid the scene lacks fails after its output folder was made (the
    weather read, the scene opened): one error line (Blender's own messages aside), and the
    folder is gone again."""
    pytest.importorskip("bpy")
    status, _, err, _ = run(["annual", "--blend", ROOT / "sample_blends" / "office.blend",
                             "--epw", EPW, "--out", "new/annual", "--sensors",
                             "no_such_grid"], tmp_path)
    errors = [line for line in err.splitlines() if "error:" in line]
    assert status == 2 and len(errors) == 1 and "no_such_grid" in errors[0], err
    assert "Traceback" not in err and not (tmp_path / "new").exists()


FULL_DISK = r"""
set -u
mount -t tmpfs -o size=48k tmpfs {mnt}
cd {work}
{python} {script} compare in.hdr in2.hdr --out {mnt}/cmp > {out}/compare.out 2> {out}/compare.err
echo $? > {out}/compare.status
{python} {script} import-hdr in.hdr --out {mnt}/imp --width 512 > {out}/import.out \
    2> {out}/import.err
echo $? > {out}/import.status
dd if=/dev/zero of={mnt}/fill bs=1k count=64 2> /dev/null
mkdir {mnt}/check
{python} {script} sky --sky cie:1 --lz 100 --width 64 --out {mnt}/sky.exr > {out}/sky.out \
    2> {out}/sky.err
echo $? > {out}/sky.status
{python} {script} glare in.hdr --csv {mnt}/glare.csv > /dev/null 2> {out}/csv.err
echo $? > {out}/csv.status
{python} {script} glare in.hdr --check {mnt}/check > /dev/null 2> {out}/check.err
echo $? > {out}/check.status
rm {mnt}/fill
rmdir {mnt}/check
ls -A {mnt} > {out}/left
umount {mnt}
"""


def _can_mount():
    if os.geteuid() != 0 or not shutil.which("unshare"):
        return False
    return subprocess.run(["unshare", "-m", "true"], capture_output=True).returncode == 0


@pytest.mark.skipif(not _can_mount(), reason="needs root and a mount namespace (unshare -m)")
def test_a_real_full_disk_under_compare_and_import(work, tmp_path_factory):
    """A real 48 KiB tmpfs (a mount namespace of its own): compare's figures and import-hdr's
    texture meet the full disk -> one line each with the system's reason and what to do
    (the write-failure path, PIL's OSError included), and nothing is left on the disk, not
    even their folders; the disk then filled, sky's EXR (which OpenEXR left empty, exit 0),
    glare's CSV and its check picture the same."""
    mnt, out = tmp_path_factory.mktemp("mnt"), tmp_path_factory.mktemp("full")
    script = FULL_DISK.format(mnt=mnt, work=work, out=out, python=sys.executable,
                              script=SCRIPT)
    subprocess.run(["unshare", "-m", "bash", "-c", script], check=True, timeout=120)
    for name in ("compare", "import", "sky", "csv", "check"):
        lines = [line for line in (out / f"{name}.err").read_text().strip().splitlines()
                 if not PROGRESS.match(line)]
        assert int((out / f"{name}.status").read_text()) == 2, lines
        assert len(lines) == 1 and "the disk is full" in lines[0], lines
        if name in ("compare", "import", "csv", "check"):
            assert "No space left on device" in lines[0]
        if name in ("compare", "import", "sky"):
            assert (out / f"{name}.out").read_text() == ""
    assert (out / "left").read_text() == ""


# -- an error that names its files --------------------------------------------------------------
def test_a_frame_at_another_aperture_is_named(work):
    """Four frames, one at f/8 among three at f/4: the line names the odd frame, both
    apertures and what to do (it said only "needs at least two exposures")."""
    from tests.test_hdr_inputs import _write

    folder = work / "frames"
    folder.mkdir()
    x = np.logspace(-2, 1, 32)[None, :, None] * np.ones((24, 1, 3))
    for j, (t, n) in enumerate([(1 / 100, 4.0), (1 / 25, 4.0), (1 / 6, 4.0), (1 / 2, 8.0)]):
        codes = np.round(255 * np.clip(x * t, 0, 1) ** (1 / 2.2)).astype(np.uint8)
        _write(folder / f"f{j}.tif", codes, t, n, 100)
    line, _ = refused(["merge", "frames", "--recover", "--out", "m.hdr"], work, "f3.tif at f/8")
    assert "3 at f/4" in line and "f0.tif" in line and "leave the frame out" in line

