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
   need no shared folder (the job is a task the batches depend on). Each batch is a task with its own key; a worker lost mid-task makes
   the scheduler run its batch again elsewhere, and each result is written into its own rows
   once (``plan.assemble``);
3. the hourly illuminance (``core.annual.illuminance``), the metrics
   (``core.annual.metrics``) and the files (``core.annual.outputs``) written into a hidden
   staging folder in the output folder and moved into place only when all exist: a failure or
   a cancel (Ctrl-C, Esc) leaves no half-written outputs.
"""

import os
import time
from pathlib import Path

import bpy
import numpy as np

from ..core.annual import metrics, plan
from ..core.annual.illuminance import centre_patches, hourly_illuminance, sun_records
from ..core.annual.outputs import ANNUAL_FILES, write_annual_outputs
from ..core.annual.sky_matrix import sky_matrix
from ..core.atomic import staging_folder
from ..core.constants import SKYLIGHT_VERSION
from ..core.errors import SkylightError
from ..core.outputs.render import prepare_out_dir
from ..core.provenance import Provenance, plain
from ..core.weather import read_weather
from . import annual_rays, sensors
from .annual_bake import worker_threads
from .blendfile import open_blend
from .console import blender_stdout_to

#: Node types whose light would be in every coefficient.
_EMITTERS = ("ShaderNodeEmission",)
#: The local workers' preload (their own bpy module found first).
WORKER_PRELOAD = "skylight_addon.core.annual.worker_path"
#: Default number of local worker processes.
DEFAULT_WORKERS = 2
#: Bakes per task (a task also opens its copy of the .blend once).
BAKES_PER_TASK = 8
#: Direct suns per task (one render of rays, or one bake each).
SUNS_PER_TASK = 512
#: Node types whose output depends on the ray's type or path.
_RAY_DEPENDENT = ("ShaderNodeLightPath",)
#: How each direct method is recorded.
DIRECT_METHODS = {"rays": "camera rays from the sensors toward the suns, 1 sample (annual_rays)",
                  "bake": "one bake per sun, Sun lamp of diameter 0, 1 sample"}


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
        if obj.type == "MESH" and not obj.hide_render and not sensors.is_sensor_grid(obj):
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
    grids = ([sensors.find_sensor_grid(scene, name) for name in sensor_objects]
             if sensor_objects else sensors.sensor_grids(scene))
    if not grids:
        raise SkylightError(f"{blend} has no sensor grid; add one (Daylight > Sensors) and save "
                            "the file")
    points, normals, names = [], [], []
    for grid in grids:
        p, n = sensors.sensor_points(grid)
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
    """A Dask client on ``scheduler``, or on a LocalCluster of ``workers`` processes."""

    def __init__(self, scheduler, workers):
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise SkylightError("the annual job needs Dask: pip install 'dask[distributed]'") \
                from None
        self.local = scheduler is None
        self.cluster = None
        if self.local:
            self.workers = int(workers or local_worker_count())
            self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                        processes=True, dashboard_address=None,
                                        preload=[WORKER_PRELOAD])
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as err:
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


def annual_steps(blend, epw, out_dir, bake, result=None, mf=1, samples=1024, seed=0,
                 scheduler=None, workers=None, overwrite=False, sensor_objects=None, command=None,
                 bakes_per_task=BAKES_PER_TASK, suns_per_task=SUNS_PER_TASK, inputs=None):
    """Do an annual job step by step, yielding ``(fraction_done, message)`` (module docstring).

    Parameters
    ----------
    blend, epw : path
        The scene (with sensor grids) and the weather file (EPW or WEA).
    out_dir : path
        Output folder (created); existing outputs are replaced only with ``overwrite``.
    mf : int
        Reinhart subdivision of the sky: 1, 2 or 4.
    samples : int
        Cycles samples per sensor in every bake.
    seed : int
    scheduler : str or None
        A Dask scheduler's address; None: a local cluster.
    workers : int or None
        Local worker processes (default 2).
    sensor_objects : list of str or None
        Sensor grids to measure; every grid when None.
    command : str or None
        The command line, for the record.
    bake : callable
        The task run for each batch: ``annual_bake.bake_batch`` through a function of a module
        that does not import bpy when it loads (``cli.annual.bake_task``), since a Dask worker
        loads the task's function in another thread than the one that runs it.
    bakes_per_task, suns_per_task : int
        Sky or indirect sun bakes, and direct suns, in one task.
    result : dict, optional
        Filled with ``out_dir``, ``files`` and ``summary`` at the end.
    inputs : tuple or None
        :func:`scene_inputs` of the scene ``blend`` holds, read already (the UI's open file,
        saved to ``blend``); None opens ``blend`` here to read them.
    """
    started = time.time()
    if int(mf) not in (1, 2, 4):
        raise SkylightError(f"--mf {mf}: the Reinhart subdivision is 1 (145 patches), 2 (577) "
                            "or 4 (2305)")
    if int(samples) < 1:
        raise SkylightError("--samples must be at least 1")
    if workers is not None and int(workers) < 1:
        raise SkylightError("--workers must be at least 1")
    blend = Path(blend)
    data = read_weather(epw)
    out = prepare_out_dir(out_dir, ANNUAL_FILES, overwrite)
    yield 0.01, f"sky matrix of {Path(epw).name} (MF {mf})"
    sky = sky_matrix(data, int(mf))
    if inputs is None:
        inputs = _read_scene(blend, sensor_objects)
    points, normals, grids, channels, north, method = inputs
    suns = sun_records(sky)
    centres = centre_patches(sky)
    cluster = _Cluster(scheduler, workers)
    try:
        threads = worker_threads(cluster.workers) if cluster.local else 0
        job = plan.CoefficientJob(blend.read_bytes(), blend.name, points, normals, int(mf),
                                  int(samples), channels, threads, north,
                                  texture_width=min(256 * int(mf), 512), direct_method=method)
        batches = plan.plan_batches(job, sky.sun_direction[suns], centres, seed=seed,
                                    bakes_per_batch=bakes_per_task, suns_per_batch=suns_per_task)
        yield 0.03, (f"{len(batches)} tasks on {cluster.workers} Dask workers: "
                     f"{len(points)} sensors, {len(sky.sky[0])} patches, {len(suns)} suns, "
                     f"{len(centres)} sun patches")
        results = {}
        for fraction, message in _run_batches(cluster.client, bake, job, batches, results):
            yield 0.03 + 0.9 * fraction, message
        coefficients_s = time.time() - started
        coefficients = plan.assemble(job, batches, results, len(suns), centres)
    finally:
        cluster.close()
    yield 0.94, "hourly illuminance and metrics"
    t0 = time.time()
    hourly = hourly_illuminance(coefficients, sky)
    records = _records(data)
    records["occupied"] = metrics.occupied(records["start_hour"])
    records["daylight_hours"] = metrics.daylight_hours(sky.diffuse_horizontal_lux)
    per_sensor = metrics.sensor_metrics(hourly.total, hourly.direct_sun, records["occupied"])
    grid = metrics.grid_metrics(per_sensor, hourly.total, records["daylight_hours"])
    product_s = time.time() - t0
    provenance = Provenance.of(
        command or "run_annual", sky=f"{data.format.lower()}:{data.path}", site=data.site,
        inputs=[str(blend), str(epw)],
        settings={"mf": int(mf), "samples": int(samples), "seed": int(seed),
                  "sky_patches_per_bake": channels, "direct_sun": DIRECT_METHODS[method],
                  "scheduler": scheduler or "local",
                  "workers": cluster.workers, "cycles_threads_per_worker": threads,
                  "blender": bpy.app.version_string, "grids": grids,
                  "north_offset_deg": north, "time_convention": data.time_convention,
                  "sky_matrix": "gendaymtx's Perez sky (core.annual.sky_matrix)"})
    summary = {"versions": {"skylight": SKYLIGHT_VERSION, "blender": bpy.app.version_string},
               "counts": {"records": len(data), "sensors": len(points), "tasks": len(batches),
                          "sky_patches": len(sky.sky[0]), "suns": len(suns),
                          "sun_patches": len(centres)},
               "seconds": {"coefficients": round(coefficients_s, 3),
                           "illuminance_and_metrics": round(product_s, 3)}}
    with staging_folder(out, ".skylight-annual-") as folder:
        document = write_annual_outputs(folder.path, provenance, records, (points, normals),
                                        hourly, per_sensor, grid, coefficients, sky, summary)
        yield 0.98, "writing outputs"
        written = folder.move_into(out, ANNUAL_FILES, overwrite)
    if result is not None:
        result.update({"out_dir": str(out), "files": written,
                       "summary": plain({**provenance.as_record(), **document})})
    yield 1.0, f"done: {len(written)} files in {out} ({time.time() - started:.0f} s)"


def _run_batches(client, bake, job, batches, results):
    """Submit every batch under its key and gather each result once, yielding progress; a
    cancel (KeyboardInterrupt, or the generator closed) cancels what is still queued."""
    from dask.distributed import as_completed
    from toolz import identity  # a dependency of Dask

    # The job is a task of its own, not scattered data: the scheduler can make it again on
    # another worker when the one holding it is lost.
    shared = client.submit(identity, job, key=f"skylight-annual-{job.digest}-job")
    futures = [client.submit(bake, shared, batch, key=batch.key) for batch in batches]
    kinds = {batch.key: batch.kind for batch in batches}
    try:
        for done, future in enumerate(as_completed(futures), start=1):
            results[future.key] = future.result()
            yield done / len(futures), f"task {done}/{len(futures)} ({kinds[future.key]})"
    finally:
        pending = [f for f in futures if not f.done()]
        if pending:
            client.cancel(pending)


def run_annual(blend, epw, out_dir, bake, progress=None, **options):
    """Run :func:`annual_steps` to the end (blocking) and return its result dict;
    ``progress(fraction, message)`` is called at each step."""
    result = {}
    for fraction, message in annual_steps(blend, epw, out_dir, bake, result=result, **options):
        if progress is not None:
            progress(fraction, message)
    return result


def local_worker_count():
    """The local workers a job gets by default: two, or one on a single CPU."""
    return min(DEFAULT_WORKERS, os.cpu_count() or 1)
