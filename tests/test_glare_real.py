"""skylight glare against evalglare on real fisheye photographs: the all-sky brackets of
../shared/data/brackets/rpi_fisheye_sky (Raspberry Pi HQ camera behind a 180-degree circular
fisheye, 1640 x 1232 JPEGs; overcast nublado1 and sunny soleado2, whose sun is clipped), merged
by ``skylight merge --recover`` (Debevec-Malik response from the bracket) as a user merges them.

The brackets come without a meter reading, so each merged picture is scaled (through the lens
calibration) to a horizontal illuminance of 4000 lx at the lens, which keeps DGP in its range;
both programs evaluate the same scaled picture, looking up. The lens is an OpenCV (Kannala-
Brandt) calibration, which Radiance has no view type for: skylight evaluates the photograph
itself with it (``skylight glare --lens KB_opencv_180.txt --view up``), and for evalglare the
picture is resampled into a 600 x 600 angular fisheye (-vta, each pixel the solid-angle-weighted
mean of 3 x 3 sub-samples looked up in the photograph) that both programs then evaluate. On the
angular fisheye the tolerances are the issue's (DGP within 0.005, E_v, E_dir, DGI, UGR and CGI
within 2 %, VCP within 2 points); the photograph through its own lens model meets them too
against evalglare on the resampled picture (measured: UGR within 0.3 %, DGP within 0.0012).
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from skylight_addon.core.calibration import calibrate_to_illuminance
from skylight_addon.core.fisheye import (FisheyeModel, Projection, picture_model, oriented,
                                         read_kannala_brandt, solid_angle_density)
from skylight_addon.core.glare import GlareSettings, evaluate_glare
from skylight_addon.core.imageio import read_image, write_hdr
from tests.glare_peer import evalglare_binary, grey_picture, run_evalglare
from tests.test_glare_evalglare import assert_agrees

pytestmark = [pytest.mark.slow, pytest.mark.long,
              pytest.mark.skipif(evalglare_binary() is None, reason="pyradiance's evalglare is "
                                 "not installed")]

ROOT = Path(__file__).resolve().parent.parent
HORIZONTAL_LUX = 4000.0


def _angular_fisheye(photo_rgb, lens, n=600, sub=3):
    """The photograph resampled into an n x n 180-degree angular fisheye looking up."""
    target = oriented(FisheyeModel(n, n, Projection("equidistant", 180)), "up")
    total = np.zeros((n, n, 3))
    weight = np.zeros((n, n))
    for oy in (np.arange(sub) + 0.5) / sub:
        for ox in (np.arange(sub) + 0.5) / sub:
            a, b = np.broadcast_arrays(*target.image_coords(np.arange(n)[None, :] + ox,
                                                            np.arange(n)[:, None] + oy))
            dirs, inside = target.directions_from_coords(a, b)
            row, col = lens.pixel_of_directions(dirs)
            ok = inside & np.isfinite(row) & (np.nan_to_num(row) >= 0) & \
                (np.nan_to_num(row) < lens.height) & (np.nan_to_num(col) >= 0) & \
                (np.nan_to_num(col) < lens.width)
            r = np.clip(np.nan_to_num(row).astype(int), 0, lens.height - 1)
            c = np.clip(np.nan_to_num(col).astype(int), 0, lens.width - 1)
            w = solid_angle_density(target.projection, np.hypot(a, b)) * ok
            total += w[..., None] * photo_rgb[r, c]
            weight += w
    return np.where(weight[..., None] > 0, total / np.where(weight > 0, weight, 1)[..., None],
                    0.0), target


@pytest.fixture(scope="module", params=["nublado1", "soleado2"])
def sky(request, tmp_path_factory):
    """(calibrated photograph path, lens file, angular fisheye path) of one merged bracket."""
    from tests.conftest import SHARED_DATA

    base = SHARED_DATA / "brackets" / "rpi_fisheye_sky"
    lens = base / "lens_calibration" / "KB_opencv_180.txt"
    if not (base / request.param).is_dir() or not lens.is_file():
        pytest.skip(f"real fisheye brackets not found at {base}")
    folder = tmp_path_factory.mktemp(request.param)
    merged = folder / "merged.hdr"
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), "merge",
                          str(base / request.param), "--exposures",
                          str(base / request.param / "image_list.txt"), "--recover", "--out",
                          str(merged)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    picture = read_image(merged)
    model = oriented(read_kannala_brandt(lens), "up")
    factor = calibrate_to_illuminance(model, picture.rgb, HORIZONTAL_LUX, (0, 0, 1)).factor
    photo = folder / "photo.hdr"
    write_hdr(photo, picture.rgb * factor, [f"SKYLIGHT_CALIBRATION= x{factor:.6g} to "
                                           f"{HORIZONTAL_LUX:g} lx horizontal"])
    resampled, target = _angular_fisheye(picture.rgb * factor, model)
    angular = folder / "angular.hdr"
    grey_picture(angular, resampled, target.radiance_view())
    return request.param, photo, lens, angular


@pytest.mark.parametrize("threshold", [None, 5.0], ids=["2000cd", "b5"])
def test_angular_fisheye_of_a_real_sky_matches_evalglare(sky, threshold):
    """The merged photograph as an angular fisheye: skylight and evalglare on the same picture,
    default threshold (2000 cd/m2) and 5 times the mean luminance (-b 5)."""
    name, _, _, angular = sky
    picture = read_image(angular)
    model = picture_model(picture)
    ours = evaluate_glare(picture.rgb, model, settings=GlareSettings(threshold_factor=threshold))
    summary, theirs = run_evalglare(angular, threshold=threshold)
    assert len(theirs) > 0
    assert_agrees(ours, summary, f"{name} angular, threshold {threshold}")


def test_photograph_through_its_lens_calibration(sky):
    """skylight glare on the photograph itself with --lens (the Kannala-Brandt polynomial
    projection) and --view up, as a user runs it: E_v is the calibration's 4000 lx (0.1 %), and
    its indices are evalglare's on the resampled angular fisheye within the issue's tolerances
    (DGP 0.005; E_v, UGR, DGI and CGI 2 %)."""
    name, photo, lens, angular = sky
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), "glare",
                          str(photo), "--lens", str(lens), "--view", "up"], capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    record = json.loads(run.stdout.strip().splitlines()[-1])
    summary, _ = run_evalglare(angular)
    print(f"{name} photograph: DGP {record['dgp']:.4f} (evalglare on the angular fisheye "
          f"{summary['dgp']:.4f}), UGR {record['ugr']:.3f}/{summary['ugr']:.3f}, Ev "
          f"{record['ev_lux']:.1f}/{summary['E_v']:.1f}")
    assert record["geometry"]["projection"] == "polynomial"
    assert record["ev_lux"] == pytest.approx(HORIZONTAL_LUX, rel=1e-3)
    assert record["ev_lux"] == pytest.approx(summary["E_v"], rel=0.02)
    assert abs(record["dgp"] - summary["dgp"]) <= 0.005
    for name_ in ("ugr", "dgi", "cgi"):
        assert record[name_] == pytest.approx(summary[name_], rel=0.02), name_
