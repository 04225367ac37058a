"""skylight: image-based and CIE skies for calibrated daylighting in Blender.

Only register() and unregister() live here; bpy is imported when Blender calls them, so the
package's core/, devices/ and cli/ import without Blender.
"""

from . import blender


def register():
    blender.register()


def unregister():
    blender.unregister()
