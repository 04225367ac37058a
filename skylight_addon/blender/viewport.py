"""The viewport's exposure under a calibrated sky: AgX with an exposure from the sky's level.

A calibrated sky holds L / K per texel (DESIGN.md), so a room under a clear sky has
scene-linear values of tens to thousands, which Blender's Standard view shows pure white.
:func:`apply_viewport_exposure` sets the scene's view transform to AgX and its exposure [EV,
stops] to ``auto + offset``: ``auto`` brings a typical interior surface to middle grey (0.18),
a surface of reflectance 0.5 at a daylight factor of 5 % of the sky's global horizontal
illuminance E_h [lx], whose scene-linear value is ``0.5 * 0.05 * E_h / (pi * K)``; ``offset``
is the Sky panel's "Viewport Exposure". For E_h = 100 klx, auto = -4.6 EV.

These are display settings only. The calibrated render sets Standard, exposure 0 and gamma 1
for its outputs (``render_setup``) and the Render operator puts the viewport's settings back
afterwards (:func:`apply_viewport_exposure` again); the EXR, HDR and CSV outputs are made from
the render's arrays and never pass a view transform.
"""

import math

from ..core.constants import K_LM_PER_W
from .world import world_metadata

#: Reflectance and daylight factor of the surface brought to middle grey, and middle grey.
REFERENCE_REFLECTANCE = 0.5
REFERENCE_DAYLIGHT_FACTOR = 0.05
MIDDLE_GREY = 0.18
#: The view transforms tried, first found first (AgX from Blender 4.0, Filmic before).
VIEW_TRANSFORMS = ("AgX", "Filmic")


def sky_horizontal_lux(world):
    """The global horizontal illuminance [lx] the world's record gives (an image sky's measured
    one), or None for a world without such a record."""
    metadata = world_metadata(world)
    imported = metadata.get("import", {})
    for value in (metadata.get("global_horizontal_lux"), imported.get("illuminance_lux"),
                  metadata.get("image_illuminance_lux"), metadata.get("diffuse_horizontal_lux")):
        if value is not None and float(value) > 0.0:
            return float(value)
    return None


def automatic_exposure_ev(horizontal_lux):
    """Exposure [EV] that brings the reference surface (module docstring) to middle grey under
    a sky of global horizontal illuminance ``horizontal_lux`` [lx]."""
    value = (REFERENCE_REFLECTANCE * REFERENCE_DAYLIGHT_FACTOR * float(horizontal_lux)
             / (math.pi * K_LM_PER_W))
    return math.log2(MIDDLE_GREY / value)


def _set_view_transform(view_settings):
    """The first of ``VIEW_TRANSFORMS`` this Blender's colour management has (a dynamic enum:
    tried, not listed)."""
    for name in VIEW_TRANSFORMS:
        try:
            view_settings.view_transform = name
            return name
        except TypeError:
            continue
    return None


def apply_viewport_exposure(scene):
    """Set ``scene``'s view transform and exposure for its sky (module docstring); returns the
    exposure [EV], or None where nothing was changed (no calibrated sky, or the automatic
    exposure off and no offset)."""
    settings = getattr(scene, "skylight_site", None)
    if settings is None:
        return None
    horizontal = sky_horizontal_lux(scene.world)
    if horizontal is None and not settings.viewport_exposure:
        return None
    auto = (automatic_exposure_ev(horizontal) if settings.viewport_auto_exposure
            and horizontal is not None else 0.0)
    _set_view_transform(scene.view_settings)
    scene.view_settings.exposure = auto + float(settings.viewport_exposure)
    return scene.view_settings.exposure


def on_exposure_setting(self, context):
    """Update callback of the Sky panel's viewport exposure settings."""
    if context is not None and context.scene is not None:
        apply_viewport_exposure(context.scene)
