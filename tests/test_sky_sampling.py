"""core.sky_sampling: the relative variance of cosine-weighted sampling of a sky, against its
closed forms (uniform sky, traditional overcast sky, a single bright texel) and against the
threshold that ``blender/bake_sampling.py`` uses to choose how a bake samples the sky."""

import math

import numpy as np
import pytest

from skylight_addon.core.equirect import texel_directions, texel_solid_angles_sr
from skylight_addon.core.sky_sampling import MAX_COSINE_VARIANCE, cosine_sampling_variance


def test_uniform_sky_has_no_variance():
    """Uniform sky: pi L is the same for every cosine-weighted direction, V = 0 for any normal."""
    v = cosine_sampling_variance(np.full((64, 128, 3), 3.0), normals=[[0, 0, 1], [0.6, 0, -0.8]])
    np.testing.assert_allclose(v, 0.0, atol=1e-4)


def test_traditional_overcast_sky_horizontal_is_2_over_49():
    """L = Lz (1 + 2 cos Z) / 3 above the horizon: V = pi (17 pi / 27) / (7 pi / 9)^2 - 1 = 2/49
    on a horizontal receiver (integrals in closed form)."""
    d = texel_directions(1024, 512)
    luminance = np.where(d[..., 2] > 0, (1 + 2 * d[..., 2]) / 3, 0.0)
    v = cosine_sampling_variance(luminance, normals=[[0, 0, 1]], max_texels=10 ** 7)
    assert v[0] == pytest.approx(2 / 49, rel=0.01)


def test_single_texel_gives_pi_over_omega_cos_minus_one():
    """All light in one texel of solid angle omega at angle theta from the normal:
    V = pi / (omega cos theta) - 1 (closed form of the two integrals)."""
    h, w = 64, 128
    texture = np.zeros((h, w))
    row, col = 20, 37
    texture[row, col] = 5.0
    d = texel_directions(w, h)[row, col]
    omega = texel_solid_angles_sr(w, h)[row, col]
    v = cosine_sampling_variance(texture, normals=[[0, 0, 1]], max_texels=10 ** 7)
    assert v[0] == pytest.approx(math.pi / (omega * d[2]) - 1, rel=1e-6)


def test_threshold_separates_a_sun_left_in_the_sky_from_smooth_skies():
    """gensky's clear and intermediate skies (sun in a lamp) stay below MAX_COSINE_VARIANCE; the
    same sky with its sun put back into one texel of a 512-wide texture is far above it."""
    import datetime as dt

    from skylight_addon.core.lighting import world_from_spec
    from skylight_addon.core.site import Site

    when = dt.datetime(2026, 3, 21, 15, 0, tzinfo=dt.timezone(dt.timedelta(hours=-8)))
    clear = world_from_spec("gensky:-ang 31.1 49.9 +s", Site(47.6, -122.3), when, width=512)
    intermediate = world_from_spec("gensky:-ang 31.1 49.9 +i", Site(47.6, -122.3), when, width=512)
    for lighting in (clear, intermediate):
        assert cosine_sampling_variance(lighting.texture).max() < MAX_COSINE_VARIANCE / 4
    texture = clear.texture.astype(np.float64)
    h, w = texture.shape[:2]
    d = texel_directions(w, h)
    sun = clear.suns[0]
    index = np.unravel_index(np.argmax(d @ np.asarray(sun.direction)), (h, w))
    texture[index] += sun.strength_w_m2 / texel_solid_angles_sr(w, h)[index]
    assert cosine_sampling_variance(texture).max() > 100 * MAX_COSINE_VARIANCE
