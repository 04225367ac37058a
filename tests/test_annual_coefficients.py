"""Daylight coefficients measured by one worker's task (``blender.annual_bake.bake_batch``),
without Dask, on the sample office.

* Direct sun coefficients of suns of the Chicago TMY3 year at the 64 workplane sensors and at
  two unobstructed sensors above the roof, by both methods (camera rays, and one bake per
  sun): against Radiance's rcontrib -ab 0 on the same room (scripts/validation/annual.py's
  ``sun_coefficients``, the direct sun of Radiance's 5-phase method) and, above the roof,
  against the analytic cos(i).

The coefficients of a sunny hour against one direct render of that hour are checked on the
annual job's own coefficients (tests/test_annual_job.py).
"""

import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from conftest import REPO_ROOT, SHARED_DATA  # noqa: E402

if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))  # scripts.validate_office: the office for Radiance

pytestmark = pytest.mark.blender

EPW = SHARED_DATA / "weather" / "USA_IL_Chicago-OHare.725300_TMY3.epw"
BLEND = REPO_ROOT / "sample_blends" / "office.blend"
#: Two sensors above the roof (nothing between them and any sun), facing up and up-west.
OPEN_POINTS = np.array([[2.0, 2.0, 10.0], [2.0, 2.0, 10.0]])
OPEN_NORMALS = np.array([[0.0, 0.0, 1.0], [-np.sqrt(0.5), 0.0, np.sqrt(0.5)]])


@pytest.fixture(scope="module")
def year():
    if not EPW.is_file():
        pytest.skip(f"the weather file is not at {EPW} (the shared data beside the checkout)")
    from skylight_addon.core.annual.sky_matrix import sky_matrix
    from skylight_addon.core.weather import read_weather

    data = read_weather(EPW)
    return data, sky_matrix(data, 1)


@pytest.fixture(scope="module")
def office():
    from skylight_addon.blender.blendfile import open_blend
    from skylight_addon.blender.sensor_grids import find_sensor_grid, sensor_points

    open_blend(BLEND)
    points, normals = sensor_points(find_sensor_grid(bpy.context.scene, "workplane"))
    return points, normals


def _job(points, normals, samples=1, method="rays", mf=1):
    from skylight_addon.core.annual.plan import CoefficientJob

    return CoefficientJob(BLEND.read_bytes(), BLEND.name, points, normals, mf, samples, 3, 2,
                          0.0, direct_method=method)


def _bake(job, kind, items, seed=0):
    from skylight_addon.blender.annual_bake import bake_batch
    from skylight_addon.core.annual.plan import Batch

    items = tuple(int(i) for i in items) if kind == "sky" else tuple(map(tuple, items))
    return bake_batch(job, Batch(f"test-{kind}", kind, items, (0, len(items)), seed))


def _suns(sky, count, seed):
    """``count`` suns of the year's hours with sun, half of them afternoons (through the west
    window onto the workplane)."""
    from skylight_addon.core.annual.illuminance import sun_records

    sunny = sun_records(sky)
    hours = sky.sun_direction[sunny]
    west = sunny[hours[:, 0] < -0.3]
    rng = np.random.default_rng(seed)
    chosen = np.concatenate([rng.choice(west, count // 2, replace=False),
                             rng.choice(sunny, count - count // 2, replace=False)])
    return sky.sun_direction[chosen]


@pytest.mark.parametrize("method, count", [("rays", 240), ("bake", 12)])
def test_direct_sun_coefficients_against_rcontrib(year, office, tmp_path, method, count):
    """Every sun at every workplane sensor as rcontrib -ab 0 has it (1e-4 of the normal
    illuminance but at shadow edges: at most 1 % of the pairs, as a point sensor and the bake's
    1 cm patch see an edge differently), and above the roof cos(i) within 1e-4 (single
    precision normals)."""
    from scripts.validation.annual import sun_coefficients
    from scripts.validation.office import scene_text
    from skylight_addon.blender.annual_rays import ray_camera_available
    from skylight_addon.core.office_model import load_spec

    if method == "rays" and not ray_camera_available():
        pytest.skip(f"Blender {bpy.app.version_string} has no custom cameras (4.5 and later)")
    _, sky = year
    suns = _suns(sky, count, seed=3)
    points = np.concatenate([office[0], OPEN_POINTS])
    normals = np.concatenate([office[1], OPEN_NORMALS])
    ours = _bake(_job(points, normals, method=method), "sun-direct", suns)
    spec = load_spec(REPO_ROOT / "scripts" / "office_spec.json")
    theirs = sun_coefficients(scene_text(spec), suns, points, normals, tmp_path)
    inside = slice(0, len(office[0]))
    assert theirs[:, inside].max() > 0.5  # suns that reach the workplane
    differ = np.abs(ours[:, inside] - theirs[:, inside]) > 1e-4
    assert differ.mean() <= 0.01
    assert ours[:, inside].sum() == pytest.approx(theirs[:, inside].sum(), rel=0.01)
    cosine = np.clip(suns @ OPEN_NORMALS.T, 0.0, None)
    np.testing.assert_allclose(ours[:, len(office[0]):], cosine, atol=1e-4)
    np.testing.assert_allclose(theirs[:, len(office[0]):], cosine, atol=1e-3)
