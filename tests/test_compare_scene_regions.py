"""Regions of scene objects (``blender.scene_regions``) against Cycles' own object index pass
rendered through the same matched camera, on the sample office; and ``skylight compare
--blend`` end to end on two renders of it, its numbers against numpy on the files."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.blender, pytest.mark.slow]
bpy = pytest.importorskip("bpy")

from skylight_addon.blender import cameras  # noqa: E402
from skylight_addon.blender.blendfile import open_blend  # noqa: E402
from skylight_addon.blender.scene_regions import object_labels  # noqa: E402
from skylight_addon.core.compare.match import PhotoMatch  # noqa: E402
from skylight_addon.core.errors import SkylightError  # noqa: E402
from skylight_addon.core.imageio import read_exr, read_image, write_hdr  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
OFFICE = ROOT / "sample_blends" / "office.blend"
SIZE = 96
#: The eye point of the office spec looking at the window, 180-degree angular fisheye.
VIEW = "-vta -vp 4.2 2.2 1.2 -vd -1 0 0 -vu 0 0 1 -vh 180 -vv 180"
GROUPS = [("desk", ["desk"]), ("window", ["glazing"]), ("walls", ["west_wall", "other_walls"]),
          ("floor", ["floor"]), ("ceiling", ["ceiling"]), ("reveal", ["reveal"])]


def _photograph(folder):
    path = Path(folder) / "interior.hdr"
    write_hdr(path, np.ones((SIZE, SIZE, 3), np.float32), [], view=VIEW)
    return path


def _index_pass(scene, camera, folder):
    """Cycles' object index of each pixel through ``camera``: one sample at the pixel centre
    (a 0.01 px filter), the glazing written (alpha threshold 0.1), not the fully transparent
    sensor grids."""
    for k, (_, names) in enumerate(GROUPS):
        for name in names:
            scene.objects[name].pass_index = k + 1
    layer = bpy.context.view_layer
    layer.use_pass_object_index = True
    layer.pass_alpha_threshold = 0.1   # the glazing (alpha 0.27), not the sensors (0)
    scene.camera = camera
    scene.render.resolution_x = scene.render.resolution_y = SIZE
    scene.render.resolution_percentage = 100
    scene.cycles.samples = 1
    scene.cycles.filter_width = 0.01
    scene.cycles.device = "CPU"
    scene.render.use_compositing = False   # the office's compositor writes its passes beside it
    settings = scene.render.image_settings
    if hasattr(settings, "media_type"):
        settings.media_type = "MULTI_LAYER_IMAGE"
    settings.file_format = "OPEN_EXR_MULTILAYER"
    settings.color_depth = "32"
    scene.render.filepath = str(Path(folder) / "index.exr")
    bpy.ops.render.render(write_still=True)
    channels, _ = read_exr(Path(folder) / "index.exr")
    key = next(k for k in channels if "IndexOB" in k or "Object Index" in k)
    return np.rint(channels[key]).astype(int)


def test_object_regions_are_what_cycles_sees_first(tmp_path):
    """The label of every pixel inside the image circle is the object Cycles' camera ray
    meets first there, but along the objects' outlines (where a pixel centre grazes an edge):
    at least 98 % of the pixels agree, and every one that does not lies next to a change of
    label."""
    open_blend(OFFICE)
    scene = bpy.context.scene
    camera = cameras.add_matched_camera(scene, PhotoMatch(str(_photograph(tmp_path))))
    view = cameras.camera_view(camera, SIZE, SIZE)
    from skylight_addon.core.camera_view import camera_model

    model = camera_model(view, SIZE, SIZE)
    ours = object_labels(scene, model, view["position_m"], GROUPS)
    theirs = _index_pass(scene, camera, tmp_path)
    inside = model.inside_mask()
    agree = (ours == theirs)[inside]
    edges = np.zeros_like(ours, dtype=bool)
    for axis in (0, 1):
        step = np.diff(ours, axis=axis) != 0
        if axis == 0:
            edges[1:] |= step
            edges[:-1] |= step
        else:
            edges[:, 1:] |= step
            edges[:, :-1] |= step
    print(f"{agree.mean():.4f} of {inside.sum()} pixels agree; counts "
          f"{[(name, int((ours == k + 1).sum())) for k, (name, _) in enumerate(GROUPS)]}")
    assert agree.mean() > 0.98
    assert np.all(edges[inside & (ours != theirs)])
    for k in range(len(GROUPS)):
        assert (ours == k + 1).sum() >= 10, GROUPS[k]


def test_unknown_objects_are_named(tmp_path):
    """An object that is not in the scene, or one cameras do not see (a sensor grid), is a
    SkylightError listing the meshes cameras see."""
    open_blend(OFFICE)
    scene = bpy.context.scene
    camera = cameras.add_matched_camera(scene, PhotoMatch(str(_photograph(tmp_path))))
    from skylight_addon.core.camera_view import camera_model

    model = camera_model(cameras.camera_view(camera, SIZE, SIZE), SIZE, SIZE)
    for name in ("chair", "workplane"):
        with pytest.raises(SkylightError, match="meshes: ceiling, desk"):
            object_labels(scene, model, (4.2, 2.2, 1.2), [("x", [name])])


def test_compare_with_scene_regions_end_to_end(tmp_path):
    """skylight render --match twice (two seeds) under the overcast sky, then skylight compare
    --blend --regions desk window=glazing walls=west_wall+other_walls: exit 0, the files, the
    regions' pixel counts those of the object labels, every region mean numpy's on the two
    pictures over those pixels, and the two renders' means within their noise (10 %)."""
    photo = _photograph(tmp_path)
    outs = []
    for seed in (1, 2):
        out = tmp_path / f"render{seed}"
        run = subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), "render",
                              "--blend", str(OFFICE), "--sky", "cie:overcast", "--site",
                              "47.6,-122.3", "--time", "2026-03-21T15:00-08:00", "--match",
                              str(photo), "--samples", "128", "--sensor-samples", "16",
                              "--seed", str(seed), "--out", str(out)],
                             capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
        assert json.loads(run.stdout.strip().splitlines()[-1])["matched_to"] == str(photo)
        outs.append(out / "luminance.hdr")
    out = tmp_path / "compare"
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), "compare",
                          *map(str, outs), "--labels", "A,B", "--blend", str(OFFICE),
                          "--regions", "desk", "window=glazing", "walls=west_wall+other_walls",
                          "--out", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    summary = json.loads((out / "compare.json").read_text())
    assert {p.name for p in out.iterdir()} >= {"table1.csv", "table1.json", "table1.png",
                                                "falsecolor.png", "ratio.png",
                                                "distributions.png", "regions.csv",
                                                "regions.png", "compare.json"}
    open_blend(OFFICE)
    picture = read_image(outs[0])
    from skylight_addon.core.fisheye import picture_model

    model = picture_model(picture)
    labels = object_labels(bpy.context.scene, model, (4.2, 2.2, 1.2), [
        ("desk", ["desk"]), ("window", ["glazing"]), ("walls", ["west_wall", "other_walls"])])
    luminance = [179.0 * read_image(p).rgb.astype(np.float64) @ [0.2126, 0.7152, 0.0722]
                 for p in outs]
    inside = model.inside_mask()
    for k, region in enumerate(("desk", "window", "walls")):
        mask = inside & (labels == k + 1)
        counted = next(r for r in summary["regions"] if r["name"] == region)["pixels"]
        assert counted == mask.sum()
        for label, lum in zip("AB", luminance):
            assert summary["region_means_cd_m2"][region][label] == pytest.approx(
                lum[mask].mean(), rel=1e-6)
    assert summary["ratio_of_means"]["image circle"]["B"] == pytest.approx(1.0, abs=0.1)
    found = summary["alignment"]   # two renders of one camera: no misregistration
    assert found["correlation"] > 0.8 and found["largest_displacement_px"] < 0.25
