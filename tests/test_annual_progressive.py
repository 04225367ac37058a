"""Progressive annual metrics (``core.annual.progressive``): targets, and the jackknife
standard errors against the spread of repeated experiments.

The reference for an uncertainty is the experiment repeated: synthetic passes (true
coefficients plus independent noise of known size) are drawn many times, and the standard
error the jackknife gives from one draw's passes must match the standard deviation of the
estimate over the draws. It must also shrink as 1 / sqrt(passes).
"""

import numpy as np
import pytest

from conftest import SHARED_DATA
from skylight_addon.core.annual import metrics, progressive, reinhart
from skylight_addon.core.annual.illuminance import centre_patches
from skylight_addon.core.annual.plan import Coefficients
from skylight_addon.core.errors import SkylightError

EPW = SHARED_DATA / "weather" / "USA_IL_Chicago-OHare.725300_TMY3.epw"


@pytest.mark.parametrize("text, expected", [
    ("sda=1,da=2", {"sda": 1.0, "da": 2.0}), (" SDA = 0.5 ", {"sda": 0.5}), ("", {}),
    (None, {}), ("udi=3,mean_da=0.25", {"udi": 3.0, "mean_da": 0.25})])
def test_targets_parse(text, expected):
    """Names and points as written (case and spaces aside)."""
    assert progressive.parse_target(text) == expected


@pytest.mark.parametrize("text", ["sda", "sda=", "sda=x", "foo=1", "sda=0", "sda=-1",
                                  "sda=nan", "sda=1,sda=2", "da=101"])
def test_bad_targets_say_what_to_do(text):
    """Each bad target is one SkylightError line naming what to give."""
    with pytest.raises(SkylightError) as error:
        progressive.parse_target(text)
    assert "\n" not in str(error.value) and "--target" in str(error.value)


@pytest.fixture(scope="module")
def year():
    if not EPW.is_file():
        pytest.skip(f"the weather file is not at {EPW}")
    from skylight_addon.core.annual.sky_matrix import sky_matrix
    from skylight_addon.core.weather import read_weather

    sky = sky_matrix(read_weather(EPW), 1)
    occupied = metrics.occupied(np.array([h % 24 for h in range(len(sky.sky))], dtype=float))
    daylight = metrics.daylight_hours(sky.diffuse_horizontal_lux)
    return sky, occupied, daylight


def _draws(year, sensors, noise, passes, draws, seed):
    """``draws`` experiments of ``passes`` noisy passes around fixed true coefficients: each
    experiment's estimate and jackknife standard errors."""
    sky, occupied, daylight = year
    rng = np.random.default_rng(seed)
    patches = reinhart.patch_count(1)
    centres = centre_patches(sky)
    suns = int(np.sum(sky.sun_normal_lux > 0))
    true_sky = rng.uniform(0.5, 3.0, (patches, sensors))  # [lx per unit]: DA near 50 %
    true_indirect = rng.uniform(0.0, 0.01, (len(centres), sensors))
    direct = rng.uniform(0.0, 0.02, (suns, sensors))

    def coefficients_of(sky_rows, indirect_rows):
        return Coefficients(sky_rows, direct, centres, indirect_rows)

    out = []
    for _ in range(draws):
        passes_list = [(true_sky * (1 + noise * rng.standard_normal(true_sky.shape)),
                        true_indirect * (1 + noise * rng.standard_normal(true_indirect.shape)))
                       for _ in range(passes)]
        out.append(progressive.estimate(passes_list, coefficients_of, sky, occupied, daylight))
    return out


@pytest.mark.slow
def test_jackknife_matches_the_spread_of_repeats(year):
    """Over 24 repeats of 8 passes: the mean jackknife standard error of mean DA and of each
    sensor's DA within a factor 1.6 of the standard deviation of the estimates (the spread of
    24 draws is itself uncertain by about 15 %), and ASE, from the exact direct suns, has
    none."""
    estimates = _draws(year, sensors=12, noise=0.5, passes=8, draws=24, seed=3)
    spread = np.std([100 * e.grid["mean_da"] for e in estimates], ddof=1)
    jack = np.mean([e.grid_se["mean_da"] for e in estimates])
    assert spread > 0 and 1 / 1.6 <= jack / spread <= 1.6
    per_sensor = np.std([100 * e.per_sensor["da"] for e in estimates], axis=0, ddof=1)
    per_sensor_jack = np.mean([e.sensor_se["da"] for e in estimates], axis=0)
    ratio = np.median(per_sensor_jack[per_sensor > 0] / per_sensor[per_sensor > 0])
    assert 1 / 1.6 <= ratio <= 1.6
    assert all(e.grid_se["ase"] == 0.0 for e in estimates)


@pytest.mark.slow
def test_more_passes_less_uncertainty_and_the_target(year):
    """Four times the passes halve the standard error of mean DA (within 40 %: 1 / sqrt(4)),
    a target above the error is met and one far below it is not."""
    few = _draws(year, sensors=8, noise=0.5, passes=4, draws=8, seed=5)
    many = _draws(year, sensors=8, noise=0.5, passes=16, draws=8, seed=5)
    ratio = np.mean([e.grid_se["mean_da"] for e in many]) / np.mean(
        [e.grid_se["mean_da"] for e in few])
    assert 0.5 * 0.6 <= ratio <= 0.5 * 1.4
    estimate = many[0]
    assert estimate.meets({"mean_da": 10 * estimate.grid_se["mean_da"] + 1e-9})
    assert not estimate.meets({"da": estimate.uncertainty("da") / 10})
    assert not estimate.meets({})
    single = _draws(year, sensors=4, noise=0.5, passes=1, draws=1, seed=6)[0]
    assert single.uncertainty("sda") is None and not single.meets({"sda": 100})
