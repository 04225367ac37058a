"""Keep Blender's own console output (render progress, file notes) off a script's stdout."""

import contextlib
import os
import sys


@contextlib.contextmanager
def blender_stdout_to(target="stderr"):
    """Redirect file descriptor 1 (where Blender's C code prints) for the duration.

    ``target``: ``"stderr"`` (keep the notes visible) or ``"devnull"`` (drop them). Python's
    own ``print`` goes the same way inside the block.
    """
    sys.stdout.flush()
    saved = os.dup(1)
    sink = os.open(os.devnull, os.O_WRONLY) if target == "devnull" else None
    try:
        os.dup2(sink if sink is not None else 2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        if sink is not None:
            os.close(sink)
