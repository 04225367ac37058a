"""A Dask worker inside a background Blender whose tasks run on Blender's main thread.

Blender's data and operators belong to its main thread: a bake run from another thread can
crash Blender (seen in Blender 4.3: a segmentation fault in the first bake of a worker that ran
its tasks in Dask's thread pool). :func:`serve` runs the Dask ``Worker`` and its event loop in a
second thread and gives it a :class:`MainThreadExecutor`, whose tasks the main thread runs one by
one until the worker closes (its scheduler closed it, or lost it for ``death_timeout_s``).
Started by ``annual_cluster.BlenderWorker``::

    blender -b --python-expr "...serve(...)" -- SCHEDULER NAME DEATH_TIMEOUT_S
"""

import asyncio
import queue
import threading
from concurrent.futures import Executor, Future

from distributed import Worker  # Dask: this module runs only in an annual job's worker

#: How often the main thread looks for the worker's end while no task is queued [s].
POLL_S = 0.5


class MainThreadExecutor(Executor):
    """An executor whose submitted calls run in the thread that calls :meth:`run`."""

    def __init__(self):
        self._queue = queue.Queue()
        self._stopped = threading.Event()

    def submit(self, fn, /, *args, **kwargs):
        if self._stopped.is_set():
            raise RuntimeError("the worker has closed")
        future = Future()
        self._queue.put((future, fn, args, kwargs))
        return future

    def shutdown(self, wait=True, *, cancel_futures=False):
        self._stopped.set()

    def run(self):
        """Run the submitted calls in order until :meth:`shutdown`; queued calls left then are
        cancelled."""
        while not self._stopped.is_set():
            try:
                future, fn, args, kwargs = self._queue.get(timeout=POLL_S)
            except queue.Empty:
                continue
            if not future.set_running_or_notify_cancel():
                continue
            try:
                future.set_result(fn(*args, **kwargs))
            except BaseException as err:  # the task's error goes back to the scheduler
                future.set_exception(err)
        while not self._queue.empty():
            self._queue.get_nowait()[0].cancel()


def serve(scheduler, name, death_timeout_s):
    """Run a one-task-at-a-time Dask worker of ``scheduler`` (an address) named ``name`` until it
    closes; tasks on this (Blender's main) thread, the worker's event loop on another."""
    executor = MainThreadExecutor()

    async def work():
        async with Worker(scheduler, name=name, nthreads=1, executor=executor,
                          death_timeout=float(death_timeout_s), dashboard=False) as worker:
            await worker.finished()

    def loop():
        try:
            asyncio.run(work())
        finally:
            executor.shutdown()

    thread = threading.Thread(target=loop, name="skylight-dask-worker", daemon=True)
    thread.start()
    executor.run()
    thread.join(timeout=10.0)
