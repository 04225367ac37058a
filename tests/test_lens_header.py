"""The lens geometry read once: merge writes it into the picture, every later step reads it.

Compared with: Radiance's getinfo (the header as Radiance reads it) and evalglare -V (the
vertical illuminance Radiance's glare tool computes from the picture's VIEW=), on pictures merged
from synthetic frames of a gensky sky; the analytic illuminance of a uniform field (pi L);
Radiance's pfilt resizing a picture (its header kept).
"""

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from skylight_addon.cli import main as cli_main
from skylight_addon.core.fisheye import (FisheyeModel, Projection, geometry_header, oriented,
                                         picture_model)
from skylight_addon.core.imageio import read_image, write_hdr
from tests.glare_peer import evalglare_binary, run_evalglare

WIDTH, HEIGHT, RADIUS = 240, 160, 76.0   # a full-frame camera's circle inside a wider frame
CENTRE = (121.5, 79.0)


def _radiance_bin(name):
    pyradiance = pytest.importorskip("pyradiance")
    return str(Path(pyradiance.__file__).parent / "bin" / name)


def _frames(folder, model, scene_rgb, times):
    """8-bit JPEG frames (EXIF t, f/8, ISO 100) of ``scene_rgb`` through a gamma-2.2 camera
    normalised so that 1.0 is white at t = 1 s."""
    import OpenImageIO as oiio

    folder.mkdir()
    for k, t in enumerate(times):
        x = np.clip(scene_rgb * t, 0.0, 1.0)
        codes = np.round(255 * x ** (1 / 2.2)).astype(np.uint8)
        spec = oiio.ImageSpec(model.width, model.height, 3, "uint8")
        spec.attribute("ExposureTime", float(t))
        spec.attribute("FNumber", 8.0)
        spec.attribute("Exif:PhotographicSensitivity", 100)
        spec.attribute("Compression", "jpeg:100")
        out = oiio.ImageOutput.create(str(folder / f"f{k}.jpg"))
        out.open(str(folder / f"f{k}.jpg"), spec)
        out.write_image(codes)
        out.close()
    return sorted(folder.iterdir())


def _sky_frames(tmp_path, projection, fov):
    """Frames of a smooth sky (brighter toward the zenith) seen by ``projection``/``fov`` in a
    wide frame, looking up; the .rsp of the camera."""
    model = FisheyeModel(WIDTH, HEIGHT, Projection(projection, fov), cx=CENTRE[0], cy=CENTRE[1],
                         rx=RADIUS, ry=RADIUS)
    d, inside = model.pixel_directions()
    scene = np.where(inside, 0.3 + 0.7 * np.clip(d[..., 2], 0, 1), 0.0)[..., None] * [1.0, 1.0, 1.1]
    paths = _frames(tmp_path / "frames", model, scene, [1 / 30, 1 / 9, 0.3, 1.0, 3.0])
    rsp = tmp_path / "gamma.rsp"
    rsp.write_text("2 1.0 0.0 0.0\n" * 3)  # a stand-in: the merge's response need not be exact
    return paths, rsp


def _merge(paths, rsp, out, *options):
    return cli_main(["merge", *map(str, paths), "--profile", str(rsp), "--out", str(out),
                     *map(str, options)])


def test_equisolid_lens_goes_into_fisheye_line_that_import_reads(tmp_path, capsys):
    """merge --projection equisolid --fov 186 --centre --radius writes skylight's FISHEYE= line
    (no Radiance view type for it) with the circle and the picture size; Radiance's getinfo
    prints it; import-hdr given no lens option reads the same geometry from the file and
    assumes nothing."""
    paths, rsp = _sky_frames(tmp_path, "equisolid", 186.0)
    out = tmp_path / "sky.hdr"
    status = _merge(paths, rsp, out, "--projection", "equisolid", "--fov", "186", "--centre",
                    f"{CENTRE[0]},{CENTRE[1]}", "--radius", RADIUS)
    assert status == 0, capsys.readouterr().err
    info = subprocess.run([_radiance_bin("getinfo"), str(out)], capture_output=True, text=True,
                          check=True).stdout
    line = next(ln.strip() for ln in info.splitlines() if ln.strip().startswith("FISHEYE="))
    assert "projection=equisolid" in line and "fov=186" in line
    assert f"centre={CENTRE[0]:g},{CENTRE[1]:g}" in line and f"size={WIDTH}x{HEIGHT}" in line
    assert "VIEW=" not in info
    capsys.readouterr()
    assert cli_main(["import-hdr", str(out), "--out", str(tmp_path / "imported")]) == 0
    printed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert printed["geometry_from"] == "FISHEYE= header" and printed["geometry_assumed"] == []
    geometry = json.loads((tmp_path / "imported" / "import.json").read_text())["geometry"]
    assert geometry["projection"] == "equisolid" and geometry["fov_deg"] == pytest.approx(186)
    assert geometry["centre_px"] == pytest.approx(list(CENTRE))
    assert geometry["radius_px"] == pytest.approx([RADIUS, RADIUS])


@pytest.mark.skipif(evalglare_binary() is None, reason="pyradiance's evalglare is not installed")
def test_equidistant_lens_gives_a_view_radiance_reads(tmp_path, capsys):
    """merge --projection equidistant on a circle narrower than the frame writes VIEW= -vta
    enclosing the whole picture (-vh over 180 degrees) beside the FISHEYE= line: evalglare -V
    reads the picture by that VIEW= and its vertical illuminance equals skylight illuminance
    on the same file (read by its FISHEYE= line) within 0.1 %."""
    paths, rsp = _sky_frames(tmp_path, "equidistant", 180.0)
    out = tmp_path / "sky.hdr"
    status = _merge(paths, rsp, out, "--projection", "equidistant", "--fov", "180", "--centre",
                    f"{CENTRE[0]},{CENTRE[1]}", "--radius", RADIUS, "--view", "up")
    assert status == 0, capsys.readouterr().err
    picture = read_image(out)
    assert picture.view.startswith("-vta") and any(h.startswith("FISHEYE=") for h in picture.header)
    vh = float(picture.view.split("-vh ")[1].split()[0])
    assert vh == pytest.approx(180.0 * WIDTH / (2 * RADIUS), rel=1e-5)
    summary, _ = run_evalglare(out)
    capsys.readouterr()
    assert cli_main(["illuminance", str(out)]) == 0
    record = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert record["geometry_from"] == "FISHEYE= header"
    assert record["illuminance_lux"] == pytest.approx(summary["E_v"], rel=1e-3)


def test_assumed_lens_is_said_and_recorded(tmp_path, capsys):
    """A merge calibrated to a lux reading without lens options: one line on stderr says what
    the geometry assumes (equidistant, 180 degrees, the detected circle), the record lists it,
    and the header carries that geometry. import-hdr of a picture with no header and no
    --projection says the same in one line and records it in import.json."""
    paths, rsp = _sky_frames(tmp_path, "equidistant", 180.0)
    out = tmp_path / "sky.hdr"
    assert _merge(paths, rsp, out, "--calibrate-lux", "10000") == 0
    err = capsys.readouterr().err
    notes = [ln for ln in err.splitlines() if "lens geometry assumed" in ln]
    assert len(notes) == 1 and "equidistant" in notes[0] and "detected" in notes[0]
    record = json.loads((tmp_path / "sky.merge.json").read_text())
    assert len(record["fisheye"]["assumed"]) == 3
    assert read_image(out).view.startswith("-vta")
    bare = tmp_path / "bare.hdr"
    write_hdr(bare, read_image(out).rgb)
    assert cli_main(["import-hdr", str(bare), "--out", str(tmp_path / "imported")]) == 0
    err = capsys.readouterr().err
    notes = [ln for ln in err.splitlines() if "lens geometry assumed" in ln]
    assert len(notes) == 1 and "equidistant" in notes[0] and "180" in notes[0]
    geometry = json.loads((tmp_path / "imported" / "import.json").read_text())["geometry"]
    assert any("equidistant" in a for a in geometry["assumed"])


def test_fisheye_line_follows_a_resized_picture(tmp_path):
    """Radiance's pfilt halves a picture and keeps its header lines: the FISHEYE= line's circle
    (written for the full size, size=WxH) is read at half the centre and radius."""
    model = oriented(FisheyeModel(WIDTH, HEIGHT, Projection("equisolid", 186.0), cx=CENTRE[0],
                                  cy=CENTRE[1], rx=RADIUS, ry=RADIUS), "up")
    view, lines = geometry_header(model)
    assert view is None
    path = tmp_path / "full.hdr"
    write_hdr(path, np.full((HEIGHT, WIDTH, 3), 0.5, np.float32), lines)
    half = tmp_path / "half.hdr"
    with open(half, "wb") as handle:
        subprocess.run([_radiance_bin("pfilt"), "-1", "-x", "/2", "-y", "/2", str(path)],
                       stdout=handle, check=True)
    img = read_image(half)
    assert img.rgb.shape[:2] == (HEIGHT // 2, WIDTH // 2)
    read = picture_model(img)
    assert (read.cx, read.cy) == pytest.approx((CENTRE[0] / 2, CENTRE[1] / 2))
    assert read.rx == pytest.approx(RADIUS / 2)


def test_illuminance_of_a_uniform_field_is_pi_l(tmp_path, capsys):
    """skylight illuminance of a uniform 180-degree field of luminance L (an angular fisheye
    with VIEW=) along its axis gives pi L (analytic) to 1e-6; --direction at 90 degrees to the
    axis gives pi L / 2 from the half of the field in front (analytic, 1e-3)."""
    model = oriented(FisheyeModel(200, 200, Projection("equidistant", 180.0)), "up")
    path = tmp_path / "uniform.hdr"
    lum = 1000.0
    write_hdr(path, np.full((200, 200, 3), lum / 179.0, np.float32), view=model.radiance_view())
    assert cli_main(["illuminance", str(path)]) == 0
    record = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    value = lum * (1 + 2.0 ** -9)  # RGBE stores 1000/179 in its truncation bin's centre
    stored = read_image(path).rgb[100, 100, 1] * 179.0
    assert record["illuminance_lux"] == pytest.approx(math.pi * stored, rel=1e-6)
    assert stored == pytest.approx(value, rel=5e-3)
    assert cli_main(["illuminance", str(path), "--direction", "east"]) == 0
    out = capsys.readouterr()
    side = json.loads(out.out.strip().splitlines()[-1])
    assert side["illuminance_lux"] == pytest.approx(math.pi * stored / 2, rel=1e-3)
    assert "covers 50.0 %" in out.err


def test_output_folders_are_made_when_their_parent_exists(tmp_path, capsys):
    """import-hdr --out NEW (parent exists) and merge --out NEW/x.hdr make the folder; a folder
    whose parent is missing is refused in one line, before any work, and nothing is made."""
    model = oriented(FisheyeModel(64, 64, Projection("equidistant", 180.0)), "up")
    path = tmp_path / "sky.hdr"
    d, inside = model.pixel_directions()
    write_hdr(path, np.where(inside, 1.0 + d[..., 2], 0.0)[..., None] * np.ones(3),
              view=model.radiance_view())
    assert cli_main(["import-hdr", str(path), "--out", str(tmp_path / "new")]) == 0
    assert (tmp_path / "new" / "import.json").is_file()
    capsys.readouterr()
    assert cli_main(["import-hdr", str(path), "--out", str(tmp_path / "no" / "such")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "does not exist" in err and not (tmp_path / "no").exists()
    paths, rsp = _sky_frames(tmp_path, "equidistant", 180.0)
    assert _merge(paths, rsp, tmp_path / "merged" / "sky.hdr") == 0
    assert (tmp_path / "merged" / "sky.merge.json").is_file()
