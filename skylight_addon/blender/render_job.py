"""One render job for the CLI and the UI: sky, measurement set-up, sensors, camera image.

:func:`render_steps` is a generator that does the work in named steps and yields progress
``(fraction, message)`` between them; :func:`render_scene` runs it to the end (the CLI and
background mode), the "Render" operator advances it from a modal timer so the UI stays
responsive and Esc cancels between steps. Either way it is the same code. The steps:

1. :func:`_plan`: every input checked (camera, projection, sensors, output folder) before
   anything is rendered; sensors lying on surfaces lifted off them, sensors inside solids
   refused (``core.sensor_placement``);
2. :func:`_set_sky`: the sky spec made into the world and sun lamps (or the scene's kept);
3. :func:`_set_up_render`: Cycles set up for measurement (``render_setup``);
4. :func:`_measure_sensors`: the sensors sampled in independent batches (bakes of every sensor
   at once), to a fixed number of samples or until a precision is reached, each reading with
   its standard error (``core.sensor_batches``);
5. :func:`_render_camera`: the camera's picture as plain arrays;
6. the outputs written by ``core.outputs.render`` from those arrays into a hidden staging folder
   inside the output folder, and moved into place only when all of them exist, so a failure or
   a cancel leaves no half-written outputs.

The job produces arrays only; what the files hold and how they record their making
(``core.provenance``) is ``core.outputs.render``'s.
"""

import dataclasses
import platform
import time
from pathlib import Path

import bpy
import numpy as np
from mathutils import Vector

from ..core.atomic import (check_free, output_folder, remove_stale_staging, staging_folder,
                           staging_note, write_failure)
from ..core.compare.match import matched_image
from ..core.constants import K_LM_PER_W, LUMINANCE_WEIGHTS, SKYLIGHT_VERSION
from ..core.deprecation import warn_deprecated
from ..core.equirect import angles_from_direction
from ..core.errors import SkylightError
from ..core.ibl.resample import texture_illuminance_lux
from ..core.image_limits import check_render_size
from ..core.imageio import read_exr
from ..core.lighting import world_from_spec
from ..core.outputs.render import (STAGING_PREFIX, CameraImage, SensorReadings, SensorSet,
                                   output_names, write_render_outputs)
from ..core.provenance import Provenance, plain
from ..core.sensor_batches import SamplingPlan, stream_of
from ..core.sensor_points import read_sensor_points
from . import cameras, bake_portals, bake_sampling, scene_rays, sensor_bake, sensor_grids
from .render_setup import configure_measurement_render
from .world import apply_world, world_metadata, NORTH_KEY


@dataclasses.dataclass
class RenderOptions:
    """What a render job is asked for (``skylight render``'s options).

    Attributes
    ----------
    sky : str or None
        Sky spec for ``core.lighting.world_from_spec`` (``cie:12``, ``gensky:+s`` ...); None keeps
        the scene's world and lamps.
    site : core.site.Site or None
    when : datetime.datetime (aware) or None
    samples : int
        Camera samples per pixel; also the sensors' samples unless ``sensor_samples`` or
        ``precision`` is given.
    sensor_samples : int or None
        Samples per sensor (in 16 batches: ``core.sensor_batches.SamplingPlan.fixed``).
    precision : float or None
        Sample the sensors until their relative standard error is at most this [1] (0.02 is
        2 %) at ``precision_quantile``, or ``time_limit_s`` is reached; instead of
        ``sensor_samples``.
    precision_quantile : float
        Fraction of the sensors that must reach ``precision`` [1] (1: every sensor).
    time_limit_s : float or None
        Time limit of sampling to a precision [s]; none when None.
    resolution : (int, int) or None
        Image size (width, height) [px]; the scene's when None.
    camera_name : str or None
        Camera object to render; the scene camera when None.
    sensor_objects : list of str or None
        Sensor grid names; every grid in the scene when None.
    sensor_points_csv : str or None
        Extra sensors from a CSV of x,y,z,nx,ny,nz, after the grids'.
    images : bool
        Render the camera (False: sensors only).
    seed : int or None
        Cycles seed of the camera; the sensors' bakes take seeds hashed from it, the sky's
        stream and the bake's number (``core.sensor_batches.bake_seed``).
    device : {"CPU", "GPU"}
    camera_projection : str or None
        Override the camera's projection (``cameras.PROJECTIONS``: a Blender camera's, not a
        lens projection); fisheyes become square. ``projection`` is its deprecated spelling
        (accepted for one release).
    adaptive_threshold : float or None
        Adaptive sampling noise threshold; off when None.
    overwrite : bool
        Replace existing outputs in the output folder.
    command : str or None
        The command line, recorded in the outputs.
    sky_level : dict or None
        ``diffuse_horizontal_lux`` [lx] or ``zenith_luminance`` [cd/m2] for the sky.
    north_offset_deg : float or None
        Angle from the scene's +Y to true north, counter-clockwise seen from above [degrees];
        the scene's site setting (Scene.skylight_site) when None, else 0.
    texture_width : int or None
        Sky texture width [px]; the scene's site setting when None, else 2048.
    falsecolor_log : bool
        falsecolor.png on a log scale (True) or a linear one.
    falsecolor_range : (float, float) or None
        falsecolor.png's scale range [cd/m2]; chosen from the image when None.
    match : core.compare.match.PhotoMatch or None
        Render through a temporary camera matched to a photograph, posed by ``camera_name``'s
        camera if given (``cameras.add_matched_camera``), at the photograph's size.
    glare : bool
        Add the camera picture's glare indices to the summary (a fisheye camera's only).
    """
    sky: str = None
    site: object = None
    when: object = None
    samples: int = 256
    sensor_samples: int = None
    precision: float = None
    precision_quantile: float = 1.0
    time_limit_s: float = None
    resolution: tuple = None
    camera_name: str = None
    sensor_objects: list = None
    sensor_points_csv: str = None
    images: bool = True
    seed: int = 0
    device: str = "CPU"
    camera_projection: str = None
    adaptive_threshold: float = None
    overwrite: bool = False
    command: str = None
    sky_level: dict = None
    north_offset_deg: float = None
    texture_width: int = None
    falsecolor_log: bool = True
    falsecolor_range: tuple = None
    match: object = None
    glare: bool = False
    projection: str = None

    def __post_init__(self):
        if self.projection is not None:
            warn_deprecated("render_scene(projection=...)", "render_scene(camera_projection=...)")
            self.camera_projection, self.projection = self.projection, None


@dataclasses.dataclass
class _Plan:
    """What the checked inputs resolved to: the camera (or None), its view and resolution, the
    sensor sets without readings yet (at the points they are measured at), how they are sampled
    and the notes on moved sensors, the output folder and the files it will get."""

    camera: object
    view: dict
    resolution: tuple
    sensor_sets: list
    sampling: SamplingPlan
    notes: list
    out: Path
    names: list


def _resolve_sensors(scene, sensor_objects, sensor_points_csv):
    """(SensorSet without readings, grid object or None) in output order: the grids named in
    ``sensor_objects`` (every grid in the scene when None), then the CSV's points."""
    sets = []
    if sensor_objects is None:
        grids = sensor_grids.sensor_grids(scene)
    else:
        grids = [sensor_grids.find_sensor_grid(scene, name) for name in (sensor_objects or ())]
    for grid in grids:
        points, normals = sensor_grids.sensor_points(grid)
        if len(points):
            sets.append((SensorSet(grid.name, points, normals), grid))
    if sensor_points_csv is not None:
        points, normals = read_sensor_points(sensor_points_csv)
        sets.append((SensorSet(Path(sensor_points_csv).name, points, normals), None))
    return sets


def _resolve_camera(scene, camera_name, images):
    if not images:
        return None
    if camera_name:
        camera = scene.objects.get(camera_name)
        if camera is None or camera.type != "CAMERA":
            names = ", ".join(o.name for o in scene.objects if o.type == "CAMERA") or "none"
            raise SkylightError(f"no camera {camera_name!r} in the scene (cameras: {names})")
        return camera
    return scene.camera


def _site_setting(scene, name, default):
    """A value of the scene's site settings (Scene.skylight_site) where they are registered."""
    settings = getattr(scene, "skylight_site", None)
    return getattr(settings, name, default) if settings is not None else default


def _sampling_plan(options):
    """How the sensors are sampled: to ``precision``, else a fixed number of samples."""
    if options.precision is not None:
        return SamplingPlan.to_precision(options.precision, options.precision_quantile,
                                         options.time_limit_s)
    return SamplingPlan.fixed(options.sensor_samples or options.samples)


def _place_sensors(scene, sensor_sets):
    """Sensors lying on surfaces lifted off them, in place (``core.sensor_placement``); a sensor
    inside a solid is a SkylightError. Returns the notes on the moved ones."""
    if not sensor_sets:
        return []
    sets = [s for s, _ in sensor_sets]
    labels = [(s.label, number) for s in sets for number in range(1, len(s.points) + 1)]
    placement = scene_rays.place_sensors(scene, np.concatenate([s.points for s in sets]),
                                      np.concatenate([s.normals for s in sets]), labels)
    start = 0
    for sensor_set in sets:
        sensor_set.points = placement.points[start:start + len(sensor_set.points)]
        start += len(sensor_set.points)
    return placement.notes(labels)


def _plan(scene, out_dir, options):
    """Step 1: check every input and resolve the camera, its view and the sensors."""
    bpy.context.view_layer.update()  # object matrices current before reading positions
    sampling = _sampling_plan(options)
    camera = _resolve_camera(scene, options.camera_name, options.images)
    sensor_sets = _resolve_sensors(scene, options.sensor_objects, options.sensor_points_csv)
    if camera is None and not sensor_sets:
        raise SkylightError("nothing to render: the scene has no camera and no sensor grids "
                            "(add a camera, a sensor grid, or give --sensor-points)")
    notes = _place_sensors(scene, sensor_sets)
    view, resolution = None, options.resolution
    if camera is not None:
        if options.camera_projection is not None:
            square = cameras.set_projection(camera, options.camera_projection)
            if square and resolution is not None and resolution[0] != resolution[1]:
                raise SkylightError(f"fisheye renders are square; got --resolution "
                                    f"{resolution[0]}x{resolution[1]}")
            if square and resolution is None:
                size = min(scene.render.resolution_x, scene.render.resolution_y)
                resolution = (size, size)
        if resolution is None:  # rendered at 100 % (render_setup)
            width, height = check_render_size(scene.render.resolution_x,
                                              scene.render.resolution_y, "the scene's resolution")
        else:
            width, height = check_render_size(*resolution)
        view = cameras.camera_view(camera, int(width), int(height))
    names = output_names(camera is not None, bool(sensor_sets))
    out = check_free(out_dir, names, options.overwrite)
    return _Plan(camera, view, resolution, sensor_sets, sampling, notes, out, names)


def _set_sky(scene, options):
    """Step 2: the sky spec as the world and sun lamps (or the scene's own world kept); returns
    the lighting's metadata for the record."""
    if options.sky is None:
        if scene.world is None:
            raise SkylightError("the scene has no world (sky); give --sky or generate one")
        return world_metadata(scene.world)
    north = options.north_offset_deg
    if north is None:
        north = float(_site_setting(scene, "north_offset_deg", 0.0))
    width = options.texture_width
    if width is None:
        width = int(_site_setting(scene, "texture_width", 2048))
    try:
        lighting = world_from_spec(options.sky, options.site, options.when, width=width,
                                   north_offset_deg=north, **(options.sky_level or {}))
    except (ValueError, KeyError) as err:
        raise SkylightError(f"cannot make sky {options.sky!r}: {err}") from None
    apply_world(scene, lighting)
    metadata = dict(lighting.metadata)
    if metadata.get("diffuse_horizontal_lux") is None:  # an image sky: its texture's own Dv

        metadata["diffuse_horizontal_lux"] = texture_illuminance_lux(lighting.texture)
    return metadata


def _set_up_render(scene, plan, options):
    """Step 3: Cycles set up for measurement; returns the settings for the record."""
    bpy.context.view_layer.update()  # the new sun lamps' matrices
    if any(grid is not None for _, grid in plan.sensor_sets):
        sensor_grids.ensure_illuminance_aov(bpy.context.view_layer)
    settings = configure_measurement_render(scene, options.samples, seed=options.seed,
                                            device=options.device,
                                            adaptive_threshold=options.adaptive_threshold,
                                            resolution=plan.resolution)
    if plan.sensor_sets:
        bake = bake_sampling.BakeSettings()
        settings["sensor_sampling"] = plan.sampling.as_record()
        if plan.sampling.target is None:
            settings["sensor_samples"] = plan.sampling.batches * plan.sampling.batch_samples
        settings["sensor_sky_sampling"] = bake_sampling.sky_sampling_method(scene, bake)
        _, portals = bake_portals.window_portal_plan(scene, bake)
        settings["sensor_bake"] = {"sampling_pattern": bake_sampling.bake_sampling_pattern(scene, bake),
                                   "window_portals": portals["portal_lamps"],
                                   "window_portal_plan": portals,
                                   "seeds": "bake k: core.sensor_batches.bake_seed(seed, "
                                            "stream, k)",
                                   "stream": _stream(options)}
    return settings


def _sun_position(scene):
    """Zenith and azimuth (true, clockwise from north) [degrees] of the strongest sun lamp, or None.

    The lamp's world direction is turned back by the world's north offset, so the azimuth is the
    site's compass azimuth whatever the building's orientation.
    """
    lamps = [obj for obj in scene.objects
             if obj.type == "LIGHT" and obj.data.type == "SUN" and not obj.hide_render]
    if not lamps:
        return None
    lamp = max(lamps, key=lambda obj: float(obj.data.energy))
    to_sun = lamp.matrix_world.to_3x3() @ Vector((0.0, 0.0, 1.0))
    zenith, world_azimuth = angles_from_direction(np.asarray(to_sun, dtype=np.float64))
    north = float(scene.world.get(NORTH_KEY, 0.0)) if scene.world is not None else 0.0
    return {"zenith_deg": float(zenith), "azimuth_deg": float((world_azimuth + north) % 360.0),
            "elevation_deg": 90.0 - float(zenith), "lamp": lamp.name,
            "strength_w_m2": float(lamp.data.energy),
            "normal_illuminance_lux": K_LM_PER_W * float(lamp.data.energy)}


def _stream(options):
    """The sensors' stream of random numbers (``core.sensor_batches.bake_seed``): the sky's,
    so that the skies of one seed do not share their random numbers."""
    return stream_of(options.sky if options.sky is not None else "scene world")


def _measure_sensors(scene, plan, options):
    """Step 4: every sensor sampled together (``sensor_bake.measure_sensors``: bakes of all the
    sets at once), the readings and their standard errors split back into the sets; the grids
    keep them for the viewport. A generator of ``(fraction, message)`` after each bake that
    returns the SensorReadings."""
    started = time.time()
    sets = [s for s, _ in plan.sensor_sets]
    points = np.concatenate([s.points for s in sets])
    normals = np.concatenate([s.normals for s in sets])
    sampling = yield from sensor_bake.measure_sensors(scene, points, normals, plan.sampling,
                                                  seed=options.seed, stream=_stream(options))
    lux, stderr = sampling.lux, sampling.lux_stderr
    start = 0
    for sensor_set, grid in plan.sensor_sets:
        end = start + len(sensor_set.points)
        sensor_set.lux, sensor_set.lux_stderr = lux[start:end], stderr[start:end]
        start = end
        if grid is not None:
            sensor_grids.store_illuminance(grid, sensor_set.lux, sensor_set.lux_stderr)
    return SensorReadings(sets, round(time.time() - started, 3), sampling=sampling.as_record())


def _render_camera(scene, plan, staging):
    """Step 5: render the camera into a multilayer EXR (all passes, row 0 at the top) in the
    staging folder and read it back as a CameraImage (the Illuminance AOV where sensor grids
    are in the scene)."""
    started = time.time()
    render = scene.render
    settings = render.image_settings
    has_media = hasattr(settings, "media_type")  # 5.0: multilayer is a media type
    saved = (scene.camera, render.filepath, settings.file_format, settings.color_depth,
             render.use_compositing, render.use_sequencer,
             settings.media_type if has_media else None)
    target = Path(staging) / "camera_raw.exr"
    try:
        scene.camera = plan.camera
        if has_media:
            settings.media_type = "MULTI_LAYER_IMAGE"
        settings.file_format = "OPEN_EXR_MULTILAYER"
        settings.color_depth = "32"
        render.use_compositing = False
        render.use_sequencer = False
        render.filepath = str(target)
        bpy.ops.render.render(write_still=True)
    finally:
        if has_media:
            settings.media_type = saved[6]
        (scene.camera, render.filepath, settings.file_format, settings.color_depth,
         render.use_compositing, render.use_sequencer) = saved[:6]
    if not target.is_file():
        raise SkylightError("Cycles wrote no image; check the scene renders")
    channels, _ = read_exr(target)
    target.unlink()

    def find(suffix):
        keys = [k for k in channels if k.endswith(suffix)]
        return channels[keys[0]] if keys else None

    rgb = [find(f"Combined.{c}") for c in "RGB"]
    if any(c is None for c in rgb):
        raise SkylightError(f"the render holds no Combined pass (channels: {sorted(channels)})")
    aov = None
    if any(grid is not None for _, grid in plan.sensor_sets):
        for suffix in ("V", "X"):  # a value AOV's one channel, named by the Blender release
            if aov is None:
                aov = find(f"{sensor_grids.ILLUMINANCE_AOV}.{suffix}")
    return CameraImage(np.stack(rgb, axis=-1), plan.view, aov, round(time.time() - started, 3))


def _daylight_levels(scene, lighting):
    """The unobstructed levels the scene is lit by: the sky's horizontal illuminance Dv (sun
    excluded) and the sun lamp's normal illuminance E_n [lx] (None where unknown: a world that
    skylight did not make)."""
    sun = _sun_position(scene)
    dv = lighting.get("diffuse_horizontal_lux")
    return {"sky_diffuse_horizontal_lux": None if dv is None else float(dv),
            "sun_normal_lux": 0.0 if sun is None else sun["normal_illuminance_lux"]}


def _provenance(scene, options, lighting, settings):
    """How the job's outputs are made (``core.provenance``)."""
    sky = options.sky if options.sky is not None else lighting.get(
        "sky", lighting.get("spec", "scene world"))
    return Provenance.of(options.command or "render_scene", sky, options.site, options.when,
                         inputs=[bpy.data.filepath] if bpy.data.filepath else [],
                         settings={"render": settings, "sun": _sun_position(scene),
                                   "lighting": lighting,
                                   "luminance_weights": list(LUMINANCE_WEIGHTS)})


def render_steps(scene, out_dir, result=None, **options):
    """Do a render job step by step, yielding ``(fraction_done, message)`` (the module doc's
    steps; ``options`` are :class:`RenderOptions`'). ``result``, a dict, is filled with
    ``out_dir``, ``files`` and ``summary`` at the end. A camera whose projection the job
    overrides gets its own settings back."""
    options = RenderOptions(**options)
    camera = matched = None
    if options.match is not None and options.images:
        if options.camera_projection is not None or options.resolution is not None:
            raise SkylightError("a camera matched to a photograph renders the photograph's own "
                                "projection and size; leave out --camera-projection and "
                                "--resolution")
        base = _resolve_camera(scene, options.camera_name, True) if options.camera_name else None
        matched = cameras.add_matched_camera(scene, options.match, base)
        width, height = cameras.matched_size(matched)
        options = dataclasses.replace(options, camera_name=matched.name,
                                      resolution=(width, height))
    elif options.camera_projection is not None and options.images:
        camera = _resolve_camera(scene, options.camera_name, True)
    saved = cameras.projection_state(camera) if camera is not None else None
    try:
        yield from _steps(scene, out_dir, options, result)
    finally:
        if saved is not None:
            cameras.restore_projection(camera, saved)
        if matched is not None:
            cameras.remove_camera(matched)


def _steps(scene, out_dir, options, result):
    """The steps; an output folder the job made is removed again when the job fails and the
    folder is still empty (``core.atomic.output_folder``: the user's folders are left as they
    were)."""
    with output_folder(out_dir):
        yield from _job(scene, out_dir, options, result)


def _job(scene, out_dir, options, result):
    started = time.time()
    plan = _plan(scene, out_dir, options)
    stale = staging_note(plan.out, remove_stale_staging(plan.out, STAGING_PREFIX)[1])
    if options.glare and (plan.camera is None or plan.view["projection"] == "perspective"):
        raise SkylightError("glare indices need the images of a fisheye camera: render with "
                            "--camera-projection fisheye-equidistant (Camera Projection), or add "
                            "an eye camera (Render > Glare); leave out --glare otherwise")
    if options.sky is not None:
        yield 0.02, f"making sky {options.sky}"
    lighting = _set_sky(scene, options)
    settings = _set_up_render(scene, plan, options)
    provenance = _provenance(scene, options, lighting, settings)
    with staging_folder(plan.out, STAGING_PREFIX) as folder:
        staging = folder.path
        readings = image = None
        steps = (1 if plan.sensor_sets else 0) + (1 if plan.camera is not None else 0)
        if plan.sensor_sets:
            count = sum(len(s.points) for s, _ in plan.sensor_sets)
            labels = ", ".join(s.label for s, _ in plan.sensor_sets)
            yield 0.05, f"measuring {count} sensors ({labels})"
            span = 0.9 / steps
            measuring = _measure_sensors(scene, plan, options)
            while True:
                try:
                    fraction, message = next(measuring)
                except StopIteration as done:
                    readings = done.value
                    break
                yield 0.05 + span * fraction, message
        if plan.camera is not None:
            yield 0.05 + 0.9 * (steps - 1) / steps, f"rendering camera {plan.camera.name}"
            image = matched_image(_render_camera(scene, plan, staging))
        summary = {"versions": {"skylight": SKYLIGHT_VERSION, "blender": bpy.app.version_string,
                                "python": platform.python_version(), "numpy": np.__version__},
                   "daylight": _daylight_levels(scene, lighting)}
        notes = list(plan.notes) + ([stale] if stale else [])
        portals = settings.get("sensor_bake", {}).get("window_portal_plan", {})
        if portals.get("portals"):
            notes.append(portals["text"])
        notes += ((lighting or {}).get("weather") or {}).get("notes", [])  # water, sun time
        if plan.camera is None and options.images:
            notes.append("the scene has no camera: sensors only, no images")
        if notes:
            summary["notes"] = notes
        summary["render_seconds"] = round(time.time() - started, 3)
        try:
            summary = write_render_outputs(staging, provenance, image, readings,
                                           options.falsecolor_log, options.falsecolor_range,
                                           summary, glare=options.glare)
        except OSError as err:
            raise write_failure(err, plan.out, "the render's outputs") from None
        yield 0.97, "writing outputs"
        try:
            written = folder.move_into(plan.out, plan.names, options.overwrite)
        except OSError as err:
            raise write_failure(err, plan.out, "the render's outputs") from None
    if result is not None:
        result.update({"out_dir": str(plan.out), "files": written,
                       "summary": plain({**provenance.as_record(), **summary})})
    yield 1.0, f"done: {len(written)} files in {plan.out}"


def render_scene(scene, out_dir, **options):
    """Run :func:`render_steps` to the end (blocking) and return its result dict.

    ``progress`` (optional callable ``(fraction, message)``) is called at each step.
    """
    progress = options.pop("progress", None)
    result = {}
    for fraction, message in render_steps(scene, out_dir, result=result, **options):
        if progress is not None:
            progress(fraction, message)
    return result
