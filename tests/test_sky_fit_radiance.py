"""fit-sky on skies made by Radiance: gensky's skies and a gendaylit (Perez) sky rendered as
fisheye pictures by rpict (-vta equidistant and -vth orthographic, from the pyradiance wheel).

References: gensky's own sky types and printed zenith radiance (its -c is the traditional CIE
overcast sky, -u the uniform sky, CIE type 5, +s/-s the CIE clear sky, CIE type 12, +i/-i its
intermediate sky); gendaylit's printed Perez coefficients. Radiance's skybright.cal blends the
sky with the ground glow near the horizon (by (Dz + 1.01)^10 against its inverse: 10 % of ground
at 6 deg of altitude, 2 % at 12 deg), which no CIE sky has, so these pictures are fitted above
12 deg (--min-altitude 12).
"""

import subprocess

import numpy as np
import pytest

from skylight_addon.core.equirect import angles_from_direction
from skylight_addon.core.skyfit import FitOptions, fit_sky

from scripts.validation.radiance import (gendaylit, gendaylit_values, gensky, oconv,
                                         printed_values, radiance_dir, radiance_env, radiance_tool,
                                         sky_scene)

pytestmark = pytest.mark.skipif(radiance_dir() is None, reason="pyradiance is not installed")

ALTITUDE, AZIMUTH = 40.0, 150.0      # gensky -ang takes the azimuth from south towards west
EXPECTED = {"-c": "cie:overcast", "-u": "cie:5", "+s": "cie:12", "-s": "cie:12",
            "+i": "intermediate", "-i": "intermediate"}


def rpict_fisheye(sky_text, folder, view="-vta", size=160):
    """rpict's upward 180-degree fisheye of a sky (north at the top), point-sampled at pixel
    centres (-ps 1 -pj 0), -ab 0: each pixel is the sky function itself."""
    scene = folder / "sky.rad"
    scene.write_text(sky_scene(sky_text))
    octree = oconv([scene], folder / "sky.oct")
    picture = folder / "sky.hdr"
    with open(picture, "wb") as out:
        subprocess.run([radiance_tool("rpict"), view, "-vp", "0", "0", "0", "-vd", "0", "0", "1",
                        "-vu", "0", "1", "0", "-vh", "180", "-vv", "180", "-x", str(size), "-y",
                        str(size), "-ps", "1", "-pj", "0", "-ab", "0", str(octree)],
                       stdout=out, stderr=subprocess.DEVNULL, check=True, env=radiance_env(),
                       cwd=folder)
    return picture


@pytest.mark.parametrize("view", ["-vta", "-vth"])
@pytest.mark.parametrize("kind", list(EXPECTED))
def test_gensky_skies_are_recognised_at_their_level(kind, view, tmp_path):
    """Each gensky sky rendered by rpict ranks its own type first, its zenith luminance (gensky's
    printed zenith radiance times K) within 1 %, the runner-up at least 10 times its residual
    away."""
    text = gensky(["-ang", ALTITUDE, AZIMUTH - 180.0, kind])
    _, args, _ = printed_values(text)
    picture = rpict_fisheye(text, tmp_path, view)
    result = fit_sky(str(picture), FitOptions(sun=(ALTITUDE, AZIMUTH), min_altitude_deg=12.0),
                     perez=False)
    assert result.best.label == EXPECTED[kind]
    assert result.best.zenith_luminance_cd_m2 == pytest.approx(179.0 * args[0], rel=0.01)
    assert result.ranking[1].rms_log > 10 * result.best.rms_log


@pytest.mark.long
@pytest.mark.parametrize("altitude", [20.0, 65.0])
def test_gensky_skies_are_recognised_at_other_sun_altitudes(altitude, tmp_path):
    """The six gensky skies with the sun at 20 and 65 deg (rpict -vta): each its own type first,
    its zenith luminance within 1 %."""
    for kind, label in EXPECTED.items():
        text = gensky(["-ang", altitude, AZIMUTH - 180.0, kind])
        _, args, _ = printed_values(text)
        picture = rpict_fisheye(text, tmp_path)
        result = fit_sky(str(picture), FitOptions(sun=(altitude, AZIMUTH),
                                                  min_altitude_deg=12.0), perez=False)
        assert result.best.label == label, kind
        assert result.best.zenith_luminance_cd_m2 == pytest.approx(179.0 * args[0], rel=0.01)


@pytest.mark.parametrize("irradiance", [(600, 120), (100, 300)])
def test_gendaylit_perez_coefficients_are_recovered(irradiance, tmp_path):
    """A gendaylit sky (Perez 1993) rendered by rpict: the (eps, Delta) fit gives gendaylit's
    five coefficients within 0.02 (absolute) and its clearness bin; the free fit matches too."""
    text = gendaylit([3, 21, 14.5, "-a", 47.6, "-o", 122.3, "-m", 120, "-W", *irradiance])
    values = gendaylit_values(text)
    zenith, azimuth = angles_from_direction(values["sun_direction"])
    picture = rpict_fisheye(text, tmp_path)
    result = fit_sky(str(picture), FitOptions(sun=(90.0 - float(zenith), float(azimuth)),
                                              min_altitude_deg=12.0))
    want = np.array(values["skyfunc"][2:7])
    params = result.perez.parameters
    got = np.array([params["coefficients"][k] for k in "abcde"])
    np.testing.assert_allclose(got, want, atol=0.02)
    low, high = params["epsilon_range"]
    assert low <= values["epsilon"] <= high
    free = np.array([params["free_fit"]["coefficients"][k] for k in "abcde"])
    np.testing.assert_allclose(free, want, atol=0.06, rtol=0.02)
