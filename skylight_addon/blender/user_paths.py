"""Where outputs go when a setting is relative to a .blend that has not been saved yet.

Blender resolves ``//`` against the open file's folder. For an unsaved file that would be the
process's working folder; skylight uses its own user folder instead
(``bpy.utils.extension_path_user``), as extensions must, or the working folder where skylight
is not installed as an extension (the bpy module in tests and scripts).
"""

import os
from pathlib import Path

import bpy

#: skylight's own package (``bl_ext.REPO.skylight`` when installed as an extension).
PACKAGE = __package__.rpartition(".")[0]


def user_folder():
    """skylight's folder for user files [path], created if missing."""
    try:
        return Path(bpy.utils.extension_path_user(PACKAGE, path="outputs", create=True))
    except ValueError:  # not running as an extension
        return Path(os.getcwd())


def absolute_path(setting):
    """An absolute path for a path setting; ``//`` is the .blend's folder, or skylight's user
    folder while the file is unsaved. An empty setting stays empty."""
    if not setting:
        return setting
    if setting.startswith("//") and not bpy.data.filepath:
        return str(user_folder() / setting[2:])
    return bpy.path.abspath(setting)
