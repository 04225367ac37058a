"""Every worker of the annual job's local Dask cluster runs tasks, and the default cluster's
size follows the machine.

The reference for "which worker ran a task" is the operating system: each task leaves a file
named by the process id that ran it (``annual_tasks.bake_and_sign``), and Dask's own task
stream (``distributed.get_task_stream``), recorded in metrics.json, must agree with it. Reduced
case: the sample office's workplane thinned to 4 sensors, MF 1, 16 samples per bake.
"""

import json
import os

import pytest

bpy = pytest.importorskip("bpy")
pytest.importorskip("dask.distributed")

from annual_scene import EPW, reduced_office  # noqa: E402

from skylight_addon.blender.annual_job import WORKER_MEMORY_BYTES, local_worker_count  # noqa: E402

pytestmark = [pytest.mark.blender]


@pytest.mark.slow
def test_every_worker_of_two_runs_tasks(tmp_path, monkeypatch):
    """Two local workers: two worker processes (not this one) each ran at least a quarter of
    the batches, each batch ran once, and Dask's task stream counts the same per worker."""
    if not EPW.is_file():
        pytest.skip(f"the weather file is not at {EPW} (the shared data beside the checkout)")
    from annual_tasks import bake_and_sign
    from skylight_addon.blender.annual_job import run_annual
    from skylight_addon.core.annual.settings import AnnualSettings

    blend = reduced_office(tmp_path, step=4)
    signs = tmp_path / "signs"
    signs.mkdir()
    monkeypatch.setenv("SKYLIGHT_TEST_SIGN_FOLDER", str(signs))
    result = run_annual(blend, EPW, tmp_path / "out", bake_and_sign,
                        AnnualSettings(mf=1, samples=16, workers=2, sensor_objects=["workplane"]))
    ran = {}
    for sign in signs.iterdir():
        pid, key = sign.name.split("-", 1)
        ran.setdefault(int(pid), []).append(key)
    tasks = result["summary"]["counts"]["tasks"]
    assert os.getpid() not in ran and len(ran) == 2
    assert sum(len(keys) for keys in ran.values()) == tasks  # each batch once
    assert min(len(keys) for keys in ran.values()) >= tasks // 4
    document = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert sorted(document["tasks_per_worker"].values()) == sorted(len(k) for k in ran.values())


@pytest.mark.parametrize("cpus, memory_gib, expected", [
    (2, 22, 2), (16, 128, 16), (16, 4.5, 4), (8, 0.5, 1), (1, 64, 1)])
def test_default_workers_follow_cpus_and_memory(cpus, memory_gib, expected):
    """One worker per CPU, no more than the free memory holds at 1 GiB each, at least one."""
    assert WORKER_MEMORY_BYTES == 1 << 30
    assert local_worker_count(cpus, int(memory_gib * (1 << 30))) == expected

