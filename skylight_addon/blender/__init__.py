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


#: How many registered modules list each class two modules share (``blender.lens``'s group).
_USERS = {}


def register_modules(modules):
    """Register each module's ``classes`` in order, then its ``register_extra()``; a class
    another registered module lists already (a shared property group) is registered once."""
    for module in modules:
        for cls in getattr(module, "classes", ()):
            if _USERS.get(cls, 0) == 0:
                bpy.utils.register_class(cls)
            _USERS[cls] = _USERS.get(cls, 0) + 1
        if hasattr(module, "register_extra"):
            module.register_extra()


def unregister_modules(modules):
    """Undo :func:`register_modules` for the same modules, in reverse (a shared class when
    its last module goes)."""
    for module in reversed(modules):
        if hasattr(module, "unregister_extra"):
            module.unregister_extra()
        for cls in reversed(getattr(module, "classes", ())):
            _USERS[cls] = _USERS.get(cls, 1) - 1
            if _USERS[cls] == 0:
                bpy.utils.unregister_class(cls)


def register():
    register_modules(_modules())


def unregister():
    unregister_modules(_modules())
