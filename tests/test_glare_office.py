"""skylight glare against evalglare on renders of the sample office (sample_blends/office.blend):
``skylight render --camera-projection fisheye-equidistant`` (Cycles, 256 x 256, 32 samples,
seed 0: a calibrated 180-degree angular fisheye with a VIEW= -vta header, from the eye point at
1.2 m looking at the window) under the CIE clear sky (cie:12, the sun on the floor and the desk) and
the CIE overcast sky, March 21 15:00 in Seattle. Both programs read the same grey picture
(R = G = B = the render's luminance) with the same settings: the defaults (2000 cd/m2), a task
area with its 5-times-task-luminance threshold, and a threshold of 5 times the mean luminance
(evalglare -b 5). Tolerances as the issue sets them: DGP within 0.005, E_v, E_dir, DGI, UGR and
CGI within 2 %, VCP within 2 points of its 0-100 scale.

At 256 pixels across 180 degrees a pixel is 0.7 degree wide, and evalglare takes a source's
position index at the pixel its truncated centroid falls in (test_glare_evalglare shows it), so
its index is up to 1.5 % off skylight's here; UGR differs by about 0.1.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from skylight_addon.core.fisheye import picture_model
from skylight_addon.core.glare import GlareSettings, TaskArea, evaluate_glare
from skylight_addon.core.imageio import read_image
from tests.glare_peer import evalglare_binary, evalglare_row, grey_picture, run_evalglare
from tests.test_glare_evalglare import assert_agrees

pytestmark = [pytest.mark.blender, pytest.mark.slow,
              pytest.mark.skipif(evalglare_binary() is None, reason="pyradiance's evalglare is "
                                 "not installed")]
pytest.importorskip("bpy")

ROOT = Path(__file__).resolve().parent.parent
OFFICE = ROOT / "sample_blends" / "office.blend"
SKIES = {"clear": "cie:12", "overcast": "cie:overcast"}


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    """{sky: (grey picture path, HdrImage)} of the two renders."""
    out = {}
    for name, sky in SKIES.items():
        folder = tmp_path_factory.mktemp(name)
        run = subprocess.run(
            [sys.executable, str(ROOT / "scripts" / "skylight.py"), "render", "--blend",
             str(OFFICE), "--sky", sky, "--site", "47.6,-122.3", "--time",
             "2026-03-21T15:00-08:00", "--camera-projection", "fisheye-equidistant",
             "--resolution",
             "256x256", "--samples", "32", "--sensor-samples", "1", "--width", "512", "--seed",
             "0", "--glare", "--out", str(folder / "render")], capture_output=True, text=True,
            cwd=ROOT, timeout=600)
        assert run.returncode == 0, run.stderr
        render = read_image(folder / "render" / "luminance.hdr")
        assert render.view.startswith("-vta")
        grey = folder / "grey.hdr"
        grey_picture(grey, render.rgb, render.view, render.header)
        out[name] = grey, read_image(grey)
        RENDERED_GLARE[name] = json.loads((folder / "render" / "summary.json").read_text())["glare"]
    return out


#: summary.json's glare of each render (``render --glare``), filled by the fixture.
RENDERED_GLARE = {}


def _ours(picture, settings=None):
    model = picture_model(picture)
    return evaluate_glare(picture.rgb, model, settings=settings), model


@pytest.mark.parametrize("sky", SKIES)
def test_default_settings_match_evalglare(renders, sky):
    """Defaults (2000 cd/m2, merge angle 5.73 degrees, peaks from 50 000 cd/m2): the clear sky's
    sunlit floor and desk and the window are the sources (the overcast sky has none: DGP is its
    illuminance term alone, UGR 0 and VCP 100 in both)."""
    path, picture = renders[sky]
    ours, _ = _ours(picture)
    summary, theirs = run_evalglare(path)
    assert len(ours.sources) == len(theirs)
    assert (len(theirs) > 0) == (sky == "clear")
    assert_agrees(ours, summary, f"office {sky}")


@pytest.mark.parametrize("sky", SKIES)
def test_render_glare_in_the_summary_matches_evalglare(renders, sky):
    """``render --glare`` puts the picture's indices into summary.json: its DGP is evalglare's on
    the same render within 0.005, its E_v within 2 %, its sources as many."""
    path, _ = renders[sky]
    glare = RENDERED_GLARE[sky]
    summary, theirs = run_evalglare(path)
    assert abs(glare["dgp"] - summary["dgp"]) <= 0.005
    assert glare["ev_lux"] == pytest.approx(summary["E_v"], rel=0.02)
    assert glare["source_count"] == len(theirs)


def test_task_area_matches_evalglare(renders):
    """Clear sky, a task area of 0.5 rad around the desk below the line of sight (column 128,
    row 150): the task luminance within 0.5 % and the indices within the tolerances."""
    path, picture = renders["clear"]
    model = picture_model(picture)
    direction, _ = model.directions_from_coords(*model.image_coords(128.5, 150.5))
    ours, _ = _ours(picture, GlareSettings(task=TaskArea(tuple(direction), 28.6478897565)))
    summary, theirs = run_evalglare(path, task=(128, evalglare_row(150, 256), 0.5))
    assert ours.task_luminance_cd_m2 == pytest.approx(theirs[0]["L_t"], rel=0.005)
    assert len(ours.sources) == len(theirs)
    assert_agrees(ours, summary, "office clear, task")


@pytest.mark.parametrize("sky", SKIES)
def test_threshold_factor_matches_evalglare(renders, sky):
    """A threshold of 5 times the mean luminance (evalglare -b 5): under the overcast sky the
    window is the glare source."""
    path, picture = renders[sky]
    ours, _ = _ours(picture, GlareSettings(threshold_factor=5.0))
    summary, theirs = run_evalglare(path, threshold=5)
    assert len(ours.sources) == len(theirs) > 0
    assert_agrees(ours, summary, f"office {sky}, -b 5")


def test_glare_command_on_the_render(renders, tmp_path):
    """skylight glare on the render's grey picture prints one JSON line with evalglare's
    indices (within the tolerances) and writes its CSV row."""
    path, _ = renders["clear"]
    csv = tmp_path / "series.csv"
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), "glare",
                          str(path), "--csv", str(csv)], capture_output=True, text=True,
                         cwd=ROOT, timeout=300)
    assert run.returncode == 0, run.stderr
    record = json.loads(run.stdout.strip().splitlines()[-1])
    summary, _ = run_evalglare(path)
    assert abs(record["dgp"] - summary["dgp"]) <= 0.005
    assert record["ugr"] == pytest.approx(summary["ugr"], rel=0.02)
    assert record["time"] == "2026-03-21T15:00:00-08:00"
    rows = [line for line in csv.read_text().splitlines() if not line.startswith("#")]
    assert len(rows) == 2 and rows[1].startswith(str(path))
