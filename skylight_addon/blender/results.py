"""Results in the scene: each sensor grid coloured by its values, a legend, the glare class.

After a render (the Render operator) each sensor grid holds its illuminance [lx] and standard
errors [lx] from the render's ``illuminance.csv``; after an annual job it holds a metric (DA,
UDI in %, direct sun hours). The record is a JSON custom property of the grid object
(``RESULT_KEY``), saved with the .blend. :func:`grid_result` reads it back with its scale: the
heat map's own (``core.pictures.heatmap.heatmap_scale``: log where the values span more than a
factor of 10, the range rounded outward), so the viewport's colours are those of
``illuminance.png``.

Two 3D View draw handlers show them while ``Scene.skylight_results.show`` is on: the grids'
faces in their colours drawn after the scene without the depth test (so they show through a
closed room's walls and ceiling), and in pixels a legend (the quantity, its unit, the scale's
ticks, the grid's name and statistics, the active sensor's value and standard error) and the
eye camera's glare class at the camera. The Results panel repeats the figures and opens the
render's images in an Image Editor.
"""

import json
import math
from pathlib import Path

import blf
import bpy
import gpu
import numpy as np
from bpy.props import BoolProperty, PointerProperty
from bpy_extras.view3d_utils import location_3d_to_region_2d
from gpu_extras.batch import batch_for_shader

from ..core.errors import SkylightError
from ..core.glare.indices import dgp_class
from ..core.pictures.draw import format_value, scale_colours
from ..core.pictures.heatmap import heatmap_scale
from .view_handlers import add_view_handlers, redraw_views, remove_view_handlers

#: The grid object's custom property holding its result (JSON).
RESULT_KEY = "skylight_result"
#: The scene's custom property holding the last glare evaluation (JSON).
GLARE_KEY = "skylight_glare_result"
#: Opacity of the grids' colours over the scene.
GRID_ALPHA = 0.85
#: Legend geometry [px at UI scale 1].
LEGEND_BAR_W, LEGEND_BAR_H, LEGEND_MARGIN = 14.0, 170.0, 18.0

_handles = []
_batches = {}
#: The sensor under the mouse while Probe Sensors runs: {"grid": name, "index": face}.
HOVER = {}
#: How near the mouse a sensor's centre must be to be under it [px at UI scale 1].
HOVER_PX = 24.0


def set_grid_result(grid, quantity, unit, values, errors=None, source="", value_range=None,
                    log=None, note=""):
    """Store a result on sensor grid ``grid``: ``values`` per face (in ``unit``), optional
    standard errors (same unit), where it came from, the scale's range and kind (the heat
    map's own when None), and a line for the legend (an annual job's verdict)."""
    values = np.asarray(values, dtype=np.float64).ravel()
    if values.size != len(grid.data.polygons):
        raise SkylightError(f"{grid.name!r} has {len(grid.data.polygons)} sensors and the "
                            f"result {values.size} values; render the grid again")
    record = {"quantity": quantity, "unit": unit, "source": str(source),
              "values": [float(v) if np.isfinite(v) else None for v in values],
              "errors": None if errors is None else
              [float(e) if np.isfinite(e) else None for e in np.asarray(errors, float).ravel()],
              "range": None if value_range is None else [float(v) for v in value_range],
              "log": log, "note": note}
    grid[RESULT_KEY] = json.dumps(record)
    _batches.pop(grid.name, None)
    redraw_views()


class GridResult:
    """A grid's stored result: values, errors, scale and its statistics."""

    def __init__(self, grid, record):
        self.grid = grid
        self.quantity, self.unit = record["quantity"], record["unit"]
        self.source = record.get("source", "")
        self.note = record.get("note", "")
        self.values = np.array([np.nan if v is None else v for v in record["values"]], float)
        errors = record.get("errors")
        self.errors = None if errors is None else np.array(
            [np.nan if e is None else e for e in errors], float)
        self.scale = heatmap_scale(self.values, record.get("log"), record.get("range"))

    def colours(self):
        """sRGB colours [0..1] (faces, 3) on the heat map's scale."""
        return scale_colours(self.scale.position(self.values)) / 255.0

    def relative_errors(self):
        if self.errors is None:
            return None
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.values > 0, self.errors / self.values, np.nan)

    def statistics(self):
        """Mean, minimum, maximum (the values' unit), uniformity min/mean [1] and the largest
        relative standard error [1] (None where unknown)."""
        known = self.values[np.isfinite(self.values)]
        if known.size == 0:
            return None
        mean = float(known.mean())
        relative = self.relative_errors()
        largest = (float(np.nanmax(relative)) if relative is not None
                   and np.isfinite(relative).any() else None)
        return {"mean": mean, "min": float(known.min()), "max": float(known.max()),
                "uniformity": float(known.min() / mean) if mean > 0 else None,
                "largest_relative_error": largest}

    def sensor_line(self, index):
        """The value (and standard error) of sensor ``index`` (0-based) in one line."""
        value = self.values[index]
        text = f"Sensor {index + 1}: {format_value(value)} {self.unit}"
        if self.errors is not None and np.isfinite(self.errors[index]) and value > 0:
            text += (f" \u00b1 {format_value(self.errors[index])} "
                     f"({100.0 * self.errors[index] / value:.1f} %)")
        return text


def grid_result(grid):
    """The result stored on ``grid`` (a GridResult), or None."""
    text = grid.get(RESULT_KEY) if grid is not None else None
    if not text:
        return None
    try:
        return GridResult(grid, json.loads(text))
    except (ValueError, KeyError, TypeError):  # a record of another version: nothing shown
        return None


def stats_line(result):
    """A grid's statistics in one line: mean, range, uniformity, largest relative error."""
    figures = result.statistics()
    if figures is None:
        return "no values"
    unit = result.unit
    text = (f"mean {format_value(figures['mean'])} {unit}, {format_value(figures['min'])}"
            f"\u2013{format_value(figures['max'])} {unit}")
    if figures["uniformity"] is not None and unit == "lx":
        text += f", U0 {figures['uniformity']:.2f}"
    if figures["largest_relative_error"] is not None:
        text += f", error \u2264 {100.0 * figures['largest_relative_error']:.1f} %"
    return text


def sensor_under(region, view, grids, xy, reach_px):
    """(grid, face index) of the sensor whose centre is drawn nearest the region pixel ``xy``
    within ``reach_px``, or None."""
    best, best_gap = None, float(reach_px)
    for grid in grids:
        for polygon in grid.data.polygons:
            at = location_3d_to_region_2d(region, view, grid.matrix_world @ polygon.center)
            if at is not None:
                gap = math.hypot(at.x - xy[0], at.y - xy[1])
                if gap < best_gap:
                    best, best_gap = (grid, polygon.index), gap
    return best


def active_sensor(context):
    """(grid result, face index) of the sensor under the mouse (Probe Sensors), else of the
    active grid's active face, or None."""
    hovered = context.scene.objects.get(HOVER.get("grid", "")) if context.scene else None
    if hovered is not None:
        result = grid_result(hovered)
        if result is not None and 0 <= HOVER["index"] < len(result.values):
            return result, HOVER["index"]
    obj = context.active_object
    if obj is None or obj.type != "MESH":
        return None
    result = grid_result(obj)
    index = obj.data.polygons.active
    if result is None or not 0 <= index < len(result.values):
        return None
    return result, index


def show_render_results(scene, out_dir, summary):
    """Store a render's sensor readings (``illuminance.csv`` in ``out_dir``) on the scene's
    grids, in the order of the summary's ``illuminance.grids`` (each grid's figures by its name);
    returns the grids' names."""
    path = Path(out_dir) / "illuminance.csv"
    if not path.is_file():
        return []
    table = np.genfromtxt(path, delimiter=",", names=True)
    lux, stderr = np.atleast_1d(table["lux"]), np.atleast_1d(table["lux_stderr"])
    shown, start = [], 0
    for name, figures in summary.get("illuminance", {}).get("grids", {}).items():
        count = int(figures.get("sensors", 0))
        grid = scene.objects.get(name)
        if grid is not None and grid.type == "MESH" and len(grid.data.polygons) == count:
            set_grid_result(grid, "Illuminance", "lx", lux[start:start + count],
                            stderr[start:start + count], source=str(out_dir))
            shown.append(grid.name)
        start += count
    return shown


def set_glare(scene, camera_name, glare, out_dir):
    """Keep the eye camera's glare figures (DGP, its class) for the viewport and the panel."""
    record = {k: v for k, v in glare.items() if not isinstance(v, (list, dict))}
    record.update(camera=camera_name, dgp_class=dgp_class(glare["dgp"]), source=str(out_dir))
    scene[GLARE_KEY] = json.dumps(record)
    redraw_views()


def glare_record(scene):
    text = scene.get(GLARE_KEY) if scene is not None else None
    return json.loads(text) if text else {}


# --- drawing -------------------------------------------------------------------------------------
def _grid_batch(grid, result):
    """The grid's triangles in world space with their faces' colours, cached per grid."""
    key = (tuple(tuple(row) for row in grid.matrix_world), grid.get(RESULT_KEY))
    cached = _batches.get(grid.name)
    if cached is not None and cached[0] == key:
        return cached[1]
    mesh = grid.data
    mesh.calc_loop_triangles()
    count = len(mesh.loop_triangles)
    corners = np.empty(count * 3, dtype=np.int32)
    faces = np.empty(count, dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", corners)
    mesh.loop_triangles.foreach_get("polygon_index", faces)
    local = np.empty(len(mesh.vertices) * 3, dtype=np.float64)
    mesh.vertices.foreach_get("co", local)
    matrix = np.array(grid.matrix_world, dtype=np.float64)
    points = local.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3]
    colours = np.concatenate([result.colours(), np.full((len(result.values), 1), GRID_ALPHA)],
                             axis=1)
    shader = gpu.shader.from_builtin("FLAT_COLOR")
    batch = batch_for_shader(shader, "TRIS", {
        "pos": points[corners].astype(np.float32).tolist(),
        "color": np.repeat(colours[faces], 3, axis=0).astype(np.float32).tolist()})
    _batches[grid.name] = (key, (shader, batch))
    return shader, batch


def _shown_grids(scene):
    return [(g, r) for g in scene.objects if g.type == "MESH" and RESULT_KEY in g
            and g.visible_get() for r in (grid_result(g),) if r is not None]


def _draw_grids():
    scene = bpy.context.scene
    if scene is None or not scene.skylight_results.show:
        return
    shown = _shown_grids(scene)
    if not shown:
        return
    gpu.state.blend_set("ALPHA")
    gpu.state.depth_test_set("NONE")
    for grid, result in shown:
        shader, batch = _grid_batch(grid, result)
        batch.draw(shader)
    gpu.state.blend_set("NONE")


def _rect(x0, y0, x1, y1, colour):
    shader = gpu.shader.from_builtin("UNIFORM_COLOR")
    batch = batch_for_shader(shader, "TRIS", {"pos": [(x0, y0), (x1, y0), (x1, y1),
                                                      (x0, y0), (x1, y1), (x0, y1)]})
    shader.uniform_float("color", colour)
    batch.draw(shader)


def legend_ticks(scale):
    """Scale positions [0..1] and labels of the legend's ticks: 1-2-5 steps on a log scale,
    six even steps on a linear one."""
    if scale.log:
        decades = range(int(math.floor(math.log10(scale.low))),
                        int(math.ceil(math.log10(scale.high))) + 1)
        values = [m * 10.0 ** d for d in decades for m in (1, 2, 5)
                  if scale.low * (1 - 1e-9) <= m * 10.0 ** d <= scale.high * (1 + 1e-9)]
        return [(float(scale.position(v)), format_value(v)) for v in values]
    return [(t, format_value(float(scale.value(t)))) for t in np.linspace(0.0, 1.0, 6)]


def _legend_grid(context, shown):
    """The grid the legend describes: the active object if it is a shown grid, else the first."""
    active = context.active_object
    return next(((g, r) for g, r in shown if g == active), shown[0])


def _draw_legend():
    context = bpy.context
    scene = context.scene
    if scene is None or not scene.skylight_results.show:
        return
    shown = _shown_grids(scene)
    glare = glare_record(scene)
    if not shown and not glare:
        return
    ui = context.preferences.system.ui_scale
    font = 0
    gpu.state.blend_set("ALPHA")
    if shown:
        grid, result = _legend_grid(context, shown)
        lines = [f"{result.quantity} [{result.unit}]", grid.name, stats_line(result)]
        if result.note:
            lines.append(result.note)
        sensor = active_sensor(context)
        if sensor is not None:
            lines.append(sensor[0].sensor_line(sensor[1]))
        blf.size(font, 12.0 * ui)
        x0, y0 = LEGEND_MARGIN * ui, LEGEND_MARGIN * ui + 24.0 * ui
        bar_w, bar_h = LEGEND_BAR_W * ui, LEGEND_BAR_H * ui
        text_h = 16.0 * ui
        width = max(max(blf.dimensions(font, t)[0] for t in lines), bar_w + 60.0 * ui) + 16 * ui
        _rect(x0 - 8 * ui, y0 - 8 * ui, x0 + width, y0 + bar_h + (len(lines) + 1.2) * text_h,
              (0.0, 0.0, 0.0, 0.55))
        steps = 64
        for k in range(steps):
            colour = scale_colours(np.array([(k + 0.5) / steps]))[0] / 255.0
            _rect(x0, y0 + bar_h * k / steps, x0 + bar_w, y0 + bar_h * (k + 1) / steps,
                  (*colour, 1.0))
        blf.color(font, 1.0, 1.0, 1.0, 1.0)
        for t, label in legend_ticks(result.scale):
            y = y0 + t * bar_h
            _rect(x0 + bar_w, y - 0.5 * ui, x0 + bar_w + 5 * ui, y + 0.5 * ui, (1, 1, 1, 1))
            blf.position(font, x0 + bar_w + 8 * ui, y - 4 * ui, 0.0)
            blf.draw(font, label)
        for number, text in enumerate(reversed(lines)):
            blf.position(font, x0, y0 + bar_h + (number + 1.2) * text_h, 0.0)
            blf.draw(font, text)
    if glare:
        _draw_glare_label(context, glare, font, ui)
    _draw_hover_mark(context, ui)
    gpu.state.blend_set("NONE")


def _draw_hover_mark(context, ui):
    """A ring around the sensor under the mouse."""
    grid = context.scene.objects.get(HOVER.get("grid", ""))
    if grid is None or HOVER["index"] >= len(grid.data.polygons):
        return
    at = location_3d_to_region_2d(context.region, context.region_data,
                                  grid.matrix_world @ grid.data.polygons[HOVER["index"]].center)
    if at is None:
        return
    radius = 9.0 * ui
    ring = [(at.x + radius * math.cos(a), at.y + radius * math.sin(a))
            for a in np.linspace(0.0, 2.0 * math.pi, 25)]
    shader = gpu.shader.from_builtin("POLYLINE_UNIFORM_COLOR")
    shader.uniform_float("viewportSize", (context.region.width, context.region.height))
    shader.uniform_float("lineWidth", 2.0 * ui)
    shader.uniform_float("color", (1.0, 1.0, 1.0, 1.0))
    batch_for_shader(shader, "LINE_STRIP", {"pos": ring}).draw(shader)


def _draw_glare_label(context, glare, font, ui):
    """The DGP and its class at the eye camera's place in the view."""
    camera = context.scene.objects.get(glare.get("camera", ""))
    if camera is None:
        return
    xy = location_3d_to_region_2d(context.region, context.region_data,
                                  camera.matrix_world.translation)
    if xy is None:
        return
    text = f"DGP {glare['dgp']:.2f}: {glare['dgp_class']}"
    blf.size(font, 13.0 * ui)
    w, h = blf.dimensions(font, text)
    _rect(xy.x + 8 * ui, xy.y - 4 * ui, xy.x + 16 * ui + w, xy.y + h + 4 * ui,
          (0.0, 0.0, 0.0, 0.6))
    blf.color(font, 1.0, 0.85, 0.3, 1.0)
    blf.position(font, xy.x + 12 * ui, xy.y, 0.0)
    blf.draw(font, text)


def _on_show(self, context):
    redraw_views()


class SkylightResultsSettings(bpy.types.PropertyGroup):
    """``Scene.skylight_results``: whether the viewport shows the results."""

    show: BoolProperty(name="Show in Viewport", default=True, update=_on_show,
                       description="Colour the sensor grids by their results over the scene "
                       "(through walls) with a legend, and show the eye camera's glare class")


classes = (SkylightResultsSettings,)


def register_extra():
    bpy.types.Scene.skylight_results = PointerProperty(type=SkylightResultsSettings)
    if not bpy.app.background:
        add_view_handlers(_handles, _draw_grids, _draw_legend)


def unregister_extra():
    remove_view_handlers(_handles)
    _batches.clear()
    del bpy.types.Scene.skylight_results

