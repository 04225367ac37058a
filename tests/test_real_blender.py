"""skylight in a real Blender executable (Debian 13's Blender 4.3 on Python 3.13, in a chroot).

Run by ``make test-real-blender`` (``pytest -m real_blender --real-blender``); without
``--real-blender`` these tests skip. What they compare against:

- the extension zip, installed by Blender's own installer (``blender --command extension
  install-file``, and the ``extensions.package_install_files`` operator), must give the bundled
  modules from its own wheels and run its own ``sky`` job to the checkout core's numbers;
- ``blender -b office.blend -P scripts/skylight.py -- sky/render`` against the same jobs under
  the bpy module in this venv (same sky, same seed): the sky exactly, the render within its
  Monte Carlo noise;
- the GUI at 1920x1080 with the default panel states, driven along the architect's path
  (tests/real_blender/gui_driver.py): no Python error or warning in Blender's log, the
  imported picture still the sky after the render, Generate Sky's replacement undone by
  Ctrl-Z, the eye camera's DGP class by Wienold's bounds, a screenshot of every state in
  out/ui/, the meter panel's reading equal to what the T-10A simulator was told to read.
"""

import csv
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.real_blender import chroot
from tests.test_cli_sky import json_line, read_exr
from tests.test_extension import BUNDLED_MODULES, UNBUNDLED_MODULES, builder, \
    check_installed_sky_job

pytestmark = pytest.mark.real_blender

REPO = Path(__file__).resolve().parent.parent
WORK = REPO / "out" / "real-blender"
UI_SHOTS = REPO / "out" / "ui"
OFFICE = "sample_blends/office.blend"
SITE_TIME = ["--site", "47.6,-122.3", "--time", "2026-03-21T15:00-08:00"]
#: Where Blender keeps its user resources (preferences, extensions) for these tests.
USER = WORK / "user"


@pytest.fixture(scope="module")
def blender():
    """The chroot's Blender with the linux-x64 zip installed by ``--command extension
    install-file`` into a fresh user folder; returns (version line, zip path, environment)."""
    try:
        version = chroot.ensure()
    except chroot.SetupError as err:
        pytest.fail(f"no real Blender: {err}")
    chroot.mount_checkout(REPO)
    WORK.mkdir(parents=True, exist_ok=True)
    subprocess.run(["rm", "-rf", str(USER)], check=True)
    try:
        (zip_path,) = builder.build(["linux-x64"], stage_dir=WORK / "stage", dist_dir=WORK / "dist")
    except builder.BuildError as err:
        pytest.fail(f"the extension could not be built: {err}")
    env = {"BLENDER_USER_RESOURCES": chroot.inside(USER, REPO)}
    USER.mkdir(parents=True)
    result = chroot.run(["blender", "--command", "extension", "install-file", "-r",
                         "user_default", "-e", chroot.inside(zip_path, REPO)], env=env)
    assert result.returncode == 0 and 'Installed "skylight"' in result.stdout, (
        result.stdout + result.stderr)
    return version, zip_path, env


def _blender_run(args, env, timeout=600):
    result = chroot.run(["blender", *args], env=env, timeout=timeout)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return result


def _python_errors(log):
    """Lines of a Blender log that show a Python error or warning (Blender's own notes aside)."""
    bad = re.compile(r"Traceback|Error:|\w+Warning:|^Warning: .*skylight|Exception")
    return [line for line in log.splitlines()
            if bad.search(line) and not line.startswith("Error: Not freed memory blocks")]


def test_blender_version_is_supported(blender):
    """The chroot's Blender is within the manifest's range (4.2 to below 5.4)."""
    version, _, _ = blender
    major, minor = map(int, re.search(r"Blender (\d+)\.(\d+)", version).groups())
    assert (4, 2) <= (major, minor) < (5, 4), version


def test_installer_operator_gives_bundled_modules_and_the_sky_job(blender, tmp_path):
    """In a fresh user folder, Blender's ``extensions.package_install_files`` installs and enables
    the zip; every bundled module comes from its wheels (the system's own are hidden), every
    declared class registers, the installed extension's sky job matches the checkout's core, and
    disabling leaves nothing behind."""
    _, zip_path, _ = blender
    work = WORK / "probe"
    subprocess.run(["rm", "-rf", str(work)], check=True)
    work.mkdir(parents=True)
    env = {"BLENDER_USER_RESOURCES": chroot.inside(work / "user", REPO)}
    result = _blender_run(
        ["-b", "--factory-startup", "-P", "tests/extension_install_probe.py", "--",
         chroot.inside(zip_path, REPO), "--hide", ",".join(BUNDLED_MODULES + UNBUNDLED_MODULES),
         "--import", ",".join(m for m in BUNDLED_MODULES if m != "typing_extensions"),
         "--sky", chroot.inside(work / "sky.exr", REPO)], env)
    report = json.loads([line for line in result.stdout.splitlines() if line.startswith("{")][-1])
    assert not report["errors"] and report["enabled"], report
    assert report["bpy_version"][:2] >= [4, 2]
    assert all(c["registered"] for c in report["declared"]), report["declared"]
    local = f"{chroot.inside(work / 'user', REPO)}/extensions/.local/"
    for name, where in report["imports"].items():
        assert where.startswith(local), f"{name} came from {where}, not the bundled wheels"
    assert "python3.13" in next(iter(report["imports"].values()))  # the cp313 wheels
    check_installed_sky_job(report, work / "sky.exr")
    assert not report["still_registered"] and report["left_behind"] == {
        "types": [], "handlers": {}, "id_props": {}}, report["left_behind"]


def test_headless_sky_job_equals_the_bpy_module(blender):
    """``blender -b office.blend -P scripts/skylight.py -- sky ...`` prints the same sky as the
    same command under the bpy module, writes the same texture, and saves a .blend whose world
    is the sky."""
    _, _, env = blender
    args = ["sky", "--sky", "gensky:+s -t 2.45", *SITE_TIME, "--width", "256"]
    real_exr, module_exr = WORK / "sky-real.exr", WORK / "sky-module.exr"
    saved = WORK / "office-sky.blend"
    for path in (real_exr, module_exr, saved):
        path.unlink(missing_ok=True)
    real = _blender_run(["-b", OFFICE, "-P", "scripts/skylight.py", "--", *args,
                         "--out", chroot.inside(real_exr, REPO), "--save",
                         chroot.inside(saved, REPO)], env)
    module = subprocess.run([sys.executable, "scripts/skylight.py", *args, "--out",
                             str(module_exr)], capture_output=True, text=True, cwd=REPO)
    inside, outside = json_line(real), json_line(module)
    for key, value in outside.items():
        if isinstance(value, float):
            assert inside[key] == pytest.approx(value, rel=1e-9, abs=1e-9), key
    real_pixels, _, _ = read_exr(real_exr)
    module_pixels, _, _ = read_exr(module_exr)
    np.testing.assert_allclose(real_pixels, module_pixels, rtol=1e-6, atol=0)
    assert saved.is_file()


def _lux(path):
    with open(path, newline="") as handle:
        return np.array([float(row["lux"]) for row in csv.DictReader(handle)])


def test_headless_render_agrees_with_the_bpy_module(blender):
    """``blender -b office.blend -P scripts/skylight.py -- render ...`` against the same render
    under the bpy module (bpy 5.3; Cycles' sampling differs between versions, so the comparison
    is statistical): the workplane mean within 1 %, and each of the 65 sensors within 3 standard
    errors of two independent renders (2 / sqrt(samples) relative, measured at these settings);
    the same seed makes the two far closer than that in practice (0.2 % mean absolute difference
    between Blender 4.3 and bpy 5.3). Every output file is written."""
    _, _, env = blender
    args = ["render", "--sky", "cie:overcast", *SITE_TIME, "--samples", "4", "--sensor-samples",
            "8192", "--resolution", "48x36", "--seed", "7", "--overwrite"]
    real_out, module_out = WORK / "render-real", WORK / "render-module"
    real = _blender_run(["-b", OFFICE, "-P", "scripts/skylight.py", "--", *args,
                         "--out", chroot.inside(real_out, REPO)], env)
    module = subprocess.run([sys.executable, "scripts/skylight.py", *args, "--blend", OFFICE,
                             "--out", str(module_out)], capture_output=True, text=True, cwd=REPO)
    assert module.returncode == 0, module.stderr
    printed = [line for line in real.stdout.splitlines() if line.startswith("{")]
    assert printed and all(grid["mean_lux"] > 0 for grid in
                           json.loads(printed[-1])["grids"].values()), real.stdout[-2000:]
    names = {p.name for p in real_out.iterdir()}
    assert names == {p.name for p in module_out.iterdir()}
    inside, outside = _lux(real_out / "illuminance.csv"), _lux(module_out / "illuminance.csv")
    assert inside.shape == outside.shape == (65,)
    assert inside[:64].mean() == pytest.approx(outside[:64].mean(), rel=0.01)
    relative_noise = 1.0 / np.sqrt(8192) * 2.0  # per sensor, measured: about 2 / sqrt(samples)
    sigma = np.hypot(inside, outside) * relative_noise
    assert np.all(np.abs(inside - outside) < 3.0 * sigma), np.abs(inside - outside) / sigma


def _metrics(folder):
    with open(folder / "metrics.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    return {key: np.array([float(r[key]) for r in rows]) for key in ("da", "direct_sun_hours")}


def test_headless_annual_runs_on_blender_workers(blender):
    """``blender -b office.blend -P scripts/skylight.py -- annual`` (MF 1, 128 samples) on the
    default local cluster, whose two workers are background Blenders, against the same job under
    the bpy module (bpy 5.3, itself checked against Radiance's 5-phase run in
    tests/test_annual_*): both workers run tasks; each sensor's direct sun hours (shadow rays of
    the same 4025 suns) within 1 h and ASE equal; the workplane's mean DA within 2 points (the
    two Blenders sample differently: 4.3 bakes, 5.3 renders); no worker Blender is left."""
    _, _, env = blender
    weather = _weather_inside()
    args = ["annual", "--blend", OFFICE, "--mf", "1", "--samples", "128", "--overwrite"]
    real_out, module_out = WORK / "annual-real", WORK / "annual-module"
    real = _blender_run(["-b", OFFICE, "-P", "scripts/skylight.py", "--", *args, "--epw",
                         weather, "--out", chroot.inside(real_out, REPO)], env, timeout=1500)
    from conftest import SHARED_DATA

    module = subprocess.run([sys.executable, "scripts/skylight.py", *args, "--epw",
                             str(SHARED_DATA / "weather" / EPW_NAME), "--out", str(module_out)],
                            capture_output=True, text=True, cwd=REPO, timeout=1500)
    assert module.returncode == 0, module.stderr[-3000:]
    record = json.loads((real_out / "metrics.json").read_text())
    assert record["scheduler"] == "local" and record["workers"] == 2
    assert len(record["tasks_per_worker"]) == 2, record["tasks_per_worker"]
    inside, outside = _metrics(real_out), _metrics(module_out)
    np.testing.assert_allclose(inside["direct_sun_hours"], outside["direct_sun_hours"], atol=1)
    expected = json.loads((module_out / "metrics.json").read_text())["grid"]
    assert record["grid"]["ase_percent"] == pytest.approx(expected["ase_percent"], abs=1e-9)
    assert inside["da"][:64].mean() == pytest.approx(outside["da"][:64].mean(), abs=0.02)
    left = subprocess.run(["pgrep", "-f", "annual_worker"], capture_output=True, text=True)
    assert not left.stdout.strip(), f"worker Blenders left running: {left.stdout}"
    assert "Traceback" not in real.stderr, real.stderr[-3000:]


#: The GUI run's time limits [s]: the whole run inside the chroot, and the chroot call around
#: it. Measured: the path takes about 4 minutes on an idle 2-core machine; these leave room for
#: a loaded one (another test suite beside it, or the chroot being set up in the same run).
GUI_LIMIT_S = 1500
GUI_OUTER_LIMIT_S = GUI_LIMIT_S + 120
EPW_NAME = "USA_IL_Chicago-OHare.725300_TMY3.epw"


def _weather_inside():
    """The sample weather file copied where the chroot sees it; its path inside."""
    from conftest import SHARED_DATA

    copy = WORK / EPW_NAME
    shutil.copyfile(SHARED_DATA / "weather" / EPW_NAME, copy)
    return chroot.inside(copy, REPO)


@pytest.fixture(scope="module")
def gui_run(blender):
    """The GUI under a 1920x1080 Xvfb, driven along the architect's path; returns (report,
    log)."""
    _, _, env = blender
    fisheye = WORK / "fisheye.hdr"
    made = subprocess.run([sys.executable, "scripts/skylight.py", "sky", "--sky", "cie:12",
                           *SITE_TIME, "--format", "fisheye", "--width", "256", "--out",
                           str(fisheye)], capture_output=True, text=True, cwd=REPO)
    assert made.returncode == 0 or "exists" in made.stderr, made.stderr
    weather = _weather_inside()
    subprocess.run(["rm", "-rf", str(UI_SHOTS), str(WORK / "gui-render"), str(WORK / "gui-glare"),
                    str(WORK / "gui-annual")], check=True)
    # Xvfb picks a free display itself (-displayfd): another virtual screen may be running.
    script = (
        "rm -f /tmp/skylight-display; Xvfb -displayfd 3 -screen 0 1920x1080x24 "
        "3>/tmp/skylight-display 2>/dev/null & xvfb=$!; "
        "for i in $(seq 100); do [ -s /tmp/skylight-display ] && break; sleep 0.1; done; "
        f"DISPLAY=:$(cat /tmp/skylight-display) timeout {GUI_LIMIT_S} blender "
        f"--window-geometry 0 0 1920 1080 {OFFICE} --python "
        f"tests/real_blender/gui_driver.py -- {chroot.inside(UI_SHOTS, REPO)} "
        f"{chroot.inside(fisheye, REPO)} {weather}; status=$?; "
        "kill $xvfb; exit $status")
    result = chroot.run(["bash", "-c", script], env=env, timeout=GUI_OUTER_LIMIT_S)
    log = result.stdout + result.stderr
    (WORK / "gui.log").write_text(log)
    assert result.returncode == 0, log[-3000:]
    return json.loads((UI_SHOTS / "report.json").read_text()), log


def test_gui_states_run_without_python_errors(gui_run):
    """Every state was reached with the extension enabled, and Blender's log holds no Python
    traceback, exception or warning (the one expected report: no camera attached)."""
    report, log = gui_run
    assert report["addon_enabled"]
    assert not report["errors"], "\n".join(report["errors"])
    errors = [line for line in _python_errors(log) if "no camera found (-105)" not in line]
    assert not errors, "\n".join(errors)
    assert [s["name"] for s in report["states"]] == [
        "01-default-tab", "02-dropped-picture", "03-drop-options", "04-image-sky-imported",
        "05-viewport-exposed", "06-render-running", "07-render-results", "08-probe-sensor",
        "09-result-images", "10-generate-asks", "11-generated-sky", "12-undo-restores-picture",
        "13-annual-running", "14-annual-metric", "15-glare", "16-camera-unavailable",
        "17-meter-reading", "18-overlay-image-sky", "19-overlay-generated-sky"]
    assert "no camera found" in report["camera_connect"]
    running = next(s for s in report["states"] if s["name"] == "06-render-running")
    assert "skylight.render" in running["jobs"], running["jobs"]  # the panel's progress bar
    annual = next(s for s in report["states"] if s["name"] == "13-annual-running")
    assert "skylight.run_annual" in annual["jobs"], annual["jobs"]


def test_gui_render_keeps_the_image_sky_and_shows_results(gui_run):
    """The architect's path: the render leaves the imported picture as the sky; Generate Sky
    replaces it only when confirmed and Ctrl-Z brings it back; the probed sensor, the images
    window, the annual metric on the grid and the eye camera's DGP class are there."""
    report, _ = gui_run
    assert report["viewport_view"][0] == "AgX" and report["viewport_view"][1] < -3.0
    assert report["world_after_render"] == "IMAGE"
    assert report["world_after_generate"] == "MODEL"
    assert report["world_after_undo"] == "IMAGE"
    assert report["probed"].get("grid") == "workplane", report["probed"]
    assert report["image_windows"] == 1
    assert report["annual_metric"] == ["Daylight Autonomy", "%"]
    assert re.fullmatch(r"sDA \d+ %, ASE \d+ %, EN 17037 minimum (met|not met)",
                        report["annual_summary"]), report["annual_summary"]
    glare = report["glare"]
    bounds = ((0.35, "imperceptible"), (0.40, "perceptible"), (0.45, "disturbing"))
    assert glare["dgp_class"] == next((n for b, n in bounds if glare["dgp"] < b), "intolerable")


def test_gui_drop_imports_the_picture(gui_run):
    """A fisheye .hdr dropped on the 3D View (Blender's drop operator and menu of the importers
    that take the file, its FileHandler, Return in the options dialog) is imported: the world's
    record names it, with its VIEW= geometry and the CIE 12 sky's one source, the sun."""
    report, _ = gui_run
    dropped = report["dropped_import"]
    assert dropped["image"] == "fisheye.hdr" and dropped["geometry"] == "VIEW= header"
    assert dropped["sources"] == 1


def test_gui_panels_cut_no_text(gui_run):
    """In every state, no label, value, button or message of a skylight panel is longer than the
    real sidebar gives it (Blender's own font; tests/layout_recorder.py's geometry)."""
    report, _ = gui_run
    cut = {s["name"]: s["cut"] for s in report["states"] if s["cut"]}
    assert not cut, cut


def test_gui_screenshots_show_the_panels(gui_run):
    """Each state's screenshots exist and are not blank (a failed capture is one flat colour):
    the window, the sidebar at its default width and the Properties editor."""
    from PIL import Image

    report, _ = gui_run
    for state in report["states"]:
        for kind, name in state["shots"].items():
            pixels = np.asarray(Image.open(UI_SHOTS / name).convert("L"), dtype=float)
            assert pixels.std() > 5.0, f"{name} is blank"
            if kind == "sidebar":
                assert pixels.shape[1] == report["sidebar_width_px"]


def test_gui_meter_panel_reads_the_simulator(gui_run):
    """The Meter panel's Read, against the T-10A simulator set to 23456 lx: the meter's four
    significant digits, 23460 lx."""
    report, _ = gui_run
    assert report["meter_reading"] == {"value": 23460.0, "unit": "lx"}
