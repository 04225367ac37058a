"""A local Dask cluster for an annual job started inside Blender: workers that are Blender
processes.

A ``LocalCluster``'s workers are processes of ``sys.executable``. Under the bpy module that is a
Python that imports bpy, and a worker can bake; inside Blender it is Blender's own Python, which
has no ``bpy`` outside Blender, so a worker there could run no bake. Here each worker is a
background Blender (``blender -b``, the user's own preferences and extensions) that runs a Dask
worker in its own process (``annual_worker``: no nanny, tasks on Blender's main thread), started
and stopped by Dask's ``SpecCluster`` through a ``ProcessInterface``, as dask-jobqueue starts its
batch jobs. The scheduler runs in this process. A worker that cannot start (a Blender without the extension's
Dask) is reported with its log's last lines instead of leaving the job waiting.
"""

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import bpy
from distributed import Client, Scheduler  # Dask: imported only when an annual job runs
from distributed.deploy.spec import ProcessInterface, SpecCluster

from ..core.errors import SkylightError

#: The time a Blender worker has to start and join the scheduler [s] (about 3 s on an idle
#: 2-core machine; Blender's start, the extension and Dask's import, on a loaded machine).
WORKER_START_TIMEOUT_S = 180.0
#: A worker that has lost its scheduler (Blender quit mid-job) closes after this long [s].
WORKER_DEATH_TIMEOUT_S = 60.0
#: What a worker Blender runs: ``annual_worker.serve`` (a Dask worker in the Blender process
#: itself, its tasks on Blender's main thread) with the arguments after ``--``: the module's
#: name, the scheduler, the worker's name, its death timeout [s]. The worker finds the module
#: and Dask on this process's module path, given as its PYTHONPATH (Blender reads it with
#: ``--python-use-system-env``).
WORKER_SCRIPT = ("import importlib, sys\n"
                 "args = sys.argv[sys.argv.index('--') + 1:]\n"
                 "importlib.import_module(args[0]).serve(*args[1:])\n")
WORKER_MODULE = f"{__package__}.annual_worker"


class BlenderWorker(ProcessInterface):
    """One Dask worker in a background Blender, for ``SpecCluster`` (module docstring).

    Parameters
    ----------
    scheduler : str
        The scheduler's address (given by ``SpecCluster``).
    name : str or int
        The worker's name in the cluster.
    log_dir : str
        Folder of the worker's log (Blender's and Dask's output), read when it fails.
    """

    def __init__(self, scheduler, name, log_dir):
        super().__init__()
        self.scheduler = scheduler
        self.name = name
        self.log = Path(log_dir) / f"worker-{name}.log"
        self.process = None

    async def start(self):
        command = [bpy.app.binary_path, "-b", "--python-use-system-env", "--python-expr",
                   WORKER_SCRIPT, "--", WORKER_MODULE, self.scheduler, str(self.name),
                   f"{WORKER_DEATH_TIMEOUT_S:g}"]
        environment = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
        with open(self.log, "wb") as log:
            self.process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=log,
                                            stderr=subprocess.STDOUT, env=environment)
        await super().start()

    async def close(self):
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        await super().close()

    def log_tail(self, lines=12):
        """The last ``lines`` lines of the worker's log ("" when there is none)."""
        try:
            text = self.log.read_text(encoding="utf-8", errors="replace")
        except OSError:
            return ""
        return "\n".join(text.splitlines()[-lines:])


class BlenderCluster:
    """A scheduler in this process and ``workers`` Blender workers (:class:`BlenderWorker`), with
    a client on it; :meth:`close` stops the workers and removes their logs.

    Raises
    ------
    SkylightError
        No worker joined within :data:`WORKER_START_TIMEOUT_S`, or every worker exited: the
        message holds a worker's last log lines.
    """

    def __init__(self, workers, start_timeout_s=WORKER_START_TIMEOUT_S):
        self.log_dir = tempfile.mkdtemp(prefix="skylight-workers-")
        spec = {index: {"cls": BlenderWorker, "options": {"log_dir": self.log_dir}}
                for index in range(int(workers))}
        self.cluster = SpecCluster(workers=spec, scheduler={
            "cls": Scheduler, "options": {"dashboard_address": None}}, silence_logs=40)
        self.client = Client(self.cluster)
        try:
            self._wait_for_workers(start_timeout_s)
        except BaseException:
            self.close()
            raise

    def _wait_for_workers(self, timeout_s):
        """Wait until every worker still running has joined (the job's copies go to the workers
        there when it starts, and a worker that joins later would get no task), at most
        ``timeout_s`` [s]; past it the job goes on with those that have joined, if any."""
        deadline = time.monotonic() + timeout_s
        while True:
            self.check()
            joined = len(self.client.scheduler_info(n_workers=-1)["workers"])
            running = sum(1 for w in self.cluster.workers.values()
                          if w.process is not None and w.process.poll() is None)
            if joined and joined >= running:
                return
            if time.monotonic() > deadline:
                if joined:
                    return
                raise SkylightError(self._failure(
                    f"no Blender worker joined within {timeout_s:g} s"))
            time.sleep(0.2)

    def check(self):
        """Raise SkylightError when every worker's Blender has exited (a job would wait for
        ever): the message holds a worker's last log lines."""
        processes = [w.process for w in self.cluster.workers.values()]
        if not processes or all(p is not None and p.poll() is not None for p in processes):
            raise SkylightError(self._failure("every Blender worker exited"))

    def _failure(self, what):
        tail = next(filter(None, (w.log_tail() for w in self.cluster.workers.values())), "")
        return (f"the annual job's local cluster failed: {what}; check that the "
                "skylight extension (with its Dask) is enabled in this Blender "
                f"({bpy.app.binary_path}). A worker's last lines:\n{tail or '(no output)'}")

    def close(self):
        try:
            self.client.close()
            self.cluster.close()
        finally:
            for path in Path(self.log_dir).glob("*"):
                path.unlink(missing_ok=True)
            Path(self.log_dir).rmdir()
