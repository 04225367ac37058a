"""One batch of daylight coefficients (``core.annual.plan``), measured by skylight's sensor bake
or, for the direct suns, by a render of rays (``annual_rays``).

:func:`bake_batch` is the task a worker runs (in a Dask worker process, with the bpy module):
it opens its own copy of the job's .blend, switches the scene's lamps off and sets Cycles up
for measurement exactly as a single render (``render_setup.configure_measurement_render``) with
the job's samples, then measures its batch:

* sky patches, up to three per bake: a world texture holding each patch's exact share of every
  texel (``core.annual.reinhart.patch_texture``) in one channel, through ``world.apply_world``
  as any sky; the world keeps its importance map, which aims the bake's light samples at the
  patches (the ground, which would take most of them, is baked alone). The sensors' bake
  (``sensor_bake.measure_channel_illuminance``) reads each channel;
* indirect suns, one per bake: a white Sun lamp of 0.533 degrees and 1 lx normal illuminance
  alone over a black world, the bake's indirect pass;
* direct suns, every bounce limit 0 (each sensor counts only the light that reaches it straight
  from the sun, through glazing that passes rays unrefracted, as the Transparent BSDF does: a
  refracting Glass BSDF stops Cycles' shadow rays): with the job's ``rays`` method one render
  for the whole batch (``annual_rays``); with ``bake`` one bake per sun of a Sun lamp of
  diameter 0 at one sample, which is exact (a point source and a fixed shadow ray: more
  samples only move the ray within the sensor's 1 cm patch).

* with the job's ``render`` sky method, one pass of every sky patch and indirect sun in one
  render (``annual_camera``) at the job's ``pass_samples``.

A scene that is not grey gets one sky patch per bake in white light. The world, the lamps and
the settings changed here belong to the worker's own copy of the file, never the user's.
"""

import hashlib
import os
import tempfile
from pathlib import Path

import bpy
import numpy as np

from ..core.annual import reinhart
from ..core.annual import glare
from ..core.annual.plan import HEMISPHERE, VIEW_CELLS
from ..core.constants import LUMINANCE_WEIGHTS, SUN_ANGULAR_DIAMETER_DEG
from ..core.errors import SkylightError
from ..core.sun_path import site_to_world
from ..core.world import SunLamp, WorldLighting
from . import annual_camera, annual_rays, sensor_bake
from .blendfile import open_blend
from .console import blender_stdout_to
from .render_setup import configure_measurement_render, resolve_device
from .world import apply_world

#: The ground patch's samples per sensor, in the job's: it lights a room through its windows
#: from below the horizon, so a sample aimed at it reaches a sensor only by way of the ceiling
#: and the window (13 % noise per sensor at 1024 samples on the office, 2.4 % in the median of
#: the 40 sky patches that give most light), and it is half of a sunless hour's light there:
#: alone it made 99 % of such an hour's noise.
GROUND_SAMPLES_FACTOR = 16
#: Width of the black world behind the suns [px].
_BLACK_WIDTH = 64
#: Files this process wrote, by the content's hash.
_BLEND_FILES = {}


def _blend_file(job):
    """A file of this process holding the job's .blend (written once per content)."""
    digest = hashlib.sha256(job.blend).hexdigest()[:16]
    path = _BLEND_FILES.get(digest)
    if path is None or not Path(path).is_file():
        folder = Path(tempfile.mkdtemp(prefix="skylight-annual-"))
        path = folder / Path(job.blend_name).name
        path.write_bytes(job.blend)
        _BLEND_FILES[digest] = path
    return path


def _lamps_off(scene):
    """Keep only the coefficient's own light: every lamp of the scene is left out of renders."""
    for obj in scene.objects:
        if obj.type == "LIGHT":
            obj.hide_render = True


def _direct_only(scene):
    """Every bounce limit 0: each sensor counts the light straight from the source."""
    cycles = scene.cycles
    cycles.max_bounces = cycles.diffuse_bounces = cycles.glossy_bounces = 0
    cycles.transmission_bounces = cycles.volume_bounces = 0


def _groups(items, size):
    """Items in bakes of ``size``; the ground, which outshines any sky patch, in a bake of its
    own (the light samples go to the patches of a bake in proportion to their luminance)."""
    alone = [(0,)] if 0 in items and size > 1 else []
    rest = [item for item in items if not alone or item != 0]
    return alone + [tuple(rest[i:i + size]) for i in range(0, len(rest), size)]


def _sky_lighting(job, patches):
    """A world holding each patch of ``patches`` in its own channel, or one patch in white."""
    width = job.texture_width
    texture = np.zeros((width // 2, width, 3), dtype=np.float32)
    for channel, patch in enumerate(patches):
        share = reinhart.patch_texture(job.mf, patch, width)
        if len(patches) == 1:
            texture += share[..., None]
        else:
            texture[..., channel] = share
    return WorldLighting(texture, [], {"sky": f"Reinhart MF {job.mf} patches {list(patches)}"},
                         job.north_offset_deg)


def _sun_lighting(job, direction, angular_diameter_deg):
    """A white Sun lamp of 1 lx toward ``direction`` (site axes) over a black world."""
    texture = np.zeros((_BLACK_WIDTH // 2, _BLACK_WIDTH, 3), dtype=np.float32)
    lamp = SunLamp("sun", np.asarray(direction, dtype=np.float64), 1.0, angular_diameter_deg)
    return WorldLighting(texture, [lamp], {"sky": "sun coefficient"}, job.north_offset_deg)


def _bake(job, scene, lighting, seed, indirect_only=False, samples=None):
    """The sensors' lux per channel (N, 3) under ``lighting``, baked with Cycles seed ``seed``.

    The world's texture is read texel by texel (closest, not linear, interpolation): a patch
    texture's texels hold its exact shares, which linear filtering would spread a texel into
    the neighbouring patches (1.3 % per MF 1 patch in the median and 12 % at most on an open
    sensor at 1024 samples, against 0.13 % and 0.85 % read texel by texel)."""
    world = apply_world(scene, lighting, pack=False)
    for node in world.node_tree.nodes:
        if node.bl_idname == "ShaderNodeTexEnvironment":
            node.interpolation = "Closest"
    bpy.context.view_layer.update()
    scene.cycles.seed = seed
    return sensor_bake.measure_channel_illuminance(scene, job.points, job.normals, samples,
                                               indirect_only=indirect_only)


def _white(lux):
    """A white light's illuminance from the channels' [lx]."""
    return lux @ np.asarray(LUMINANCE_WEIGHTS)


def _sky_rows(job, batch, scene):
    rows = []
    for index, group in enumerate(_groups(batch.items, job.channels)):
        samples = job.samples * GROUND_SAMPLES_FACTOR if group == (0,) else None
        lux = _bake(job, scene, _sky_lighting(job, group), batch.seed + index, samples=samples)
        rows.extend([_white(lux)] if len(group) == 1 else [lux[:, c] for c in range(len(group))])
    return rows


def _indirect_rows(job, batch, scene):
    return [_white(_bake(job, scene, _sun_lighting(job, direction, SUN_ANGULAR_DIAMETER_DEG),
                         batch.seed + index, indirect_only=True))
            for index, direction in enumerate(batch.items)]


def _direct_rows(job, batch, scene):
    if job.direct_method == "rays":
        if not annual_rays.ray_camera_available():
            raise SkylightError(f"this worker's Blender {bpy.app.version_string} has no custom "
                                "cameras (4.5 and later); give the workers the client's bpy")
        annual_rays.prepare_scene(scene)
        directions = site_to_world(np.asarray(batch.items), job.north_offset_deg)
        return annual_rays.direct_sun_coefficients(scene, job.points, job.normals, directions)
    _direct_only(scene)
    scene.cycles.samples = 1
    return [_white(_bake(job, scene, _sun_lighting(job, direction, 0.0), batch.seed + index))
            for index, direction in enumerate(batch.items)]


def _hemisphere_rows(job, batch, scene):
    """One pass of the ``render`` method: the sky patches' rows, then the indirect suns'."""
    if not annual_rays.ray_camera_available():
        raise SkylightError(f"this worker's Blender {bpy.app.version_string} has no custom "
                            "cameras (4.5 and later); give the workers the client's bpy")
    scene.cycles.samples = int(job.pass_samples)
    sky, indirect = annual_camera.hemisphere_coefficients(
        scene, job.mf, np.asarray(batch.items).reshape(-1, 3), job.points, job.normals,
        job.north_offset_deg)
    return np.concatenate([sky, indirect])


def _view_cell_rows(job, batch, scene):
    """A view's cells' transmittance from its eye (``core.annual.glare.view_cells``)."""
    if not annual_rays.ray_camera_available():
        raise SkylightError(f"this worker's Blender {bpy.app.version_string} has no custom "
                            "cameras (4.5 and later); annual glare needs them")
    eye, line_of_sight, up = (np.asarray(v, dtype=np.float64) for v in batch.items)
    cells, _ = glare.view_cells(line_of_sight, up)
    annual_rays.prepare_scene(scene)
    return _transmittance(scene, eye, cells)


def _transmittance(scene, eye, directions):
    """T of rays from ``eye`` toward each of ``directions`` (M,) [-], a render of rays."""
    out = np.empty(len(directions))
    for start in range(0, len(directions), annual_rays.MAX_SUNS_PER_RENDER):
        part = directions[start:start + annual_rays.MAX_SUNS_PER_RENDER]
        out[start:start + len(part)] = annual_rays.transmittance(scene, eye[None], part)[0]
    return out


_ROWS = {"sky": _sky_rows, "sun-indirect": _indirect_rows, "sun-direct": _direct_rows,
         HEMISPHERE: _hemisphere_rows, VIEW_CELLS: _view_cell_rows}


def bake_batch(job, batch):
    """The coefficients of ``batch`` (``core.annual.plan.Batch``) for ``job``
    (``CoefficientJob``): an array (items, sensors) [lx per unit texel value or per lx of the
    sun's normal illuminance]."""
    with blender_stdout_to("devnull"):
        open_blend(_blend_file(job))
        scene = bpy.context.scene
        _lamps_off(scene)
        configure_measurement_render(scene, job.samples, seed=batch.seed, threads=job.threads,
                                     device=task_device(job, batch))
        rows = _ROWS[batch.kind](job, batch, scene)
    if batch.kind in (HEMISPHERE, VIEW_CELLS):
        return np.asarray(rows, dtype=np.float64)
    return np.asarray(rows, dtype=np.float64).reshape(len(batch.items), len(job.points))


def task_device(job, batch):
    """The device a batch renders on: the job's, except that the custom (OSL) cameras of the
    render method and the direct suns' rays run on the CPU or through OptiX only, so that a
    GPU of another backend leaves those tasks to the CPU."""
    kind, backend, _ = resolve_device(job.device)
    cameras = batch.kind == HEMISPHERE or (batch.kind == "sun-direct"
                                           and job.direct_method == "rays")
    if kind == "GPU" and cameras and backend != "OPTIX":
        return "CPU"
    return kind


def worker_threads(workers):
    """Cycles threads for each of ``workers`` local workers sharing this machine's CPUs."""
    return max(1, (os.cpu_count() or 1) // max(1, int(workers)))
