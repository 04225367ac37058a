"""fit-sky on a real sky photograph (../shared/data/brackets/rpi_fisheye_sky/soleado2, a
Raspberry Pi HQ camera under a 180-degree lens, the sun clipped), merged by ``skylight merge``.

References: the merge's own record (its frames give no f-number, so its header says the pixels
need a calibration), and the camera's own frames: the sun is where the shortest exposure is
clipped, mapped to directions by the lens's OpenCV calibration.
"""

import glob
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from skylight_addon.core.fisheye import oriented, read_kannala_brandt

ROOT = Path(__file__).resolve().parent.parent
pytestmark = [pytest.mark.slow, pytest.mark.long]


def _skylight(*args):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT)


def test_real_sunny_sky_is_refused_uncalibrated_then_fitted_at_the_sun(shared_data, tmp_path):
    """The merged soleado2 picture: refused in one line (exit 2) without --calibrate-lux; with
    a nominal one, fitted with the sun within 2 deg of the centre of the shortest frame's clipped
    pixels, a
    sun-dependent sky first, and its ranking unchanged by a 5 % calibration change."""
    from PIL import Image

    base = shared_data / "brackets" / "rpi_fisheye_sky"
    frames = sorted(glob.glob(str(base / "soleado2" / "*.jpg")))
    lens = base / "lens_calibration" / "KB_opencv_180.txt"
    if not frames or not lens.is_file():
        pytest.skip("rpi_fisheye_sky data not found")
    merged = tmp_path / "soleado2.hdr"
    run = _skylight("merge", *frames, "--exposures", base / "soleado2" / "image_list.txt",
                    "--recover", "debevec", "--view", "up", "--out", merged)
    assert run.returncode == 0, run.stderr
    refused = _skylight("fit-sky", merged, "--lens-calibration", lens)
    assert refused.returncode == 2 and "not calibrated" in refused.stderr
    assert len(refused.stderr.strip().splitlines()) == 1
    fits = []
    for lux in (10000, 10500):
        run = _skylight("fit-sky", merged, "--lens-calibration", lens, "--calibrate-lux", lux,
                        "--min-altitude", 15, "--no-perez")
        assert run.returncode == 0, run.stderr
        fits.append(json.loads(run.stdout.strip().splitlines()[-1]))
    shortest = min(frames, key=lambda f: float(Path(f).stem.split("exp")[1].split("_")[0]))
    raw = np.asarray(Image.open(shortest))
    plateau = np.all(raw >= 250, axis=-1)              # clipped in the shortest frame
    rows, cols = np.nonzero(plateau)
    model = oriented(read_kannala_brandt(lens), "up", 0.0, False)
    d, _ = model.directions_from_coords(*model.image_coords(cols + 0.5, rows + 0.5))
    d = d.mean(axis=0)
    sun = fits[0]["sun"]
    alt, az = math.radians(sun["altitude_deg"]), math.radians(sun["azimuth_deg"])
    found = np.array([math.cos(alt) * math.sin(az), math.cos(alt) * math.cos(az), math.sin(alt)])
    offset = math.degrees(math.acos(min(1.0, float(found @ d / np.linalg.norm(d)))))
    print("sun offset from the clipped pixels", offset, "deg; fit", fits[0]["best"], sun)
    assert offset < 2.0
    assert fits[0]["best"] not in ("cie:1", "cie:3", "cie:5", "cie:overcast")
    assert [r["sky"] for r in fits[0]["ranking"]] == [r["sky"] for r in fits[1]["ranking"]]
    assert fits[1]["zenith_luminance_cd_m2"] == pytest.approx(
        1.05 * fits[0]["zenith_luminance_cd_m2"], rel=1e-3)
