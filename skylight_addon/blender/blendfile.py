"""Opening .blend files with a message a user can act on."""

from pathlib import Path

import bpy

from ..core.errors import SkylightError


def open_blend(path):
    """Open ``path`` as the current file; a missing or unreadable file is a SkylightError.

    Blender raises a bare RuntimeError for a file it cannot read, most often one saved by a newer
    Blender (5.0 changed the file header, so 4.x cannot read 5.0 files).
    """
    path = Path(path)
    if not path.is_file():
        raise SkylightError(f"{path} does not exist; give the path of a .blend file")
    try:
        bpy.ops.wm.open_mainfile(filepath=str(path.resolve()))
    except RuntimeError as err:
        reason = str(err).strip().splitlines()[-1] if str(err).strip() else "unreadable"
        raise SkylightError(
            f"Blender {bpy.app.version_string} cannot open {path} ({reason}); if it was saved by "
            "a newer Blender, open and save it there with File > Save As... in a version this "
            "Blender reads, or use a newer Blender"
        ) from None
