"""The sun-path overlay's geometry (blender/overlay.py on core/sun_path.py).

References: the Sun lamp that Generate sky places (the drawn sun must point where the rendered
sun shines from, to 0.01 degree, with and without a north offset), pvlib's NREL SPA for the
path's hour marks, the compass's definition of the north offset (docs/conventions.md: north along world -X
at 90 degrees), and an imported image sky's sources.json (the markers' shares).
"""

import datetime as dt
import math
import sys

import numpy as np
import pytest

pytestmark = pytest.mark.blender
bpy = pytest.importorskip("bpy")


@pytest.fixture
def overlay(blank_blender):
    from skylight_addon.blender import _modules, register_modules, unregister_modules

    modules = _modules()
    register_modules(modules)
    yield sys.modules["skylight_addon.blender.overlay"]
    unregister_modules(modules)


def _sun_lamp_direction(scene):
    from mathutils import Vector

    (sun,) = [o for c in scene.collection.children for o in c.objects if o.type == "LIGHT"]
    return np.array(sun.matrix_world.to_3x3() @ Vector((0.0, 0.0, 1.0)))


@pytest.mark.parametrize("north_deg", [0.0, 30.0, -115.0])
def test_drawn_sun_is_the_sun_lamp(overlay, north_deg):
    """After Generate sky (CIE 12, Seattle, 2026-03-21 15:00 UTC-8), the overlay's sun and the
    Sun lamp point the same way within 0.01 degree, whatever the north offset."""
    from skylight_addon.core.sun_path import angle_between_deg

    scene = bpy.context.scene
    scene.skylight_site.north_offset = math.radians(north_deg)
    assert bpy.ops.skylight.generate_sky() == {"FINISHED"}
    geometry = overlay.overlay_geometry(scene)
    assert angle_between_deg(geometry.path.sun, _sun_lamp_direction(scene)) < 0.01


def test_hour_marks_follow_pvlib_and_move_with_the_settings(overlay):
    """Each hour mark's altitude and azimuth (from true north) equal pvlib's SPA at that local
    hour within 0.01 degree; changing the day moves the path (cache invalidated)."""
    pvlib = pytest.importorskip("pvlib")
    import pandas as pd

    from skylight_addon.core.sun_path import direction_angles

    scene = bpy.context.scene
    settings = scene.skylight_site
    settings.north_offset = math.radians(40.0)
    geometry = overlay.overlay_geometry(scene)
    tz = dt.timezone(dt.timedelta(hours=settings.utc_offset_hours))
    hours = [h.hour for h in geometry.path.hours]
    assert hours == list(range(hours[0], hours[-1] + 1)) and 6 <= len(hours) <= 14
    times = pd.DatetimeIndex([dt.datetime(2026, 3, 21, h, tzinfo=tz) for h in hours])
    spa = pvlib.solarposition.spa_python(times, math.degrees(settings.latitude),
                                         math.degrees(settings.longitude))
    for mark, (_, row) in zip(geometry.path.hours, spa.iterrows()):
        altitude, azimuth = direction_angles(mark.direction, 40.0)
        assert altitude == pytest.approx(row["apparent_elevation"], abs=0.01)
        assert azimuth == pytest.approx(row["azimuth"], abs=0.01)
    settings.month = 6
    assert len(overlay.overlay_geometry(scene).path.hours) > len(hours)  # longer June day


def test_compass_north_follows_the_north_offset(overlay):
    """North offset 90 degrees puts true north along world -X (docs/conventions.md)."""
    scene = bpy.context.scene
    scene.skylight_site.north_offset = math.radians(90.0)
    north = overlay.overlay_geometry(scene).path.compass["N"]
    np.testing.assert_allclose(north, (-1.0, 0.0, 0.0), atol=1e-6)  # a float32 angle


def test_image_sky_sources_are_marked_by_their_share(overlay, tmp_path):
    """An imported fisheye's sources become markers whose shares equal sources.json's share of
    the picture's horizontal illuminance, and which point where the lamps point."""
    import json
    import subprocess
    from pathlib import Path

    repo = Path(__file__).resolve().parent.parent
    fisheye = tmp_path / "sky.hdr"
    made = subprocess.run([sys.executable, str(repo / "scripts" / "skylight.py"), "sky", "--sky",
                           "gensky:+s", "--site", "47.6,-122.3", "--time",
                           "2026-03-21T15:00-08:00", "--format", "fisheye", "--width", "256",
                           "--out", str(fisheye)], capture_output=True, text=True)
    assert made.returncode == 0, made.stderr
    out = tmp_path / "import"
    out.mkdir()
    ran = subprocess.run([sys.executable, str(repo / "scripts" / "skylight.py"), "import-hdr",
                          str(fisheye), "--out", str(out)], capture_output=True, text=True)
    assert ran.returncode == 0, ran.stderr
    sources = json.loads((out / "sources.json").read_text())["sources"]
    scene = bpy.context.scene
    assert bpy.ops.skylight.import_fisheye_hdr(filepath=str(fisheye)) == {"FINISHED"}
    markers = overlay.overlay_geometry(scene).markers
    assert len(markers) == len(sources) >= 1
    for marker, source in zip(sorted(markers, key=lambda m: -m.share),
                              sorted(sources, key=lambda s: -s["share_of_image_illuminance"])):
        assert marker.share == pytest.approx(source["share_of_image_illuminance"], rel=1e-4)
        zenith = math.degrees(math.acos(marker.direction[2]))
        assert zenith == pytest.approx(source["zenith_deg"], abs=0.01)


def test_labels_never_overlap_and_keep_the_first_ones(overlay):
    """The hour labels of a day whose path crowds them (every hour 5 px apart, 20 px wide
    labels), with the compass's N among them: no two placed labels' boxes intersect (checked box
    by box, the reference is plain rectangle geometry), N is always placed, none covers the
    sun's marker, and labels far apart all keep their places at their anchors' upper right."""
    place = sys.modules["skylight_addon.blender.overlay"].place_labels
    crowded = [(f"{h}", 100.0 + 5.0 * h, 200.0 + 1.0 * h, 1) for h in range(6, 19)]
    placed = place(crowded + [("N", 150.0, 220.0, 3)], lambda text: 20.0, 13.0)
    boxes = [(x, y, x + 20.0, y + 13.0) for _, x, y in placed]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            assert not (a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]), (a, b)
    assert "N" in [text for text, _, _ in placed]
    assert 0 < len(placed) < len(crowded) + 1
    marker = (140.0, 190.0, 170.0, 230.0)  # the sun's marker among them
    placed = place(crowded, lambda text: 20.0, 13.0, obstacles=[marker])
    assert all(not (x < marker[2] and marker[0] < x + 20.0 and y < marker[3]
                    and marker[1] < y + 13.0) for _, x, y in placed)
    apart = [(f"{h}", 100.0 * h, 50.0, 1) for h in range(5)]
    assert place(apart, lambda text: 20.0, 13.0) == [(f"{h}", 100.0 * h + 6.0, 56.0)
                                                     for h in range(5)]
