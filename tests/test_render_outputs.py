"""A render's outputs written from plain arrays (core.outputs.render), without Blender.

Compared with: an independent count of the pixel centres inside the image circle, numpy's own
statistics of the given arrays, Radiance's getinfo for the .hdr header, the CSV read back with
numpy, and what the file system holds after a refused move.
"""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from skylight_addon.core.atomic import move_into_place
from skylight_addon.core.constants import K_LM_PER_W
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.fisheye import picture_model
from skylight_addon.core.imageio import read_hdr
from skylight_addon.core.outputs.render import (CameraImage, SensorReadings, SensorSet,
                                                output_names, write_render_outputs)
from skylight_addon.core.provenance import Provenance

pyradiance = pytest.importorskip("pyradiance")
RAD = Path(pyradiance.__file__).parent

FISHEYE_VIEW = {"projection": "fisheye-equisolid", "position_m": [1.0, 2.0, 1.2],
                "direction": [1.0, 0.0, 0.0], "up": [0.0, 0.0, 1.0],
                "hfov_deg": 180.0, "vfov_deg": 180.0}


def _record():
    return Provenance(command="test", sky="cie:12", site="47.6,-122.3,0",
                      time="2026-03-21T15:00:00-08:00", settings={"render": {"samples": 4}})


def test_fisheye_image_outputs(tmp_path):
    """A uniform 32 x 32 equisolid render of L/K = 2: luminance.hdr holds it inside the circle
    (the pixels whose centres lie within it, counted here) and 0 outside, with a FISHEYE= line
    that picture_model reads back as the camera's axis, getinfo shows the record; the
    summary's luminance statistics are K * 2 over exactly those pixels."""
    size = 32
    rgb = np.full((size, size, 3), 2.0, np.float32)
    summary = write_render_outputs(tmp_path, _record(), CameraImage(rgb, FISHEYE_VIEW))
    yy, xx = np.mgrid[0:size, 0:size] + 0.5
    inside = np.hypot(xx - size / 2, yy - size / 2) <= size / 2
    picture = read_hdr(tmp_path / "luminance.hdr")
    assert np.all(picture.rgb[~inside] == 0)
    np.testing.assert_allclose(picture.rgb[inside], 2.0, rtol=1 / 128)
    model = picture_model(picture)
    assert model.projection.name == "equisolid"
    np.testing.assert_allclose(model.axis, [1.0, 0.0, 0.0], atol=1e-9)
    env = dict(os.environ, RAYPATH=str(RAD / "lib"))
    header = subprocess.run([str(RAD / "bin" / "getinfo"), str(tmp_path / "luminance.hdr")],
                            capture_output=True, text=True, check=True, env=env).stdout
    assert "SKYLIGHT_SKY= cie:12" in header and "SKYLIGHT_PROJECTION= fisheye-equisolid" in header
    assert summary["luminance"]["pixels"] == int(inside.sum())
    assert summary["luminance"]["mean_cd_m2"] == pytest.approx(2.0 * K_LM_PER_W)
    stored = json.loads((tmp_path / "summary.json").read_text())
    assert stored["luminance"] == summary["luminance"] and stored["sky"] == "cie:12"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(output_names(True, False))


def test_sensor_outputs(tmp_path):
    """Two sensor sets, a vertical one first and a workplane facing up: illuminance.csv holds
    every sensor and its standard error in order (read back with numpy), and the headline
    figures are the workplane's (numpy's mean and min / mean of its readings, the median and
    largest of numpy's stderr / lux), each set's under ``grids``, every sensor's under ``all``;
    the relative errors are drawn too."""
    wall = SensorSet("wall", np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 1.0]]),
                     np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]), np.array([50.0, 70.0]),
                     np.array([2.5, 0.7]))
    floor = SensorSet("workplane", np.array([[1.0, 1.0, 0.8], [2.0, 1.0, 0.8], [3.0, 1.0, 0.8]]),
                      np.tile([0.0, 0.0, 1.0], (3, 1)), np.array([300.0, 500.0, 400.0]),
                      np.array([3.0, 10.0, 6.0]))
    summary = write_render_outputs(tmp_path, _record(), sensors=SensorReadings([wall, floor], 1.5))
    rows = np.genfromtxt(tmp_path / "illuminance.csv", delimiter=",", skip_header=1)
    np.testing.assert_allclose(rows[:, 6], [50.0, 70.0, 300.0, 500.0, 400.0])
    np.testing.assert_allclose(rows[:, 7], [2.5, 0.7, 3.0, 10.0, 6.0])
    np.testing.assert_allclose(rows[:, :3], np.vstack([wall.points, floor.points]))
    lux = summary["illuminance"]
    assert lux["grid"] == "workplane" and lux["mean_lux"] == pytest.approx(400.0)
    assert lux["uniformity_min_mean"] == pytest.approx(300.0 / 400.0)
    assert lux["median_relative_error"] == pytest.approx(np.median([0.01, 0.02, 0.015]))
    assert lux["max_relative_error"] == pytest.approx(0.02)
    assert lux["all"]["max_relative_error"] == pytest.approx(0.05)
    assert lux["all"]["median_relative_error"] == pytest.approx(0.015)
    assert list(lux["grids"]) == ["wall", "workplane"]
    wall_figures = lux["grids"]["wall"]
    assert wall_figures["mean_lux"] == pytest.approx(60.0) and lux["seconds"] == 1.5
    assert wall_figures["min_lux"] == 50.0 and wall_figures["max_lux"] == 70.0
    assert wall_figures["uniformity_min_mean"] == pytest.approx(50.0 / 60.0)
    assert wall_figures["max_relative_error"] == pytest.approx(0.05)
    assert lux["grids"]["workplane"]["mean_lux"] == pytest.approx(400.0)
    assert (tmp_path / "illuminance.png").is_file() and not (tmp_path / "luminance.hdr").exists()
    assert (tmp_path / "illuminance_error.png").is_file()


def test_a_file_that_appeared_is_not_replaced(tmp_path):
    """Moving the outputs into a folder where one of them appeared meanwhile: nothing is moved,
    the user's file keeps its bytes, every output stays in the staging folder; with overwrite
    they all move."""
    staging, out = tmp_path / "staging", tmp_path / "out"
    staging.mkdir()
    out.mkdir()
    for name in ("summary.json", "illuminance.csv"):
        (staging / name).write_text(name)
    (out / "illuminance.csv").write_text("the user's")
    with pytest.raises(SkylightError, match="illuminance.csv appeared"):
        move_into_place(staging, out, ["illuminance.csv", "summary.json"])
    assert (out / "illuminance.csv").read_text() == "the user's"
    assert sorted(p.name for p in out.iterdir()) == ["illuminance.csv"]
    assert sorted(p.name for p in staging.iterdir()) == ["illuminance.csv", "summary.json"]
    moved = move_into_place(staging, out, ["illuminance.csv", "summary.json"], overwrite=True)
    assert sorted(Path(p).name for p in moved) == ["illuminance.csv", "summary.json"]
    assert (out / "illuminance.csv").read_text() == "illuminance.csv"
    assert not list(staging.iterdir())
