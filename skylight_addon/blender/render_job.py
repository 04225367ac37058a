"""One render job for the CLI and the UI: sky, measurement set-up, sensors, images, outputs.

:func:`render_steps` is a generator that does the work in steps and yields progress
``(fraction, message)`` between them; :func:`render_scene` runs it to the end (the CLI and
background mode), the "Render" operator advances it from a modal timer so the UI stays
responsive and Esc cancels between steps. Either way it is the same code.

Every input is checked before anything is rendered; outputs are written into a hidden staging
folder inside ``out_dir`` and moved into place only when all of them exist, so a failure or a
cancel leaves no half-written outputs.
"""

import json
import os
import platform
import shutil
import tempfile
import time
from pathlib import Path

import bpy
import numpy as np
from mathutils import Vector

from ..core.constants import K_LM_PER_W, LUMINANCE_WEIGHTS, SKYLIGHT_VERSION
from ..core.errors import SkylightError
from ..core.outputs.falsecolor import write_falsecolor
from ..core.outputs.heatmap import write_heatmap
from ..core.outputs.statistics import (illuminance_statistics, luminance_statistics,
                                       write_illuminance_csv)
from ..core.sensor_points import read_sensor_points
from . import cameras, sensors
from .render_setup import configure_measurement_render

#: The files a job can write into its output folder.
OUTPUT_FILES = ("luminance.exr", "luminance.hdr", "falsecolor.png", "illuminance.csv",
                "illuminance.png", "summary.json")


def _json_safe(value):
    """``value`` with plain JSON types only: numpy scalars and arrays as numbers and lists, a
    non-finite number (the uniformity of an unlit grid) as None, which strict JSON readers
    accept (``NaN`` is not JSON), anything else as its text."""
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    return str(value)


def _prepare_out_dir(out_dir, names, overwrite):
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise SkylightError(f"output {out} is a file, not a folder; choose a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise SkylightError(f"cannot create output folder {out}: {err.strerror}") from None
    if not os.access(out, os.W_OK):
        raise SkylightError(f"output folder {out} is not writable; choose another one")
    clashes = [n for n in names if (out / n).exists()]
    if clashes and not overwrite:
        raise SkylightError(f"{out} already holds {', '.join(clashes)}; choose another folder or "
                            "allow overwriting (--overwrite)")
    return out


def _resolve_sensors(scene, sensor_objects, sensor_points_csv):
    """List of (label, points, normals, grid object or None) in output order: the grids named in
    ``sensor_objects`` (every grid in the scene when None), then the CSV's points."""
    sets = []
    if sensor_objects is None:
        grids = sensors.sensor_grids(scene)
    else:
        grids = [sensors.find_sensor_grid(scene, name) for name in (sensor_objects or ())]
    for grid in grids:
        points, normals = sensors.sensor_points(grid)
        if len(points):
            sets.append((grid.name, points, normals, grid))
    if sensor_points_csv is not None:
        points, normals = read_sensor_points(sensor_points_csv)
        sets.append((Path(sensor_points_csv).name, points, normals, None))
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


def _lighting(spec, site, when, level, width, north_offset_deg):
    """WorldLighting from a sky spec (core.lighting), with SkylightError for bad specs.

    ``level`` holds ``diffuse_horizontal_lux`` or ``zenith_luminance`` when the sky's absolute
    level is given; ``width`` is the texture width [px]; ``north_offset_deg`` the site's north
    offset [degrees] (core/world.py)."""
    from ..core.lighting import world_from_spec

    try:
        return world_from_spec(spec, site, when, width=width, north_offset_deg=north_offset_deg,
                               **(level or {}))
    except SkylightError:
        raise
    except (ValueError, KeyError) as err:
        raise SkylightError(f"cannot make sky {spec!r}: {err}") from None


def _site_setting(scene, name, default):
    """A value of the scene's site settings (Scene.skylight_site) where they are registered."""
    settings = getattr(scene, "skylight_site", None)
    return getattr(settings, name, default) if settings is not None else default


def _sun_position(scene):
    """Zenith and azimuth (true, clockwise from north) [degrees] of the strongest sun lamp, or None.

    The lamp's world direction is turned back by the world's north offset, so the azimuth is the
    site's compass azimuth whatever the building's orientation.
    """
    from ..core.equirect import angles_from_direction
    from .world import NORTH_KEY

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


def _render_camera(scene, camera, staging):
    """Render ``camera``; return scene-linear RGB (H, W, 3) and the Illuminance AOV (H, W) or None.

    The render goes to a multilayer EXR (all passes, row 0 at the top) that is read back whole.
    """
    from ..core.imageio import read_exr

    render = scene.render
    settings = render.image_settings
    has_media = hasattr(settings, "media_type")  # 5.0: multilayer is a media type
    saved = (scene.camera, render.filepath, settings.file_format, settings.color_depth,
             render.use_compositing, render.use_sequencer,
             settings.media_type if has_media else None)
    target = Path(staging) / "camera_raw.exr"
    try:
        scene.camera = camera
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
    for suffix in ("V", "X"):  # a value AOV's one channel, named by the Blender release
        if aov is None:
            aov = find(f"{sensors.ILLUMINANCE_AOV}.{suffix}")
    return np.stack(rgb, axis=-1), aov


def render_steps(scene, out_dir, **options):
    """Do a render job step by step, yielding ``(fraction_done, message)`` (see :func:`_steps`
    for the options). A camera whose projection the job overrides gets its own settings back."""
    camera = None
    if options.get("projection") is not None and options.get("images", True):
        camera = _resolve_camera(scene, options.get("camera_name"), True)
    saved = cameras.projection_state(camera) if camera is not None else None
    try:
        yield from _steps(scene, out_dir, **options)
    finally:
        if saved is not None:
            cameras.restore_projection(camera, saved)


def _steps(scene, out_dir, sky=None, site=None, when=None, samples=256, sensor_samples=None,
           resolution=None, camera_name=None, sensor_objects=None, sensor_points_csv=None,
           images=True, seed=0, device="CPU", projection=None, adaptive_threshold=None,
           overwrite=False, command=None, sky_level=None, north_offset_deg=None,
           texture_width=None, falsecolor_log=True, falsecolor_range=None, result=None):
    """Do a render job step by step, yielding ``(fraction_done, message)``; see the module doc.

    Parameters
    ----------
    scene : bpy.types.Scene
    out_dir : str or Path
        Output folder (created if missing).
    sky : str or None
        Sky spec for ``core.lighting.world_from_spec`` (``cie:12``, ``gensky:+s`` ...); None keeps
        the scene's world and lamps.
    site : core.site.Site or None
    when : datetime.datetime (aware) or None
    samples : int
        Camera samples per pixel; also the sensors' samples unless ``sensor_samples`` is given.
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
        Cycles seed.
    device : {"CPU", "GPU"}
    projection : str or None
        Override the camera's projection (``cameras.PROJECTIONS``); fisheyes become square.
    adaptive_threshold : float or None
        Adaptive sampling noise threshold; off when None.
    overwrite : bool
        Replace existing outputs in ``out_dir``.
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
    result : dict or None
        Filled with ``out_dir``, ``files`` and ``summary`` at the end.
    """
    started = time.time()
    bpy.context.view_layer.update()  # object matrices current before reading positions
    camera = _resolve_camera(scene, camera_name, images)
    sensor_sets = _resolve_sensors(scene, sensor_objects, sensor_points_csv)
    if camera is None and not sensor_sets:
        raise SkylightError("nothing to render: the scene has no camera and no sensor grids "
                            "(add a camera, a sensor grid, or give --sensor-points)")
    view = None
    if camera is not None:
        if projection is not None:
            square = cameras.set_projection(camera, projection)
            if square and resolution is not None and resolution[0] != resolution[1]:
                raise SkylightError(f"fisheye renders are square; got --resolution "
                                    f"{resolution[0]}x{resolution[1]}")
            if square and resolution is None:
                size = min(scene.render.resolution_x, scene.render.resolution_y)
                resolution = (size, size)
        width, height = resolution or (scene.render.resolution_x, scene.render.resolution_y)
        view = cameras.camera_view(camera, int(width), int(height))
    names = [n for n in OUTPUT_FILES if camera is not None or n not in
             ("luminance.exr", "luminance.hdr", "falsecolor.png")]
    if not sensor_sets:
        names = [n for n in names if not n.startswith("illuminance")]
    out = _prepare_out_dir(out_dir, names, overwrite)

    lighting_metadata = {}
    if sky is not None:
        yield 0.02, f"making sky {sky}"
        if north_offset_deg is None:
            north_offset_deg = float(_site_setting(scene, "north_offset_deg", 0.0))
        if texture_width is None:
            texture_width = int(_site_setting(scene, "texture_width", 2048))
        lighting = _lighting(sky, site, when, sky_level, texture_width, north_offset_deg)
        from .world import apply_world

        apply_world(scene, lighting)
        lighting_metadata = dict(lighting.metadata)
    elif scene.world is not None:
        from .world import world_metadata

        lighting_metadata = world_metadata(scene.world)
    if scene.world is None:
        raise SkylightError("the scene has no world (sky); give --sky or generate one")

    bpy.context.view_layer.update()  # the new sun lamps' matrices
    if any(grid is not None for *_, grid in sensor_sets):
        sensors.ensure_illuminance_aov(bpy.context.view_layer)
    settings = configure_measurement_render(scene, samples, seed=seed, device=device,
                                            adaptive_threshold=adaptive_threshold,
                                            resolution=resolution)
    settings["sensor_samples"] = int(sensor_samples or samples)
    if sensor_sets:
        settings["sensor_sky_sampling"] = sensors.sky_sampling_method(scene)
    staging = Path(tempfile.mkdtemp(prefix=".skylight-render-", dir=out))
    keep_staging = False
    try:
        metadata = {
            "skylight_version": SKYLIGHT_VERSION,
            "K_lm_per_W": K_LM_PER_W,
            "luminance_weights": list(LUMINANCE_WEIGHTS),
            "sky": sky if sky is not None else lighting_metadata.get(
                "sky", lighting_metadata.get("spec", "scene world")),
            "site": None if site is None else {"latitude": site.latitude, "longitude": site.longitude,
                                               "elevation": getattr(site, "elevation", 0.0),
                                               "name": getattr(site, "name", "")},
            "time": None if when is None else when.isoformat(),
            "sun": _sun_position(scene),
            "lighting": lighting_metadata,
            "render": settings,
            "blend_file": bpy.data.filepath or None,
            "command": command,
        }
        summary = dict(metadata)
        if camera is None and images:
            summary["note"] = "the scene has no camera: sensors only, no images"
        summary["versions"] = {"skylight": SKYLIGHT_VERSION, "blender": bpy.app.version_string,
                               "python": platform.python_version(), "numpy": np.__version__}
        steps_total = (1 if sensor_sets else 0) + (1 if camera is not None else 0)
        done = 0

        if sensor_sets:
            # One bake for every sensor (one scene sync), split back into the sets afterwards.
            count = sum(len(p) for _, p, _, _ in sensor_sets)
            yield 0.05, f"measuring {count} sensors ({', '.join(l for l, _, _, _ in sensor_sets)})"
            t0 = time.time()
            points = np.concatenate([p for _, p, _, _ in sensor_sets])
            normals = np.concatenate([n for _, _, n, _ in sensor_sets])
            lux = sensors.measure_illuminance(scene, points, normals, samples=sensor_samples)
            bake_seconds = round(time.time() - t0, 3)
            all_lux, grids_summary, start = [], [], 0
            for label, set_points, _, grid in sensor_sets:
                set_lux = lux[start:start + len(set_points)]
                start += len(set_points)
                if grid is not None:
                    sensors.store_illuminance(grid, set_lux)
                grids_summary.append({"name": label, **illuminance_statistics(set_lux)})
                all_lux.append(set_lux)
            done += 1
            write_illuminance_csv(staging / "illuminance.csv", points, normals, lux)
            title = f"{metadata['sky']}  {metadata['time'] or ''}"
            # Plan view of the first grid facing up (the workplane); else of all points.
            plan = [(l, p, e) for (l, p, n, _), e in zip(sensor_sets, all_lux)
                    if np.all(n[:, 2] > 0.9)]
            plan_label, plan_points, plan_lux = plan[0] if plan else ("all sensors", points, lux)
            write_heatmap(staging / "illuminance.png", plan_points, plan_lux,
                          title=f"{plan_label}: {title}", metadata=_json_safe(metadata))
            # Headline figures: the plan-view (workplane) grid; every set under "grids".
            summary["illuminance"] = {"grid": plan_label, **illuminance_statistics(plan_lux),
                                      "grids": grids_summary,
                                      "seconds": bake_seconds}

        if camera is not None:
            yield 0.05 + 0.9 * done / steps_total, f"rendering camera {camera.name}"
            t0 = time.time()
            rgb, illuminance_pass = _render_camera(scene, camera, staging)
            height, width = rgb.shape[:2]
            luminance = (K_LM_PER_W * (rgb.astype(np.float64) @ np.asarray(LUMINANCE_WEIGHTS)))
            mask = cameras.image_circle_mask(view, width, height)
            flat = {f"skylight:{k}": json.dumps(_json_safe(v)) for k, v in metadata.items()}
            flat["skylight:view"] = json.dumps(view)
            flat["skylight:K_lm_per_W"] = K_LM_PER_W
            from ..core.imageio import write_exr, write_hdr

            channels = {"R": rgb[..., 0], "G": rgb[..., 1], "B": rgb[..., 2],
                        "Y": luminance.astype(np.float32)}
            if illuminance_pass is not None and sensor_sets:
                # Lux on the sensor grids' faces as seen by the camera, 0 elsewhere.
                channels["Illuminance"] = illuminance_pass
            write_exr(staging / "luminance.exr", channels, flat)
            options = cameras.radiance_view_options(view)
            header = [
                f"SOFTWARE= skylight {SKYLIGHT_VERSION} (Blender {bpy.app.version_string}, Cycles)",
                f"SKYLIGHT_COMMAND= {command or 'render_scene'}",
                f"SKYLIGHT_SKY= {metadata['sky']}",
                f"SKYLIGHT_TIME= {metadata['time']}",
                f"SKYLIGHT_K= {K_LM_PER_W:g} lm/W (pixel x {K_LM_PER_W:g} = cd/m2)",
                f"SKYLIGHT_PROJECTION= {view['projection']} fov {view['hfov_deg']:.6g} x "
                f"{view['vfov_deg']:.6g} deg",
                "SKYLIGHT_RENDER= " + " ".join(f"{k}={v}" for k, v in settings.items()),
                *cameras.header_lines(view, rgb.shape[1], rgb.shape[0], site),
            ]
            write_hdr(staging / "luminance.hdr", np.where(mask[..., None], rgb, 0.0),
                      header_lines=header, view=options, exposure=1.0)
            write_falsecolor(staging / "falsecolor.png", np.where(mask, luminance, np.nan),
                             log=falsecolor_log, value_range=falsecolor_range,
                             title=f"Luminance [cd/m2], {metadata['sky']}  {metadata['time'] or ''}"
                                   f"  (K = {K_LM_PER_W:g} lm/W)", metadata=_json_safe(metadata))
            summary["luminance"] = luminance_statistics(luminance, mask)
            summary["view"] = view
            summary["image_seconds"] = round(time.time() - t0, 3)
            done += 1

        summary["render_seconds"] = round(time.time() - started, 3)
        from ..core.atomic import write_json

        write_json(staging / "summary.json", _json_safe(summary))
        yield 0.97, "writing outputs"
        ready = [name for name in OUTPUT_FILES if (staging / name).exists()]
        appeared = [name for name in ready if (out / name).exists()]
        if appeared and not overwrite:
            keep_staging = True
            raise SkylightError(
                f"{', '.join(appeared)} appeared in {out} during the render and would be "
                f"replaced; nothing was moved, and this render's outputs are kept in {staging}")
        written = []
        for name in ready:
            os.replace(staging / name, out / name)
            written.append(str(out / name))
    finally:
        if not keep_staging:
            shutil.rmtree(staging, ignore_errors=True)
    if result is not None:
        result.update({"out_dir": str(out), "files": written, "summary": _json_safe(summary)})
    yield 1.0, f"done: {len(written)} files in {out}"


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
