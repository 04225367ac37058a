"""skylight: image-based and CIE skies for calibrated daylighting in Blender.

Only register() and unregister() live here; bpy is imported when Blender calls them, so the
package's core/, devices/ and cli/ import without Blender.
"""


def register():
    from . import blender  # needs bpy: importing the package (core, cli) must not

    blender.register()


def unregister():
    from . import blender  # needs bpy: importing the package (core, cli) must not

    blender.unregister()
