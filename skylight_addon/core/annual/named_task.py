"""A task given by its module and function names, imported only when it runs.

A Dask worker loads a task's function in its event loop's thread and runs it in another; the
annual bake imports Blender's module, which must be loaded and used by one thread. A
:class:`NamedTask` pickles as two names and imports its function in the thread that calls it.
"""

import importlib
from dataclasses import dataclass


@dataclass(frozen=True)
class NamedTask:
    """``module.function``, imported when called (module docstring)."""

    module: str
    function: str

    def __call__(self, *args, **kwargs):
        return getattr(importlib.import_module(self.module), self.function)(*args, **kwargs)
