"""Cycles settings for measurement renders: nothing between the light transport and the pixels.

One function, :func:`configure_measurement_render`, is used by the operator, the CLI and the
tests. It returns the settings as a dict that is written into every output's metadata.

Choices that matter for photometry:

- Colour management: view transform Standard, look None, exposure 0, gamma 1. Float outputs
  (EXR, HDR) are scene-linear anyway; this keeps the Image Editor's readout and any 8-bit preview
  free of tone mapping.
- No clamping (``sample_clamp_direct = sample_clamp_indirect = 0``): clamping removes energy from
  bright paths (sun patches, specular reflections) and biases illuminance low.
- No denoiser: denoisers blur and shift values; measurement outputs are plain path-traced means.
- Bounces: diffuse >= 6 (an office's interreflections converge to well under 1 % by then at
  reflectances up to 0.75), transparent >= 32 so stacked glazing and sensor surfaces never stop a
  ray, total ``max_bounces`` >= diffuse + glossy + transmission so no sub-limit is cut by it.
- Adaptive sampling only with a stated noise threshold; otherwise every pixel gets ``samples``.
- Pixel filter: Blackman-Harris of 1.0 px width by default. Cycles' default 1.5 px spreads a
  pixel's value over its neighbours, which blurs small bright sources (the sun's reflection, a
  window seen from far away) and lowers their peak luminance; 1.0 px keeps a uniform area's value
  exact and edges sharp while still anti-aliasing. ``filter_width_px`` may be given.
- Film not transparent: the background (sky) is part of the measured luminance.
"""

import bpy

from ..core.errors import SkylightError

#: Smallest bounce limits for interiors (see module docstring).
MIN_DIFFUSE_BOUNCES = 6
MIN_TRANSPARENT_BOUNCES = 32

#: Default pixel filter width [px] (see module docstring).
DEFAULT_FILTER_WIDTH_PX = 1.0


#: Cycles' GPU backends, tried in this order (OptiX first: it also runs OSL).
GPU_BACKENDS = ("OPTIX", "CUDA", "HIP", "ONEAPI", "METAL")


def gpu_backend():
    """The first of Cycles' GPU backends with a usable device here, as ``(backend, [device
    names])``, its devices switched on in Cycles' preferences; ``(None, [])`` where there is
    none (no GPU, or a Blender built without them)."""
    prefs = bpy.context.preferences.addons.get("cycles")
    if prefs is None:
        return None, []
    cprefs = prefs.preferences
    for backend in GPU_BACKENDS:
        try:
            cprefs.compute_device_type = backend
        except TypeError:
            continue
        cprefs.get_devices()
        gpus = [d for d in cprefs.devices if d.type == backend]
        if gpus:
            for d in cprefs.devices:
                d.use = d.type == backend
            return backend, [d.name for d in gpus]
    cprefs.compute_device_type = "NONE"
    return None, []


def resolve_device(device):
    """``device`` (auto, cpu or gpu, any case) as the device Cycles will use: ``("CPU", None,
    [])`` or ``("GPU", backend, [names])``; ``auto`` takes a GPU where there is one. A GPU asked
    for where there is none is a SkylightError."""
    device = str(device).upper()
    if device not in ("AUTO", "CPU", "GPU"):
        raise SkylightError(f"--device {device.lower()}: use auto, cpu or gpu")
    if device == "CPU":
        return "CPU", None, []
    backend, names = gpu_backend()
    if backend is None:
        if device == "GPU":
            raise SkylightError("no GPU usable by Cycles (CUDA, OptiX, HIP, Metal or oneAPI) was "
                                "found; use --device cpu or auto")
        return "CPU", None, []
    return "GPU", backend, names


def device_record(device):
    """How ``resolve_device``'s result is written in outputs' provenance, e.g. ``"CPU"`` or
    ``"GPU (OPTIX: NVIDIA H100 80GB HBM3)"``."""
    kind, backend, names = device
    return kind if backend is None else f"{kind} ({backend}: {', '.join(names)})"


def _set_compute_device(scene, device):
    kind, backend, names = resolve_device(device)
    scene.cycles.device = kind
    return device_record((kind, backend, names))


def configure_measurement_render(scene, samples, seed=None, adaptive_threshold=None, device="CPU",
                                 resolution=None, filter_width_px=DEFAULT_FILTER_WIDTH_PX,
                                 diffuse_bounces=8, glossy_bounces=4, transmission_bounces=8,
                                 transparent_bounces=MIN_TRANSPARENT_BOUNCES, threads=0):
    """Set ``scene`` up for a calibrated Cycles render and return the settings used.

    Parameters
    ----------
    scene : bpy.types.Scene
    samples : int
        Samples per pixel (the maximum when adaptive sampling is on) and per baked sensor.
    seed : int or None
        Fixed noise seed; None leaves the scene's seed (animated seed off either way).
    adaptive_threshold : float or None
        Adaptive sampling's noise threshold [relative]; None turns adaptive sampling off.
    device : {"auto", "cpu", "gpu"}
        Any case; ``auto`` takes a GPU where Cycles has one (``resolve_device``). The record
        names the backend and the devices.
    resolution : (int, int) or None
        Output size in pixels (width, height) at 100 %; None keeps the scene's.
    filter_width_px : float
        Blackman-Harris pixel filter width [px].
    diffuse_bounces, glossy_bounces, transmission_bounces, transparent_bounces : int
        Bounce limits; diffuse is raised to at least 6 and transparent to at least 32.
    threads : int
        CPU threads (0 = automatic).

    Returns
    -------
    dict
        Every setting that affects the values, for the outputs' metadata.
    """
    samples = int(samples)
    if samples < 1:
        raise ValueError(f"samples must be >= 1, got {samples}")
    scene.render.engine = "CYCLES"
    used_device = _set_compute_device(scene, device)
    _set_sampling(scene.cycles, samples, seed, adaptive_threshold)
    _set_bounces(scene.cycles, diffuse_bounces, glossy_bounces, transmission_bounces,
                 transparent_bounces)
    _set_film(scene, filter_width_px, threads)
    _set_view(scene)
    _set_resolution(scene, resolution)
    return _render_record(scene, used_device)


def _set_sampling(cycles, samples, seed, adaptive_threshold):
    """Samples, adaptive sampling (off for None), a fixed seed; no denoiser, clamp or light
    threshold (every one biases the values)."""
    cycles.samples = samples
    cycles.use_adaptive_sampling = adaptive_threshold is not None
    if adaptive_threshold is not None:
        if not adaptive_threshold > 0:
            raise ValueError(f"adaptive noise threshold must be > 0, got {adaptive_threshold}")
        cycles.adaptive_threshold = float(adaptive_threshold)
        cycles.adaptive_min_samples = 0
    cycles.use_denoising = False
    cycles.use_preview_denoising = False
    cycles.sample_clamp_direct = 0.0
    cycles.sample_clamp_indirect = 0.0
    cycles.use_light_tree = True
    cycles.light_sampling_threshold = 0.0
    if seed is not None:
        cycles.seed = int(seed)
    cycles.use_animated_seed = False


def _set_bounces(cycles, diffuse_bounces, glossy_bounces, transmission_bounces,
                 transparent_bounces):
    """The bounce limits (diffuse and transparent raised to their minimums), caustics on and
    no glossy blur."""
    diffuse = max(int(diffuse_bounces), MIN_DIFFUSE_BOUNCES)
    transparent = max(int(transparent_bounces), MIN_TRANSPARENT_BOUNCES)
    cycles.diffuse_bounces = diffuse
    cycles.glossy_bounces = int(glossy_bounces)
    cycles.transmission_bounces = int(transmission_bounces)
    cycles.volume_bounces = 0
    cycles.transparent_max_bounces = transparent
    cycles.max_bounces = diffuse + int(glossy_bounces) + int(transmission_bounces)
    cycles.caustics_reflective = True
    cycles.caustics_refractive = True
    cycles.blur_glossy = 0.0


def _set_film(scene, filter_width_px, threads):
    """The Blackman-Harris pixel filter [px], an opaque film at exposure 1, the CPU threads
    (0: automatic)."""
    cycles = scene.cycles
    cycles.filter_width = float(filter_width_px)
    cycles.pixel_filter_type = "BLACKMAN_HARRIS"
    scene.render.film_transparent = False
    cycles.film_exposure = 1.0
    scene.render.threads_mode = "FIXED" if threads else "AUTO"
    if threads:
        scene.render.threads = int(threads)


def _set_view(scene):
    """The Standard view transform with no look, exposure, gamma or curve (linear values)."""
    view = scene.view_settings
    scene.display_settings.display_device = "sRGB"
    view.view_transform = "Standard"
    view.look = "None"
    view.exposure = 0.0
    view.gamma = 1.0
    view.use_curve_mapping = False


def _set_resolution(scene, resolution):
    """The output size (width, height) [px] at 100 % (None keeps the scene's), square pixels."""
    if resolution is not None:
        width, height = (int(v) for v in resolution)
        if width < 1 or height < 1:
            raise ValueError(f"resolution must be positive, got {resolution}")
        scene.render.resolution_x = width
        scene.render.resolution_y = height
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0


def _render_record(scene, used_device):
    """Every setting that affects the values, read back from the scene: the record states what
    Blender holds, not what was asked for (single-precision settings rounded to 6 decimals)."""
    cycles, view = scene.cycles, scene.view_settings
    return {
        "engine": scene.render.engine,
        "blender_version": bpy.app.version_string,
        "device": used_device,
        "samples": int(cycles.samples),
        "seed": int(cycles.seed),
        "adaptive_sampling": bool(cycles.use_adaptive_sampling),
        "adaptive_threshold": (round(cycles.adaptive_threshold, 6) if cycles.use_adaptive_sampling
                               else None),
        "denoising": bool(cycles.use_denoising),
        "clamp_direct": float(cycles.sample_clamp_direct),
        "clamp_indirect": float(cycles.sample_clamp_indirect),
        "max_bounces": int(cycles.max_bounces),
        "diffuse_bounces": int(cycles.diffuse_bounces),
        "glossy_bounces": int(cycles.glossy_bounces),
        "transmission_bounces": int(cycles.transmission_bounces),
        "transparent_bounces": int(cycles.transparent_max_bounces),
        "pixel_filter": cycles.pixel_filter_type,
        "filter_width_px": round(cycles.filter_width, 6),
        "film_transparent": bool(scene.render.film_transparent),
        "view_transform": view.view_transform,
        "look": view.look,
        "exposure": float(view.exposure),
        "gamma": float(view.gamma),
        "resolution": [int(scene.render.resolution_x), int(scene.render.resolution_y)],
    }
