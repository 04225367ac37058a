"""The annual job's passes stop at a target or a time limit, say which stopped them, and the
metrics of the passes done converge to those of every pass.

The reference for convergence is the job run to its end (8 passes): the mean DA of a job
stopped early must lie within the noise of a two-pass mean, measured by the full run, of it. Reduced
case: the sample office's workplane thinned to 4 sensors, MF 1, 64 camera samples per sensor in a pass.
"""

import json
from dataclasses import replace

import pytest

bpy = pytest.importorskip("bpy")
pytest.importorskip("dask.distributed")

from annual_scene import EPW, reduced_office  # noqa: E402

from skylight_addon.blender.annual_rays import ray_camera_available  # noqa: E402

pytestmark = [pytest.mark.blender, pytest.mark.slow,
              pytest.mark.skipif(not ray_camera_available(),
                                 reason="passes are the render method's (Blender 4.5+)")]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    if not EPW.is_file():
        pytest.skip(f"the weather file is not at {EPW} (the shared data beside the checkout)")
    from skylight_addon.blender.annual_job import run_annual
    from skylight_addon.cli.annual import bake_task
    from skylight_addon.core.annual.settings import AnnualSettings

    folder = tmp_path_factory.mktemp("progressive")
    blend = reduced_office(folder, step=4)
    settings = AnnualSettings(mf=1, samples=64, workers=2, sensor_objects=["workplane"])
    lines = []
    full = run_annual(blend, EPW, folder / "full", bake_task, replace(settings, passes=8))
    target = run_annual(blend, EPW, folder / "target", bake_task,
                        replace(settings, target={"mean_da": 5.0}),
                        progress=lambda f, m: lines.append(m))
    timed = run_annual(blend, EPW, folder / "timed", bake_task,
                       replace(settings, time_limit_s=0.001))
    return folder, full, target, timed, lines


def test_target_stops_the_passes(runs):
    """A loose target (mean DA within 5 points) stops after the second pass, the first with an
    uncertainty; metrics.json says so and keeps each pass's figures."""
    folder, full, target, _, lines = runs
    summary = target["summary"]
    assert summary["stopped_by"] == "target mean_da=5"
    assert summary["passes"] == 2
    document = json.loads((folder / "target" / "metrics.json").read_text())
    assert [p["passes"] for p in document["progress"]] == [1, 2]
    assert document["progress"][-1]["se_points"]["mean_da"] <= 5.0
    assert any(line.startswith("pass 2: sDA") for line in lines)
    assert full["summary"]["passes"] == 8 and full["summary"]["stopped_by"] == "every pass"


def test_time_limit_stops_after_one_pass(runs):
    """A time limit already past when the first pass ends stops there."""
    _, _, _, timed, _ = runs
    assert timed["summary"]["stopped_by"] == "time limit 0.001 s"
    assert timed["summary"]["passes"] == 1


def test_stopped_run_converges_to_the_full_run(runs):
    """The early stop's mean DA (two passes) within 4 standard deviations of its difference
    from the full run's (eight passes), that deviation taken from the full run's spread: its
    jackknife standard error se is that of a mean of 8 passes, so a mean of 2 passes deviates
    by 2 se and the difference of the two means by at most sqrt(4 + 1) se (the passes of a
    stopped run are whichever two came in first, so the early run's own standard error, of one
    degree of freedom, is no yardstick; with the full run's seven, |t| above 4 has a chance of
    0.5 %). That the standard error falls as 1 / sqrt(passes) is tested over 24 repeated runs
    in tests/test_annual_progressive.py."""
    _, full, target, _, _ = runs
    early, final = target["summary"]["progress"][-1], full["summary"]["progress"][-1]
    se_final = final["se_points"]["mean_da"]
    difference = 100 * abs(early["mean_da"] - final["mean_da"])
    assert early["passes"] == 2 and final["passes"] == 8
    assert difference <= 4.0 * 5 ** 0.5 * se_final + 0.1
    assert target["summary"]["grid"]["ase_percent"] == full["summary"]["grid"]["ase_percent"]
