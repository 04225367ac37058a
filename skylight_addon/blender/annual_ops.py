"""The Annual panel: a year of daylight at the scene's sensor grids, from the UI.

**Run Annual** runs the job of ``skylight annual`` (``annual_job.annual_steps``) on the open
scene with the Sky panel's weather file: the scene is read here (its sensor grids, materials and
north offset) and saved as a copy that travels with the job; the daylight coefficients are baked
on Dask (by default a local cluster of worker processes on this machine, or the cluster at the
panel's scheduler address), then the year's illuminance, the metrics and the heat maps are
written into the panel's folder. The job runs in a worker thread (``jobs.Worker``): the panel and
the status bar show its progress, Esc cancels it (queued tasks are cancelled, nothing is
written); in background mode it runs to the end.

When it ends, the chosen metric (DA, cDA, UDI, direct sun hours) colours the grids in the
viewport (``results``) on the scale of the job's own heat maps, and the panel shows the verdict:
sDA300/50% and ASE1000,250h (IES LM-83) and whether the grid meets EN 17037's minimum level.
"""

import importlib.util
import json
import os
import tempfile
from pathlib import Path

import bpy
from bpy.props import BoolProperty, EnumProperty, IntProperty, PointerProperty, StringProperty

from ..core.annual.named_task import NamedTask
from ..core.annual.settings import AnnualSettings
from ..core.errors import SkylightError
from . import annual_bake
from .annual_grid import METRICS, match_sensors, read_metrics
from .annual_job import annual_steps, scene_inputs
from .jobs import RUNNING, JobOperator, Worker, draw_progress, operator_key
from .results import set_grid_result
from .sensor_grids import sensor_grids, sensor_points
from .sidebar import DaylightPanel, order_of, region_width, split
from .text import wrapped_labels
from .user_paths import absolute_path


def _metric_items():
    return [(name, label, "", number) for number, (name, (label, _, _)) in
            enumerate(METRICS.items())]


class SkylightAnnualSettings(bpy.types.PropertyGroup):
    """``Scene.skylight_annual``: the annual job's settings (``skylight annual``'s options)."""

    out_dir: StringProperty(name="Output", subtype="DIR_PATH", default="//skylight_annual/",
                            description="Folder for annual.npz/.csv, metrics.csv/.json and the "
                            "metrics' heat maps")
    mf: EnumProperty(name="Sky Patches", default="1", description="Reinhart subdivision of the "
                     "sky (MF)", items=(("1", "MF 1, 145", "Tregenza's 145 patches"),
                                        ("2", "MF 2, 577", "577 patches"),
                                        ("4", "MF 4, 2305", "2305 patches")))
    samples: IntProperty(name="Bake Samples", default=1024, min=1,
                         description="Cycles samples per sensor in every bake")
    workers: IntProperty(name="Local Workers", default=0, min=0, max=64,
                         description="Worker processes of the local Dask cluster (0: two, or "
                         "one on a single CPU)")
    scheduler: StringProperty(name="Scheduler", default="",
                              description="A Dask scheduler's address (tcp://HOST:8786); "
                              "empty: a local cluster on this machine")
    metric: EnumProperty(name="Show", items=_metric_items(), default="da",
                         description="The metric the sensor grids are coloured by")
    overwrite: BoolProperty(name="Overwrite", default=False,
                            description="Replace an earlier job's outputs in the folder")


def _annual_work(blend, epw, out_dir, settings, inputs):
    """The job's work for a ``jobs.Worker``: ``annual_steps`` with its progress passed on."""
    bake = NamedTask(annual_bake.__name__, "bake_batch")

    def work(worker):
        result = {}
        steps = annual_steps(blend, epw, out_dir, bake, settings, result=result, inputs=inputs)
        try:
            for fraction, message in steps:
                worker.progress(fraction, message)
        finally:
            steps.close()  # a cancel: the job's own clean-up (queued tasks, the cluster)
        return result
    return work


def _annual_job(worker, blocking, copy):
    try:
        return (yield from worker.steps(threaded=not blocking))
    finally:
        Path(copy).unlink(missing_ok=True)


def verdict_line(grid):
    """sDA, ASE and EN 17037's minimum level of an annual job's grid metrics, in one line."""
    met = "met" if grid.get("en17037_minimum_level_met") else "not met"
    return (f"sDA {grid['sda_percent']:.0f} %, ASE {grid['ase_percent']:.0f} %, "
            f"EN 17037 minimum {met}")


def show_annual_metric(scene, metrics_csv, metric):
    """Colour the scene's grids by ``metric`` of an annual job's metrics.csv, with the job's
    verdict (metrics.json beside it) in the legend; returns (the names of the grids shown, the
    verdict line or "")."""
    summary = Path(metrics_csv).with_name("metrics.json")
    verdict = (verdict_line(json.loads(summary.read_text(encoding="utf-8"))["grid"])
               if summary.is_file() else "")
    job_points, metrics = read_metrics(metrics_csv)
    if metric not in metrics:
        raise SkylightError(f"{metrics_csv} has no {metric} column")
    label, factor, value_range = METRICS[metric]
    values = factor * metrics[metric]
    unit = "h" if metric == "direct_sun_hours" else "%"
    value_range = value_range or (0.0, max(float(values.max()), 1.0))
    shown = []
    for grid in sensor_grids(scene):
        index = match_sensors(sensor_points(grid)[0], job_points)
        if index is not None:
            set_grid_result(grid, label, unit, values[index], source=str(metrics_csv),
                            value_range=value_range, log=False, note=verdict)
            shown.append(grid.name)
    return shown, verdict


class SKYLIGHT_OT_run_annual(JobOperator, bpy.types.Operator):
    """A year of daylight at the sensor grids with the Sky panel's weather file (daylight
    coefficients on Dask); Esc cancels"""

    bl_idname = "skylight.run_annual"
    bl_label = "Run Annual"
    bl_options = {"REGISTER"}

    job_cancelled_message = "annual job cancelled; no outputs were written"

    @classmethod
    def poll(cls, context):
        scene = context.scene
        if operator_key(cls.bl_idname) in RUNNING:
            cls.poll_message_set("An annual job is running (Esc cancels it)")
            return False
        if scene is None or not sensor_grids(scene):
            cls.poll_message_set("No sensor grid: add one in the Sensors panel")
            return False
        if importlib.util.find_spec("distributed") is None:
            cls.poll_message_set("Dask is missing from this Blender's Python: install the "
                                 "skylight extension's zip, which bundles it")
            return False
        if not scene.skylight_site.weather_file:
            cls.poll_message_set("No weather file: choose one in the Sky panel (Sky: Weather "
                                 "File)")
            return False
        return True

    def job_steps(self, context):
        scene = context.scene
        settings = scene.skylight_annual
        epw = bpy.path.abspath(scene.skylight_site.weather_file)
        if not epw or not os.path.isfile(epw):
            raise SkylightError("choose a weather file (EPW or WEA) in the Sky panel")
        out_dir = absolute_path(settings.out_dir)
        if not out_dir.strip():
            raise SkylightError("set an output folder in the Annual panel")
        job_settings = AnnualSettings(mf=int(settings.mf), samples=int(settings.samples),
                                      scheduler=settings.scheduler.strip() or None,
                                      workers=int(settings.workers) or None,
                                      overwrite=settings.overwrite, command="Annual panel")
        inputs = scene_inputs(scene)
        handle, copy = tempfile.mkstemp(prefix="skylight-annual-", suffix=".blend")
        os.close(handle)
        bpy.ops.wm.save_as_mainfile(filepath=copy, copy=True, check_existing=False,
                                    compress=False)
        worker = Worker(_annual_work(copy, epw, out_dir, job_settings, inputs),
                        name="skylight annual", message="starting the annual job")
        return _annual_job(worker, self.job_blocking, copy)

    def job_finish(self, context, result):
        scene = context.scene
        settings = scene.skylight_annual
        out = Path(result["out_dir"])
        shown, verdict = show_annual_metric(scene, out / "metrics.csv", settings.metric)
        state = context.window_manager.skylight_render_state
        label = METRICS[settings.metric][0]
        state.annual_metric = f"{label} on {', '.join(shown)}" if shown else ""
        state.annual_summary = verdict or verdict_line(result["summary"]["grid"])
        self.report({"INFO"}, f"{state.annual_summary}; {len(result['files'])} files in {out}")
        return {"FINISHED"}


class SKYLIGHT_OT_show_annual_result(bpy.types.Operator):
    """Colour the sensor grids by the chosen metric of the Annual panel's last job"""

    bl_idname = "skylight.show_annual_result"
    bl_label = "Show Metric"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        path = Path(absolute_path(context.scene.skylight_annual.out_dir)) / "metrics.csv"
        if not path.is_file():
            cls.poll_message_set("No annual results in the output folder yet: Run Annual")
            return False
        return True

    def execute(self, context):
        settings = context.scene.skylight_annual
        path = Path(absolute_path(settings.out_dir)) / "metrics.csv"
        try:
            shown, verdict = show_annual_metric(context.scene, path, settings.metric)
        except SkylightError as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        state = context.window_manager.skylight_render_state
        state.annual_metric = f"{METRICS[settings.metric][0]} on {', '.join(shown)}"
        state.annual_summary = verdict
        return {"FINISHED"}


class SKYLIGHT_PT_annual(DaylightPanel, bpy.types.Panel):
    bl_label = "Annual"
    bl_idname = "SKYLIGHT_PT_annual"
    bl_order = order_of("SKYLIGHT_PT_annual")
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        scene = context.scene
        settings = scene.skylight_annual
        layout = split(self.layout)
        width = region_width(context)
        weather = scene.skylight_site.weather_file
        wrapped_labels(layout, f"Weather: {bpy.path.basename(weather)}" if weather else
                       "Weather: none (Sky panel, Sky: Weather File)", width, icon="TIME")
        layout.prop(settings, "out_dir")
        column = layout.column(align=True)
        column.prop(settings, "mf")
        column.prop(settings, "samples")
        column = layout.column(align=True)
        column.prop(settings, "workers")
        column.prop(settings, "scheduler")
        layout.prop(settings, "overwrite")
        if not draw_progress(layout, SKYLIGHT_OT_run_annual.bl_idname, width):
            layout.operator(SKYLIGHT_OT_run_annual.bl_idname, icon="TIME")
        row = layout.row(align=True)
        row.prop(settings, "metric")
        row.operator(SKYLIGHT_OT_show_annual_result.bl_idname, text="", icon="MOD_VERTEX_WEIGHT")
        layout.operator("skylight.show_annual_metric", text="Show from metrics.csv...",
                        icon="FILE")
        state = context.window_manager.skylight_render_state
        for text in (state.annual_metric, state.annual_summary):
            if text:
                wrapped_labels(layout, text, width)


classes = (SkylightAnnualSettings, SKYLIGHT_OT_run_annual, SKYLIGHT_OT_show_annual_result,
           SKYLIGHT_PT_annual)


def register_extra():
    bpy.types.Scene.skylight_annual = PointerProperty(type=SkylightAnnualSettings)


def unregister_extra():
    del bpy.types.Scene.skylight_annual
