"""Tasks for the annual job's Dask tests (imported by the workers, so free of bpy at import)."""

import os
import signal
from pathlib import Path


def bake_or_die(job, batch):
    """``cli.annual.bake_task``, except that the first time a task of the batch named by the
    environment's SKYLIGHT_TEST_KILL_KEY runs, it kills its own worker process (SIGKILL) in the
    middle of its work: the marker file SKYLIGHT_TEST_KILL_MARKER says it has happened."""
    from skylight_addon.cli.annual import bake_task

    marker = Path(os.environ["SKYLIGHT_TEST_KILL_MARKER"])
    if batch.key.endswith(os.environ["SKYLIGHT_TEST_KILL_KEY"]) and not marker.exists():
        bake_task(job, batch)  # the work done, then lost with the worker
        marker.write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
    return bake_task(job, batch)


def bake_and_sign(job, batch):
    """``cli.annual.bake_task``, leaving a file named by this process's id and the batch in the
    folder SKYLIGHT_TEST_SIGN_FOLDER: which process ran which batch, as the operating system
    tells it."""
    from skylight_addon.cli.annual import bake_task

    result = bake_task(job, batch)
    folder = Path(os.environ["SKYLIGHT_TEST_SIGN_FOLDER"])
    (folder / f"{os.getpid()}-{batch.key}").write_text("")
    return result
