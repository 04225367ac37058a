"""The sun-path overlay of the 3D View: the day's sun path for the scene's site with hour marks,
the current sun, the compass ring with its north arrow, and an image sky's extracted sources as
markers sized by their share of the illuminance.

Positions come from ``core.sun_path`` (skylight's own NREL SPA and the scene's north offset), so
the drawn sun is where ``Generate sky`` puts the Sun lamp; they follow the site, date and time
settings as they change. The overlay is off by default; turned on (Sky panel > Viewport
overlay), it adds two draw handlers to the 3D View (lines and points after the scene, labels in
pixels), which are removed again when it is turned off, so it costs nothing while off. The
geometry is recomputed only when a setting it depends on changes. Labels never overlap
(:func:`place_labels`: the compass first, then the sources, then every hour that fits), a
source's label starts beyond its marker, and all are drawn with a shadow to stay readable over
the sky.
"""

import math
from dataclasses import dataclass

import blf
import bpy
import gpu
from bpy.app.handlers import persistent
from bpy.props import BoolProperty, FloatProperty, PointerProperty
from bpy_extras.view3d_utils import location_3d_to_region_2d
from gpu_extras.batch import batch_for_shader
from mathutils import Vector

from ..core.errors import SkylightError
from ..core.sun_path import source_markers, sun_path
from .sidebar import DaylightSubPanel
from .site_settings import north_offset_deg, site_from_settings, time_from_settings
from .sky_ops import SKY_PANEL_IDNAME
from .view_handlers import add_view_handlers, redraw_views, remove_view_handlers
from .world import SUN_LUX_KEY, TAG, world_metadata

#: Colours (linear RGBA) of the overlay's parts.
PATH_COLOUR = (1.0, 0.62, 0.1, 0.9)
SUN_COLOUR = (1.0, 0.9, 0.2, 1.0)
COMPASS_COLOUR = (0.85, 0.85, 0.85, 0.6)
NORTH_COLOUR = (0.95, 0.25, 0.2, 1.0)
SOURCE_COLOUR = (0.2, 0.85, 1.0, 0.95)
#: The compass ring's ticks [degrees apart] and the radius when the scene is empty [m].
TICK_STEP_DEG = 15
EMPTY_SCENE_RADIUS_M = 10.0

_handles = []
_cache = {"key": None, "geometry": None}


@dataclass
class OverlayGeometry:
    """What is drawn, in world space: the sun path (``core.sun_path.SunPath``), the image sky's
    source markers, and the centre [m] and radius [m] of the dome it is drawn on."""

    path: object
    markers: list
    centre: Vector
    radius: float

    def point(self, direction):
        """The point of the dome toward a world direction."""
        return self.centre + Vector(tuple(direction)) * self.radius


def _scene_bounds(scene):
    """Centre (at floor height) and radius [m] that enclose the scene's visible meshes."""
    corners = [obj.matrix_world @ Vector(corner) for obj in scene.objects
               if obj.type == "MESH" and obj.visible_get() for corner in obj.bound_box]
    if not corners:
        return Vector((0.0, 0.0, 0.0)), EMPTY_SCENE_RADIUS_M
    lo = Vector(tuple(min(c[i] for c in corners) for i in range(3)))
    hi = Vector(tuple(max(c[i] for c in corners) for i in range(3)))
    centre = Vector(((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0, lo.z))
    return centre, max(1.0, 0.75 * (hi - lo).length)


def _sky_lamps(scene):
    """(name, world direction, normal illuminance [lx]) of the scene's skylight Sun lamps."""
    lamps = []
    for collection in scene.collection.children:
        if not collection.get(TAG):
            continue
        for obj in collection.objects:
            if obj.type == "LIGHT" and SUN_LUX_KEY in obj.data:
                toward = obj.matrix_world.to_3x3() @ Vector((0.0, 0.0, 1.0))
                lamps.append((obj.name, tuple(toward.normalized()), float(obj.data[SUN_LUX_KEY])))
    return lamps


def overlay_geometry(scene):
    """The overlay's geometry for ``scene`` (cached until a setting it depends on changes).

    Raises SkylightError where the site settings do not make a valid instant.
    """
    settings, overlay = scene.skylight_site, scene.skylight_overlay
    site, when = site_from_settings(settings), time_from_settings(settings)
    north = north_offset_deg(settings)
    metadata = world_metadata(scene.world)
    lamps = _sky_lamps(scene) if str(metadata.get("sky", "")).startswith("hdr:") else []
    centre, radius = _scene_bounds(scene)
    if overlay.radius > 0.0:
        radius = float(overlay.radius)
    key = (site, when, north, tuple(lamps), tuple(centre), radius,
           metadata.get("image_illuminance_lux"))
    if _cache["key"] != key:
        markers = source_markers(lamps, float(metadata.get("image_illuminance_lux") or 0.0))
        _cache["key"] = key
        _cache["geometry"] = OverlayGeometry(sun_path(site, when, north), markers, centre, radius)
    return _cache["geometry"]


def _segments(geometry):
    """Line segments (pairs of points) of the path, the ring, its ticks and the north arrow."""
    path = []
    for run in geometry.path.segments:
        points = [geometry.point(d) for d in run]
        path += [p for a, b in zip(points, points[1:]) for p in (a, b)]
    ring = []
    north = Vector(tuple(geometry.path.compass["N"]))
    for step in range(0, 360, 5):
        a = _horizontal(north, step, geometry)
        b = _horizontal(north, step + 5, geometry)
        ring += [a, b]
        if step % TICK_STEP_DEG == 0:
            ring += [a, geometry.centre + (a - geometry.centre) * 0.95]
    arrow = [geometry.centre, geometry.point(north) * 1.0 + north * 0.1 * geometry.radius]
    return path, ring, arrow


def _horizontal(north, azimuth_deg, geometry):
    """The ring's point at a compass azimuth [degrees clockwise from true north]."""
    a = math.radians(azimuth_deg)
    east = Vector((north.y, -north.x, 0.0))
    return geometry.point(north * math.cos(a) + east * math.sin(a))


def _draw_lines(shader, points, colour, width):
    if not points:
        return
    region = bpy.context.region
    shader.uniform_float("viewportSize", (region.width, region.height))
    shader.uniform_float("lineWidth", width)
    shader.uniform_float("color", colour)
    batch_for_shader(shader, "LINES", {"pos": [tuple(p) for p in points]}).draw(shader)


def _draw_points(points, colour, size):
    if not points:
        return
    try:  # round points (Blender 4.5+); square ones before
        shader = gpu.shader.from_builtin("POINT_UNIFORM_COLOR")
    except ValueError:
        shader = gpu.shader.from_builtin("UNIFORM_COLOR")
    gpu.state.point_size_set(size)
    shader.uniform_float("color", colour)
    batch_for_shader(shader, "POINTS", {"pos": [tuple(p) for p in points]}).draw(shader)


def _current_geometry(context):
    scene = context.scene
    if scene is None or not scene.skylight_overlay.show:
        return None
    try:
        return overlay_geometry(scene)
    except SkylightError:  # an invalid date: the Sky panel says so; nothing to draw
        return None


def _draw_view():
    geometry = _current_geometry(bpy.context)
    if geometry is None:
        return
    overlay = bpy.context.scene.skylight_overlay
    gpu.state.blend_set("ALPHA")
    gpu.state.depth_test_set("LESS_EQUAL")
    shader = gpu.shader.from_builtin("POLYLINE_UNIFORM_COLOR")
    path, ring, arrow = _segments(geometry)
    _draw_lines(shader, ring, COMPASS_COLOUR, 1.5)
    _draw_lines(shader, arrow, NORTH_COLOUR, 3.0)
    _draw_lines(shader, path, PATH_COLOUR, 2.5)
    if geometry.path.sun is not None:
        sun = geometry.point(geometry.path.sun)
        _draw_lines(shader, [geometry.centre, sun], SUN_COLOUR, 1.5)
        _draw_points([sun], SUN_COLOUR, 18.0)
    if overlay.show_hours:
        _draw_points([geometry.point(h.direction) for h in geometry.path.hours], PATH_COLOUR, 7.0)
    if overlay.show_sources:
        for marker in geometry.markers:
            _draw_points([geometry.point(marker.direction)], SOURCE_COLOUR,
                         source_marker_px(marker.share) * bpy.context.preferences.system.ui_scale)
    gpu.state.depth_test_set("NONE")
    gpu.state.point_size_set(1.0)
    gpu.state.blend_set("NONE")


def place_labels(labels, width_of, height_px, gap_px=2.0, obstacles=()):
    """The labels that can be drawn without overlapping, in order of priority.

    ``labels`` are (text, x, y, priority) with (x, y) the label's anchor [px]; ``width_of(text)``
    is its width [px] and ``height_px`` the text's height. A label goes at its anchor's right
    and above it, else at its left, else below; a label whose every place overlaps one already
    placed (or an obstacle: boxes (x0, y0, x1, y1) [px] of the sun's and the sources' markers)
    is left out. Returns (text, x, y) of the placed ones, their lower-left corners [px].
    """
    placed, boxes = [], [tuple(box) for box in obstacles]
    for text, x, y, _ in sorted(labels, key=lambda label: -label[3]):
        width = width_of(text)
        below = y - 6.0 - height_px
        for left, bottom in ((x + 6.0, y + 6.0), (x - 6.0 - width, y + 6.0), (x + 6.0, below),
                             (x - 6.0 - width, below)):
            box = (left - gap_px, bottom - gap_px, left + width + gap_px,
                   bottom + height_px + gap_px)
            if not any(box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3]
                       for b in boxes):
                boxes.append(box)
                placed.append((text, left, bottom))
                break
    return placed


def _draw_labels():
    geometry = _current_geometry(bpy.context)
    if geometry is None:
        return
    region, view = bpy.context.region, bpy.context.region_data
    overlay = bpy.context.scene.skylight_overlay
    font = 0
    ui = bpy.context.preferences.system.ui_scale
    size = 13.0 * ui
    blf.size(font, size)
    # (text, place, colour, priority, marker radius [px]): the compass first, then the sources,
    # then the hours (every one that fits).
    labels = [(name, geometry.point(d) + (geometry.point(d) - geometry.centre) * 0.06,
               NORTH_COLOUR if name == "N" else COMPASS_COLOUR, 3, 0.0)
              for name, d in geometry.path.compass.items()]
    if overlay.show_sources:
        labels += [(f"{100.0 * m.share:.1f} %", geometry.point(m.direction), SOURCE_COLOUR, 2,
                    0.5 * source_marker_px(m.share) * ui) for m in geometry.markers]
    if overlay.show_hours:
        labels += [(f"{h.hour}", geometry.point(h.direction), PATH_COLOUR, 1, 0.0)
                   for h in geometry.path.hours]
    obstacles = []
    markers = ([(geometry.point(geometry.path.sun), 9.0 * ui)] if geometry.path.sun is not None
               else [])
    if overlay.show_sources:
        markers += [(geometry.point(m.direction), 0.5 * source_marker_px(m.share) * ui)
                    for m in geometry.markers]
    for location, radius in markers:
        xy = location_3d_to_region_2d(region, view, location)
        if xy is not None:
            obstacles.append((xy.x - radius, xy.y - radius, xy.x + radius, xy.y + radius))
    anchors, colours = [], {}
    for text, location, colour, priority, radius in labels:
        xy = location_3d_to_region_2d(region, view, location)
        if xy is not None:
            # A source's label starts beyond its marker, so the marker never hides it.
            anchors.append((text, xy.x + radius, xy.y + radius, priority))
            colours[text] = colour
    blf.enable(font, blf.SHADOW)
    blf.shadow(font, 3, 0.0, 0.0, 0.0, 0.9)
    blf.shadow_offset(font, 1, -1)
    for text, x, y in place_labels(anchors, lambda t: blf.dimensions(font, t)[0], size,
                                   obstacles=obstacles):
        blf.color(font, *colours[text])
        blf.position(font, x, y, 0.0)
        blf.draw(font, text)
    blf.disable(font, blf.SHADOW)


def source_marker_px(share):
    """The diameter [px at UI scale 1] of a source's marker for its share of the illuminance."""
    return 6.0 + 40.0 * math.sqrt(max(0.0, share))


def _add_handlers():
    add_view_handlers(_handles, _draw_view, _draw_labels)


def _remove_handlers():
    remove_view_handlers(_handles)


def sync_handlers(scene):
    """Draw handlers present exactly while ``scene`` shows the overlay."""
    if scene is not None and scene.skylight_overlay.show and not bpy.app.background:
        _add_handlers()
    else:
        _remove_handlers()
    redraw_views()


def _on_show(self, context):
    sync_handlers(context.scene)


def _on_change(self, context):
    redraw_views()


class SKYLIGHT_PT_sun_path(DaylightSubPanel, bpy.types.Panel):
    bl_label = "Sun Path Overlay"
    bl_idname = "SKYLIGHT_PT_sun_path"
    bl_parent_id = SKY_PANEL_IDNAME
    bl_order = 5

    def draw_header(self, context):
        self.layout.prop(context.scene.skylight_overlay, "show", text="")

    def draw(self, context):
        overlay = context.scene.skylight_overlay
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        layout.active = overlay.show
        column = layout.column(heading="Show")
        column.prop(overlay, "show_hours")
        column.prop(overlay, "show_sources")
        layout.prop(overlay, "radius")


class SkylightOverlaySettings(bpy.types.PropertyGroup):
    """``Scene.skylight_overlay``: what the 3D View's sun-path overlay shows."""

    show: BoolProperty(
        name="Sun Path Overlay",
        description="Draw the day's sun path, the sun, the compass and the sky's sources in the "
        "3D View, from skylight's solar position for the site, date and time",
        default=False, update=_on_show)
    show_hours: BoolProperty(
        name="Hour Marks", description="Mark the sun at each whole local hour",
        default=True, update=_on_change)
    show_sources: BoolProperty(
        name="Sky Sources",
        description="Mark an image sky's extracted sources, sized by their share of the "
        "picture's horizontal illuminance",
        default=True, update=_on_change)
    radius: FloatProperty(
        name="Radius",
        description="Radius of the drawn sky dome; 0 fits it around the scene's objects",
        default=0.0, min=0.0, soft_max=1000.0, subtype="DISTANCE", unit="LENGTH",
        update=_on_change)


@persistent
def _on_load(_dummy):
    sync_handlers(bpy.context.scene)


classes = (SkylightOverlaySettings, SKYLIGHT_PT_sun_path)


def register_extra():
    bpy.types.Scene.skylight_overlay = PointerProperty(type=SkylightOverlaySettings)
    bpy.app.handlers.load_post.append(_on_load)


def unregister_extra():
    _remove_handlers()
    if _on_load in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_on_load)
    del bpy.types.Scene.skylight_overlay
