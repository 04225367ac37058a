"""Sensor standard errors and sampling to a precision, against independent references.

The small-opening case (after the CIE 171:2006 test of a roof opening): a black 4 x 4 x 3 m room
with a 1 x 1 m opening in the middle of its roof, under the traditional CIE overcast sky, with
14 sensors placed on its floor and walls (where such tests define them; the job lifts them
1 mm). Each sensor's reading is the sky component, computed exactly by numerical integration
over the opening (``tests.roof_opening.sky_component``). The sample office is compared with
Radiance's rtrace on the same polygons (scripts/validate_office.py).
"""

import importlib.util
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
import scipy.stats

pytestmark = [pytest.mark.blender, pytest.mark.slow]
bpy = pytest.importorskip("bpy")

from skylight_addon.blender import render_job  # noqa: E402

from tests.roof_opening import ROOM, opening_bounds, room_scene, sky_component  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
OPENING_M = 1.0
#: Floor points facing up, and wall points facing into the room, on the surfaces themselves.
FLOOR = [(2.0, 2.0), (1.0, 1.0), (0.5, 2.0), (3.5, 3.5), (2.0, 0.5), (3.0, 2.0), (1.0, 3.2)]
WALLS = [((0.0, 2.0, 1.0), (1, 0, 0)), ((0.0, 2.0, 2.2), (1, 0, 0)), ((4.0, 1.0, 1.5), (-1, 0, 0)),
         ((2.0, 0.0, 0.5), (0, 1, 0)), ((2.0, 0.0, 2.0), (0, 1, 0)), ((3.0, 4.0, 1.2), (0, -1, 0)),
         ((0.0, 0.5, 2.5), (1, 0, 0))]


def roof_opening_scene(glazed=False):
    """The small-opening room (tests/roof_opening.py) in a fresh scene."""
    return room_scene(OPENING_M, glazed)


def _points_csv(folder):
    rows = [(x, y, 0.0, 0, 0, 1) for x, y in FLOOR] + [(*p, *n) for p, n in WALLS]
    path = Path(folder) / "points.csv"
    path.write_text("".join(",".join(f"{v:g}" for v in row) + "\n" for row in rows))
    return path


def _measure(scene, folder, **options):
    """The 14 sensors measured by a render job: (rows of illuminance.csv, summary)."""
    points = _points_csv(Path(folder).parent)
    result = render_job.render_scene(scene, folder, images=False, sensor_objects=[],
                                     sensor_points_csv=str(points), samples=1, **options)
    rows = np.genfromtxt(Path(folder) / "illuminance.csv", delimiter=",", skip_header=1)
    return rows, result["summary"]


def _exact(rows):
    return np.array([sky_component(row[:3], row[3:6], OPENING_M) for row in rows])


def test_exact_sky_component_matches_the_view_factor_of_a_point_under_a_square():
    """The reference itself: under a uniform sky of 1 cd/m2, a point on the floor right under
    the opening's middle, facing up, gets E = pi F = 4 t atan(t), t = s / sqrt(1 + s^2),
    s = a / (2 h) (four times the view factor of a differential area to a parallel rectangle
    with a corner above it, J. R. Howell's catalogue of view factors, case B-3)."""
    (x0, x1), _ = opening_bounds(OPENING_M)
    s = (x1 - x0) / 2.0 / ROOM[2]
    t = s / math.sqrt(1.0 + s * s)
    numeric = sky_component((2.0, 2.0, 0.0), (0, 0, 1), OPENING_M, luminance=np.ones_like)
    assert numeric == pytest.approx(4.0 * t * math.atan(t), rel=1e-5)


def test_standard_errors_are_honest_on_the_roof_opening(tmp_path):
    """Three fixed-sample runs (different seeds) of the 14 sensors: every reading is within
    the bound that 42 honest readings of 16 batches (Student's t, 15 degrees of freedom) all
    pass 99 % of the time (5.1 of its own standard errors) of the exact sky component, and the
    mean of the squared
    deviations in standard errors is 0.45 .. 2.2 (it is 1 for an honest estimate, 1.15 for a
    t-distribution with 15 degrees of freedom; an error off by a factor of 2 gives 4 or 0.25).
    The sensors on the floor and walls were lifted 1 mm and read the lit sky component, not 0."""
    scene = roof_opening_scene()
    z = []
    for seed in (1, 2, 3):
        rows, summary = _measure(scene, tmp_path / f"s{seed}", sensor_samples=16 * 2048,
                                 seed=seed)
        exact = _exact(rows)
        z.append((rows[:, 6] - exact) / rows[:, 7])
    z = np.concatenate(z)
    bound = scipy.stats.t.isf(0.01 / 2 / z.size, df=15)
    assert np.all(np.abs(z) < bound), (bound, z)
    assert 0.45 < np.mean(z ** 2) < 2.2, np.mean(z ** 2)
    assert any("14 sensors of 'points.csv' lie on a surface" in n for n in summary["notes"])


def test_two_percent_precision_reaches_its_target_on_the_roof_opening(tmp_path):
    """--precision 2 % (every sensor): the job says the target was reached, every reported
    relative error is within 2 %, and every reading is within 4 of its standard errors (and
    within 8 %) of the exact sky component."""
    scene = roof_opening_scene()
    rows, summary = _measure(scene, tmp_path / "out", precision=0.02, seed=5)
    sampling = summary["illuminance"]["sampling"]
    assert sampling["reached"] is True and sampling["stopped_by"] == "target"
    relative = rows[:, 7] / rows[:, 6]
    assert relative.max() <= 0.02 * (1 + 5e-4)  # illuminance.csv keeps 4 digits of the error
    exact = _exact(rows)
    assert np.all(np.abs(rows[:, 6] - exact) <= 4 * rows[:, 7]), (rows[:, 6], exact)
    assert np.all(np.abs(rows[:, 6] / exact - 1) < 0.08)


def test_portals_over_a_clear_pane_stay_exact_and_cut_the_noise(tmp_path):
    """The opening closed by a clear pane: the bake puts light portals over it; the readings
    stay within 4.5 standard errors of the exact sky component (portals change how light is
    sampled, not what arrives), and at the same samples the median relative error is under a
    third of the open opening's, sampled by diffuse rays alone."""
    glazed_rows, glazed = _measure(roof_opening_scene(glazed=True), tmp_path / "glazed",
                                   sensor_samples=16 * 256, seed=7)
    assert glazed["render"]["sensor_bake"]["window_portals"] == 2
    open_rows, _ = _measure(roof_opening_scene(), tmp_path / "open", sensor_samples=16 * 256,
                            seed=7)
    exact = _exact(glazed_rows)
    assert np.all(np.abs(glazed_rows[:, 6] - exact) <= 4.5 * glazed_rows[:, 7])
    glazed_error = np.median(glazed_rows[:, 7] / glazed_rows[:, 6])
    open_error = np.median(open_rows[:, 7] / open_rows[:, 6])
    assert glazed_error < open_error / 3, (glazed_error, open_error)


def _validate_office():
    spec = importlib.util.spec_from_file_location("validate_office",
                                                  ROOT / "scripts" / "validate_office.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_two_percent_precision_reaches_its_target_on_the_sample_office(tmp_path):
    """The sample office under gensky's clear sky with sun (March 21 15:00, Seattle), sampled to
    2 % for every workplane sensor: the target is reached and every reported error is within
    it; against Radiance's rtrace -I at -ad 4096 -ab 7 on the same polygons and sky (its own
    noise about 1.5 % RMS), the workplane means agree within 1.5 % and the RMS relative
    difference is within 3 %."""
    from skylight_addon.core.office_model import load_spec, workplane_points
    from skylight_addon.core.site import Site

    vo = _validate_office()
    when = vo.TIMES["mar21_1500"]
    altitude, azimuth = vo.sun_angles(when)
    bpy.ops.wm.open_mainfile(filepath=str(vo.BLEND))
    result = render_job.render_scene(
        bpy.context.scene, tmp_path, sky=f"gensky:-ang {altitude:.4f} {azimuth:.4f} +s",
        site=Site(47.6, -122.3), when=when, images=False, sensor_objects=["workplane"],
        samples=1, precision=0.02, seed=3)
    rows = np.genfromtxt(tmp_path / "illuminance.csv", delimiter=",", skip_header=1)
    sampling = result["summary"]["illuminance"]["sampling"]
    assert sampling["reached"] is True and np.max(rows[:, 7] / rows[:, 6]) <= 0.02
    spec = load_spec(vo.SPEC)
    points, normals = workplane_points(spec)
    with tempfile.TemporaryDirectory() as folder:
        octree = vo.build_octree(folder, spec, "+s", altitude, azimuth)
        theirs = vo.rtrace_lux(octree, points, normals, ab=7, ad=4096, processes=2)
    ours = rows[:, 6]
    assert ours.mean() == pytest.approx(theirs.mean(), rel=0.015)
    assert np.sqrt(np.mean((ours / theirs - 1) ** 2)) < 0.03
