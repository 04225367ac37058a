"""Sky textures against the sky models' exact integrals, the equirectangular mapping and Radiance.

Compared with: each model's Dv (its exact quadrature, core/sky/integrate.py) against the texture's
sum of texel luminance times each row's exact cosine-weighted solid angle (within 0.1 %); the
analytic ground luminance rho_g (Dv + E_n cos Zs) / pi; the whole sphere's flux of a sky with a
step at the horizon (analytic for the overcast sky); the texel directions of core/equirect
(orientation: a sun in the east brightens the +X side, the circumsolar peak lies at the sun);
Radiance's rtrace of gensky's sky at texel centres (a texel equals gensky's radiance).
"""

import math

import numpy as np
import pytest

from skylight_addon.core.constants import K_LM_PER_W
from skylight_addon.core.equirect import (direction_from_angles, direction_to_pixel,
                                          row_solid_angles_sr, texel_directions)
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.sky import CIESky, GenskySky, sky_texture

from radiance_sky import gensky, radiance_dir, trace_sky


def _row_cosine_solid_angles(width):
    """Exact integral of cos(theta) d omega over one texel of each row [sr] (negative below)."""
    height = width // 2
    edges = np.pi * np.arange(height + 1) / height
    return (2 * np.pi / width) * 0.5 * (np.sin(edges[1:]) ** 2 - np.sin(edges[:-1]) ** 2)


def _texture_dv(texture):
    width = texture.shape[1]
    lum = K_LM_PER_W * texture[..., 0].astype(np.float64)
    w = _row_cosine_solid_angles(width)
    up = w > 0
    return float(np.sum(lum[up] * w[up, None]))


SKIES = [
    lambda: CIESky(12, 40.0, 135.0),
    lambda: CIESky(15, 75.0, 250.0, diffuse_horizontal_lux=20000.0),
    lambda: CIESky(8, 20.0, 10.0),
    lambda: CIESky(1, 95.0, 0.0, diffuse_horizontal_lux=500.0),
    lambda: CIESky("overcast", 50.0, 0.0),
    lambda: GenskySky("-ang 25 -40 +s -t 3"),
    lambda: GenskySky("-ang 55 100 +i"),
    lambda: GenskySky("-ang 30 0 -c"),
]


@pytest.mark.parametrize("make", SKIES, ids=[f"sky{i}" for i in range(len(SKIES))])
def test_texture_dv_matches_model_within_0_1_percent(make):
    """Sum of texel L x cos-weighted texel solid angle over the sky half = the model's Dv."""
    model = make()
    texture = sky_texture(model, width=1024)
    assert texture.shape == (512, 1024, 3) and texture.dtype == np.float32
    assert _texture_dv(texture) == pytest.approx(model.diffuse_horizontal_lux, rel=1e-3)
    assert np.array_equal(texture[..., 0], texture[..., 2])


def test_full_size_texture_dv_and_ground():
    """2048 x 1024: Dv within 0.1 %; the ground rows equal rho_g (Dv + E_n cos Zs) / pi."""
    model = CIESky(13, 35.0, 200.0, ground_reflectance=0.25)
    texture = sky_texture(model)
    assert texture.shape == (1024, 2048, 3)
    assert _texture_dv(texture) == pytest.approx(model.diffuse_horizontal_lux, rel=1e-3)
    ground = 0.25 * (model.diffuse_horizontal_lux + model.direct_normal_lux
                     * math.cos(math.radians(35.0))) / math.pi
    np.testing.assert_allclose(K_LM_PER_W * texture[512:, :, 1], ground, rtol=1e-6)


def test_horizon_step_keeps_its_flux_in_a_straddling_row():
    """Odd height (width 2 x 33): the middle row straddles the horizon; the whole sphere's flux
    integral L d omega equals the analytic value of the overcast sky (Lz 2 pi (1/3 + 1/3)) plus
    the ground (2 pi L_g), within 0.1 %."""
    model = CIESky("overcast", 50.0, 0.0, zenith_luminance_cd_m2=3000.0)
    width = 66
    texture = sky_texture(model, width=width)
    flux = float(np.sum(K_LM_PER_W * texture[..., 0] * row_solid_angles_sr(width, 33)[:, None]))
    analytic = 3000.0 * 2 * math.pi * (1 / 3 + 1 / 3) + 2 * math.pi * model.ground_luminance_cd_m2
    assert flux == pytest.approx(analytic, rel=1e-3)


def test_orientation_east_sun_brightens_plus_x_and_peak_at_sun():
    """Sun due east (azimuth 90) at zenith 50: the +X half (middle columns) is brighter than the
    -X half; the brightest sky texel is the one core/equirect maps the sun's direction to."""
    model = CIESky(12, 50.0, 90.0)
    width = 512
    texture = sky_texture(model, width=width)
    lum = texture[: width // 4, :, 0]
    dirs = texel_directions(width, width // 2)[: width // 4]
    assert lum[dirs[..., 0] > 0].mean() > 2 * lum[dirs[..., 0] < 0].mean()
    row, col = np.unravel_index(np.argmax(lum), lum.shape)
    sun_row, sun_col = direction_to_pixel(model.sun_direction, width, width // 2)
    assert abs(row - sun_row) <= 1 and abs(col - sun_col) <= 1
    np.testing.assert_allclose(model.sun_direction, direction_from_angles(50.0, 90.0))
    assert model.sun_direction[0] > 0.7


def test_texels_equal_model_at_texel_directions_and_sun_not_painted():
    """Away from the horizon, the zenith (where a texel's footprint is a thin wedge whose mean is
    not its centre's value) and the sun, texel = L(direction of texel centre) / K within 0.1 %;
    no texel holds anything like the sun's own luminance E_n / (solid angle of the disk)."""
    model = CIESky(14, 30.0, 300.0)
    width = 256
    texture = sky_texture(model, width=width)
    dirs = texel_directions(width, width // 2)
    lum = model.luminance_cd_m2(dirs)
    keep = ((np.abs(dirs[..., 2]) > 0.3) & (np.abs(dirs[..., 2]) < 0.95)
            & (dirs @ model.sun_direction < math.cos(math.radians(5))))
    np.testing.assert_allclose(K_LM_PER_W * texture[..., 0][keep], lum[keep], rtol=1e-3)
    sun_sr = 2 * math.pi * (1 - math.cos(math.radians(0.533 / 2)))
    assert K_LM_PER_W * texture.max() < 1e-3 * model.direct_normal_lux / sun_sr


@pytest.mark.skipif(radiance_dir() is None, reason="pyradiance not installed")
def test_gensky_texels_equal_radiance_rtrace_values():
    """A gensky texture's texels equal Radiance's radiance of that sky at texel centres (0.5 %),
    away from the zenith's wedge-shaped texels."""
    args = ["-ang", 40, 60, "+s", "-t", "3.2"]
    model = GenskySky(" ".join(map(str, args)))
    width = 256
    texture = sky_texture(model, width=width)
    rng = np.random.default_rng(11)
    rows = rng.integers(4, width // 2, 400)
    cols = rng.integers(0, width, 400)
    dirs = texel_directions(width, width // 2)[rows, cols]
    far = dirs @ model.sun_direction < math.cos(math.radians(3))
    traced = trace_sky(gensky(args), dirs[far])
    np.testing.assert_allclose(texture[rows[far], cols[far], 0], traced, rtol=5e-3)


def test_bad_width():
    with pytest.raises(SkylightError):
        sky_texture(CIESky(5, 30.0, 0.0), width=101)
