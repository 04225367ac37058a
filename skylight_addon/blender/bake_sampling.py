"""How a sensor bake samples the light: its settings, Cycles' sampling pattern and the sky's
sampling (by the patches' diffuse rays or by the world's importance map).

A skylight sky (a world made by ``world.apply_world``) whose texture is smooth (its sun and other
concentrated sources pulled out into lamps; checked with ``core.sky_sampling``) is sampled by the
patches' own cosine-weighted diffuse rays instead of its importance map: for the bake the
world's importance sampling (``world.cycles.sampling_method``) is set to ``NONE`` and put back
afterwards. Both estimators are unbiased (a diffuse ray that escapes to the sky counts with its
full weight); what differs is the cost. Indoors most shadow rays aimed at the sky by its
importance map end on a wall, and the map is rebuilt for every bake: with it the sample
office's workplane grid (clear sky with sun, 2 CPUs) took 1.8 times the CPU time per sample at
the same noise, plus 0.3 s of set-up per bake (benchmarks/bench_render.py). A smooth sky seen by
a Lambertian patch is what cosine-weighted sampling does well (a uniform sky has no variance at
all). Other worlds, and a sky with the sun still in its texture, keep their importance map.

The bake samples with Cycles' blue-noise pattern (``BakeSettings.sampling_pattern``): every texel
gets its own randomisation that does not repeat. The tabulated Sobol pattern repeats: at 256
samples a texel sums a whole table of a finite set, so batch values repeat exactly and keep that
set's bias whatever the seed (measured in ``core.sensor_batches`` and docs/monte-carlo.md).
Where a Blender lacks the blue-noise pattern (before 4.2) the tabulated one is used and the
record says so.
"""

import dataclasses

import numpy as np

from ..core.sky_sampling import MAX_COSINE_VARIANCE, cosine_sampling_variance
from .world import TAG as SKY_TAG


@dataclasses.dataclass(frozen=True)
class BakeSettings:
    """How a sensor bake samples the light (module docstring). Each choice is unbiased; they
    differ in speed, and in whether texels are independent.

    Attributes
    ----------
    sampling_pattern : str or None
        Cycles' sampling pattern for the bake; ``BLUE_NOISE`` gives every texel its own
        randomisation that does not repeat (the tabulated Sobol one repeats: module
        docstring). None keeps the scene's.
    window_portals : bool
        Light portals over the glazing during the bake.
    diffuse_sky : bool
        A smooth skylight sky sampled by the patches' diffuse rays instead of its importance map.
    """

    sampling_pattern: str = "BLUE_NOISE"
    window_portals: bool = True
    diffuse_sky: bool = True


#: Largest cosine-sampling variance of each sky image seen in this session, by session_uid and size.
_SKY_VARIANCE = {}


def _sky_cosine_variance(world):
    """Largest ``core.sky_sampling`` V [1] of a skylight world's sky texture (None: no texture).

    Kept per image for the session (the image is read once); an image with unsaved edits to its
    pixels is read again each time. The value only chooses the faster of two unbiased ways to
    sample the sky, so an out-of-date one costs time, never accuracy.
    """
    nodes = world.node_tree.nodes if world.node_tree is not None else ()
    image = next((n.image for n in nodes
                  if n.bl_idname == "ShaderNodeTexEnvironment" and n.image is not None), None)
    if image is None or min(image.size) < 2 or image.channels < 3:
        return None
    key = (image.session_uid, tuple(image.size))
    if key in _SKY_VARIANCE and not image.is_dirty:
        return _SKY_VARIANCE[key]
    width, height = image.size
    pixels = np.empty(width * height * image.channels, dtype=np.float32)
    image.pixels.foreach_get(pixels)
    texture = pixels.reshape(height, width, image.channels)[::-1, :, :3]  # bottom row first
    variance = float(cosine_sampling_variance(texture).max())
    if not image.is_dirty:
        _SKY_VARIANCE[key] = variance
    return variance


def world_for_diffuse_sampling(scene):
    """The scene's world where the bake samples it by diffuse rays alone, else None.

    That is a skylight sky (``world.apply_world``) whose texture cosine-weighted rays sample
    well everywhere (``core.sky_sampling``: no sun or other small bright source left in it).
    """
    world = scene.world
    if world is None or not world.get(SKY_TAG) or world.library is not None:
        return None
    variance = _sky_cosine_variance(world)
    if variance is None or variance > MAX_COSINE_VARIANCE:
        return None
    return world


def sky_sampling_method(scene, settings=BakeSettings()):
    """How the sensors' bake samples the scene's world: ``"diffuse rays"`` or ``"importance map"``
    (module docstring), for the outputs' metadata."""
    diffuse = settings.diffuse_sky and world_for_diffuse_sampling(scene) is not None
    return "diffuse rays" if diffuse else "importance map"


#: The pattern a bake falls back to where the running Blender lacks the one asked for.
FALLBACK_PATTERN = "TABULATED_SOBOL"


def set_sampling_pattern(cycles, pattern):
    """Set Cycles' sampling pattern (``FALLBACK_PATTERN`` where the running Blender lacks
    ``pattern``); returns the old one."""
    old = cycles.sampling_pattern
    for choice in ((pattern, FALLBACK_PATTERN) if pattern is not None else ()):
        try:
            cycles.sampling_pattern = choice
            break
        except TypeError:
            continue
    return old


def bake_sampling_pattern(scene, settings=BakeSettings()):
    """The sampling pattern the sensors' bake uses in the running Blender, for the record."""
    cycles = scene.cycles
    old = set_sampling_pattern(cycles, settings.sampling_pattern)
    used = cycles.sampling_pattern
    set_sampling_pattern(cycles, old)
    return used
