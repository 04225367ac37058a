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

from scripts.validation.radiance import gensky, trace_sky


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


# -- world_from_spec (core/lighting.py) --------------------------------------------------------

SEATTLE_SPEC = ("47.6,-122.3", "2026-03-21T15:00-08:00")


def _site_time():
    from skylight_addon.core.site import parse_site, parse_time

    return parse_site(SEATTLE_SPEC[0]), parse_time(SEATTLE_SPEC[1])


def _pvlib_sun(site, when):
    import pandas as pd
    import pvlib

    pos = pvlib.solarposition.spa_python(pd.DatetimeIndex([when]), site.latitude, site.longitude,
                                         altitude=site.elevation)
    return float(pos["apparent_zenith"].iloc[0]), float(pos["azimuth"].iloc[0])


def test_world_from_gensky_spec_is_gensky_at_the_sites_sun():
    """gensky:+s at Seattle 2026-03-21 15:00 PST: the sun where pvlib's SPA puts it (0.01 deg), the
    texture equal to Radiance's gensky -ang at that sun traced by rtrace (0.5 %), one 0.5 deg sun
    lamp, metadata with spec, K, levels; the north offset is passed on, not applied to pixels."""
    from skylight_addon.core.lighting import world_from_spec

    site, when = _site_time()
    zenith, azimuth = _pvlib_sun(site, when)
    lighting = world_from_spec("gensky:+s -t 2.45", site, when, width=256, north_offset_deg=12.0)
    meta = lighting.metadata
    assert meta["sun_zenith_deg"] == pytest.approx(zenith, abs=0.01)
    assert meta["sun_azimuth_deg"] == pytest.approx(azimuth, abs=0.01)
    assert meta["K_lm_per_W"] == K_LM_PER_W and meta["spec"] == "gensky:+s -t 2.45"
    for key in ("zenith_luminance_cd_m2", "diffuse_horizontal_lux", "direct_normal_lux",
                "ground_luminance_cd_m2", "parameters"):
        assert key in meta
    assert lighting.north_offset_deg == 12.0 and len(lighting.suns) == 1
    assert lighting.suns[0].angular_diameter_deg == 0.5
    args = ["-ang", f"{90 - meta['sun_zenith_deg']:.6f}", f"{meta['sun_azimuth_deg'] - 180:.6f}",
            "+s", "-t", "2.45"]
    rows, cols = np.meshgrid(np.arange(8, 128, 9), np.arange(0, 256, 7), indexing="ij")
    dirs = texel_directions(256, 128)[rows, cols].reshape(-1, 3)
    far = dirs @ lighting.suns[0].direction < math.cos(math.radians(3))
    traced = trace_sky(gensky(args), dirs[far])
    np.testing.assert_allclose(lighting.texture[rows, cols, 0].reshape(-1)[far], traced, rtol=5e-3)


def test_world_from_cie_spec_levels_sun_and_errors():
    """cie:12 with Dv given: texture Dv = the given Dv (0.1 %), Lz = Dv / (Dv/Lz integral); a sun
    lamp at pvlib's sun; cie:overcast has none; bad specs name the valid forms."""
    from skylight_addon.core.lighting import world_from_spec

    site, when = _site_time()
    zenith, azimuth = _pvlib_sun(site, when)
    lighting = world_from_spec("cie:12", site, when, diffuse_horizontal_lux=15000.0, width=512)
    assert _texture_dv(lighting.texture) == pytest.approx(15000.0, rel=1e-3)
    sun = lighting.suns[0]
    np.testing.assert_allclose(sun.direction, direction_from_angles(zenith, azimuth), atol=3e-4)
    assert sun.normal_illuminance_lux == pytest.approx(lighting.metadata["direct_normal_lux"])
    over = world_from_spec("cie:overcast,ground=0.3", site, when, zenith_luminance=4000.0, width=64)
    assert over.suns == [] and over.metadata["zenith_luminance_cd_m2"] == pytest.approx(4000.0)
    assert over.metadata["ground_reflectance"] == 0.3
    for bad in ("cie:0", "cie:16", "cie", "sky:12", "cie:12,foo=1", "gensky:+x", ""):
        with pytest.raises(SkylightError, match="valid"):
            world_from_spec(bad, site, when, width=64)
    with pytest.raises(SkylightError, match="not both"):
        world_from_spec("cie:5", site, when, diffuse_horizontal_lux=1.0, zenith_luminance=1.0)
    with pytest.raises(SkylightError, match="north offset"):
        world_from_spec("cie:5", site, when, width=64, north_offset_deg=float("nan"))
    for spec in ("cie:5", "gensky:-c"):
        with pytest.raises(SkylightError, match="finite"):
            world_from_spec(spec, site, when, width=64, diffuse_horizontal_lux=float("inf"))
        with pytest.raises(SkylightError, match="finite"):
            world_from_spec(spec, site, when, width=64, zenith_luminance=float("nan"))


def test_gensky_spec_with_dv_is_gensky_minus_B():
    """A Dv given to a gensky spec is gensky's -B Dv / K: the same printed zenith radiance."""
    from skylight_addon.core.lighting import world_from_spec
    from scripts.validation.radiance import printed_values

    site, when = _site_time()
    lighting = world_from_spec("gensky:-c", site, when, diffuse_horizontal_lux=17900.0, width=64)
    meta = lighting.metadata
    args = ["-ang", f"{90 - meta['sun_zenith_deg']:.6f}", "0", "-c", "-B", "100"]
    _, sky_args, _ = printed_values(gensky(args))
    assert meta["parameters"]["zenith_radiance_w_sr_m2"] == sky_args[0]
