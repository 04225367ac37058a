"""The annual daylight job of ``skylight annual``: coefficients on Dask, then a year of
illuminance, metrics and heat maps.

Steps (:func:`annual_steps` yields ``(fraction, message)`` between them, as the render job does;
:func:`run_annual` runs it to the end):

1. the weather file read and its sky matrix made (``core.annual.sky_matrix``); the .blend
   opened here to read its sensor grids, to check that no material emits light (the
   coefficients would all carry it), whether every material is grey (three sky patches per
   bake, else one) and whether any tells ray types apart (a Light Path node: the direct suns
   are then baked, not rendered as camera rays; ``annual_rays``); the output folder checked;
2. the batches of ``core.annual.plan`` sent to Dask: by default a ``LocalCluster`` of worker
   processes on this machine, each running the bpy module (nothing to set up); with
   ``scheduler`` (``tcp://HOST:8786``) the cluster there, whose workers need skylight and the
   bpy module. The .blend travels with the job, so workers
   need no shared folder: the job is a task copied once to each worker (``job_copies``), and
   the batches depend on the copies in turn, so that every worker runs batches. Each batch is a task with its own key; a worker lost mid-task makes
   the scheduler run its batch again elsewhere, and each result is written into its own rows
   once (``plan.assemble``);
3. the hourly illuminance (``core.annual.illuminance``), the metrics
   (``core.annual.metrics``) and the files (``core.annual.outputs``) written into a hidden
   staging folder in the output folder and moved into place only when all exist: a failure or
   a cancel (Ctrl-C, Esc) leaves no half-written outputs.
"""

import os
import time
from dataclasses import dataclass
from pathlib import Path

import bpy
import numpy as np

from ..core.annual import glare, metrics, plan, progressive, reinhart
from ..core.annual.cluster import CONNECT_TIMEOUT_S, probe_scheduler
from ..core.annual.illuminance import centre_patches, hourly_illuminance, sun_records
from ..core.annual.outputs import ANNUAL_FILES, write_annual_outputs
from ..core.annual.settings import DEFAULT_PASSES, MAX_PASSES, AnnualSettings
from ..core.annual.sky_matrix import GENDAYMTX_WATER_CM, sky_matrix
from ..core.atomic import check_free, output_folder, staging_folder, write_failure
from ..core.constants import SKYLIGHT_VERSION
from ..core.errors import SkylightError
from ..core.provenance import Provenance, plain
from ..core.sun_path import site_to_world
from ..core.weather import read_weather
from ..core.weather.sky_options import closure_check, water_statement
from . import annual_rays, sensor_grids
from .annual_bake import worker_threads
from .blendfile import open_blend
from .render_setup import device_record, resolve_device
from .console import blender_stdout_to

#: Node types whose light would be in every coefficient.
_EMITTERS = ("ShaderNodeEmission",)
#: The local workers' preload (their own bpy module found first).
WORKER_PRELOAD = "skylight_addon.core.annual.worker_path"
#: Memory one local worker is given room for by default (its Blender, a scene, the bakes) [B].
WORKER_MEMORY_BYTES = 1 << 30
#: Node types whose output depends on the ray's type or path.
_RAY_DEPENDENT = ("ShaderNodeLightPath",)
#: How each direct method is recorded.
DIRECT_METHODS = {"rays": "camera rays from the sensors toward the suns, 1 sample (annual_rays)",
                  "bake": "one bake per sun, Sun lamp of diameter 0, 1 sample"}
#: How the sky patches and indirect suns are recorded.
SKY_METHODS = {"render": "every patch and indirect sun in each pass of one render of the "
                         "sensors' hemispheres, each in its light group (annual_camera)",
               "bake": "one bake per patch group (world texture) and per indirect sun"}
#: Camera samples per sensor in a pass of the render method, per bake sample of ``samples``:
#: four passes of ``samples`` agree with Radiance as the bakes of ``samples`` do (DA per
#: sensor within 1.3 points on the office at 256, against 2.3 for the bakes; docs/annual.md).
PASS_SAMPLES_FACTOR = 1


def _grey_and_dark(materials):
    """(every material grey, the first material that emits light or None)."""
    grey = True
    for material in materials:
        tree = material.node_tree if bpy.app.version >= (5, 0, 0) or material.use_nodes else None
        if tree is None:
            grey &= len(set(round(c, 6) for c in material.diffuse_color[:3])) == 1
            continue
        for node in tree.nodes:
            if node.bl_idname in _EMITTERS and any(
                    i.name == "Strength" and (i.is_linked or i.default_value > 0.0)
                    for i in node.inputs):
                return grey, material.name
            for socket in node.inputs:
                if socket.name == "Emission Strength" and (socket.is_linked
                                                           or socket.default_value > 0.0):
                    return grey, material.name
                if socket.type == "RGBA":
                    grey &= not socket.is_linked and len(
                        set(round(c, 6) for c in socket.default_value[:3])) == 1
    return grey, None


def _tells_rays_apart(materials):
    """The first material with a node whose output depends on the ray's type, or None."""
    def trees(tree, seen):
        yield tree
        for node in tree.nodes:
            group = getattr(node, "node_tree", None)
            if group is not None and group.name not in seen:
                seen.add(group.name)
                yield from trees(group, seen)

    for material in materials:
        tree = material.node_tree if bpy.app.version >= (5, 0, 0) or material.use_nodes else None
        if tree is not None and any(node.bl_idname in _RAY_DEPENDENT
                                    for t in trees(tree, set()) for node in t.nodes):
            return material.name
    return None


def direct_method(materials):
    """``rays`` where this Blender has custom cameras and no material tells rays apart, else
    ``bake`` (``core.annual.plan``)."""
    if annual_rays.ray_camera_available() and _tells_rays_apart(materials) is None:
        return "rays"
    return "bake"


def _scene_materials(scene):
    used = set()
    for obj in scene.objects:
        if obj.type == "MESH" and not obj.hide_render and not sensor_grids.is_sensor_grid(obj):
            used.update(slot.material for slot in obj.material_slots if slot.material)
    return sorted(used, key=lambda m: m.name)


def _read_scene(blend, sensor_objects):
    """:func:`scene_inputs` of the .blend, opened here (bpy)."""
    with blender_stdout_to("devnull"):
        open_blend(blend)
    return scene_inputs(bpy.context.scene, sensor_objects, blend)


def scene_inputs(scene, sensor_objects=None, blend="the scene"):
    """The sensors (points, normals, grid names and sizes), the channels per sky bake, the
    north offset and the direct suns' method of ``scene`` (the open file's, on the main
    thread), checked."""
    bpy.context.view_layer.update()
    grids = ([sensor_grids.find_sensor_grid(scene, name) for name in sensor_objects]
             if sensor_objects else sensor_grids.sensor_grids(scene))
    if not grids:
        raise SkylightError(f"{blend} has no sensor grid; add one (Daylight > Sensors) and save "
                            "the file")
    points, normals, names = [], [], []
    for grid in grids:
        p, n = sensor_grids.sensor_points(grid)
        points.append(p)
        normals.append(n)
        names.append((grid.name, len(p)))
    materials = _scene_materials(scene)
    grey, emitter = _grey_and_dark(materials)
    if emitter is not None:
        raise SkylightError(f"material {emitter!r} emits light, which would be added to every "
                            "daylight coefficient; set its emission to 0 for the annual job")
    settings = getattr(scene, "skylight_site", None)
    north = float(getattr(settings, "north_offset_deg", 0.0)) if settings is not None else 0.0
    return (np.concatenate(points), np.concatenate(normals), names, 3 if grey else 1, north,
            direct_method(materials))


class _Cluster:
    """A Dask client on ``scheduler`` (an address ``core.annual.cluster.probe_scheduler``
    found a scheduler at), or on a local cluster of ``workers`` processes: Python processes of
    the bpy module (a ``LocalCluster``), or inside Blender background Blenders
    (``annual_cluster.BlenderCluster``)."""

    def __init__(self, scheduler, workers, connect_timeout_s=CONNECT_TIMEOUT_S):
        try:
            from dask.distributed import Client, LocalCluster  # optional: the annual cluster alone
        except ImportError:
            raise SkylightError("the annual job needs Dask: pip install 'dask[distributed]'") \
                from None
        self.local = scheduler is None
        self.cluster = None
        # check(): SkylightError when the workers are all lost unseen (Blender workers only).
        self.check = lambda: None
        if self.local and bpy.app.binary_path:  # a Blender executable, not the bpy module
            # Dask: imported only for a job; in Blender the workers are Blender processes.
            from .annual_cluster import BlenderCluster

            self.workers = int(workers or local_worker_count())
            self.cluster = BlenderCluster(self.workers)
            self.client = self.cluster.client
            self.check = self.cluster.check
        elif self.local:
            self.workers = int(workers or local_worker_count())
            self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                        processes=True, dashboard_address=None,
                                        preload=[WORKER_PRELOAD])
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(scheduler, timeout=f"{connect_timeout_s}s")
            except (OSError, TimeoutError, ValueError) as err:
                raise SkylightError(f"cannot reach the Dask scheduler {scheduler} ({err}); "
                                    "check the address and that it runs") from None
            self.workers = len(self.client.scheduler_info()["workers"])

    def close(self):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _records(data):
    starts = [data.interval(i)[0] for i in range(len(data))]
    return {"month": np.asarray(data.month), "day": np.asarray(data.day),
            "start_hour": np.array([t.hour + t.minute / 60.0 for t in starts])}


def annual_steps(blend, epw, out_dir, bake, settings=None, result=None, inputs=None):
    """Do an annual job step by step, yielding ``(fraction_done, message)`` (module docstring).

    Parameters
    ----------
    blend, epw : path
        The scene (with sensor grids) and the weather file (EPW or WEA).
    out_dir : path
        Output folder (created); existing outputs are replaced only with ``overwrite``.
    bake : callable
        The task run for each batch: ``annual_bake.bake_batch`` through a function of a module
        that does not import bpy when it loads (``cli.annual.bake_task``), since a Dask worker
        loads the task's function in another thread than the one that runs it.
    settings : core.annual.settings.AnnualSettings, optional
        The job's settings (checked when made; default ``AnnualSettings()``). A local
        cluster's device is checked here (a GPU asked for and missing is an error).
    result : dict, optional
        Filled with ``out_dir``, ``files``, ``summary`` and ``glare_dgp`` (each view's hourly
        DGP) at the end, and during the job with
        ``progress``: one ``PassEstimate.summary()`` per pass of the render method (for a
        panel drawing the metrics as they converge).
    inputs : tuple or None
        :func:`scene_inputs` of the scene ``blend`` holds, read already (the UI's open file,
        saved to ``blend``); None opens ``blend`` here to read them.
    """
    started = time.time()
    s = settings or AnnualSettings()
    resolved = resolve_device(s.device) if s.scheduler is None else None
    address = None  # a local cluster
    if s.scheduler is not None:  # before the weather and the scene: it fails in its timeout
        address = probe_scheduler(s.scheduler, s.connect_timeout_s)
    blend = Path(blend)
    data = read_weather(epw)
    # a folder made here is removed again when the job fails (nothing left behind)
    with output_folder(out_dir):
        out = check_free(out_dir, ANNUAL_FILES, s.overwrite)
        yield 0.01, f"sky matrix of {Path(epw).name} (MF {s.mf})"
        sky = sky_matrix(data, s.mf, water_cm=s.water_cm, sun_at=s.sun_at)
        closure = closure_check(data)
        scene = _JobScene.of(blend, s, inputs)
        records = _records(data)
        records["occupied"] = metrics.occupied(records["start_hour"])
        records["daylight_hours"] = metrics.daylight_hours(sky.diffuse_horizontal_lux)
        if scene.sky_method == "bake" and s.stops_early:
            yield 0.01, ("note: the bake method has no passes, so --target and --time-limit "
                         "do not apply (the render method needs Blender 4.5 or later)")
        progress = result.setdefault("progress", []) if result is not None else []
        run = yield from _measure(blend, bake, s, scene, sky, records, address, progress, started)
        yield 0.94, "hourly illuminance and metrics"
        t0 = time.time()
        products = _products(run, scene, sky, records)
        product_s = time.time() - t0
        provenance = _provenance(blend, epw, data, s, scene, run, resolved, closure)
        summary = _summary(data, scene, sky, run, progress, products["glare"], product_s)
        with staging_folder(out, ".skylight-annual-") as folder:
            try:
                document = write_annual_outputs(
                    folder.path, provenance, records, (scene.points, scene.normals),
                    products["hourly"], products["per_sensor"], products["grid"],
                    products["coefficients"], sky, summary)
            except OSError as err:  # a full disk, a folder made read-only
                raise write_failure(err, out, "the annual outputs") from None
            yield 0.98, "writing outputs"
            try:
                written = folder.move_into(out, ANNUAL_FILES, s.overwrite)
            except OSError as err:
                raise write_failure(err, out, "the annual outputs") from None
        if result is not None:
            result.update({"out_dir": str(out), "files": written,
                           "glare_dgp": products["glare_dgp"],
                           "summary": plain({**provenance.as_record(), **document})})
        yield 1.0, f"done: {len(written)} files in {out} ({time.time() - started:.0f} s)"


@dataclass
class _JobScene:
    """What a job measures: the grids' sensor points [m] and normals, the grids' names, the sky
    patches per bake, the north offset [deg], how the direct suns and the sky are measured,
    and the glare views (:func:`read_views`), whose eyes follow the sensors in the job."""

    points: np.ndarray
    normals: np.ndarray
    grids: list
    channels: int
    north: float
    direct: str
    sky_method: str
    views: list

    @classmethod
    def of(cls, blend, settings, inputs):
        """The scene of ``blend`` (or its ``inputs`` read already) under ``settings``."""
        if inputs is None:
            inputs = _read_scene(blend, settings.sensor_objects)
        points, normals, grids, channels, north, direct = inputs
        sky_method = _sky_method(settings.method, direct)
        views = read_views(settings.glare_views) if settings.glare_views is not None else []
        if views and direct != "rays":
            raise SkylightError("annual glare needs Blender 4.5 or later and no material with a "
                                "Light Path node (its rays); leave out --glare")
        return cls(points, normals, grids, channels, north, direct, sky_method, views)

    @property
    def grid_count(self):
        """The grids' sensors (the first columns of the job's points)."""
        return len(self.points)

    def job_points(self):
        """(points, normals) of every sensor and view of the job."""
        return (np.concatenate([self.points] + [[v[1]] for v in self.views]),
                np.concatenate([self.normals] + [[v[2]] for v in self.views]))


@dataclass
class _Measured:
    """The coefficients measured on the cluster and how (``_measure``)."""

    job: object
    batches: list
    results: dict
    placement: dict
    suns: np.ndarray
    centres: list
    coefficients: object
    passes: int
    used_passes: int
    stopped_by: str
    workers: int
    threads: int
    seconds: float


def _job_passes(settings, sky_method):
    """(passes, whether the samples are split into one pass per worker) of the job."""
    if sky_method == "bake":
        return 1, False
    split = settings.passes is None and not settings.stops_early
    if settings.passes is not None:
        return settings.passes, split
    return (MAX_PASSES if settings.stops_early else DEFAULT_PASSES), split


def _measure(blend, bake, s, scene, sky, records, address, progress, started):
    """Measure the coefficients on the cluster, yielding progress and each pass's estimate,
    until every batch is in or the target or time limit stops the passes; returns a
    ``_Measured``."""
    suns, centres = sun_records(sky), centre_patches(sky)
    passes, split = _job_passes(s, scene.sky_method)
    stopped_by = "every pass" if scene.sky_method == "render" else "every bake"
    cluster = _Cluster(address, s.workers, s.connect_timeout_s)
    try:
        threads = worker_threads(cluster.workers) if cluster.local else 0
        pass_samples = PASS_SAMPLES_FACTOR * int(s.samples)
        if split:
            passes, pass_samples = _split_passes(passes * pass_samples, cluster.workers)
        points, normals = scene.job_points()
        job = plan.CoefficientJob(blend.read_bytes(), blend.name, points, normals, s.mf,
                                  int(s.samples), scene.channels, threads, scene.north,
                                  texture_width=min(256 * s.mf, 512), direct_method=scene.direct,
                                  sky_method=scene.sky_method, pass_samples=pass_samples,
                                  device=s.device)
        suns_per_task = s.suns_per_task
        if scene.direct == "rays":  # a render of rays costs its set-up: one task per worker
            suns_per_task = max(int(suns_per_task), -(-len(suns) // cluster.workers))
        batches = plan.plan_batches(job, sky.sun_direction[suns], centres, seed=s.seed,
                                    bakes_per_batch=s.bakes_per_task, suns_per_batch=suns_per_task,
                                    passes=passes, views=[v[1:] for v in scene.views])
        yield 0.03, (f"{len(batches)} tasks on {cluster.workers} Dask workers: "
                     f"{scene.grid_count} sensors, {len(sky.sky[0])} patches, {len(suns)} suns, "
                     f"{len(centres)} sun patches, sky by {scene.sky_method}")
        results, placement = {}, {}
        runner = _run_batches(cluster.client, bake, job, batches, results, placement,
                              check=cluster.check)
        try:
            for fraction, message in runner:
                yield 0.03 + 0.9 * fraction, message
                estimate = _pass_estimate(job, batches, results, len(suns), centres, sky,
                                          records, progress, scene.grid_count)
                if estimate is None:
                    continue
                progress.append(estimate.summary())
                yield 0.03 + 0.9 * fraction, estimate.line()
                reason = _stop_reason(estimate, s, started)
                if reason is not None:
                    stopped_by = reason
                    break
        finally:
            runner.close()
        seconds = time.time() - started
        coefficients = plan.assemble(job, batches, results, len(suns), centres, partial=True)
    finally:
        cluster.close()
    used_passes = sum(1 for b in batches if b.kind == plan.HEMISPHERE and b.key in results)
    if scene.sky_method == "render":
        yield 0.94, f"stopped by {stopped_by} after {used_passes} of {passes} passes"
    return _Measured(job, batches, results, placement, suns, centres, coefficients, passes,
                     used_passes, stopped_by, cluster.workers, threads, seconds)


def _stop_reason(estimate, settings, started):
    """Why the passes stop after ``estimate`` (the target met, the time limit passed), or None."""
    if estimate.meets(settings.target):
        return "target " + ",".join(f"{k}={v:g}" for k, v in settings.target.items())
    if settings.time_limit_s is not None and time.time() - started >= settings.time_limit_s:
        return f"time limit {settings.time_limit_s:g} s"
    return None


def _products(run, scene, sky, records):
    """The hourly illuminance [lx], the metrics and the glare of the measured coefficients,
    at the grids' sensors."""
    grid_count = scene.grid_count
    everything = hourly_illuminance(run.coefficients, sky)
    glare_record, glare_dgp = _glare(scene.views, run.batches, run.results, everything,
                                     run.coefficients, sky, run.suns, records["occupied"],
                                     scene.north, run.job.mf, grid_count)
    hourly = type(everything)(everything.total[:, :grid_count],
                              everything.direct_sun[:, :grid_count])
    per_sensor = metrics.sensor_metrics(hourly.total, hourly.direct_sun, records["occupied"])
    return {"coefficients": _columns(run.coefficients, slice(0, grid_count)), "hourly": hourly,
            "per_sensor": per_sensor,
            "grid": metrics.grid_metrics(per_sensor, hourly.total, records["daylight_hours"]),
            "glare": glare_record, "glare_dgp": glare_dgp}


def _water_record(water_cm):
    """How the skies' precipitable water was set, for the record."""
    if water_cm is None:
        return "each record's from its dew point (Perez 1990 eq. 3; 2 cm without one)"
    if water_cm == GENDAYMTX_WATER_CM:
        return "gendaymtx's 2.004 cm (its dew point of 11 deg C)"
    return water_statement(water_cm, None)


def _provenance(blend, epw, data, s, scene, run, resolved, closure):
    """How the job's outputs were made (``core.provenance``)."""
    render = scene.sky_method == "render"
    return Provenance.of(
        s.command or "run_annual", sky=f"{data.format.lower()}:{data.path}", site=data.site,
        inputs=[str(blend), str(epw)],
        settings={"mf": s.mf, "samples": int(s.samples), "seed": int(s.seed),
                  "sky_patches_per_bake": scene.channels,
                  "direct_sun": DIRECT_METHODS[scene.direct],
                  "sky_and_indirect_sun": SKY_METHODS[scene.sky_method],
                  "passes": run.used_passes if render else None,
                  "samples_per_pass": run.job.pass_samples if render else None,
                  "stopped_by": run.stopped_by,
                  "device": s.device if resolved is None
                  else f"{s.device}: {device_record(resolved)}",
                  "scheduler": s.scheduler or "local",
                  "workers": run.workers, "cycles_threads_per_worker": run.threads,
                  "blender": bpy.app.version_string, "grids": scene.grids,
                  "north_offset_deg": scene.north, "time_convention": data.time_convention,
                  "sky_matrix": "gendaymtx's Perez sky (core.annual.sky_matrix)",
                  "precipitable_water": _water_record(s.water_cm),
                  "sun_at": s.sun_at, "irradiance_closure": closure})


def _summary(data, scene, sky, run, progress, glare_record, product_s):
    """The job's counts, task placement, pass estimates, glare and timings [s]."""
    placement = run.placement
    return {"versions": {"skylight": SKYLIGHT_VERSION, "blender": bpy.app.version_string},
            "counts": {"records": len(data), "sensors": scene.grid_count,
                       "tasks": len(run.batches), "sky_patches": len(sky.sky[0]),
                       "suns": len(run.suns), "sun_patches": len(run.centres)},
            "tasks_per_worker": {k: v for k, v in sorted(placement.items())
                                 if not k.startswith("seconds_")},
            "progress": progress,
            "glare": glare_record,
            "seconds": {"coefficients": round(run.seconds, 3),
                        **{k[len("seconds_"):] + "_tasks": round(v, 3)
                           for k, v in sorted(placement.items()) if k.startswith("seconds_")},
                        "illuminance_and_metrics": round(product_s, 3)}}


def _split_passes(total_samples, workers):
    """(passes, samples per pass) of ``total_samples`` camera samples per sensor in at least
    ``DEFAULT_PASSES`` passes and at least one per worker (at most ``MAX_PASSES``), so that
    every worker has a pass; the total is kept (rounded down to whole samples per pass)."""
    passes = min(MAX_PASSES, max(DEFAULT_PASSES, int(workers)), int(total_samples))
    return passes, int(total_samples) // passes


def _sky_method(method, direct):
    """The sky method of ``method`` (auto, render or bake) for a scene whose direct suns go by
    ``direct``: ``render`` needs the custom cameras and no material telling rays apart."""
    possible = direct == "rays" and annual_rays.ray_camera_available()
    if method == "render" and not possible:
        raise SkylightError("--method render needs Blender 4.5 or later and no material with a "
                            "Light Path node; use --method bake")
    return "render" if method == "auto" and possible else ("bake" if method == "auto"
                                                           else method)


def _columns(coefficients, columns):
    """``coefficients`` at the sensors ``columns`` (a slice)."""
    return plan.Coefficients(coefficients.sky[:, columns], coefficients.sun_direct[:, columns],
                             coefficients.centre_patches,
                             coefficients.centre_indirect[:, columns])


def read_views(names):
    """The views of the open scene's cameras ``names`` (all when empty): a list of (name,
    eye [m], line of sight, up), world axes."""
    scene = bpy.context.scene
    cameras = [obj for obj in scene.objects if obj.type == "CAMERA"]
    if names:
        found = {obj.name: obj for obj in cameras}
        missing = [n for n in names if n not in found]
        if missing:
            raise SkylightError(f"no camera {missing[0]!r} in the scene; give one of "
                                f"{', '.join(sorted(found)) or '(none: add a camera)'}")
        cameras = [found[n] for n in names]
    if not cameras:
        raise SkylightError("annual glare needs a camera at the eye (a view); add one")
    views = []
    for obj in cameras:
        m = np.array(obj.matrix_world)
        look, up = -m[:3, 2], m[:3, 1]
        views.append((obj.name, m[:3, 3].copy(), look / np.linalg.norm(look),
                      up / np.linalg.norm(up)))
    return views


def _glare(views, batches, results, hourly, coefficients, sky, suns, occupied, north, mf,
           first_view):
    """Each view's annual DGP summary (``core.annual.glare``) and its hourly DGP, two dicts by
    camera name."""
    record, hourly_dgp = {}, {}
    luminance = glare.sky_luminance(sky)
    cell_batches = [b for b in batches if b.kind == plan.VIEW_CELLS]
    for index, ((name, _, look, up), batch) in enumerate(zip(views, cell_batches)):
        column = first_view + index
        cells, omega = glare.view_cells(look, up)
        patches, position = glare.cell_terms(cells, look, up, mf, north)
        sun_t, sun_p = np.zeros(len(sky.sky)), np.ones(len(sky.sky))
        world_suns = site_to_world(sky.sun_direction[suns], north)
        sun_t[suns], sun_p[suns] = glare.sun_view_terms(
            world_suns, coefficients.sun_direct[:, column], look, up)
        dgp = glare.annual_dgp(hourly.total[:, column], luminance, patches,
                               np.asarray(results[batch.key]), omega, position,
                               sky.sun_normal_lux, sun_t, sun_p)
        record[name] = {**glare.glare_summary(dgp, occupied),
                        "eye_m": [round(float(x), 4) for x in views[index][1]],
                        "line_of_sight": [round(float(x), 6) for x in look],
                        "source_threshold_cd_m2": glare.DEFAULT_THRESHOLD_CD_M2}
        hourly_dgp[name] = dgp
    return record, hourly_dgp


def _pass_estimate(job, batches, results, sun_count, centres, sky, records, progress,
                   grid_count):
    """The ``PassEstimate`` of the grid's sensors after a new pass of the render method has
    arrived (the direct suns all in), else None."""
    if job.sky_method != "render":
        return None
    if any(b.kind != plan.HEMISPHERE and b.key not in results for b in batches):
        return None
    patches = reinhart.patch_count(job.mf)
    arrived = [np.asarray(results[b.key]) for b in batches
               if b.kind == plan.HEMISPHERE and b.key in results]
    if not arrived or (progress and progress[-1]["passes"] == len(arrived)):
        return None
    direct = np.empty((sun_count, len(job.points)))
    for b in batches:
        if b.kind == "sun-direct":
            direct[b.rows[0]:b.rows[1]] = results[b.key]
    direct = direct[:, :grid_count]

    def coefficients_of(sky_rows, indirect_rows):
        return plan.Coefficients(sky_rows, direct, np.asarray(centres, dtype=int), indirect_rows)

    return progressive.estimate([(a[:patches, :grid_count], a[patches:, :grid_count])
                                 for a in arrived], coefficients_of,
                                sky, records["occupied"], records["daylight_hours"])


def job_copies(client, job):
    """One copy of ``job`` per worker of ``client``, each a task of its own held by its worker.

    A Dask task runs only on a worker that holds its dependencies (``decide_worker``), so with
    the job on one worker every batch ran there and the others idled. Each copy is a task with
    its own key, placed on its worker but free to go elsewhere, and made again from its task
    (not scattered data) wherever its worker is lost; a batch depends on one copy, the copies
    taken in turn, so the batches start spread over every worker (work stealing then evens out
    what is left). The copies carry the .blend in the task graph by design, so Dask's warning of
    a large graph (above 10 MB) is raised to the job's size for their submission."""
    import dask  # Dask: imported only for a job
    from toolz import identity  # a dependency of Dask

    workers = sorted(client.scheduler_info()["workers"]) or [None]
    threshold = f"{max(len(job.blend) * 2, 10 * 2**20)}B"
    with dask.config.set({"distributed.admin.large-graph-warning-threshold": threshold}):
        return [client.submit(identity, job, key=f"skylight-annual-{job.digest}-job-{index}",
                              workers=None if address is None else [address],
                              allow_other_workers=True, pure=False)
                for index, address in enumerate(workers)]


def _completed(futures, check):
    """The futures as they complete; while none does, ``check()`` about once a second (it raises
    when the cluster is lost)."""
    from dask.distributed import wait  # Dask: imported only for a job

    pending = set(futures)
    while pending:
        try:
            done, pending = wait(pending, timeout=1.0, return_when="FIRST_COMPLETED")
        except TimeoutError:
            check()
            continue
        yield from done


def _run_batches(client, bake, job, batches, results, placement=None, check=lambda: None):
    """Submit every batch under its key and gather each result once, yielding progress; a
    cancel (KeyboardInterrupt, or the generator closed) cancels what is still queued.
    ``placement`` (a dict) is filled with the tasks each worker ran and the compute seconds
    of each kind of task, ``seconds_KIND`` (Dask's task stream); ``check()`` is called while
    no task completes (:func:`_completed`)."""
    from dask.distributed import get_task_stream  # optional: the annual cluster alone

    copies = job_copies(client, job)
    # The direct suns first (a pass's metrics need them), then the passes in their order.
    futures = [client.submit(bake, copies[index % len(copies)], batch, key=batch.key,
                             priority=(1 if batch.kind != plan.HEMISPHERE else 0) * len(batches)
                             - index)
               for index, batch in enumerate(batches)]
    kinds = {batch.key: batch.kind for batch in batches}
    keys = set(kinds)
    stream = get_task_stream(client)
    try:
        with stream:
            for done, future in enumerate(_completed(futures, check), start=1):
                results[future.key] = future.result()
                yield done / len(futures), f"task {done}/{len(futures)} ({kinds[future.key]})"
    finally:
        if placement is not None:
            for record in stream.data:
                if record.get("key") in keys and record.get("status", "OK") == "OK":
                    placement[record["worker"]] = placement.get(record["worker"], 0) + 1
                    compute = sum(span["stop"] - span["start"]
                                  for span in record.get("startstops", ())
                                  if span.get("action") == "compute")
                    kind = f"seconds_{kinds[record['key']]}"
                    placement[kind] = placement.get(kind, 0.0) + compute
        pending = [f for f in futures if not f.done()]
        if pending:
            client.cancel(pending)


def run_annual(blend, epw, out_dir, bake, settings=None, progress=None):
    """Run :func:`annual_steps` with ``settings`` (an ``AnnualSettings``) to the end (blocking)
    and return its result dict; ``progress(fraction, message)`` is called at each step."""
    result = {}
    for fraction, message in annual_steps(blend, epw, out_dir, bake, settings, result=result):
        if progress is not None:
            progress(fraction, message)
    return result


def local_worker_count(cpus=None, memory_bytes=None):
    """The local workers a job gets by default: one per CPU, as many as the free memory holds
    at ``WORKER_MEMORY_BYTES`` each, at least one.

    A bake spends much of its time in Blender's and Cycles' single-threaded set-up (opening the
    file, syncing the scene, building the BVH), so workers of one Cycles thread each keep every
    CPU busy where one worker of several threads leaves all but one idle through the set-up;
    each worker holds its own Blender, hence the memory bound.

    Parameters
    ----------
    cpus : int, optional
        CPUs this process may use (default: its CPU affinity, else ``os.cpu_count()``).
    memory_bytes : int, optional
        Free memory [B] (default: the free physical memory, where the system says).
    """
    if cpus is None:
        cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") \
            else (os.cpu_count() or 1)
    if memory_bytes is None:
        memory_bytes = _available_memory_bytes()
    count = max(1, int(cpus))
    if memory_bytes is not None:
        count = min(count, max(1, int(memory_bytes // WORKER_MEMORY_BYTES)))
    return count


def _available_memory_bytes():
    """Free physical memory [B], or None where the system does not say."""
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None
