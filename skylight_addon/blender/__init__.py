"""The bpy glue: properties, operators, panels and the world, lamp and render builders.

Each module listed in ``MODULES`` has a ``classes`` tuple (registered in order, unregistered in
reverse) and may have ``register_extra()`` / ``unregister_extra()`` for what is not a class
(properties attached to ID types, handlers). Nothing outside this package imports it.
"""

import importlib

import bpy

#: Modules of this package that register something, in registration order.
MODULES = ("site_props", "sky_ops", "overlay", "results", "sensors", "eye_camera", "render_ops",
           "results_panel", "match_ops", "annual_grid", "annual_ops", "glare_ops", "passes",
           "ibl_ops", "hdr_ops", "capture_ui", "fit_sky_ops", "materials", "materials_check",
           "radiance_import")


def _modules():
    return [importlib.import_module(f".{name}", __name__) for name in MODULES]


def register_modules(modules):
    """Register each module's ``classes`` in order, then its ``register_extra()``."""
    for module in modules:
        for cls in getattr(module, "classes", ()):
            bpy.utils.register_class(cls)
        if hasattr(module, "register_extra"):
            module.register_extra()


def unregister_modules(modules):
    """Undo :func:`register_modules` for the same modules, in reverse."""
    for module in reversed(modules):
        if hasattr(module, "unregister_extra"):
            module.unregister_extra()
        for cls in reversed(getattr(module, "classes", ())):
            bpy.utils.unregister_class(cls)


def register():
    register_modules(_modules())


def unregister():
    unregister_modules(_modules())
