"""The extracted lamps' angular diameter (core/ibl/sources.py, the moment rule) against the
known diameter of the disk drawn into the picture."""

import math

import numpy as np
import pytest

from skylight_addon.core.equirect import direction_from_angles
from skylight_addon.core.ibl.fisheye_sky import render_sky_fisheye
from skylight_addon.core.ibl.sources import extract_sources
from skylight_addon.core.world import SunLamp

SUN = np.asarray(direction_from_angles(50.0, 230.0), dtype=np.float64)


class _Sky:
    """Uniform sky of ``base`` cd/m2 plus a glow around the sun, and a sun disk."""

    description = "test sky"

    def __init__(self, diameter_deg, glow_cd_m2=0.0, glow_width_deg=1.0, base=5000.0):
        self.sun = SunLamp("sun", SUN, 80000.0, angular_diameter_deg=diameter_deg)
        self.glow, self.width, self.base = glow_cd_m2, glow_width_deg, base

    def luminance_cd_m2(self, directions):
        d = np.asarray(directions, dtype=np.float64)
        angle = np.degrees(np.arccos(np.clip(d @ SUN, -1.0, 1.0)))
        return self.base + self.glow * np.exp(-angle / self.width)


@pytest.mark.parametrize("diameter_deg", [2.0, 4.0])
def test_lamp_diameter_of_a_disk(diameter_deg):
    """A uniform disk on a uniform sky becomes a lamp of the disk's diameter (within 0.15 deg at
    0.35 deg per pixel)."""
    rgb, model, _ = render_sky_fisheye(_Sky(diameter_deg), width=512, supersample=2)
    ex = extract_sources(model, rgb)
    lamp = ex.sources[0].lamp("sun")
    assert lamp.angular_diameter_deg == pytest.approx(diameter_deg, abs=0.15)
    assert math.degrees(math.acos(min(1.0, float(lamp.direction @ SUN)))) < 0.05


def test_sun_with_circumsolar_glow_keeps_a_sun_sized_lamp():
    """A 0.5 degree sun in a bright circumsolar glow: the group spans the 5 degree limit, the
    lamp stays under 1 degree (the excess is the sun's), and carries the sun's flux within 2 %."""
    sky = _Sky(0.5, glow_cd_m2=60000.0, glow_width_deg=1.5)
    rgb, model, _ = render_sky_fisheye(sky, width=512, supersample=2)
    ex = extract_sources(model, rgb)
    source = ex.sources[0]
    assert source.diameter_deg > 4.0
    assert source.lamp("sun").angular_diameter_deg < 1.0
    assert source.normal_illuminance_lux == pytest.approx(80000.0, rel=0.02)
