"""The 3D View sidebar tab the skylight panels sit in ("Daylight", DESIGN.md)."""


class DaylightPanel:
    """Mix-in (before ``bpy.types.Panel``) that puts a panel in the 3D View sidebar's "Daylight"
    tab."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Daylight"
