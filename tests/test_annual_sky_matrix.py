"""Hourly sky vectors of the Chicago TMY3 year against Radiance's gendaymtx on the same file.

gendaymtx (pyradiance 1.3.1) reads epw2wea's tape of the EPW; skylight reads the EPW itself.
The two differ in the sun's position (skylight: NREL SPA with refraction; gendaymtx: Radiance's
sun.c), which matters at low sun, where the Perez efficacies change fast and the clearness bins
meet. Compared, for MF 1 and 2: which records are lit; each record's diffuse horizontal
illuminance of the patch vector (sun above 5 degrees: 99 % of records within 2 %); the patch
values over the year (the sum of absolute differences within 1 % of gendaymtx's sum); the
ground patch; and the smeared sun of gendaymtx -d (the same records with sun but for 1 %, at
sunrise and sunset, the smeared sun's weighted
centre within 0.5 degrees of gendaymtx's in the median, the year's direct sum within 1 %).
"""

import numpy as np
import pytest

from skylight_addon.core.annual import reinhart
from skylight_addon.core.annual.sky_matrix import sky_matrix
from skylight_addon.core.weather import read_epw

from conftest import SHARED_DATA
from scripts.validation.annual import SKY_COLOUR, RADIANCE_WEIGHTS, gendaymtx, weather_tape

EPW = "USA_IL_Chicago-OHare.725300_TMY3.epw"


@pytest.fixture(scope="module")
def chicago(tmp_path_factory):
    epw = SHARED_DATA / "weather" / EPW
    if not epw.is_file():
        pytest.skip(f"the weather file is not at {epw} (the shared data beside the checkout)")
    return read_epw(epw), weather_tape(epw, tmp_path_factory.mktemp("wea"))


@pytest.mark.parametrize("mf", (1, 2))
def test_sky_vectors_match_gendaymtx(chicago, mf):
    """gendaymtx -s (sky and ground, no sun) against SkyMatrix.sky, record by record."""
    data, wea = chicago
    ours = sky_matrix(data, mf)
    theirs = gendaymtx(wea, ["-s"], mf)
    theirs[:, 1:] /= SKY_COLOUR @ RADIANCE_WEIGHTS  # its sky colour's luminance, 0.99975
    lit = theirs[:, 1:].sum(axis=1) > 0
    assert np.array_equal(lit, ours.diffuse_horizontal_lux > 0)
    cosine_omega = reinhart.patch_directions(mf)[1:, 2] * reinhart.patch_solid_angles_sr(mf)[1:]
    dv_theirs = 179.0 * theirs[:, 1:] @ cosine_omega
    dv_ours = 179.0 * ours.sky[:, 1:] @ cosine_omega
    assert np.allclose(dv_ours, ours.diffuse_horizontal_lux, rtol=1e-9)
    high = lit & (ours.sun_altitude_deg > 5.0)
    assert np.percentile(np.abs(dv_ours[high] / dv_theirs[high] - 1.0), 99) < 0.02
    assert np.abs(ours.sky - theirs).sum() < 0.01 * theirs.sum()
    ground = np.abs(ours.sky[lit, 0] / theirs[lit, 0] - 1.0)
    assert np.median(ground) < 0.005


@pytest.mark.parametrize("mf", (1, 2))
def test_smeared_sun_matches_gendaymtx_d(chicago, mf):
    """gendaymtx -d (the sun in its four nearest patches) against SkyMatrix.smeared_sun."""
    data, wea = chicago
    ours = sky_matrix(data, mf).smeared_sun()
    theirs = gendaymtx(wea, ["-d"], mf)
    sunny = theirs.sum(axis=1) > 0
    assert np.mean(sunny == (ours.sum(axis=1) > 0)) > 0.99  # at sunrise and sunset they differ
    omega = reinhart.patch_solid_angles_sr(mf)
    directions = reinhart.patch_directions(mf)
    both = sunny & (ours.sum(axis=1) > 0)
    centre_ours = (ours[both] * omega) @ directions
    centre_theirs = (theirs[both] * omega) @ directions
    cosine = np.sum(centre_ours * centre_theirs, axis=1) / (
        np.linalg.norm(centre_ours, axis=1) * np.linalg.norm(centre_theirs, axis=1))
    assert np.median(np.degrees(np.arccos(np.clip(cosine, -1, 1)))) < 0.5
    assert (ours @ omega).sum() == pytest.approx((theirs @ omega).sum(), rel=0.01)
