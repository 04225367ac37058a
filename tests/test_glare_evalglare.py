"""skylight's glare indices against evalglare (Radiance, pyradiance wheel) on the same pictures
with the same settings, and where skylight deliberately differs, both numbers and why.

Pictures: synthetic 180-degree angular fisheyes (Radiance -vta, grey) of a window with the sun in
it or beside it (the sun a 0.53-degree disk, each pixel holding the share of its footprint the
disk covers), pairs of small sources either side of the merge angle, single-pixel sources all
over the field (the position index), a task area with a threshold factor, and the clear-sky
fisheye ``skylight sky --format fisheye`` writes (the sun disk in it). Tolerances as the issue
sets them: DGP within 0.005, E_v, E_dir, DGI, UGR, CGI and DGR within 2 %, and VCP (a
percentage of people) within 2 points of its 0-100 scale.

Deliberate differences, each shown with both programs' numbers:

- solid angles: skylight's are exact per pixel and clipped to the image circle, evalglare's are
  spherical quadrilaterals through each pixel's corners counted whole when the pixel's centre is
  in front; for a uniform field skylight gives pi L exactly, evalglare slightly off;
- a source's position: both take its L omega weighted centroid in the angular map, but evalglare
  evaluates the position index at the pixel whose index truncates the centroid (up to a pixel
  below-left of it, sometimes a pixel off for a source centred on a pixel by rounding), skylight
  at the centroid;
- DGP's coefficients: skylight uses the published 9.18e-2 and 0.16 [Wienold and Christoffersen
  2006], evalglare 0.092 and 0.159: DGP differs by their difference, at most 0.0013;
- colour: skylight weighs RGB by the picture's PRIMARIES= (Rec.709 luminance after conversion),
  evalglare by Radiance's standard primaries whatever the header says.
"""

import math

import numpy as np
import pytest

from skylight_addon.core.fisheye import FisheyeModel, Projection, luminance_image, oriented
from skylight_addon.core.glare import GlareSettings, TaskArea, evaluate_glare, position_index
from skylight_addon.core.imageio import read_image, write_hdr
from tests.glare_peer import evalglare_binary, evalglare_row, grey_picture, run_evalglare

pytestmark = pytest.mark.skipif(evalglare_binary() is None, reason="pyradiance's evalglare "
                                "is not installed")

K = 179.0


def assert_agrees(ours, summary, label=""):
    """The issue's tolerances between a GlareResult and evalglare's summary."""
    print(f"{label}: DGP {ours.dgp:.4f}/{summary['dgp']:.4f}  UGR {ours.ugr:.3f}/"
          f"{summary['ugr']:.3f}  DGI {ours.dgi:.3f}/{summary['dgi']:.3f}  CGI {ours.cgi:.3f}/"
          f"{summary['cgi']:.3f}  VCP {ours.vcp:.2f}/{summary['vcp']:.2f}  Ev {ours.ev_lux:.2f}/"
          f"{summary['E_v']:.2f}  Edir {ours.ev_direct_lux:.2f}/{summary['E_v_dir']:.2f}")
    assert abs(ours.dgp - summary["dgp"]) <= 0.005
    assert ours.ev_lux == pytest.approx(summary["E_v"], rel=0.02)
    assert ours.ev_direct_lux == pytest.approx(summary["E_v_dir"], rel=0.02, abs=1e-9)
    for name in ("dgi", "ugr", "cgi"):
        assert getattr(ours, name) == pytest.approx(summary[name], rel=0.02, abs=1e-9), name
    assert abs(ours.vcp - summary["vcp"]) <= 2.0


def _model(n, view="north"):
    return oriented(FisheyeModel(n, n, Projection("equidistant", 180)), view)


def _disk_share(model, direction, diameter_deg, n_sub=8):
    """Share (H, W) of each pixel's footprint inside a disk on the sphere (sub-sampled)."""
    d = np.asarray(direction, dtype=np.float64)
    d /= np.linalg.norm(d)
    rows, cols = model.pixel_of_directions(d)
    r0, c0 = int(rows), int(cols)
    pad = int(math.ceil(diameter_deg / (180.0 / model.width))) + 2
    share = np.zeros((model.height, model.width))
    offsets = (np.arange(n_sub) + 0.5) / n_sub
    cos_half = math.cos(math.radians(diameter_deg) / 2)
    for r in range(r0 - pad, r0 + pad + 1):
        for c in range(c0 - pad, c0 + pad + 1):
            px, py = np.meshgrid(c + offsets, r + offsets)
            dirs, inside = model.directions_from_coords(*model.image_coords(px, py))
            share[r, c] = np.mean((dirs @ d >= cos_half) & inside)
    return share


def _direction(azimuth_deg, elevation_deg):
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    return np.array([math.sin(az) * math.cos(el), math.cos(az) * math.cos(el), math.sin(el)])


def _window_picture(n, sun_direction, sun_normal_lux=80000.0, window_cd_m2=3000.0,
                    room_cd_m2=80.0):
    """Luminance of a room (80 cd/m2) seen looking north with a window (3000 cd/m2) and a 0.53
    degree sun disk of ``sun_normal_lux`` [lx] at ``sun_direction``."""
    model = _model(n)
    lum = np.full((n, n), room_cd_m2)
    lo, hi = int(0.25 * n), int(0.62 * n)
    lum[int(0.2 * n):int(0.5 * n), lo:hi] = window_cd_m2
    diameter = 0.533
    sun_omega = 2 * math.pi * (1 - math.cos(math.radians(diameter) / 2))
    share = _disk_share(model, sun_direction, diameter)
    lum = lum * (1 - share) + share * sun_normal_lux / sun_omega
    return model, lum


def _write(path, model, lum):
    rgb = np.repeat((lum / K)[..., None], 3, axis=-1)
    write_hdr(path, rgb, view=model.radiance_view(), overwrite=True)
    picture = read_image(path)
    return picture.rgb


@pytest.mark.parametrize("sun", [(-10.0, 25.0), (40.0, 10.0)], ids=["in-window", "beside"])
def test_sun_in_view_matches_evalglare(tmp_path, sun):
    """A window with the sun in it or beside it in the room's wall: peak extraction splits the
    sun's pixels above 50 000 cd/m2 off (from the window, or from its own dimmer rim), and the
    sources are evalglare's (number, and the sun's pixels, luminance and solid angle within 1 %),
    the indices within the tolerances."""
    # the sun through a fabric of 6 % transmittance: DGP in its range, the sun still 5e7 cd/m2
    model, lum = _window_picture(500, _direction(*sun), sun_normal_lux=0.06 * 80000.0,
                                 window_cd_m2=2500.0, room_cd_m2=60.0)
    path = tmp_path / "sun.hdr"
    rgb = _write(path, model, lum)
    ours = evaluate_glare(rgb, model)
    summary, theirs = run_evalglare(path)
    assert_agrees(ours, summary, f"sun {sun}")
    assert len(ours.sources) == len(theirs)
    sun_ours = max(ours.sources, key=lambda s: s.luminance_cd_m2)
    sun_theirs = max(theirs, key=lambda s: s["L_s"])
    assert sun_ours.pixels == sun_theirs["pixels"]
    assert sun_ours.luminance_cd_m2 == pytest.approx(sun_theirs["L_s"], rel=0.01)
    assert sun_ours.solid_angle_sr == pytest.approx(sun_theirs["Omega_s"], rel=0.01)
    assert sun_ours.peak and sun_ours.max_luminance_cd_m2 >= 50000.0


@pytest.mark.parametrize("gap_deg,count", [(4.0, 1), (7.5, 2)])
def test_merge_angle_matches_evalglare(tmp_path, gap_deg, count):
    """Two 3x3 sources of 5000 cd/m2 whose nearest pixels are 4 or 7.5 degrees apart, either
    side of the 5.73-degree merge angle (evalglare's -r 0.2): one source or two in both."""
    n = 400
    model = _model(n)
    lum = np.full((n, n), 50.0)
    step = 180.0 / n                      # degrees per pixel across the centre
    c0 = 230
    c1 = c0 + 3 + int(round(gap_deg / step))
    lum[180:183, c0:c0 + 3] = 5000.0
    lum[180:183, c1:c1 + 3] = 5000.0
    path = tmp_path / "pair.hdr"
    rgb = _write(path, model, lum)
    ours = evaluate_glare(rgb, model)
    summary, theirs = run_evalglare(path)
    assert len(ours.sources) == len(theirs) == count
    assert_agrees(ours, summary, f"gap {gap_deg}")


def test_task_area_and_threshold_factor_match_evalglare(tmp_path):
    """A task area (evalglare -t, its y from the bottom row) of 0.5 rad around a pixel below the
    window and a threshold of 4 times the task luminance (-b 4): the same task luminance (within
    0.5 %: evalglare counts whole pixels by their centres), the same threshold and the indices
    within the tolerances."""
    model, lum = _window_picture(400, _direction(20.0, 30.0), sun_normal_lux=0.0)
    lum[300:400, :] *= 3.0                                      # a brighter desk
    path = tmp_path / "task.hdr"
    rgb = _write(path, model, lum)
    col, row = 200, 290
    direction, _ = model.directions_from_coords(*model.image_coords(col + 0.5, row + 0.5))
    settings = GlareSettings(threshold_factor=4.0,
                             task=TaskArea(tuple(direction), math.degrees(0.5)))
    ours = evaluate_glare(rgb, model, settings=settings)
    summary, theirs = run_evalglare(path, threshold=4, task=(col, evalglare_row(row, 400), 0.5))
    task_theirs = theirs[0]["L_t"]
    assert ours.task_luminance_cd_m2 == pytest.approx(task_theirs, rel=0.005)
    assert ours.threshold_cd_m2 == pytest.approx(4 * task_theirs, rel=0.005)
    assert len(ours.sources) == len(theirs)
    assert_agrees(ours, summary, "task")


def test_clear_sky_fisheye_with_the_sun_matches_evalglare(tmp_path):
    """The clear-sky fisheye skylight sky --format fisheye makes (gensky +s, March 21 15:00,
    Seattle; the sun's disk spread over the pixels it covers), looking up, evaluated by both
    (threshold 5 times the mean luminance, -b 5, so that the bright circumsolar sky and the sun
    are the sources)."""
    from skylight_addon.core.ibl.fisheye_sky import write_sky_fisheye
    from skylight_addon.core.site import Site, parse_time

    path = tmp_path / "sky.hdr"
    write_sky_fisheye(path, 'gensky:+s', Site(47.6, -122.3),
                      parse_time("2026-03-21T15:00-08:00"), width=400)
    picture = read_image(path)
    grey = tmp_path / "sky_grey.hdr"
    grey_picture(grey, picture.rgb, picture.view)
    picture = read_image(grey)
    from skylight_addon.core.fisheye import picture_model

    model = picture_model(picture)
    ours = evaluate_glare(picture.rgb, model, settings=GlareSettings(threshold_factor=5.0))
    summary, theirs = run_evalglare(grey, threshold=5)
    assert any(s.peak for s in ours.sources)
    assert len(ours.sources) == len(theirs)
    assert_agrees(ours, summary, "clear sky")


def test_position_index_matches_evalglare_all_over_the_field(tmp_path):
    """Single-pixel 5000 cd/m2 sources at 60 places over the field (above, below and beside the
    line of sight, out to 85 degrees): evalglare's position index of each (Guth above, Iwata
    below, held at 16) equals skylight's within 1e-4 (evalglare prints 6 decimals), and its solid
    angle skylight's exact one within 0.2 %."""
    n = 300
    model = _model(n)
    rng = np.random.default_rng(11)
    lum = np.full((n, n), 10.0)
    placed = []
    dirs_all, inside = model.pixel_directions()
    while len(placed) < 60:
        r, c = (int(v) for v in rng.integers(2, n - 2, 2))
        d = dirs_all[r, c]
        if not inside[r, c] or d @ np.array([0.0, 1.0, 0.0]) < math.cos(math.radians(85)):
            continue
        if all(d @ dirs_all[q] < math.cos(math.radians(8)) for q in placed):
            placed.append((r, c))
            lum[r, c] = 5000.0
    path = tmp_path / "points.hdr"
    rgb = _write(path, model, lum)
    ours = evaluate_glare(rgb, model)
    _, theirs = run_evalglare(path)
    assert len(ours.sources) == len(theirs) == 60
    by_pixel = {(int(round(s.centre_px[1] - 0.5)), int(round(s.centre_px[0] - 0.5))): s
                for s in ours.sources}
    for src in theirs:
        # evalglare prints a source's x (column) and its y counted from the bottom edge
        mine = by_pixel[(int(round(src["y"])) - 1, int(round(src["x"])))]
        assert mine.position_index == pytest.approx(src["Posindx"], rel=1e-4, abs=5e-6)
        assert mine.solid_angle_sr == pytest.approx(src["Omega_s"], rel=2e-3)


# ------------------------------------------------------------------- deliberate differences
@pytest.mark.parametrize("n", [32, 256])
def test_uniform_field_exact_where_evalglare_is_not(tmp_path, n):
    """Uniform 1000 cd/m2 in a 180-degree angular fisheye: skylight's E_v is pi L to rounding
    (1e-10) at any size; evalglare's is off (its centre rule at the image circle, spherical quadrilateral
    pixels), by more than skylight at every size, within 1 % at 32 pixels."""
    model = _model(n)
    path = tmp_path / "uniform.hdr"
    rgb = _write(path, model, np.full((n, n), 1000.0))
    lum = K * float(luminance_image(rgb)[n // 2, n // 2])          # the value the file holds
    ours = evaluate_glare(rgb, model)
    summary, _ = run_evalglare(path)
    exact = math.pi * lum
    print(f"uniform {n} px: pi L = {exact:.6f}, skylight {ours.ev_lux:.6f}, evalglare "
          f"{summary['E_v']:.6f} ({summary['E_v'] / exact - 1:+.2e})")
    assert ours.ev_lux == pytest.approx(exact, rel=1e-10)
    assert abs(summary["E_v"] / exact - 1) > abs(ours.ev_lux / exact - 1)
    assert summary["E_v"] == pytest.approx(exact, rel=0.01)


def test_source_position_at_its_centroid_not_a_truncated_pixel(tmp_path):
    """A 2x2 source whose L omega centroid lies 0.7 pixel right of and 0.7 pixel below a pixel
    index: skylight's position index is the published formula's at the centroid's direction;
    evalglare's is the formula's at the pixel its index truncates the centroid to (the pixel
    left of and below it, evalglare counting rows up), 4 % lower here. skylight's is
    right: the index belongs to where the source is, not to the pixel grid."""
    n = 200
    model = _model(n)
    lum = np.full((n, n), 20.0)
    r, c = 60, 140
    # luminance-weighted 0.7 / 0.3 split of each axis (rows count down, evalglare's y up)
    lum[r, c], lum[r, c + 1], lum[r + 1, c], lum[r + 1, c + 1] = 9000, 21000, 3857, 9000
    path = tmp_path / "pair.hdr"
    rgb = _write(path, model, lum)
    ours = evaluate_glare(rgb, model)
    _, theirs = run_evalglare(path)
    assert len(ours.sources) == len(theirs) == 1
    right, up, axis = model.frame
    x, y = theirs[0]["x"], n - theirs[0]["y"]                       # evalglare's pict coords
    pixel_col, pixel_row = int(x), evalglare_row(int(y), n)
    d_pixel, _ = model.directions_from_coords(*model.image_coords(pixel_col + 0.5,
                                                                  pixel_row + 0.5))
    print(f"centroid at evalglare x {x:.3f}, y {y:.3f}: skylight P {ours.sources[0].position_index:.4f}"
          f" at the centroid, evalglare P {theirs[0]['Posindx']:.4f} at pixel ({pixel_row}, "
          f"{pixel_col})")
    assert theirs[0]["Posindx"] == pytest.approx(float(position_index(d_pixel, axis, up)),
                                                 abs=5e-6)
    centroid = np.asarray(ours.sources[0].direction)
    assert ours.sources[0].position_index == pytest.approx(
        float(position_index(centroid, axis, up)), rel=1e-12)
    # the centroid lies between the pixels (not at the truncated pixel's centre)
    col_c, row_c = ours.sources[0].centre_px
    assert col_c - (pixel_col + 0.5) == pytest.approx(x - pixel_col, abs=0.02)
    assert abs(ours.sources[0].position_index / theirs[0]["Posindx"] - 1) > 0.01


def test_dgp_coefficients_published_not_rounded(tmp_path):
    """On the sun-in-window picture, skylight's DGP minus evalglare's is the difference of the
    coefficients alone: (0.16 - 0.159) + (0.0918 - 0.092) log10(1 + sum) with sum the glare
    term over E_v^1.87 (each program's own), within 1e-4."""
    model, lum = _window_picture(400, _direction(-10.0, 25.0), sun_normal_lux=40000.0)
    lum *= 0.05
    path = tmp_path / "dgp.hdr"
    rgb = _write(path, model, lum)
    ours = evaluate_glare(rgb, model)
    summary, theirs = run_evalglare(path)
    total = sum(s.glare_term for s in ours.sources) / ours.ev_lux ** 1.87
    theirs_total = sum(s["L_s"] ** 2 * s["Omega_s"] / s["Posindx"] ** 2
                       for s in theirs) / summary["E_v"] ** 1.87
    expected = (0.16 + 0.0918 * math.log10(1 + total) + 5.87e-5 * ours.ev_lux) - (
        0.159 + 0.092 * math.log10(1 + theirs_total) + 5.87e-5 * summary["E_v"])
    print(f"DGP skylight {ours.dgp:.5f}, evalglare {summary['dgp']:.5f}, expected difference "
          f"{expected:+.5f}")
    assert ours.dgp < 1 and summary["dgp"] < 1
    assert ours.dgp - summary["dgp"] == pytest.approx(expected, abs=1e-4)


def test_colour_weights_follow_the_primaries(tmp_path):
    """A uniform saturated green written with Rec.709 PRIMARIES=: skylight's E_v is pi K Y with
    Rec.709's weights (0.2126, 0.7152, 0.0722), evalglare's pi K Y with Radiance's standard-
    primary weights (0.265, 0.670, 0.065) applied to the same numbers (it ignores PRIMARIES=)."""
    n = 64
    model = _model(n)
    rgb = np.zeros((n, n, 3))
    rgb[...] = (0.2, 1.0, 0.1)
    path = tmp_path / "green.hdr"
    write_hdr(path, rgb, view=model.radiance_view(), overwrite=True)
    picture = read_image(path)
    ours = evaluate_glare(picture.rgb, model)
    summary, _ = run_evalglare(path)
    stored = picture.rgb[n // 2, n // 2].astype(np.float64)
    y709 = float(stored @ np.array([0.2126, 0.7152, 0.0722]))
    y_std = float(stored @ np.array([0.265074126, 0.670114631, 0.064811243]))
    print(f"green: skylight E_v {ours.ev_lux:.3f} (pi K Y709 {math.pi * K * y709:.3f}), "
          f"evalglare {summary['E_v']:.3f} (pi K Y_std {math.pi * K * y_std:.3f})")
    assert ours.ev_lux == pytest.approx(math.pi * K * y709, rel=1e-9)
    assert summary["E_v"] == pytest.approx(math.pi * K * y_std, rel=2e-3)
