"""A command's stdout is its result, one JSON line; everything else goes to stderr.

While a command runs (:func:`command_output`), file descriptor 1, where Blender's C code prints
its notes ("Read blend: ...", render progress), and ``sys.stdout``, where the bpy module prints
its operators' reports ("Info: Baking map saved ..."), point at the null device: the notes are
silenced, so that neither stdout nor a user error's one line on stderr holds them (Blender's
failures reach skylight as exceptions, which the command reports; skylight's own notes go to
stderr by name). The command
hands its result to :func:`emit`, which writes it as one JSON line on the stdout the command
was started with. A command that streams results (``meter read``) emits one line per result.
"""

import contextlib
import os
import sys

from ..core.provenance import result_line

#: Where :func:`emit` writes while a command runs (None: ``sys.stdout``).
_RESULT = None


def _is_real_stdout(stream):
    """Whether ``stream`` writes to file descriptor 1 (not a capture of a test, say)."""
    try:
        return stream.fileno() == 1
    except (AttributeError, OSError, ValueError):
        return False


@contextlib.contextmanager
def command_output():
    """Run a command with fd 1 and ``sys.stdout`` silenced (module docstring); :func:`emit`
    still reaches the stdout the command was started with."""
    global _RESULT
    started_with = sys.stdout
    started_with.flush()
    saved = os.dup(1)
    result = (os.fdopen(os.dup(saved), "w", encoding="utf-8") if _is_real_stdout(started_with)
              else started_with)
    previous = _RESULT
    sink = os.open(os.devnull, os.O_WRONLY)
    silenced = open(os.devnull, "w", encoding="utf-8")
    try:
        os.dup2(sink, 1)
        sys.stdout = silenced
        _RESULT = result
        yield
    finally:
        sys.stderr.flush()
        os.dup2(saved, 1)
        os.close(saved)
        os.close(sink)
        sys.stdout = started_with
        silenced.close()
        _RESULT = previous
        if result is not started_with:
            result.close()


def emit(record):
    """Write ``record`` as one JSON line on the command's stdout (``core.provenance.result_line``:
    unknown figures as null, never NaN or Infinity)."""
    stream = _RESULT if _RESULT is not None else sys.stdout
    stream.write(result_line(record) + "\n")
    stream.flush()
