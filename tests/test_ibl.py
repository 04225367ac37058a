"""Fisheye HDR -> world texture and concentrated sources, against Radiance and analytic values.

Peers: Radiance's mksource (pyradiance) on the same clear-sky picture, gensky's own sun (its
direction and normal illuminance), analytic integrals of uniform skies, the fisheye picture's own
illuminance by Eq. 1 (computed with exact pixel solid angles, tested in test_fisheye.py).
"""

import json
import math
import os
import re
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from skylight_addon.core.calibration import CalibrationRequest
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.fisheye import (
    FisheyeModel,
    LensGeometry,
    Projection,
    illuminance_lux,
    oriented,
)
from skylight_addon.core.ibl.fisheye_sky import render_sky_fisheye
from skylight_addon.core.ibl.importer import ImportOptions, import_fisheye
from skylight_addon.core.ibl.resample import Fill, texture_illuminance_lux, to_equirect
from skylight_addon.core.ibl.sources import extract_sources
from skylight_addon.core.imageio import HdrImage, read_exr, write_hdr
from skylight_addon.core.site import Site, parse_time
from skylight_addon.core.sky import GenskySky

pyradiance = pytest.importorskip("pyradiance")
RAD = Path(pyradiance.__file__).parent
K = 179.0
# gensky +s for Seattle, March 21 15:00 PST: the sun at altitude 30.3, azimuth 229.3 deg
SUN_ALT, SUN_AZ = 30.3, 229.3
#: Run-to-run relative spread of mksource's sun power at 10^6 samples on this picture (measured).
MKSOURCE_SPREAD = 0.05
#: Run-to-run rms spread of mksource's sun direction at 10^6 samples on this picture [deg].
MKSOURCE_DIRECTION_SPREAD_DEG = 0.16


@pytest.fixture(scope="module")
def clear_sky():
    return GenskySky("+s", SUN_ALT, SUN_AZ)


@pytest.fixture(scope="module")
def clear_256(clear_sky):
    rgb, model, header = render_sky_fisheye(clear_sky, 256, "equidistant", supersample=2)
    return rgb, model, header


class Uniform:
    sun = None

    def __init__(self, lum):
        self.lum = lum

    def luminance_cd_m2(self, d):
        return np.where(d[..., 2] > 0, self.lum, 0.0)


@pytest.mark.parametrize("projection", ["equidistant", "equisolid", "orthographic",
                                        "stereographic"])
def test_texture_keeps_horizontal_illuminance(clear_sky, projection):
    """The equirect texture of a clear-sky fisheye (sun included, not extracted) has the
    picture's horizontal illuminance within 0.2 %, and the picture the sky's (diffuse + direct,
    gensky's own numbers) within 0.1 %."""
    rgb, model, _ = render_sky_fisheye(clear_sky, 192, projection, supersample=2)
    e_img = illuminance_lux(model, rgb)
    e_sky = clear_sky.diffuse_horizontal_lux + clear_sky.direct_horizontal_lux
    assert e_img == pytest.approx(e_sky, rel=1e-3)
    tex = to_equirect(model, rgb, 256).texture
    assert texture_illuminance_lux(tex) == pytest.approx(e_img, rel=2e-3)


def test_uniform_sky_fills_and_ground():
    """A uniform sky stays uniform in the texture (a footprint mean, not noisy), the ground below
    is rho_g E_h / pi with E_h = pi L (analytic), and a vertical fisheye leaves the hemisphere
    behind it black."""
    rgb, model, _ = render_sky_fisheye(Uniform(1000.0), 128, "equisolid", supersample=2)
    res = to_equirect(model, rgb, 128, Fill("ground", 0.3))
    sky_rows = res.texture[:30] * K
    np.testing.assert_allclose(sky_rows, 1000.0, rtol=1e-4)
    np.testing.assert_allclose(res.texture[40:] * K, 0.3 * 1000.0, rtol=2e-3)
    vert = oriented(FisheyeModel(128, 128, Projection("equisolid")), "west")
    rgb_v = np.full((128, 128, 3), 1000.0 / K)
    tex = to_equirect(vert, rgb_v, 128).texture
    # column 0 faces -X (west) in Cycles' mapping, the middle column +X (east)
    assert tex[32, 0, 0] * K == pytest.approx(1000.0, rel=1e-6)
    assert tex[32, 64, 0] == 0.0
    assert texture_illuminance_lux(tex, (-1, 0, 0)) == pytest.approx(
        illuminance_lux(vert, rgb_v), rel=2e-3)


def test_vertical_fisheye_cropped_by_the_frame():
    """A west-facing fisheye whose circle the frame crops at top and bottom (64 x 40 pixels,
    radius 32): directions beyond the frame are uncovered (black), not the edge pixels smeared
    outward, so the texture's illuminance on the west-facing sensor equals the picture's (Eq. 1
    over the pixels that exist) within 0.2 %, and the zenith texel is black (analytic: the
    zenith lies 90 deg above the axis, on the circle but 12 pixels beyond the frame)."""
    model = oriented(FisheyeModel(64, 40, Projection("equidistant"), cx=32, cy=20, rx=32,
                                  ry=32), "west")
    rgb = np.full((40, 64, 3), 1000.0 / K)
    tex = to_equirect(model, rgb, 128).texture
    assert texture_illuminance_lux(tex, (-1, 0, 0)) == pytest.approx(
        illuminance_lux(model, rgb), rel=2e-3)
    assert tex[0, 0, 0] == 0.0


def test_second_image_fills_uncovered_directions():
    """With fill 'image' the hemisphere behind a west-facing fisheye comes from an east-facing
    second picture."""
    west = oriented(FisheyeModel(64, 64, Projection("equidistant")), "west")
    east = oriented(FisheyeModel(64, 64, Projection("equidistant")), "east")
    tex = to_equirect(west, np.full((64, 64, 3), 1.0), 128,
                      Fill("image", model=east, rgb=np.full((64, 64, 3), 5.0))).texture
    assert tex[32, 0, 0] == pytest.approx(1.0) and tex[32, 64, 0] == pytest.approx(5.0)


def test_fill_picture_without_orientation_is_refused(clear_256, tmp_path):
    """A second picture with no VIEW=/FISHEYE= header has no known orientation (it would be
    taken as a second sky dome): the import refuses it, naming the header it needs."""
    rgb, model, _ = clear_256
    second = tmp_path / "ground.hdr"
    write_hdr(second, rgb)
    with pytest.raises(SkylightError, match="no VIEW= or FISHEYE= header"):
        import_fisheye(HdrImage(rgb=rgb, view=model.radiance_view()),
                       ImportOptions(fill="image", fill_image=str(second), texture_width=64))


def test_sources_conserve_energy_and_find_gensky_sun(clear_256, clear_sky):
    """Default extraction (top 2 %, 5 degree sources): texture plus lamps keep the picture's
    horizontal illuminance within 0.1 %; with a sun-only threshold the lamp is gensky's sun:
    direction within a quarter of a pixel (0.7 deg at 256 px: the disk is smaller than a pixel),
    normal illuminance within 0.5 % of gensky's."""
    rgb, model, _ = clear_256
    e_img = illuminance_lux(model, rgb)
    ex = extract_sources(model, rgb)
    assert ex.sources and all(s.diameter_deg <= 5.3 for s in ex.sources)
    tex = to_equirect(model, ex.residual, 256).texture
    e_lamps = sum(s.normal_illuminance_lux * s.direction[2] for s in ex.sources)
    assert texture_illuminance_lux(tex) + e_lamps == pytest.approx(e_img, rel=1e-3)
    sun = extract_sources(model, rgb, threshold_cd_m2=1e6).sources
    assert len(sun) == 1
    angle = math.degrees(math.acos(min(1.0, float(sun[0].direction @ clear_sky.sun_direction))))
    assert angle < 0.25 * 180.0 / 256
    assert sun[0].normal_illuminance_lux == pytest.approx(clear_sky.direct_normal_lux, rel=5e-3)


def test_source_keeps_threshold_or_local_background():
    """A 3 x 3 pixel source of 10^6 cd/m2 on a uniform 1000 cd/m2 sky, threshold 5000 cd/m2,
    sources up to 15 deg: keep='threshold' leaves 5000 cd/m2 in its pixels, keep='background'
    the sky's 1000, and every other pixel is the sky's (the picture without the source, known by
    construction); either way texture plus lamp keep the picture's horizontal illuminance (Eq. 1)
    within 1e-6. An unknown keep is refused."""
    model = FisheyeModel(96, 96, Projection("equidistant"))
    sky = np.full((96, 96, 3), 1000.0 / K, dtype=np.float32)
    rgb = sky.copy()
    patch = (slice(30, 33), slice(60, 63))
    rgb[patch] = 1e6 / K
    outside = np.ones((96, 96), dtype=bool)
    outside[patch] = False
    e_img = illuminance_lux(model, rgb)
    for keep, kept in (("threshold", 5000.0), ("background", 1000.0)):
        ex = extract_sources(model, rgb, threshold_cd_m2=5000.0, max_diameter_deg=15.0,
                             keep=keep)
        assert len(ex.sources) == 1
        assert ex.sources[0].kept_luminance_cd_m2 == pytest.approx(kept)
        np.testing.assert_allclose(ex.residual[patch] * K, kept, rtol=1e-6)
        np.testing.assert_array_equal(ex.residual[outside], sky[outside])
        lamp = ex.sources[0]
        e_lamp = lamp.normal_illuminance_lux * lamp.direction[2]
        assert illuminance_lux(model, ex.residual) + e_lamp == pytest.approx(e_img, rel=1e-6)
    with pytest.raises(SkylightError, match="keep must be"):
        extract_sources(model, sky, keep="median")


def _mksource_sources(oct_path, cwd, samples, threshold_w):
    env = dict(os.environ, RAYPATH=f".:{RAD / 'lib'}")
    out = subprocess.run([str(RAD / "bin" / "mksource"), "-d", str(samples), "-t",
                          str(threshold_w), "-a", "5", str(oct_path)], capture_output=True,
                         check=True, timeout=60, env=env, cwd=cwd).stdout.decode()
    found = []
    for r, x, y, z, ang in re.findall(r"3 (\S+) \S+ \S+\s+IBLout source \S+\s+0\s+0\s+4 (\S+) "
                                      r"(\S+) (\S+) (\S+)", out):
        d = np.array([float(x), float(y), float(z)])
        omega = 2 * math.pi * (1 - math.cos(math.radians(float(ang)) / 2))
        found.append((d / np.linalg.norm(d), K * float(r) * omega))
    return found


@pytest.mark.slow
def test_sun_against_radiance_mksource(clear_sky, tmp_path):
    """Radiance's mksource on the same 512 x 512 clear-sky picture (mapped as an angular fisheye
    glow with a .cal file), 2 runs of 10^6 samples with a 1000 W/(sr m2) threshold (about 4 s a
    run). mksource is stochastic (seeded by the clock: runs in the same second are identical):
    run to run its sun moves by up to 0.3 deg and its power by +-5 % here (+-12 % at its default
    262 144 samples). Its mean sun (power-weighted
    direction of its sources within 5 deg of the sun, which it often splits) is within 0.2 deg
    of skylight's, or 3 of its own standard errors; its mean power within 2 % or 3 of its
    standard errors. skylight's own sun on this picture is gensky's to 0.05 deg and 0.2 %."""
    rgb, model, header = render_sky_fisheye(clear_sky, 512, "equidistant", supersample=1)
    write_hdr(tmp_path / "sky.hdr", rgb, header, view=model.radiance_view())
    (tmp_path / "fish.cal").write_text(
        "hyp = sqrt(Dx*Dx+Dy*Dy);\nr = acos(Dz)/PI*2;\n"
        "fu = .5 + .5*r*if(hyp-1e-9, -Dx/hyp, 0);\nfv = .5 + .5*r*if(hyp-1e-9, Dy/hyp, 0);\n")
    (tmp_path / "scene.rad").write_text(
        "void colorpict skyimg\n7 red green blue sky.hdr fish.cal fu fv\n0\n0\n"
        "skyimg glow skyglow\n0\n0\n4 1 1 1 0\nskyglow source skydome\n0\n0\n4 0 0 1 180\n")
    env = dict(os.environ, RAYPATH=f".:{RAD / 'lib'}")
    oct_bytes = subprocess.run([str(RAD / "bin" / "oconv"), "scene.rad"], capture_output=True,
                               check=True, cwd=tmp_path, env=env).stdout
    (tmp_path / "scene.oct").write_bytes(oct_bytes)
    ours = extract_sources(model, rgb, threshold_cd_m2=1000.0 * K).sources[0]
    true_angle = math.degrees(math.acos(min(1.0, float(ours.direction @ clear_sky.sun_direction))))
    assert true_angle < 0.05
    assert ours.normal_illuminance_lux == pytest.approx(clear_sky.direct_normal_lux, rel=2e-3)
    powers, directions = [], []
    for run in range(2):
        if run:
            time.sleep(1.0)
        found = _mksource_sources("scene.oct", tmp_path, 1 << 20, 1000)
        near = [(d, p) for d, p in found if d @ ours.direction > math.cos(math.radians(5))]
        assert near, "mksource found no source near the sun"
        powers.append(sum(p for _, p in near))
        vec = sum(p * d for d, p in near)
        directions.append(vec / np.linalg.norm(vec))
    powers, directions = np.array(powers), np.array(directions)
    mean_dir = (powers[:, None] * directions).sum(axis=0)
    mean_dir /= np.linalg.norm(mean_dir)
    spread = np.degrees(np.arccos(np.clip(directions @ mean_dir, -1, 1)))
    # the larger of the runs' scatter and mksource's measured per-run spread (rms 0.16 deg at
    # 10^6 samples over 6 runs on this picture), over the square root of the runs
    dir_sem = max(float(np.sqrt(np.sum(spread ** 2) / (len(spread) - 1))),
                  MKSOURCE_DIRECTION_SPREAD_DEG) / math.sqrt(len(spread))
    angle = math.degrees(math.acos(min(1.0, float(mean_dir @ ours.direction))))
    assert angle <= max(0.2, 3 * dir_sem)
    mean = float(powers.mean())
    # mksource's own sampling error: the larger of the runs' standard error and the 5 % per run
    # spread measured over 6 runs at 10^6 samples (their mean was 2.1 % above gensky's sun)
    sem = max(float(powers.std(ddof=1)), MKSOURCE_SPREAD * mean) / math.sqrt(len(powers))
    assert abs(ours.normal_illuminance_lux - mean) <= max(0.02 * mean, 3 * sem)


def test_import_writes_outputs_and_checks_orientation(clear_256, tmp_path):
    """import-hdr end to end on skylight's own sky fisheye: sources.json with the sun at gensky's
    position, a preview, a texture EXR; with site and time the orientation check passes, and a
    picture rotated by 30 degrees (wrong --north) or mirrored is reported."""
    from skylight_addon.cli import main

    rgb, model, header = clear_256
    path = tmp_path / "sky.hdr"
    write_hdr(path, rgb, header, view=model.radiance_view())
    out = tmp_path / "out"
    out.mkdir()
    site, when = "47.6,-122.3", "2026-03-21T15:00-08:00"
    assert main(["import-hdr", str(path), "--out", str(out), "--width", "256", "--site", site,
                 "--time", when]) == 0
    doc = json.loads((out / "sources.json").read_text())
    sun = doc["sources"][0]
    # the 5-degree source holds the sun and its circumsolar excess: centroid within 0.3 deg
    assert sun["zenith_deg"] == pytest.approx(90 - SUN_ALT, abs=0.3)
    assert sun["azimuth_deg"] == pytest.approx(SUN_AZ, abs=0.3)
    assert abs(doc["energy_balance"]) < 1e-3 and not doc["warnings"]
    assert doc["orientation_check"]["difference_deg"] < 2.0
    assert (out / "preview.png").stat().st_size > 1000
    chans, meta = read_exr(out / "sky_texture.exr")
    assert chans["R"].shape == (128, 256) and meta["skylight:K_lm_per_W"] == "179.0"
    opts = ImportOptions(site=Site(47.6, -122.3), when=parse_time(when), texture_width=64)
    img = HdrImage(rgb=rgb, view=model.radiance_view())
    rotated = import_fisheye(img, ImportOptions(**{**opts.__dict__, "lens": LensGeometry(
        north_deg=30.0, view="up")}))
    assert any("orientation check" in w and "rotation" in w for w in rotated.warnings)
    mirrored = import_fisheye(img, ImportOptions(**{**opts.__dict__, "lens": LensGeometry(
        mirrored=True, view="up", north_deg=0.0)}))
    assert any("mirrored" in w for w in mirrored.warnings)


def test_import_records_site_time_and_reading(clear_256, tmp_path):
    """sky_texture.exr's metadata and preview.png's text chunks (read back with OpenImageIO and
    Pillow) hold the site, the time and the measured illuminance given to the import, as
    import.json does, and the calibration factor E_measured / E_image (Eq. 1 on the picture)."""
    from PIL import Image

    from skylight_addon.core.ibl.importer import write_import

    rgb, model, _ = clear_256
    when = parse_time("2026-03-21T15:00-08:00")
    measured = 1.1 * illuminance_lux(model, rgb, (0.0, 0.0, 1.0))
    result = import_fisheye(HdrImage(rgb=rgb, view=model.radiance_view()),
                            ImportOptions(site=Site(47.6, -122.3, 50.0), when=when,
                                          calibration=CalibrationRequest(lux=measured),
                                          texture_width=64))
    write_import(result, tmp_path)
    report = json.loads((tmp_path / "import.json").read_text())
    assert report["site"] == "47.6,-122.3,50" and report["K_lm_per_W"] == K
    assert report["time"] == when.isoformat()
    _, meta = read_exr(tmp_path / "sky_texture.exr")
    assert meta["skylight:site"] == "47.6,-122.3,50"
    assert meta["skylight:time"] == when.isoformat()
    assert float(meta["skylight:measured_illuminance_lux"]) == pytest.approx(measured, rel=1e-12)
    assert meta["skylight:calibration_method"] == report["calibration"]["method"]
    assert float(meta["skylight:calibration_factor"]) == pytest.approx(1.1, rel=1e-6)
    preview = json.loads(Image.open(tmp_path / "preview.png").text["skylight"])
    assert preview["site"] == "47.6,-122.3,50" and preview["time"] == when.isoformat()
    assert preview["measured_illuminance_lux"] == pytest.approx(measured, rel=1e-12)
    assert preview["K_lm_per_W"] == K and preview["geometry"]["projection"] == "equidistant"


def test_import_writes_nothing_when_an_output_exists(clear_256, tmp_path):
    """An earlier preview.png in the output folder: the import is refused before any file is
    written (no texture without its sources.json), and the user's file is left as it was."""
    from skylight_addon.core.ibl.importer import write_import

    rgb, model, _ = clear_256
    result = import_fisheye(HdrImage(rgb=rgb, view=model.radiance_view()),
                            ImportOptions(texture_width=64))
    (tmp_path / "preview.png").write_bytes(b"the user's own")
    with pytest.raises(SkylightError, match="preview.png already exists"):
        write_import(result, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["preview.png"]
    assert (tmp_path / "preview.png").read_bytes() == b"the user's own"


def test_clipped_sun_from_measurement(clear_256, clear_sky):
    """A sun clipped to a plateau (as a saturated photograph holds it): with the measured
    horizontal illuminance (gensky's global), site and time, the sun lamp goes to the computed
    sun position (core.solar) with E_n = (E_measured - E_without_sun) / cos(incidence) within
    1 % of gensky's sun; without a measurement a warning names the clipped sun."""
    rgb, model, _ = clear_256
    clipped = np.array(rgb)
    lum = clipped[..., 1] * K
    peak_cap = 2e5 / K
    clipped[lum > 2e5] = peak_cap
    e_meas = clear_sky.diffuse_horizontal_lux + clear_sky.direct_horizontal_lux
    site, when = Site(47.6, -122.3), parse_time("2026-03-21T15:00-08:00")
    res = import_fisheye(HdrImage(rgb=clipped, view=model.radiance_view()),
                         ImportOptions(calibration=CalibrationRequest(lux=e_meas), site=site,
                                       when=when, texture_width=64))
    lamp = res.lighting.suns[0]
    assert lamp.name.startswith("sun (clipped")
    assert res.report["clipped_sun"]["found_by"] == "saturated plateau"
    from skylight_addon.core.solar import sun_position

    computed = np.asarray(sun_position(when, 47.6, -122.3).direction).reshape(3)
    np.testing.assert_allclose(lamp.direction, computed, atol=1e-9)
    cos_i = computed[2]
    sky_sun_h = clear_sky.direct_normal_lux * math.sin(math.radians(SUN_ALT))
    assert lamp.normal_illuminance_lux * cos_i == pytest.approx(sky_sun_h, rel=0.01)
    warned = import_fisheye(HdrImage(rgb=clipped, view=model.radiance_view()),
                            ImportOptions(texture_width=64))
    assert any("clipped sun" in w for w in warned.warnings)


@pytest.mark.parametrize("bad", ["nan", "negative", "zero", "square"])
def test_bad_input_is_refused_with_the_check_named(bad, tmp_path):
    """NaN, negative or all-zero pictures and a non-fisheye (no circle) are refused before
    anything is produced."""
    rgb = np.zeros((64, 64, 3))
    yy, xx = np.mgrid[0:64, 0:64] + 0.5
    rgb[np.hypot(xx - 32, yy - 32) <= 30] = 1.0
    if bad == "nan":
        rgb[10, 30] = np.nan
    elif bad == "negative":
        rgb[30, 30] = -2.0
    elif bad == "zero":
        rgb[:] = 0.0
    else:
        rgb[:] = 0.0
        rgb[8:56, 8:56] = 1.0
    path = tmp_path / "bad.hdr"
    with pytest.raises(SkylightError, match="pixel check|circle detection"):
        import_fisheye(HdrImage(rgb=rgb, path=str(path)), ImportOptions(texture_width=64))


def test_sky_command_writes_fisheye_with_view(tmp_path):
    """skylight sky --format fisheye: a Radiance picture with a VIEW= header that Radiance's
    getinfo reports, and whose horizontal illuminance equals the sky's (diffuse + direct)."""
    from skylight_addon.cli import main

    out = tmp_path / "sky.hdr"
    assert main(["sky", "--sky", "gensky:+s", "--site", "47.6,-122.3", "--time",
                 "2026-03-21T15:00-08:00", "--format", "fisheye", "--projection",
                 "equidistant", "--width", "128", "--out", str(out)]) == 0
    info = subprocess.run([str(RAD / "bin" / "getinfo"), str(out)], capture_output=True,
                          check=True).stdout.decode()
    assert "VIEW= -vta" in info and "-vd 0 0 1 -vu 0 1 0 -vh 180 -vv 180" in info
    res = import_fisheye(out, ImportOptions(texture_width=64, extract=False))
    assert res.model.source == "VIEW= header"


def test_equisolid_exr_fisheye_imports_with_its_geometry(tmp_path):
    """An equisolid fisheye written as OpenEXR (no Radiance view type: skylight's FISHEYE= line
    in the file's header attribute) imports as equisolid with no option, and its horizontal
    illuminance is the sky's (gensky's diffuse + direct) within 0.1 %; read as the detected
    circle's default equidistant lens it was 10 % off."""
    from skylight_addon.core.ibl.fisheye_sky import write_sky_fisheye

    path = tmp_path / "eq.exr"
    summary = write_sky_fisheye(path, "gensky:+s", Site(47.6, -122.3),
                                parse_time("2026-03-21T15:00-08:00"), width=96,
                                projection="equisolid")
    res = import_fisheye(path, ImportOptions(texture_width=64, extract=False))
    assert res.model.projection.name == "equisolid" and res.model.source == "FISHEYE= header"
    assert res.report["image_horizontal_illuminance_lux"] == pytest.approx(
        summary["sky_horizontal_lux"], rel=1e-3)


def test_hdr_sky_spec_in_lighting(clear_256, tmp_path):
    """core.lighting's hdr:IMAGE[,options] spec gives the imported texture and lamps."""
    from skylight_addon.core.lighting import world_from_spec

    rgb, model, header = clear_256
    path = tmp_path / "s.hdr"
    write_hdr(path, rgb, header, view=model.radiance_view())
    lighting = world_from_spec(f"hdr:{path},threshold=1e6", None, None, width=64)
    assert len(lighting.suns) == 1 and lighting.texture.shape == (32, 64, 3)
    assert abs(lighting.metadata["energy_balance"]) < 1e-3
    with pytest.raises(SkylightError, match="unknown option"):
        world_from_spec(f"hdr:{path},bogus=1", None, None, width=64)


class Overcast:
    """CIE traditional overcast sky L = Lz (1 + 2 cos Z) / 3, black ground; E_h = 7 pi Lz / 9."""

    sun = None

    def luminance_cd_m2(self, d):
        z = d[..., 2]
        return np.where(z > 0, 9000.0 * (1 + 2 * z) / 3, 0.0)


@pytest.mark.parametrize("sky", [Uniform(5000.0), Overcast()], ids=["uniform", "overcast"])
def test_smooth_sky_is_no_clipped_sun(sky):
    """A sky with no sun (uniform; the overcast sky, whose zenith is a smooth maximum of many
    nearly equal pixels) has no saturated plateau: a measured illuminance with site and time
    calibrates it (factor 1.2 against Eq. 1, analytic 7 pi Lz / 9 for the overcast sky) and no
    sun lamp is made from the measurement."""
    from skylight_addon.core.ibl.sun import saturated_plateau

    rgb, model, _ = render_sky_fisheye(sky, 128, "equidistant", supersample=2)
    omega, _ = model.geometry()
    assert saturated_plateau(rgb[..., 1] * K, omega) is None
    e_img = illuminance_lux(model, rgb)
    if isinstance(sky, Overcast):
        assert e_img == pytest.approx(7 * math.pi * 9000.0 / 9, rel=1e-3)
    res = import_fisheye(HdrImage(rgb=rgb, view=model.radiance_view()),
                         ImportOptions(calibration=CalibrationRequest(lux=1.2 * e_img),
                                       site=Site(47.6, -122.3),
                                       when=parse_time("2026-03-21T15:00-08:00"),
                                       texture_width=64))
    assert res.calibration is not None and res.calibration.factor == pytest.approx(1.2)
    assert "clipped_sun" not in res.report and not res.lighting.suns
    assert not any("clipped sun" in w for w in res.warnings)


def test_clipped_sun_warnings_and_merge_mask(clear_256, clear_sky, tmp_path):
    """The merge's saturation mask (EXR channel 'saturated') marks the clipped sun; a measured
    illuminance below the picture's sky gives a negative sun (warned, no lamp); one far above
    gives a sun beyond the clear-sky maximum for its altitude (warned as implausible)."""
    from skylight_addon.core.imageio import read_image, write_exr

    rgb, model, _ = clear_256
    clipped = np.array(rgb)
    lum = clipped[..., 1] * K
    sat = lum > 2e5
    clipped[sat] = 2e5 / K
    path = tmp_path / "clipped.exr"
    write_exr(path, {"R": clipped[..., 0], "G": clipped[..., 1], "B": clipped[..., 2],
                     "saturated": sat.astype(np.float32)},
              {"radiance:view": model.radiance_view()})
    img = read_image(path)
    assert img.view == model.radiance_view() and "saturated" in img.channels
    site, when = Site(47.6, -122.3), parse_time("2026-03-21T15:00-08:00")
    low = import_fisheye(img, ImportOptions(calibration=CalibrationRequest(lux=1000.0),
                                            site=site, when=when, texture_width=64))
    assert low.report["clipped_sun"]["found_by"] == "merge mask"
    assert any("negative sun" in w for w in low.warnings)
    assert not any(l.name.startswith("sun (clipped") for l in low.lighting.suns)
    high = import_fisheye(img, ImportOptions(calibration=CalibrationRequest(lux=400000.0),
                                             site=site, when=when, texture_width=64))
    assert any("implausible" in w for w in high.warnings)


@pytest.mark.slow
@pytest.mark.long
def test_real_sunny_sky_clipped_sun_found(shared_data):
    """A real all-sky picture with the sun clipped (Raspberry Pi HQ camera, shortest exposure of
    the soleado2 bracket, ../shared/data), geometry from its OpenCV lens calibration: the
    saturated plateau found is made of pixels the camera wrote as 255 in all channels (the
    clipping ground truth), the import warns about the clipped sun, and texture plus lamps keep
    the picture's illuminance within 0.1 %."""
    from PIL import Image

    folder = shared_data / "brackets" / "rpi_fisheye_sky"
    jpeg = folder / "soleado2" / "img_exp50_ev0.0.jpg"
    lens = folder / "lens_calibration" / "KB_opencv_180.txt"
    if not jpeg.is_file() or not lens.is_file():
        pytest.skip("rpi_fisheye_sky data not found")
    raw = np.asarray(Image.open(jpeg))
    srgb = raw.astype(np.float64) / 255
    linear = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4) * 100
    res = import_fisheye(HdrImage(rgb=linear.astype(np.float32)),
                         ImportOptions(lens=LensGeometry(lens_calibration=str(lens)),
                                       texture_width=128))
    assert res.model.projection.name == "polynomial"
    assert res.report["clipped_sun"]["found_by"] == "saturated plateau"
    assert any("clipped sun" in w for w in res.warnings)
    from skylight_addon.core.ibl.sun import saturated_plateau

    omega, _ = res.model.geometry()
    plateau = saturated_plateau(linear @ np.array([0.2126, 0.7152, 0.0722]), omega)
    assert np.all(raw[plateau] == 255)
    assert abs(res.report["energy_balance"]) < 1e-3


def test_import_hdr_command_refuses_bad_input(tmp_path, capsys):
    """skylight import-hdr on an all-black picture or a missing file: exit status 2, one line
    naming the check, nothing written."""
    from skylight_addon.cli import main

    black = tmp_path / "black.hdr"
    write_hdr(black, np.zeros((32, 32, 3)))
    out = tmp_path / "out"
    out.mkdir()
    assert main(["import-hdr", str(black), "--out", str(out)]) == 2
    assert "pixel check" in capsys.readouterr().err
    assert main(["import-hdr", str(tmp_path / "none.hdr"), "--out", str(out)]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert list(out.iterdir()) == []
