"""A Dask worker preload for local clusters started from a process that runs the bpy module.

Importing the bpy module puts Blender's script folders on ``sys.path``, one of which holds the
Python side of ``bpy`` as a plain package. A worker process spawned from such a process inherits
that path, and its own ``import bpy`` would find that package before the compiled module that
it needs, and fail ("No module named '_bpy'"). As the worker's preload (``LocalCluster(preload=
[...])``) this module takes those folders off the worker's path before anything imports bpy;
the bpy module puts them back when it loads. It imports nothing itself.
"""

import sys
from pathlib import Path


def without_blender_scripts(paths):
    """A path list less the folders holding a plain-Python ``bpy`` package (Blender's scripts).

    Parameters
    ----------
    paths : list of str
        ``sys.path``, say ("" for the current folder).

    Returns
    -------
    list of str
        The others, in order.
    """
    return [p for p in paths if not (Path(p or ".") / "bpy" / "__init__.py").is_file()]


sys.path[:] = without_blender_scripts(sys.path)
