"""The fisheye model: Radiance views, exact solid angles, illuminance, circle, lens models.

Peers: Radiance's vwrays (ray directions of a view), rpict and evalglare -V (pyradiance wheel),
analytic integrals of simple skies, scipy's adaptive quadrature.
"""

import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from skylight_addon.core.errors import SkylightError
from skylight_addon.core.fisheye import (
    FisheyeModel,
    LensGeometry,
    Projection,
    check_pixels,
    detect_circle,
    illuminance_lux,
    model_for_image,
    model_from_view,
    oriented,
    picture_model,
    read_lens,
)
from skylight_addon.core.ibl.fisheye_sky import render_sky_fisheye
from skylight_addon.core.imageio import read_hdr, write_hdr

pyradiance = pytest.importorskip("pyradiance")
RAD = Path(pyradiance.__file__).parent
K = 179.0


def rad(tool, *args, cwd=None):
    """Run a Radiance binary of the pyradiance wheel; stdout bytes (evalglare exits 1 when done)."""
    env = dict(os.environ, RAYPATH=f".:{RAD / 'lib'}")
    res = subprocess.run([str(RAD / "bin" / tool), *map(str, args)], capture_output=True,
                         timeout=60, env=env, cwd=cwd, check=False)
    if res.returncode not in (0, 1) or (res.returncode and not res.stdout):
        raise RuntimeError(f"{tool} failed: {res.stderr.decode(errors='replace')[:300]}")
    return res.stdout


class Overcast:
    """CIE traditional overcast sky L = Lz (1 + 2 cos Z) / 3, black ground; E_h = 7 pi Lz / 9."""

    sun = None

    def __init__(self, lz=9000.0):
        self.lz = lz

    def luminance_cd_m2(self, d):
        z = d[..., 2] / np.linalg.norm(d, axis=-1)
        return np.where(z > 0, self.lz * (1 + 2 * z) / 3, 0.0)


class Uniform:
    """Uniform sky of luminance L above the horizon, black below."""

    sun = None

    def __init__(self, lum=1000.0):
        self.lum = lum

    def luminance_cd_m2(self, d):
        return np.where(d[..., 2] > 0, self.lum, 0.0)


VIEWS = [("-vta -vd 0 0 1 -vu 0 1 0 -vh 180 -vv 180", 16, 16),
         ("-vth -vd 1 0.2 0.3 -vu 0 0 1 -vh 170 -vv 120", 20, 14),
         ("-vts -vd 0 -1 0.1 -vu 0 0 1 -vh 200 -vv 200 -vs 0.1 -vl -0.05", 12, 12),
         ("-vtv -vd 1 1 0 -vu 0 0 1 -vh 60 -vv 40", 30, 20),
         ("-vta -vd 0 0 1 -vu 1 0 0 -vh 186 -vv 150", 31, 25)]


@pytest.mark.parametrize("view,w,h", VIEWS)
def test_pixel_directions_match_radiance_vwrays(view, w, h):
    """Every pixel's direction equals the ray Radiance's vwrays generates for the same view
    (-vta angular, -vth hemispherical, -vts planisphere, -vtv perspective; shifts and non-square
    fields included)."""
    out = rad("vwrays", "-ff", "-x", w, "-y", h, "-pj", 0, "-pa", 0, *view.split())
    theirs = np.frombuffer(out, dtype=np.float32).reshape(h * w, 6)[:, 3:].astype(np.float64)
    model = model_from_view(view, w, h)
    ours, inside = model.pixel_directions()
    ours, inside = ours.reshape(-1, 3), inside.reshape(-1)
    norm = np.linalg.norm(theirs, axis=1)
    ok = inside & (norm > 0)
    assert ok.sum() > 0.6 * w * h
    np.testing.assert_allclose(ours[ok], theirs[ok] / norm[ok, None], atol=3e-7)


def test_view_lines_apply_in_order_like_radiance_vf(tmp_path):
    """A picture whose header holds two VIEW= lines (the second changing -vu and the field):
    read_image applies them in order, and every pixel's direction equals the ray Radiance's
    vwrays -vf gives for the same file (Radiance reads a picture's VIEW= lines cumulatively)."""
    from skylight_addon.core.imageio import read_image

    path = tmp_path / "two_views.hdr"
    write_hdr(path, np.ones((14, 18, 3)), header_lines=["VIEW= -vta -vd 0 0 1 -vu 1 0 0"],
              view="-vu 0 1 0 -vh 170 -vv 150")
    out = rad("vwrays", "-ff", "-x", 18, "-y", 14, "-pj", 0, "-pa", 0, "-vf", path)
    theirs = np.frombuffer(out, dtype=np.float32).reshape(14 * 18, 6)[:, 3:].astype(np.float64)
    img = read_image(path)
    ours, inside = picture_model(img).pixel_directions()
    ours, inside = ours.reshape(-1, 3), inside.reshape(-1)
    norm = np.linalg.norm(theirs, axis=1)
    ok = inside & (norm > 0)
    assert ok.sum() > 0.6 * 14 * 18
    np.testing.assert_allclose(ours[ok], theirs[ok] / norm[ok, None], atol=3e-7)


@pytest.mark.parametrize("projection", ["equidistant", "equisolid", "orthographic",
                                        "stereographic"])
def test_solid_angles_sum_to_hemisphere(projection):
    """Over a 180-degree circle the solid angles sum to 2 pi and the cosine-weighted ones to pi
    (analytic), within 1e-4, also off-centre and non-square."""
    for model in (FisheyeModel(200, 200, Projection(projection)),
                  FisheyeModel(173, 151, Projection(projection), cx=80.3, cy=77.9, rx=70.2,
                               ry=70.2)):
        omega, moment = model.geometry()
        assert omega.sum() == pytest.approx(2 * math.pi, abs=1e-4)
        assert moment[..., 2].sum() == pytest.approx(math.pi, abs=1e-4)
        assert np.abs(moment[..., :2].sum(axis=(0, 1))).max() < 1e-4


def test_pixels_beyond_the_circle_see_nothing():
    """A circle given far off the picture (a mistyped --centre): every pixel lies wholly outside
    it, so every solid angle and direction moment is exactly 0 (analytic), not the rounding left
    by the telescoped edges, which gave sources of no direction."""
    model = FisheyeModel(20, 20, cx=1e9, cy=1e9, rx=10.0, ry=10.0)
    omega, moment = model.geometry()
    assert not omega.any() and not moment.any()


def test_wide_and_polynomial_fields():
    """A 186-degree equisolid lens covers 2 pi (1 - cos 93 deg); a polynomial r(theta) equal to
    the equidistant one gives the equidistant solid angles (analytic)."""
    wide = FisheyeModel(128, 128, Projection("equisolid", 186.0))
    assert wide.geometry()[0].sum() == pytest.approx(
        2 * math.pi * (1 - math.cos(math.radians(93))), abs=1e-4)
    poly = FisheyeModel(96, 96, Projection("polynomial", coefficients=(2 / math.pi, 0.0)))
    assert poly.projection.fov_deg == pytest.approx(180.0)
    equi = FisheyeModel(96, 96, Projection("equidistant"))
    np.testing.assert_allclose(poly.geometry()[0], equi.geometry()[0], atol=1e-12)


def _density(p, a, b):
    """Solid angle per image-plane area, sin(theta) theta'(rho) / rho, zero outside the circle."""
    rho = np.hypot(a, b)
    r = np.clip(rho, 1e-9, 1.0)
    eps = 1e-7
    lo, hi = np.clip(r - eps, 0, 1), np.clip(r + eps, 0, 1)
    dtheta = (p.theta(hi) - p.theta(lo)) / (hi - lo)
    return np.where(rho < 1.0, np.sin(p.theta(r)) * dtheta / r, 0.0)


@pytest.mark.parametrize("projection", ["equidistant", "stereographic", "equisolid"])
def test_pixel_solid_angle_matches_independent_quadrature(projection):
    """Single pixels against a direct 2-D quadrature of the density sin(theta) theta'(rho)/rho:
    48 x 48 Gauss-Legendre for pixels inside the circle (1e-7), a 1500 x 1500 midpoint grid for
    pixels cut by the circle (1e-4). Not the centre approximation (which is 1e-3 off there)."""
    model = FisheyeModel(40, 40, Projection(projection))
    omega, _ = model.geometry()
    x, w = np.polynomial.legendre.leggauss(48)
    for row, col, cut in ((20, 20, False), (7, 12, False), (1, 17, True), (19, 0, True)):
        a0, a1 = (col - model.cx) / model.rx, (col + 1 - model.cx) / model.rx
        b0, b1 = (model.cy - row - 1) / model.ry, (model.cy - row) / model.ry
        if cut:
            n = 1500
            s = (np.arange(n) + 0.5) / n
            a, b = np.meshgrid(a0 + (a1 - a0) * s, b0 + (b1 - b0) * s)
            ref = _density(model.projection, a, b).mean() * (a1 - a0) * (b1 - b0)
            assert omega[row, col] == pytest.approx(ref, rel=1e-4)
        else:
            a = (a0 + a1) / 2 + (a1 - a0) / 2 * x
            b = (b0 + b1) / 2 + (b1 - b0) / 2 * x
            dens = _density(model.projection, a[None, :], b[:, None])
            ref = (w[:, None] * w[None, :] * dens).sum() * (a1 - a0) * (b1 - b0) / 4
            assert omega[row, col] == pytest.approx(ref, rel=1e-7)


@pytest.mark.parametrize("projection", ["equidistant", "equisolid", "orthographic",
                                        "stereographic"])
def test_horizontal_illuminance_of_analytic_overcast_sky(projection):
    """CIE overcast sky rendered into each projection: Eq. 1 gives 7 pi Lz / 9 (analytic) within
    1e-4; 5e-4 for the orthographic one, whose pixels at the circle span many degrees (a pixel's
    solid-angle mean is not its cosine-weighted mean there)."""
    sky = Overcast(9000.0)
    rgb, model, _ = render_sky_fisheye(sky, 160, projection, supersample=3)
    tol = 5e-4 if projection == "orthographic" else 1e-4
    assert illuminance_lux(model, rgb) == pytest.approx(7 * math.pi * 9000.0 / 9, rel=tol)


def test_vertical_fisheye_illuminance_along_axis():
    """A vertical fisheye facing west under a uniform sky (black ground): the illuminance on the
    west-facing sensor is pi L / 2 (analytic), and the optical axis points west."""
    sky = Uniform(2000.0)
    rgb, model, _ = render_sky_fisheye(sky, 160, "equisolid", view="west", supersample=3)
    np.testing.assert_allclose(model.axis, (-1, 0, 0), atol=1e-12)
    assert illuminance_lux(model, rgb) == pytest.approx(math.pi * 2000.0 / 2, rel=2e-4)


def test_illuminance_matches_evalglare_on_rpict_image(tmp_path):
    """rpict -vta of a gensky -c sky imports with no option (VIEW= header, Radiance primaries);
    its illuminance agrees with Radiance's evalglare -V on the same file."""
    sky = tmp_path / "sky.rad"
    sky.write_bytes(rad("gensky", 3, 21, 15, "-a", 47.6, "-o", 122.3, "-m", 120, "-c"))
    with open(sky, "a") as f:
        f.write("skyfunc glow skyglow 0 0 4 1 1 1 0\nskyglow source sky 0 0 4 0 0 1 180\n")
    (tmp_path / "sky.oct").write_bytes(rad("oconv", sky))
    pic = tmp_path / "sky.hdr"
    pic.write_bytes(rad("rpict", "-vta", "-vp", 0, 0, 0, "-vd", 0, 0, 1, "-vu", 0, 1, 0, "-vh",
                        180, "-vv", 180, "-x", 128, "-y", 128, tmp_path / "sky.oct"))
    img = read_hdr(pic)
    model = picture_model(img)
    assert model.source == "VIEW= header"
    ev = float(rad("evalglare", "-V", pic).split()[0])
    assert illuminance_lux(model, img.rgb) == pytest.approx(ev, rel=3e-3)


def test_skylight_fisheye_matches_evalglare(tmp_path):
    """skylight's own footprint-mean fisheye, written with its VIEW= header: evalglare -V reads
    the same illuminance as skylight (Radiance's pixel-solid-angle approximation: 0.5 %)."""
    sky = Overcast(7000.0)
    rgb, model, header = render_sky_fisheye(sky, 200, "equidistant", supersample=2)
    path = tmp_path / "o.hdr"
    write_hdr(path, rgb, header, view=model.radiance_view())
    ev = float(rad("evalglare", "-V", path).split()[0])
    assert ev == pytest.approx(7 * math.pi * 7000.0 / 9, rel=5e-3)
    assert illuminance_lux(model, read_hdr(path).rgb) == pytest.approx(ev, rel=5e-3)


def test_circle_detection_and_manual_override():
    """A lit disk of known centre and radius is found to a fraction of a pixel; a disk touching
    the frame is snapped to the inscribed circle; options override detection."""
    h, w = 120, 140
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    disk = np.hypot(xx - 71.3, yy - 58.6) <= 47.0
    rgb = np.repeat((disk * 5.0)[..., None], 3, axis=-1)
    c = detect_circle(rgb)
    assert (c.cx, c.cy) == pytest.approx((71.3, 58.6), abs=0.3)
    assert c.radius == pytest.approx(47.0, abs=0.5) and not c.snapped
    yy, xx = np.mgrid[0:100, 0:100] + 0.5
    full = np.repeat((np.hypot(xx - 50, yy - 50) <= 50)[..., None] * 3.0, 3, axis=-1)
    c2 = detect_circle(full)
    assert c2.snapped and (c2.cx, c2.cy, c2.radius) == (50.0, 50.0, 50.0)
    m = model_for_image(rgb.shape, LensGeometry(centre_px=(70, 60), radius_px=45))
    assert (m.cx, m.cy, m.rx) == (70.0, 60.0, 45.0)
    found = model_for_image(rgb.shape, read_lens(rgb, LensGeometry(radius_px=45)))
    assert (found.cx, found.cy, found.rx) == pytest.approx((71.3, 58.6, 45.0), abs=0.3)
    with pytest.raises(SkylightError, match="centre needs 2 numbers"):
        LensGeometry(centre_px=(70,), radius_px=45)
    # a header's horizontal view is not silently turned to the zenith by a north rotation
    west = "-vta -vd -1 0 0 -vu 0 0 1 -vh 180 -vv 180"
    with pytest.raises(SkylightError, match="not the zenith"):
        model_for_image(rgb.shape, LensGeometry(radiance_view=west, north_deg=30.0))
    assert model_for_image(rgb.shape, LensGeometry(radiance_view=west)).axis == \
        pytest.approx((-1, 0, 0))
    assert model_for_image(rgb.shape, LensGeometry(radiance_view=west, view="up")).axis == \
        pytest.approx((0, 0, 1))


@pytest.mark.parametrize("case", ["fullframe", "square", "cropped"])
def test_circle_detection_rejects_non_fisheye(case):
    """No dark surround, a non-round lit region, or a circle off the frame: SkylightError naming
    the check and the way out (the circle given with --centre)."""
    rng = np.random.default_rng(0)
    yy, xx = np.mgrid[0:100, 0:120] + 0.5
    if case == "fullframe":
        rgb = rng.random((100, 120, 3)) + 0.1
    elif case == "square":
        rgb = np.repeat(((abs(xx - 60) < 30) & (abs(yy - 50) < 30))[..., None] * 1.0, 3, -1)
    else:
        rgb = np.repeat((np.hypot(xx - 100, yy - 50) <= 45)[..., None] * 1.0, 3, -1)
    with pytest.raises(SkylightError, match="circle detection.*--centre"):
        detect_circle(rgb)


@pytest.mark.parametrize("bad", ["nan", "inf", "negative", "zero"])
def test_bad_pixels_are_named(bad):
    """NaN, infinite, negative and all-zero pictures fail the pixel check with its name."""
    rgb = np.ones((10, 10, 3))
    if bad == "nan":
        rgb[2, 3, 1] = np.nan
    elif bad == "inf":
        rgb[2, 3, 1] = np.inf
    elif bad == "negative":
        rgb[2, 3, 1] = -1.0
    else:
        rgb[:] = 0.0
    with pytest.raises(SkylightError, match="pixel check"):
        check_pixels(rgb)


def test_orientation_conventions():
    """Looking up with north at the top puts east on the left (Radiance's hvec = vdir x vup);
    north=90 puts east at the top; mirroring swaps east and west; 'west' looks along -X."""
    m = oriented(FisheyeModel(64, 64), "up", 0.0)
    d, _ = m.directions_from_coords(np.array([-0.9, 0.0, 0.0]), np.array([0.0, 0.9, 0.0]))
    assert d[0, 0] > 0.95 and d[1, 1] > 0.95             # left = east, top = north
    m90 = oriented(FisheyeModel(64, 64), "up", 90.0)
    d, _ = m90.directions_from_coords(np.array(0.0), np.array(0.9))
    assert d[0] > 0.95                                   # top = east
    mm = oriented(FisheyeModel(64, 64), "up", 0.0, mirrored=True)
    d, _ = mm.directions_from_coords(np.array(-0.9), np.array(0.0))
    assert d[0] < -0.95                                  # left = west
    assert oriented(FisheyeModel(64, 64), "west").axis == pytest.approx((-1, 0, 0))


@pytest.mark.slow
def test_kannala_brandt_lens_matches_opencv(shared_data):
    """A real 180-degree lens calibration (OpenCV fisheye / Kannala-Brandt, Raspberry Pi HQ
    camera, ../shared/data): skylight's polynomial projection gives each pixel the ray OpenCV's
    cv2.fisheye.undistortPoints gives it; the per-pixel solid angles still sum to the covered
    part of the hemisphere."""
    cv2 = pytest.importorskip("cv2")
    from skylight_addon.core.fisheye import read_kannala_brandt

    path = shared_data / "brackets" / "rpi_fisheye_sky" / "lens_calibration" / "KB_opencv_180.txt"
    if not path.is_file():
        pytest.skip(f"{path} not found")
    model = read_kannala_brandt(path)
    assert model.projection.fov_deg == pytest.approx(180.0)
    tokens = path.read_text().replace(":", " ").split()
    k = np.array([float(v) for v in tokens[tokens.index("K") + 1:][:9]]).reshape(3, 3)
    d = np.array([float(v) for v in tokens[tokens.index("D") + 1:][:4]])
    rng = np.random.default_rng(4)
    px = rng.uniform(0, model.width, 400)
    py = rng.uniform(0, model.height, 400)
    a, b = model.image_coords(px, py)
    keep = np.hypot(a, b) < 0.97            # rays up to about 87 deg (OpenCV returns tan theta)
    px, py, a, b = px[keep], py[keep], a[keep], b[keep]
    pix_cv = np.stack([px - 0.5, py - 0.5], -1)[:, None, :]
    und = cv2.fisheye.undistortPoints(pix_cv, k, d)
    # OpenCV's iterative inverse is not converged near 88 degrees: keep the points it maps back
    back = cv2.fisheye.distortPoints(und, k, d)
    ok = np.hypot(*(back - pix_cv)[:, 0, :].T) < 0.01
    assert ok.mean() > 0.9
    px, py, a, b, und = px[ok], py[ok], a[ok], b[ok], und[ok]
    x, y = und[:, 0, 0], und[:, 0, 1]
    theirs = np.stack([x, -y, np.ones_like(x)], -1)     # OpenCV: y down, z forward
    theirs /= np.linalg.norm(theirs, axis=1, keepdims=True)
    right, up, axis = model.frame
    ours, _ = model.directions_from_coords(a, b)
    ours_cam = np.stack([ours @ right, ours @ up, ours @ axis], -1)
    angle = np.degrees(np.arccos(np.clip(np.sum(ours_cam * theirs, 1), -1, 1)))
    assert angle.max() < 0.02
    omega, _ = model.geometry()
    assert 0.8 * 2 * math.pi < omega.sum() <= 2 * math.pi + 1e-6   # the frame crops the circle
