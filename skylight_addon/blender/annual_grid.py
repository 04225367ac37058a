"""An annual metric on a sensor grid in Blender: a value per face and its false colour.

:func:`show_metric` is what a panel calls once an annual job's metrics.csv or annual.npz is
read: it writes the metric's values into the face attribute ``skylight_<name>`` and their colour
on the heat maps' scale (``core.outputs``' false colour, the same as ``da.png`` and the others)
into the colour attribute ``skylight_<name>_colour`` (on the face corners, which Blender's
viewport colours by; linear, as colour attributes are), made the grid's active colour, so
that the viewport's Solid shading coloured by Attribute (Blender's "VERTEX" colour type) shows
the metric over the plan.

**Show Annual Metric** (Annual > Show from metrics.csv) reads an annual job's ``metrics.csv``,
finds each of the scene's sensor grids among its sensors by position (a face centre within 1 mm of a sensor, so
the grid's order need not be the job's), and shows the chosen metric on them, also as the
viewport's results (``results``).
"""

import json
from pathlib import Path

import bpy
import numpy as np
from bpy.props import EnumProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from ..core.errors import SkylightError
from ..core.pictures.draw import Scale, scale_colours
from .results import set_grid_result
from .sensor_grids import sensor_grids, sensor_points

#: The per-sensor metrics the panel shows: name -> (label, scale factor, value range or None).
METRICS = {"da": ("Daylight Autonomy", 100.0, (0.0, 100.0)),
           "cda": ("Continuous DA", 100.0, (0.0, 100.0)),
           "udi_useful": ("UDI 100-3000 lx", 100.0, (0.0, 100.0)),
           "udi_exceeded": ("UDI above 3000 lx", 100.0, (0.0, 100.0)),
           "direct_sun_hours": ("Direct Sun Hours", 1.0, None)}
#: How close a grid's face centre and a job's sensor must be to be the same sensor [m].
MATCH_M = 1e-3


def show_metric(obj, name, values, value_range):
    """Store a per-sensor metric on sensor grid ``obj`` (module docstring).

    Parameters
    ----------
    obj : bpy.types.Object
        A sensor grid (one face per sensor, in the order of the annual job's outputs).
    name : str
        The metric (``da``, ``direct_sun_hours`` ...).
    values : array (faces,)
        Its values (fractions, or hours).
    value_range : (float, float)
        The colour scale's ends, in the values' unit.

    Returns
    -------
    (str, str)
        The names of the value and colour attributes.
    """
    mesh = obj.data
    values = np.asarray(values, dtype=np.float64).ravel()
    if values.size != len(mesh.polygons):
        raise SkylightError(f"{obj.name!r} has {len(mesh.polygons)} sensors and the metric "
                            f"{values.size} values; read the metrics of this grid's job")
    value_name, colour_name = f"skylight_{name}", f"skylight_{name}_colour"
    for key, kind, domain in ((value_name, "FLOAT", "FACE"),
                              (colour_name, "FLOAT_COLOR", "CORNER")):
        if key in mesh.attributes:
            mesh.attributes.remove(mesh.attributes[key])
        mesh.attributes.new(key, kind, domain)
    mesh.attributes[value_name].data.foreach_set("value", values.astype(np.float32))
    encoded = scale_colours(Scale(*value_range, log=False).position(values)) / 255.0
    linear = np.where(encoded <= 0.04045, encoded / 12.92,
                      ((encoded + 0.055) / 1.055) ** 2.4)  # the sRGB decoding, IEC 61966-2-1
    face_of_corner = np.repeat(np.arange(values.size),
                               [len(p.loop_indices) for p in mesh.polygons])
    rgba = np.concatenate([linear, np.ones((values.size, 1))], axis=1)[face_of_corner]
    mesh.attributes[colour_name].data.foreach_set("color", rgba.astype(np.float32).ravel())
    mesh.color_attributes.active_color = mesh.color_attributes[colour_name]
    mesh.update()
    return value_name, colour_name


def read_metrics(path):
    """(points (n, 3) [m], {metric: values (n,)}) of an annual job's metrics.csv."""
    path = Path(path)
    try:
        names = path.read_text(encoding="utf-8").splitlines()[0].split(",")
        table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2,  # empty: unknown
                           converters=lambda cell: float(cell) if cell.strip() else np.nan)
    except (OSError, UnicodeDecodeError, ValueError, IndexError) as err:
        raise SkylightError(f"{path} is not an annual job's metrics.csv ({err}); pick the "
                            "metrics.csv that skylight annual wrote") from None
    if names[:3] != ["x", "y", "z"] or table.shape[1] != len(names):
        raise SkylightError(f"{path} does not have the columns of an annual job's metrics.csv")
    return table[:, :3], {name: table[:, i] for i, name in enumerate(names) if i >= 6}


def match_sensors(grid_points, job_points):
    """Index of each grid sensor among the job's sensors (the nearest within ``MATCH_M``), or
    None when any grid sensor has none."""
    gaps = np.linalg.norm(grid_points[:, None, :] - job_points[None, :, :], axis=-1)
    nearest = np.argmin(gaps, axis=1)
    if not np.all(gaps[np.arange(len(nearest)), nearest] <= MATCH_M):
        return None
    return nearest


class SKYLIGHT_OT_show_annual_metric(bpy.types.Operator, ImportHelper):
    """Show an annual metric of skylight annual's metrics.csv on the scene's sensor grids"""

    bl_idname = "skylight.show_annual_metric"
    bl_label = "Show Annual Metric"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".csv"
    filter_glob: StringProperty(default="metrics.csv", options={"HIDDEN"})
    metric: EnumProperty(name="Metric", items=[(k, v[0], "") for k, v in METRICS.items()],
                         default="da")

    def execute(self, context):
        try:
            job_points, metrics = read_metrics(self.filepath)
            if self.metric not in metrics:
                raise SkylightError(f"{self.filepath} has no {self.metric} column")
            label, factor, value_range = METRICS[self.metric]
            values = factor * metrics[self.metric]
            value_range = value_range or (0.0, max(float(values.max()), 1.0))
            shown = []
            for grid in sensor_grids(context.scene):
                index = match_sensors(sensor_points(grid)[0], job_points)
                if index is not None:
                    show_metric(grid, self.metric, values[index], value_range)
                    set_grid_result(grid, label, "h" if self.metric == "direct_sun_hours"
                                    else "%", values[index], source=self.filepath,
                                    value_range=value_range, log=False)
                    shown.append(grid.name)
            if not shown:
                raise SkylightError("none of the scene's sensor grids is among the job's "
                                    "sensors; open the .blend the job ran on")
        except SkylightError as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        for area in context.screen.areas if context.screen is not None else ():
            if area.type == "VIEW_3D":
                area.spaces.active.shading.color_type = "VERTEX"  # the active colour attribute
        state = context.window_manager.skylight_render_state
        state.annual_metric = f"{label} on {', '.join(shown)}"
        summary = Path(self.filepath).with_name("metrics.json")
        if summary.is_file():
            grid = json.loads(summary.read_text(encoding="utf-8")).get("grid", {})
            state.annual_summary = (f"sDA {grid.get('sda_percent', float('nan')):.0f} %, "
                                    f"ASE {grid.get('ase_percent', float('nan')):.0f} %")
        self.report({"INFO"}, f"{label} shown on {', '.join(shown)}")
        return {"FINISHED"}


classes = (SKYLIGHT_OT_show_annual_metric,)
