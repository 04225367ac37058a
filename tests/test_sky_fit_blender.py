"""The Fit Sky operator and fit: worlds in Blender: the fitted sky becomes the world with the
picture's sun; a bad picture leaves the scene as it was; the fitted sky renders from the command
line. Compared with: the sky the picture was made of (CIE S 011 type 12 at a known zenith
luminance, core.sky) and the luminous turbidity model's sun (core.sky.levels)."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from skylight_addon.core.fisheye import geometry_header
from skylight_addon.core.ibl.fisheye_sky import fisheye_picture
from skylight_addon.core.imageio import write_hdr
from skylight_addon.core.sky import CIESky

pytestmark = pytest.mark.blender

ROOT = Path(__file__).resolve().parent.parent
SUN = (40.0, 150.0)
LZ = 5000.0


@pytest.fixture(scope="module")
def clear_sky_file(tmp_path_factory):
    sky = CIESky(12, 90.0 - SUN[0], SUN[1], zenith_luminance_cd_m2=LZ)
    rgb, model, _ = fisheye_picture(sky, 256, supersample=2)
    view, geometry = geometry_header(model)
    path = tmp_path_factory.mktemp("fit") / "sky.hdr"
    write_hdr(path, rgb, geometry, view=view)
    return path, sky


@pytest.fixture
def fit_registered(blank_blender):
    from skylight_addon.blender import (fit_sky_ops, ibl_ops, register_modules, site_props,
                                        unregister_modules)

    modules = [site_props, ibl_ops, fit_sky_ops]
    register_modules(modules)
    yield blank_blender
    unregister_modules(modules)


def test_fit_sky_operator_sets_the_fitted_world_and_sun(fit_registered, clear_sky_file):
    """bpy.ops.skylight.fit_sky on a cie:12 picture: the world's record names cie:12, its zenith
    texel is Lz / K within 1 %, and one Sun lamp toward the true sun (0.3 deg) of strength
    E_n / K within 2 %."""
    bpy = fit_registered
    path, sky = clear_sky_file
    assert bpy.ops.skylight.fit_sky(filepath=str(path)) == {"FINISHED"}
    scene = bpy.context.scene
    record = json.loads(scene.world["skylight_metadata"])
    assert record["fitted_sky"] == "cie:12" and record["fit"]["best"] == "cie:12"
    assert record["zenith_luminance_cd_m2"] == pytest.approx(LZ, rel=0.01)
    suns = [o for o in scene.objects if o.type == "LIGHT"]
    assert len(suns) == 1
    axis = suns[0].matrix_world.to_3x3() @ __import__("mathutils").Vector((0, 0, 1))
    angle = math.degrees(math.acos(min(1.0, float(np.dot(axis.normalized(),
                                                         sky.sun_direction)))))
    assert angle < 0.3
    assert suns[0].data.energy == pytest.approx(sky.direct_normal_lux / 179.0, rel=0.02)
    image = next(n.image for n in scene.world.node_tree.nodes if n.type == "TEX_ENVIRONMENT")
    pixels = np.array(image.pixels[:]).reshape(image.size[1], image.size[0], 4)
    assert 179.0 * pixels[-1, :, 1].mean() == pytest.approx(LZ, rel=0.01)   # top row: zenith


def test_fit_sky_refuses_a_picture_without_a_lens_and_keeps_the_scene(fit_registered,
                                                                     tmp_path):
    """A picture with no fisheye header: the operator reports it and changes nothing."""
    bpy = fit_registered
    path = tmp_path / "flat.hdr"
    write_hdr(path, np.full((32, 64, 3), 30.0, dtype=np.float32))
    before = (len(bpy.data.images), len(bpy.data.lights), len(bpy.data.worlds))
    with pytest.raises(RuntimeError, match="no fisheye"):
        bpy.ops.skylight.fit_sky(filepath=str(path))
    assert (len(bpy.data.images), len(bpy.data.lights), len(bpy.data.worlds)) == before


def test_fit_sky_renders_from_the_command_line(clear_sky_file, tmp_path):
    """``skylight render --sky fit:SKY.hdr`` of the sample office: exit 0, the summary records
    the fit: sky, and the workplane is lit (sun and sky through the window)."""
    path, _ = clear_sky_file
    out = tmp_path / "office"
    run = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "skylight.py"), "render", "--blend",
         str(ROOT / "sample_blends" / "office.blend"), "--sky", f"fit:{path}", "--out",
         str(out), "--samples", "1", "--sensor-samples", "16", "--resolution", "16x12",
         "--seed", "1"], capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 0, run.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["sky"].startswith("fit:")
    assert summary["illuminance"]["mean_lux"] > 0


@pytest.mark.long
def test_renders_under_the_photographed_and_the_fitted_sky_compare(clear_sky_file, tmp_path):
    """The office rendered under ``hdr:SKY.hdr`` (the picture itself, its sun extracted) and
    under ``fit:SKY.hdr`` (its best CIE sky and sun) side by side in ``skylight compare``: for a
    picture of a CIE sky the two views' mean luminances agree within 2 % (a claim about the
    fitted sky only; the reference is the picture's own import)."""
    path, _ = clear_sky_file
    renders = []
    for kind in ("hdr", "fit"):
        out = tmp_path / kind
        run = subprocess.run(
            [sys.executable, str(ROOT / "scripts" / "skylight.py"), "render", "--blend",
             str(ROOT / "sample_blends" / "office.blend"), "--sky", f"{kind}:{path}", "--out",
             str(out), "--samples", "2", "--sensor-samples", "16", "--resolution", "32x24",
             "--seed", "1"], capture_output=True, text=True, cwd=ROOT)
        assert run.returncode == 0, run.stderr
        renders.append(out / "luminance.hdr")
    run = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "skylight.py"), "compare", *map(str, renders),
         "--labels", "photographed sky,fitted sky", "--out", str(tmp_path / "compare")],
        capture_output=True, text=True, cwd=ROOT)
    assert run.returncode == 0, run.stderr
    line = json.loads(run.stdout.strip().splitlines()[-1])
    assert line["ratio_of_means"]["fitted sky"] == pytest.approx(1.0, abs=0.02)
