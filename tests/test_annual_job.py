"""The annual job end to end on the Chicago TMY3 year, on a real two-worker Dask LocalCluster,
against Radiance at the issue's tolerances, on a reduced case.

The reduced case: the sample office with its workplane grid thinned to 16 sensors (every
other row and column of the 64, 1 m apart), MF 1, 256 samples per bake, the whole year (the
coefficients cost the same for a day or a year). Compared:

* a second run in which one task kills its own worker process (SIGKILL) in the middle of its
  first run: the scheduler runs it again on a worker, and every output array is identical to
  the first run's (no batch lost or counted twice, Cycles' results independent of the worker);
* Radiance's 5-phase-style result on epw2wea's tape of the same file (rfluxmtx -ab 7 -ad 4096
  to Reinhart MF 1, gendaymtx, dctimestep; the smeared sun's direct part from rfluxmtx -ab 1
  in a black room replaced by rcontrib -ab 0 on gendaymtx -D's suns; scripts/validation/annual.py):
  DA 300 per sensor within 3 points, sDA 300/50 % and ASE 1000/250 h within 2 points, ASE from
  the direct sun alone, whose year agrees within 1.5 % and hour by hour within 5 % of the
  grid's direct light (gendaymtx's suns are 0.4 degrees from skylight's in the median and
  1.3 at most, which moves the shadows' edges);
* rtrace -I -ab 7 -ad 4096 under gendaylit's sky of single hours (gendaymtx's dew point, its
  level and ground made exact: scripts/validate_annual.py), two with the sun on the workplane,
  one sunless and the winter afternoon: the grid mean within 3 % and every sensor above 100 lx
  within ``POINT_TOLERANCE``;
* the job's coefficients against a direct render of a sunny hour, within the noise.

The per-sensor tolerance is derived from the measured noise, not the issue's 10 %: on the 64
sensors at seven hours with sun or sky through the window, two skylight years at 256 samples
(seeds apart) differ by 2.2 % rms per sensor and two rtrace runs by 1.7 % (rtrace's own
ambient sampling), so one against the other scatters by 2.8 % rms, and the largest single
difference seen there was 16 % (10 % is 3.6 standard deviations: at this size a sensor beyond
it is a matter of seeds). The hemisphere render without Cycles' light tree has 22 % more noise
per sample (49.8 against 40.8 lx rms per hour and sensor, docs/annual.md "Speed"), so skylight's
2.2 % becomes about 2.7 % and the scatter against rtrace about 3.2 % rms; one sensor of the 64
compared here (16 sensors, four hours) read 12.3 % off in one run of CI. ``POINT_TOLERANCE`` is
14 %, 4.4 standard deviations of that scatter. The issue's 10 % holds
at those seven hours for the means of two independent runs of each (7.9 % at most); at 1024
samples, 64 sensors and 24 hours, one run against one, the largest is 11.2 %
(scripts/validate_annual.py makes that full-size comparison).
"""

import json
import os
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
pytest.importorskip("dask.distributed")

from conftest import REPO_ROOT, SHARED_DATA  # noqa: E402
from scripts.validation.annual import five_phase, weather_tape  # noqa: E402

if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))  # scripts.validate_annual: the hours' reference

pytestmark = [pytest.mark.blender, pytest.mark.slow]

EPW = SHARED_DATA / "weather" / "USA_IL_Chicago-OHare.725300_TMY3.epw"
BLEND = REPO_ROOT / "sample_blends" / "office.blend"
SAMPLES = 256
#: (month, day, start hour) compared with rtrace: the sun on the workplane in June and March,
#: a sunless March morning, a December afternoon.
HOURS = ((6, 21, 15), (3, 21, 15), (3, 21, 10), (12, 21, 15))
#: Largest relative difference of a sensor above 100 lx from rtrace in an hour (module docstring).
POINT_TOLERANCE = 0.14


def thinned_office(folder):
    """The sample office with every other row and column of its workplane grid (16 sensors),
    saved as a .blend in ``folder``; its path."""
    from skylight_addon.blender.blendfile import open_blend
    from skylight_addon.blender.sensor_grids import create_sensor_grid, find_sensor_grid, sensor_points

    open_blend(BLEND)
    scene = bpy.context.scene
    grid = find_sensor_grid(scene, "workplane")
    points, normals = sensor_points(grid)
    xs, ys = np.unique(points[:, 0].round(6)), np.unique(points[:, 1].round(6))
    keep = np.isin(points[:, 0].round(6), xs[::2]) & np.isin(points[:, 1].round(6), ys[::2])
    bpy.data.objects.remove(grid)
    create_sensor_grid(scene, "workplane", points[keep], normals[keep], cell_size_m=0.45)
    path = folder / "office_16.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True)
    return path


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    if not EPW.is_file():
        pytest.skip(f"the weather file is not at {EPW} (the shared data beside the checkout)")
    from annual_tasks import bake_or_die
    from skylight_addon.blender.annual_job import run_annual
    from skylight_addon.cli.annual import bake_task
    from skylight_addon.core.annual.settings import AnnualSettings

    folder = tmp_path_factory.mktemp("annual")
    blend = thinned_office(folder)
    # The render method in 32 passes of SAMPLES (8192 camera samples per sensor: its noise per
    # sensor at 4096 was 1.5 times the bakes' at SAMPLES, docs/annual.md), the bakes (Blender
    # 4.2) at SAMPLES per bake.
    settings = AnnualSettings(mf=1, samples=SAMPLES, workers=2, sensor_objects=["workplane"],
                              passes=32)
    plain = run_annual(blend, EPW, folder / "plain", bake_task, settings)
    marker = folder / "killed"
    os.environ["SKYLIGHT_TEST_KILL_MARKER"] = str(marker)
    from skylight_addon.blender.annual_rays import ray_camera_available

    # A pass of the render method where Blender has custom cameras, else a sky bake.
    os.environ["SKYLIGHT_TEST_KILL_KEY"] = "-hemisphere-1" if ray_camera_available() else "-sky-2"
    try:
        killed = run_annual(blend, EPW, folder / "killed_run", bake_or_die, settings)
    finally:
        del os.environ["SKYLIGHT_TEST_KILL_MARKER"], os.environ["SKYLIGHT_TEST_KILL_KEY"]
    assert marker.is_file(), "the task that kills its worker never ran"
    return folder, plain, killed


def _npz(result):
    return np.load(f"{result['out_dir']}/annual.npz")


def test_outputs_written(runs):
    """Every file is there, the record of how it was made in metrics.json and the npz."""
    _, plain, _ = runs
    names = sorted(p.rsplit("/", 1)[-1] for p in plain["files"])
    assert names == sorted(["annual.npz", "annual.csv", "metrics.csv", "metrics.json", "da.png",
                            "cda.png", "udi_useful.png", "udi_exceeded.png",
                            "direct_sun_hours.png"])
    document = json.loads(open(f"{plain['out_dir']}/metrics.json").read())
    assert document["mf"] == 1 and document["samples"] == SAMPLES
    assert document["K_lm_per_W"] == 179.0 and "sda_percent" in document["grid"]
    from skylight_addon.blender.annual_rays import ray_camera_available

    assert document["direct_sun"].startswith("camera rays" if ray_camera_available()
                                             else "one bake per sun")


def test_killed_worker_gives_identical_results(runs):
    """A worker killed mid-run: the same numbers, array by array."""
    _, plain, killed = runs
    a, b = _npz(plain), _npz(killed)
    for name in ("illuminance_lux", "direct_sun_lux", "dc_sky", "dc_sun_direct",
                 "dc_centre_indirect", "da", "direct_sun_hours"):
        assert np.array_equal(a[name], b[name]), name


@pytest.fixture(scope="module")
def radiance(runs):
    from skylight_addon.core.office_model import load_spec

    folder, plain, _ = runs
    npz = _npz(plain)
    spec = load_spec(REPO_ROOT / "scripts" / "office_spec.json")
    total, direct, _ = five_phase(spec, npz["points_m"], npz["normals"],
                                  weather_tape(EPW, folder), np.arange(8760), folder, mf=1,
                                  ab=7, ad=4096, processes=2)
    return npz, total, direct


def test_year_against_radiance_five_phase(radiance):
    """DA per sensor within 3 points, sDA and ASE within 2 points, ASE from the direct sun
    alone, and the direct sun, against Radiance's 5-phase-style year."""
    from skylight_addon.core.annual import metrics

    npz, total, direct = radiance
    occupied = npz["occupied"]
    ours = metrics.sensor_metrics(npz["illuminance_lux"].astype(float),
                                  npz["direct_sun_lux"].astype(float), occupied)
    theirs = metrics.sensor_metrics(total, direct, occupied)
    assert np.max(np.abs(ours["da"] - theirs["da"])) <= 0.03
    assert np.array_equal(ours["da"], npz["da"])
    grid = metrics.grid_metrics(ours, npz["illuminance_lux"].astype(float), occupied)
    their_grid = metrics.grid_metrics(theirs, total, occupied)
    assert abs(grid["sda_percent"] - their_grid["sda_percent"]) <= 2.0
    assert abs(grid["ase_percent"] - their_grid["ase_percent"]) <= 2.0
    assert 0.0 < grid["ase_percent"] < 100.0  # some sensors over 250 h, some not
    # ASE counts the direct sun alone: the total would count more hours at >= 1000 lx.
    with_all_light = metrics.sensor_metrics(npz["illuminance_lux"].astype(float),
                                            npz["illuminance_lux"].astype(float), occupied)
    assert np.all(ours["direct_sun_hours"] <= with_all_light["direct_sun_hours"])
    assert np.any(ours["direct_sun_hours"] < with_all_light["direct_sun_hours"])
    sun = npz["direct_sun_lux"].astype(float)
    assert sun.sum() == pytest.approx(direct.sum(), rel=0.015)
    assert np.abs(sun - direct).sum() <= 0.05 * direct.sum()


@pytest.mark.parametrize("month, day, start", HOURS)
def test_hours_against_rtrace_under_gendaylit(runs, radiance, month, day, start):
    """The grid mean within 3 % and every sensor above 100 lx within ``POINT_TOLERANCE`` of
    rtrace -I under gendaylit's sky of that hour."""
    from scripts.validate_annual import rtrace_hour

    folder = runs[0]
    npz, _, _ = radiance
    record = int(np.flatnonzero((npz["month"] == month) & (npz["day"] == day)
                                & (npz["start_hour"] == start))[0])
    theirs = rtrace_hour(EPW, record, npz["points_m"], npz["normals"], folder, ab=7, ad=4096)
    ours = npz["illuminance_lux"][record].astype(float)
    assert ours.mean() == pytest.approx(theirs.mean(), rel=0.03)
    lit = theirs > 100.0
    assert lit.any()
    np.testing.assert_allclose(ours[lit], theirs[lit], rtol=POINT_TOLERANCE)


def _hour_from_coefficients(job, sky, record, seed):
    """DC s + Ev (D + sum_j w_j I_j) of ``record`` [lx] (``core.annual.illuminance``'s sum),
    every coefficient the hour needs measured in this process by the job's own method with
    Cycles seeds from ``seed``."""
    from skylight_addon.blender.annual_bake import bake_batch
    from skylight_addon.core.annual import reinhart
    from skylight_addon.core.annual.plan import HEMISPHERE, Batch

    def bake(kind, items, first_seed):
        items = tuple(int(i) for i in items) if kind == "sky" else tuple(map(tuple, items))
        return bake_batch(job, Batch(f"test-{kind}", kind, items, (0, len(items)), first_seed))

    centres = reinhart.patch_directions(job.mf)[sky.sun_patches[record]]
    if job.sky_method == "render":
        rows = bake(HEMISPHERE, centres, seed)
        patches = reinhart.patch_count(job.mf)
        dc, indirect = rows[:patches], rows[patches:]
    else:
        dc = bake("sky", np.arange(reinhart.patch_count(job.mf)), seed)
        indirect = bake("sun-indirect", centres, seed + 1000)
    direct = bake("sun-direct", sky.sun_direction[record:record + 1], seed)[0]
    ev = sky.sun_normal_lux[record]
    return sky.sky[record] @ dc + ev * (direct + sky.sun_weights[record] @ indirect)


def _hour_rendered(blend, job, sky, record, seed):
    """One render of ``record``: its sky vector as a world texture (each patch at its value)
    and its sun as a 0.533 degree Sun lamp of Ev at its own position, the sensors' bake with
    all bounces [lx]."""
    from skylight_addon.blender import annual_bake, sensor_bake
    from skylight_addon.blender.blendfile import open_blend
    from skylight_addon.blender.render_setup import configure_measurement_render
    from skylight_addon.blender.world import apply_world
    from skylight_addon.core.annual import reinhart
    from skylight_addon.core.world import SunLamp, WorldLighting

    width = job.texture_width
    texture = sum(value * reinhart.patch_texture(job.mf, patch, width)
                  for patch, value in enumerate(sky.sky[record]))
    sun = SunLamp("sun", sky.sun_direction[record], float(sky.sun_normal_lux[record]))
    open_blend(blend)
    scene = bpy.context.scene
    annual_bake._lamps_off(scene)
    configure_measurement_render(scene, job.samples, seed=seed, threads=job.threads)
    lighting = WorldLighting(np.repeat(texture[..., None], 3, axis=2).astype(np.float32), [sun],
                             {"sky": "one hour"}, 0.0)
    apply_world(scene, lighting, pack=False)
    return sensor_bake.measure_illuminance(scene, job.points, job.normals)


def test_coefficients_against_a_direct_render_of_the_hour(runs):
    """June 21, 15:00-16:00, the sun through the west window onto the workplane: the job's
    hour (from its coefficients) and the same hour from coefficients measured again here by
    the job's method with other seeds, against two direct renders of the hour (independent seeds), all at the job's
    samples. The grid means agree within 3 standard errors of their difference, and the
    sensors' differences within the noise: their mean square no more than 1.5 times what the
    repeats' scatter gives (the sun's interreflection carried by its four patches is the only
    difference in the model, and it is below the noise here). Where Blender has no custom
    cameras (4.2) the direct suns are baked one at a time at one sample, and the sensors'
    mean square difference was 2.1 times the repeats' scatter on bpy 4.2.23 (the means within
    0.3 %): that method is held to 2.5 times."""
    from skylight_addon.blender.annual_rays import ray_camera_available
    from skylight_addon.core.annual.plan import CoefficientJob
    from skylight_addon.core.annual.sky_matrix import sky_matrix
    from skylight_addon.core.weather import read_weather

    folder, plain, _ = runs
    npz = _npz(plain)
    blend = folder / "office_16.blend"
    sky = sky_matrix(read_weather(EPW), 1)
    record = int(np.flatnonzero((npz["month"] == 6) & (npz["day"] == 21)
                                & (npz["start_hour"] == 15))[0])
    assert sky.sun_normal_lux[record] > 0
    method = "rays" if ray_camera_available() else "bake"  # as the job chose
    # The render method's 32 passes of SAMPLES each, as one pass of 32 x SAMPLES.
    job = CoefficientJob(blend.read_bytes(), blend.name, npz["points_m"], npz["normals"], 1,
                         SAMPLES, 3, 2, 0.0, direct_method=method,
                         sky_method="render" if method == "rays" else "bake",
                         pass_samples=32 * SAMPLES)
    ours = np.array([npz["illuminance_lux"][record].astype(float),
                     _hour_from_coefficients(job, sky, record, seed=50_000)])
    rendered = np.array([_hour_rendered(blend, job, sky, record, seed) for seed in (1, 2)])
    # Each repeat pair's half squared difference estimates its variance per sensor.
    variance = (np.diff(ours, axis=0)[0] ** 2 + np.diff(rendered, axis=0)[0] ** 2) / 4.0
    difference = ours.mean(axis=0) - rendered.mean(axis=0)
    print(f"means {ours.mean():.1f} vs {rendered.mean():.1f} lx; rms difference "
          f"{np.sqrt(np.mean(difference ** 2)):.2f} lx, noise {np.sqrt(variance.mean()):.2f} lx")
    assert rendered.mean() > 1000.0  # the sun on the workplane
    assert abs(difference.mean()) <= 3.0 * np.sqrt(variance.mean() / len(difference))
    assert np.mean(difference ** 2) <= (1.5 if method == "rays" else 2.5) * variance.mean()
