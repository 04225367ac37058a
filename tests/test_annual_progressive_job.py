"""The annual job's passes stop at a target or a time limit, say which stopped them, and the
metrics of the passes done converge to those of every pass.

The reference for convergence is the job run to its end (8 passes): the mean DA of a job
stopped early must lie within 3 of its own standard errors (plus the full run's) of it. Reduced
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
    """The early stop's mean DA within 3 combined standard errors of the full run's, and the
    full run's own error below the early one's (more passes, less noise)."""
    _, full, target, _, _ = runs
    early, final = target["summary"]["progress"][-1], full["summary"]["progress"][-1]
    se_early, se_final = early["se_points"]["mean_da"], final["se_points"]["mean_da"]
    difference = 100 * abs(early["mean_da"] - final["mean_da"])
    assert difference <= 3.0 * (se_early ** 2 + se_final ** 2) ** 0.5 + 0.1
    assert se_final < se_early
    assert target["summary"]["grid"]["ase_percent"] == full["summary"]["grid"]["ase_percent"]
