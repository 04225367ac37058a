"""The 3D View sidebar tab the skylight panels sit in ("Daylight", DESIGN.md), and its order.

The tab follows the work: where and when, the sky (generated, a weather hour, or an imported
picture), the sensors, the render and its results, then the longer jobs (annual, glare), the
check of the model's materials, then the capture chain in the order it is done (meter, capture,
HDR assembly, which ends with the import). ``PANEL_ORDER`` lists the top-level panels in that order; a panel takes its place with
``bl_order = order_of(bl_idname)``, and a new panel is placed by adding its idname to the list.
Sub-panels derive from :class:`DaylightSubPanel` (closed by default, ordered by their own
``bl_order`` within their parent).
"""

#: The Daylight tab's top-level panels, in the order of the work.
PANEL_ORDER = (
    "SKYLIGHT_PT_site",
    "SKYLIGHT_PT_view3d_sky",
    "SKYLIGHT_PT_ibl",
    "SKYLIGHT_PT_sensors",
    "SKYLIGHT_PT_render",
    "SKYLIGHT_PT_results",
    "SKYLIGHT_PT_annual",
    "SKYLIGHT_PT_glare",
    "SKYLIGHT_PT_materials_check",
    "SKYLIGHT_PT_meter",
    "SKYLIGHT_PT_capture",
    "SKYLIGHT_PT_hdr",
)


def order_of(idname):
    """``bl_order`` of a top-level panel: its place in ``PANEL_ORDER`` (after them all when it
    is not listed)."""
    return PANEL_ORDER.index(idname) if idname in PANEL_ORDER else len(PANEL_ORDER)


class DaylightPanel:
    """Mix-in (before ``bpy.types.Panel``) that puts a panel in the 3D View sidebar's "Daylight"
    tab."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Daylight"


class DaylightSubPanel(DaylightPanel):
    """Mix-in for a sub-panel of a Daylight panel: closed by default; a subclass sets
    ``bl_parent_id`` (and ``bl_order`` for its place among its siblings)."""

    bl_options = {"DEFAULT_CLOSED"}


def split(layout):
    """``layout`` with Blender's property split and no decorators (the HIG's form layout)."""
    layout.use_property_split = True
    layout.use_property_decorate = False
    return layout


def region_width(context, default=300):
    """The drawing region's width [px] (``default`` outside a region, as in tests)."""
    return context.region.width if context.region is not None else default
