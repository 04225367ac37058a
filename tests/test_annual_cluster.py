"""``skylight annual --scheduler`` on a real Dask cluster: a ``dask scheduler`` and two ``dask
worker`` processes started on 127.0.0.1 as docs/annual-cluster.md tells a user (the
repository on each worker's PYTHONPATH, the bpy module in its Python), one worker killed
(SIGKILL, with its nanny) in the middle of the run.

The reference is the same job on a local cluster (``run_annual``, two workers in this
process's cluster): every array of annual.npz must be identical, since each batch's Cycles
seeds are its own whichever worker runs it, and a batch lost with its worker is run again
elsewhere and counted once. Reduced case: the sample office's workplane thinned to 4 sensors,
MF 1, 16 samples per bake, the whole Chicago year.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
pytest.importorskip("dask.distributed")

from annual_scene import EPW, reduced_office  # noqa: E402
from conftest import REPO_ROOT  # noqa: E402

pytestmark = [pytest.mark.blender, pytest.mark.slow]

SAMPLES = 16
#: Longest wait for the cluster to come up, and for the job [s].
START_S, JOB_S = 120, 900
ARRAYS = ("illuminance_lux", "direct_sun_lux", "dc_sky", "dc_sun_direct", "dc_centre_indirect",
          "da", "direct_sun_hours")


def _dask(*args, log):
    """``dask ARGS`` in a process group of its own (a worker's nanny and its worker)."""
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    dask = Path(sys.executable).with_name("dask")
    return subprocess.Popen([str(dask), *args], cwd=REPO_ROOT, env=env, stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)


def _wait_for_workers(scheduler_file, count):
    from dask.distributed import Client

    deadline = time.time() + START_S
    while not scheduler_file.is_file():
        if time.time() > deadline:
            pytest.fail("dask scheduler never wrote its scheduler file")
        time.sleep(0.2)
    with Client(scheduler_file=str(scheduler_file), timeout=START_S) as client:
        client.wait_for_workers(count, timeout=START_S)
        return client.scheduler.address


def _stop(process):
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def test_real_cluster_with_a_worker_killed_matches_the_local_cluster(tmp_path):
    """The CLI on a scheduler and two workers of their own, one worker killed once the first
    tasks are done: exit 0, and every output array identical to the local cluster's."""
    if not EPW.is_file():
        pytest.skip(f"the weather file is not at {EPW} (the shared data beside the checkout)")
    from skylight_addon.blender.annual_job import run_annual
    from skylight_addon.cli.annual import bake_task
    from skylight_addon.core.annual.settings import AnnualSettings

    blend = reduced_office(tmp_path, step=4)
    local = run_annual(blend, EPW, tmp_path / "local", bake_task,
                       AnnualSettings(mf=1, samples=SAMPLES, workers=2,
                                      sensor_objects=["workplane"]))
    scheduler_file = tmp_path / "scheduler.json"
    logs = [open(tmp_path / f"{name}.log", "w") for name in ("scheduler", "worker0", "worker1")]
    scheduler = _dask("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                      "--scheduler-file", str(scheduler_file), log=logs[0])
    workers = [_dask("worker", "--scheduler-file", str(scheduler_file), "--nthreads", "1",
                     "--host", "127.0.0.1", "--no-dashboard", log=log) for log in logs[1:]]
    job = None
    try:
        address = _wait_for_workers(scheduler_file, 2)
        assert address.startswith("tcp://127.0.0.1:")
        job = subprocess.Popen(
            [sys.executable, str(REPO_ROOT / "scripts" / "skylight.py"), "annual", "--blend",
             str(blend), "--epw", str(EPW), "--out", str(tmp_path / "cluster"), "--mf", "1",
             "--samples", str(SAMPLES), "--sensors", "workplane", "--scheduler", address],
            cwd=REPO_ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        killed_at = None
        for line in job.stderr:
            if killed_at is None and "] task 2/" in line:
                os.killpg(workers[0].pid, signal.SIGKILL)
                workers[0].wait()
                killed_at = line.strip()
        stdout = job.stdout.read()
        assert job.wait(timeout=JOB_S) == 0, stdout
        assert killed_at is not None, "the job ended before a worker could be killed"
    finally:
        if job is not None and job.poll() is None:
            job.kill()
            job.wait()
        for process in (*workers, scheduler):
            _stop(process)
        for log in logs:
            log.close()
    ours, theirs = (np.load(tmp_path / name / "annual.npz") for name in ("cluster", "local"))
    for name in ARRAYS:
        assert np.array_equal(ours[name], theirs[name]), name
    assert local["summary"]["counts"]["tasks"] > 2
