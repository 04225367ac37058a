"""Output writers and sensor layouts without Blender: false colour bands against log10
arithmetic, heat maps, the sensor table round trip, grids over polygons against counted lattice
points, and the office polygons against the spec's areas."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from skylight_addon.core.errors import SkylightError
from skylight_addon.core.office_model import office_polygons, workplane_points
from skylight_addon.core.pictures.draw import Scale, auto_range, scale_colours
from skylight_addon.core.pictures.falsecolor import falsecolor_image, write_falsecolor
from skylight_addon.core.pictures.heatmap import write_heatmap
from skylight_addon.core.outputs.sensor_table import write_illuminance_csv
from skylight_addon.core.pictures.statistics import illuminance_statistics, luminance_statistics
from skylight_addon.core.provenance import Provenance
from skylight_addon.core.sensor_points import grid_in_polygon, read_sensor_points

SPEC = json.loads((Path(__file__).resolve().parent.parent / "scripts" / "office_spec.json").read_text())


def test_falsecolor_bands_follow_log10():
    """10, 100, 1000 cd/m2 on a 1..10^4 log scale of 8 steps fall in bands floor(2 log10 L):
    2, 4 and 6 (arithmetic), and NaN pixels are black."""
    lum = np.array([[10.0, 100.0, 1000.0, np.nan]]).repeat(4, axis=0).repeat(4, axis=1)
    picture = np.asarray(falsecolor_image(lum, log=True, value_range=(1.0, 1e4), steps=8))
    zoom = -(-360 // 4)  # small pictures are enlarged to at least 360 px high
    for column, band in enumerate((2, 4, 6)):
        pixel = picture[zoom, (4 * column + 1) * zoom]
        np.testing.assert_array_equal(pixel, scale_colours(np.array(band / 7)))
    np.testing.assert_array_equal(picture[zoom, 13 * zoom], [0, 0, 0])


def test_falsecolor_linear_and_auto_range(tmp_path):
    """A linear scale maps 0..100 evenly; the automatic range covers the data's bulk; the PNG is
    written atomically (and not over an existing file)."""
    scale = Scale(0.0, 100.0, log=False)
    assert scale.position(25.0) == pytest.approx(0.25)
    low, high = auto_range(np.geomspace(3.0, 3000.0, 1000))
    assert low <= 3.2 and high >= 2900
    path = tmp_path / "falsecolor.png"
    write_falsecolor(path, np.full((20, 30), 50.0), log=False)
    assert Image.open(path).size[0] > 30
    with pytest.raises(SkylightError):
        write_falsecolor(path, np.full((20, 30), 50.0))


@pytest.mark.parametrize("axis", [0, 1])
def test_heatmap_cells_are_coloured_by_value_in_plan_view(tmp_path, axis):
    """Illuminance growing eastward (axis 0) or northward (axis 1) over the 8 x 8 workplane, on a
    linear 150 .. 500 lx scale: each of the 8 values colours at least half of its 8 cells' area
    with the scale's colour for its position, and those colours lie left to right (east) or
    bottom to top (north) in the order of the values: plan view seen from above."""
    points, _ = workplane_points(SPEC)
    coordinate = points[:, axis]
    steps = np.unique(coordinate)
    lux = 150.0 + 350.0 * (coordinate - steps[0]) / (steps[-1] - steps[0])
    path = write_heatmap(tmp_path / "illuminance.png", points, lux, log=False,
                         value_range=(150, 500))
    picture = np.asarray(Image.open(path).convert("RGB"))
    assert picture.shape[0] > 400 and picture.shape[1] > 600
    rows, cols = np.mgrid[0:picture.shape[0], 0:picture.shape[1]]
    centres = []
    for k in range(len(steps)):
        colour = scale_colours(np.array(k / (len(steps) - 1)))
        match = np.all(picture == colour, axis=-1)
        # 8 cells of (pitch x 640 px / 4 m)^2 each, less the printed value.
        assert match.sum() > 0.5 * 8 * (0.5 * 640 / 4.0) ** 2, k
        centres.append((cols[match].mean(), -rows[match].mean())[axis])
    assert np.all(np.diff(centres) > 0), centres


def test_sensor_table_round_trip(tmp_path):
    """illuminance.csv's first six columns read back as sensor points (x,y,z,nx,ny,nz); numpy
    reads the lux and lux_stderr columns back (4 significant digits for the error), an unknown
    error (an empty cell, never "nan") as NaN."""
    points, normals = workplane_points(SPEC)
    lux = np.arange(len(points), dtype=float)
    stderr = 0.01 * lux + 0.123456
    stderr[3] = np.nan
    path = write_illuminance_csv(tmp_path / "illuminance.csv", points, normals, lux,
                                 stderr_lux=stderr)
    back_points, back_normals = read_sensor_points(path)
    np.testing.assert_allclose(back_points, points)
    np.testing.assert_allclose(back_normals, normals)
    assert path.read_text().splitlines()[0] == "x,y,z,nx,ny,nz,lux,lux_stderr"
    rows = np.genfromtxt(path, delimiter=",", skip_header=1)
    assert "nan" not in path.read_text().lower()
    np.testing.assert_allclose(rows[:, 6], lux)
    np.testing.assert_allclose(rows[:, 7], stderr, rtol=5e-4)
    assert np.isnan(rows[3, 7])


def test_bad_sensor_files(tmp_path):
    """Short rows, text, zero normals and non-finite numbers (which Python's float() reads
    from "nan" and "inf") are SkylightErrors naming the line."""
    for text, match in (("1,2,3\n", "expected 6"), ("a,b,c,d,e,f\n1,2,3,0,0,1\n", ":1:"),
                        ("0,0,0,0,0,0\n", "zero normal"), ("0,0,0,0,0,1\n1,nan,0,0,0,1\n", ":2:"),
                        ("0,0,0,0,inf,1\n", "finite")):
        path = tmp_path / "points.csv"
        path.write_text(text)
        with pytest.raises(SkylightError, match=match):
            read_sensor_points(path)


def test_grid_in_polygon_counts_lattice_points():
    """A 4.5 x 4.4 m floor at 0.5 m: 9 x 8 points, centred, at the height; an L-shaped floor keeps
    only the points inside it (counted by hand: 3 x 3 square minus its 2 x 2 corner = 5)."""
    floor = [(0, 0, 0), (4.5, 0, 0), (4.5, 4.4, 0), (0, 4.4, 0)]
    pts = grid_in_polygon(floor, (0, 0, 1), 0.5, 0.8)
    assert len(pts) == 72
    np.testing.assert_allclose(pts[:, 2], 0.8)
    assert pts[:, 0].min() == pytest.approx(0.25) and pts[:, 1].min() == pytest.approx(0.45)
    ell = [(0, 0, 0), (3, 0, 0), (3, 1, 0), (1, 1, 0), (1, 3, 0), (0, 3, 0)]
    assert len(grid_in_polygon(ell, (0, 0, 1), 1.0, 0.0)) == 5
    wall = [(0, 0, 0), (0, 2, 0), (0, 2, 2), (0, 0, 2)]
    vertical = grid_in_polygon(wall, (1, 0, 0), 1.0, 0.1)
    np.testing.assert_allclose(vertical[:, 0], 0.1)


def test_statistics():
    """Descriptive statistics against hand values; uniformity is min / mean."""
    stats = luminance_statistics(np.array([[1.0, 2.0], [3.0, np.nan]]))
    assert (stats["min_cd_m2"], stats["max_cd_m2"], stats["median_cd_m2"]) == (1.0, 3.0, 2.0)
    assert stats["std_cd_m2"] == pytest.approx(math.sqrt(2 / 3))
    ill = illuminance_statistics([100.0, 300.0])
    assert ill["uniformity_min_mean"] == pytest.approx(0.5)


def test_office_polygons_match_spec():
    """Areas from the spec: the west wall is its rectangle minus the window; the reveal spans the
    wall thickness; every interior surface faces into the room."""
    polys = office_polygons(SPEC)
    room, window = SPEC["room"], SPEC["window"]
    height = room["z"][1] - room["z"][0]
    depth = room["y"][1] - room["y"][0]
    win_w, win_h = window["y"][1] - window["y"][0], window["z"][1] - window["z"][0]

    def area(p):
        v = p.vertices
        return 0.5 * np.linalg.norm(sum(np.cross(v[i], v[(i + 1) % len(v)]) for i in range(len(v))))

    west = sum(area(p) for p in polys if p.group == "west_wall")
    assert west == pytest.approx(depth * height - win_w * win_h)
    reveal = sum(area(p) for p in polys if p.group == "reveal")
    assert reveal == pytest.approx(2 * (win_w + win_h) * room["wall_thickness"])
    centre = np.array([np.mean(room["x"]), np.mean(room["y"]), np.mean(room["z"])])
    for p in polys:
        if p.group in ("floor", "ceiling", "west_wall", "other_walls"):
            assert np.dot(centre - p.vertices.mean(axis=0), p.normal) > 0, p.group


def test_falsecolor_linear_range_given_and_recorded(tmp_path):
    """A linear scale over a given 0..800 cd/m2 in 8 steps puts 450 cd/m2 in band floor(450 / 100)
    = 4 (arithmetic); the PNG's text chunks (read back with Pillow) record the scale, the range,
    K and the caller's metadata."""
    from skylight_addon.core.constants import K_LM_PER_W, SKYLIGHT_VERSION

    path = tmp_path / "falsecolor.png"
    write_falsecolor(path, np.full((8, 8), 450.0), log=False, value_range=(0.0, 800.0),
                     provenance=Provenance(sky="cie:12", time="2026-03-21T15:00:00-08:00",
                                           settings={"render": {"samples": 4}}))
    image = Image.open(path)
    pixel = np.asarray(image.convert("RGB"))[4, 4]
    np.testing.assert_array_equal(pixel, scale_colours(np.array(4 / 7)))
    assert image.text["Software"] == f"skylight {SKYLIGHT_VERSION}"
    record = json.loads(image.text["skylight"])
    assert record["falsecolor"] == {"scale": "linear", "range_cd_m2": [0.0, 800.0], "steps": 8}
    assert record["sky"] == "cie:12" and record["render"] == {"samples": 4}
    assert record["K_lm_per_W"] == K_LM_PER_W and record["skylight_version"] == SKYLIGHT_VERSION


@pytest.mark.parametrize("low, high, log, words", [
    (0.0, 100.0, True, "MIN > 0"),
    (500.0, 20.0, False, "MIN < MAX"),
    (1.0, float("nan"), True, "MIN < MAX"),
])
def test_bad_colour_scale_ranges_say_what_to_do(low, high, log, words):
    """Ranges a user can give that no scale can show are SkylightErrors saying what to give."""
    with pytest.raises(SkylightError, match=words):
        falsecolor_image(np.ones((4, 4)), log=log, value_range=(low, high))


def test_heatmap_png_records_metadata(tmp_path):
    """illuminance.png's text chunks (read back with Pillow) hold the caller's record."""
    points, _ = workplane_points(SPEC)
    path = write_heatmap(tmp_path / "illuminance.png", points, np.full(len(points), 300.0),
                         provenance=Provenance(sky="cie:overcast", site="47.6,-122.3,0"))
    record = json.loads(Image.open(path).text["skylight"])
    assert record["sky"] == "cie:overcast" and record["site"] == "47.6,-122.3,0"
    assert record["K_lm_per_W"] == 179.0
