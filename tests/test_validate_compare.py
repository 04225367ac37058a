"""The Radiance-as-camera validation (scripts/validate_compare.py): its light probe's function
file against skylight's lens model of the same calibration (Radiance's rcalc evaluating it),
and the whole script at a tiny size (slow)."""

import importlib.util
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("validate_compare",
                                               ROOT / "scripts" / "validate_compare.py")
validate_compare = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(validate_compare)
LENS = SHARED_DATA / "brackets" / "rpi_fisheye_sky" / "lens_calibration" / "KB_opencv_180.txt"


def test_light_probe_function_file_is_the_lens_model(tmp_path):
    """Radiance's rcalc evaluating the Kannala-Brandt function file the script writes puts
    every direction of the upper hemisphere on the photograph's pixel where skylight's lens
    model (core.fisheye.read_kannala_brandt, looking up, north at the top) puts it, within
    0.01 px, in Radiance's picture coordinates (pixel centres from 0 to the aspect ratio)."""
    pyradiance = pytest.importorskip("pyradiance")
    if not LENS.is_file():
        pytest.skip(f"the lens calibration {LENS} is not there")
    from skylight_addon.core.fisheye import oriented, read_kannala_brandt

    model = oriented(read_kannala_brandt(LENS), "up")
    cal = tmp_path / "kb.cal"
    cal.write_text(validate_compare.kannala_brandt_cal(LENS, model.width, model.height))
    rng = np.random.default_rng(4)
    d = rng.normal(size=(500, 3))
    d[:, 2] = np.abs(d[:, 2]) + 0.02
    d /= np.linalg.norm(d, axis=1)[:, None]
    rcalc = Path(pyradiance.__file__).parent / "bin" / "rcalc"
    out = subprocess.run([str(rcalc), "-f", str(cal), "-e", "Dx=$1;Dy=$2;Dz=$3;$1=u;$2=v"],
                         input="\n".join(" ".join(f"{v:.9f}" for v in row) for row in d),
                         capture_output=True, text=True, check=True).stdout
    uv = np.array(out.split(), dtype=np.float64).reshape(-1, 2)
    row, col = model.pixel_of_directions(d)
    short = min(model.width, model.height)
    u = (col - 0.5) / (model.width - 1) * model.width / short
    v = (model.height - 0.5 - row) / (model.height - 1) * model.height / short
    px = short * np.hypot(uv[:, 0] - u, uv[:, 1] - v)
    assert px.max() < 0.01, px.max()


@pytest.mark.slow
@pytest.mark.long
def test_validation_runs_at_a_tiny_size(tmp_path):
    """The whole pipeline at 32 px (merge, calibration, rpict, two matched renders, compare):
    every output, Table 1 with the three pictures, and the IBL mean within 25 % of Radiance's
    even at this size (the full-size goal is 5 %, docs/compare.md)."""
    if not (SHARED_DATA / "brackets" / "rpi_fisheye_sky" / "semi2").is_dir():
        pytest.skip("the real fisheye brackets are not in ../shared/data")
    pytest.importorskip("bpy")
    pytest.importorskip("pyradiance")
    results = validate_compare.run_validation(tmp_path, size=32, samples=16, ab=2, ad=64,
                                              log=lambda *a, **k: None)
    for name in ("sky.hdr", "radiance/interior.hdr", "ibl/luminance.hdr", "cie/luminance.hdr",
                 "compare/table1.csv", "compare/table1.png", "compare/falsecolor.png",
                 "validate_compare.json"):
        assert (tmp_path / name).is_file(), name
    labels = {c["picture"] for c in results["table1"]["columns"]}
    assert labels == {"HDR (Radiance)", "IBL", "CIE"}
    assert abs(results["ratio_of_means"]["image circle"]["IBL"] - 1) < 0.25
    saved = json.loads((tmp_path / "validate_compare.json").read_text())
    assert saved["K_lm_per_W"] == 179.0 and saved["cie_sky"].startswith("cie:12,sun=")
