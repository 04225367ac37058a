"""The "Generate sky" operator and the sky panels (World properties, 3D View "Daylight" tab)."""

import bpy

from .reporting import reports_errors
from .sidebar import DaylightPanel
from .site_props import (
    level_from_settings,
    site_from_settings,
    spec_from_settings,
    time_from_settings,
)
from .world import apply_world


def lighting_from_settings(settings):
    """``core.lighting.world_from_spec`` for a scene's ``skylight_site`` settings."""
    from ..core.lighting import world_from_spec

    return world_from_spec(
        spec_from_settings(settings),
        site_from_settings(settings),
        time_from_settings(settings),
        width=int(settings.texture_width),
        north_offset_deg=float(settings.north_offset_deg),
        **level_from_settings(settings),
    )


def sky_report(metadata):
    """One line with the sun's position and the sky's levels, from a WorldLighting's metadata."""
    return (
        f"{metadata.get('spec', 'sky')}: sun zenith {metadata['sun_zenith_deg']:.2f} deg, "
        f"azimuth {metadata['sun_azimuth_deg']:.2f} deg; "
        f"Dv {metadata['diffuse_horizontal_lux']:.0f} lx, "
        f"E_n {metadata['direct_normal_lux']:.0f} lx, "
        f"Lz {metadata['zenith_luminance_cd_m2']:.0f} cd/m2"
    )


class SKYLIGHT_OT_generate_sky(bpy.types.Operator):
    """Build the world texture and sun lamps of the scene's site, time and sky"""

    bl_idname = "skylight.generate_sky"
    bl_label = "Generate sky"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    @reports_errors
    def execute(self, context):
        lighting = lighting_from_settings(context.scene.skylight_site)
        apply_world(context.scene, lighting)
        self.report({"INFO"}, sky_report(lighting.metadata))
        return {"FINISHED"}


def draw_sky_settings(layout, settings):
    """The site, time and sky settings and the Generate button (shared by both panels)."""
    layout.use_property_split = True
    layout.use_property_decorate = False
    column = layout.column(align=True)
    column.prop(settings, "latitude")
    column.prop(settings, "longitude")
    column.prop(settings, "elevation")
    column.prop(settings, "north_offset_deg")
    column = layout.column(align=True)
    column.prop(settings, "year")
    column.prop(settings, "month")
    column.prop(settings, "day")
    column.prop(settings, "hour")
    column.prop(settings, "minute")
    column.prop(settings, "time_zone")
    row = column.row()
    row.enabled = not settings.time_zone.strip()
    row.prop(settings, "utc_offset_hours")
    column = layout.column(align=True)
    column.prop(settings, "sky_kind")
    column.prop(settings, "level_mode")
    row = column.row()
    row.enabled = settings.level_mode != "DEFAULT"
    row.prop(settings, "level_value", text="Dv (lx)" if settings.level_mode == "DV"
             else "Lz (cd/m2)" if settings.level_mode == "LZ" else "Level")
    if settings.sky_kind.startswith("CIE"):
        column.prop(settings, "given_sun")
        row = column.row()
        row.enabled = settings.given_sun
        row.prop(settings, "sun_normal_illuminance")
    column.prop(settings, "turbidity")
    column.prop(settings, "ground_reflectance")
    column.prop(settings, "texture_width")
    layout.operator(SKYLIGHT_OT_generate_sky.bl_idname, icon="LIGHT_SUN")


class SKYLIGHT_PT_sky_world(bpy.types.Panel):
    bl_label = "Skylight sky"
    bl_idname = "SKYLIGHT_PT_sky_world"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "world"

    def draw(self, context):
        draw_sky_settings(self.layout, context.scene.skylight_site)


class SKYLIGHT_PT_sky_view3d(DaylightPanel, bpy.types.Panel):
    bl_label = "Sky"
    bl_idname = "SKYLIGHT_PT_sky_view3d"

    def draw(self, context):
        draw_sky_settings(self.layout, context.scene.skylight_site)


classes = (SKYLIGHT_OT_generate_sky, SKYLIGHT_PT_sky_world, SKYLIGHT_PT_sky_view3d)
