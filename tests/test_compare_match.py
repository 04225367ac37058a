"""A camera matched to a photograph (``render --match``, the Match photograph operator): a sky
whose colour is its own direction, (d + 1) / 2, rendered through the matched camera, gives back
each pixel's direction, compared with the photograph's pixel directions computed by a peer:
Radiance's vwrays for the VIEW= pictures (angular fisheye, off-centre and cut by the frame;
perspective with a lens shift), OpenCV's fisheye model (cv2.fisheye.undistortPoints) for a
Kannala-Brandt calibration (which Cycles has no camera for: rendered through a fitted lens and
resampled), the equisolid formula r = 2 f sin(theta / 2) for an equisolid lens."""

import math
import subprocess
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.blender, pytest.mark.slow]
bpy = pytest.importorskip("bpy")

from skylight_addon.blender import cameras, render_job  # noqa: E402
from skylight_addon.core.compare.match import PhotoMatch  # noqa: E402
from skylight_addon.core.errors import SkylightError  # noqa: E402
from skylight_addon.core.fisheye import (FisheyeModel, Projection, fisheye_header_line,  # noqa: E402
                                         read_kannala_brandt)
from skylight_addon.core.imageio import read_exr, read_image, write_hdr  # noqa: E402
from tests.conftest import SHARED_DATA  # noqa: E402

W, H = 80, 60
AXIS, UP = (0.3, -1.0, 0.2), (0.0, 0.0, 1.0)
KB_FILE = SHARED_DATA / "brackets" / "rpi_fisheye_sky" / "lens_calibration" / "KB_opencv_180.txt"


def _direction_sky():
    """An empty scene whose world's colour is (d + 1) / 2 for the ray direction d."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    world = bpy.data.worlds.new("directions")
    scene.world = world
    if bpy.app.version < (5, 0, 0):
        world.use_nodes = True   # always on from 5.0
    nodes, links = world.node_tree.nodes, world.node_tree.links
    for node in list(nodes):
        nodes.remove(node)
    coords = nodes.new("ShaderNodeTexCoord")
    half = nodes.new("ShaderNodeVectorMath")
    half.operation = "MULTIPLY_ADD"
    half.inputs[1].default_value = half.inputs[2].default_value = (0.5, 0.5, 0.5)
    background = nodes.new("ShaderNodeBackground")
    output = nodes.new("ShaderNodeOutputWorld")
    links.new(coords.outputs["Generated"], half.inputs[0])
    links.new(half.outputs[0], background.inputs["Color"])
    links.new(background.outputs[0], output.inputs[0])
    return scene


def _rendered_directions(out):
    channels, _ = read_exr(Path(out) / "luminance.exr")
    d = np.stack([channels[c] for c in "RGB"], axis=-1).astype(np.float64) * 2 - 1
    return d / np.maximum(np.linalg.norm(d, axis=-1), 1e-12)[..., None]


def _errors_px(rendered, expected, keep):
    """Angle between rendered and expected directions in units of the expected field's own
    pixel pitch there (the angle to the next pixel's expected direction), over ``keep``."""
    dot = np.clip(np.sum(rendered * expected, axis=-1), -1, 1)
    pitch = np.full(keep.shape, np.nan)
    step = np.clip(np.sum(expected[:, 1:] * expected[:, :-1], axis=-1), -1, 1)
    pitch[:, :-1] = np.arccos(step)
    pitch[:, -1] = pitch[:, -2]
    return (np.arccos(dot) / pitch)[keep]


def _vwrays(options):
    import pyradiance

    tool = Path(pyradiance.__file__).parent / "bin" / "vwrays"
    out = subprocess.run([str(tool), "-fa", "-pa", "0", "-pj", "0", "-x", str(W), "-y", str(H),
                          *options.split()], capture_output=True, text=True, check=True).stdout
    rays = np.array(out.split(), dtype=np.float64).reshape(H, W, 6)[..., 3:]
    norm = np.linalg.norm(rays, axis=-1)
    return rays / np.maximum(norm, 1e-12)[..., None], norm > 0


def _radiance_photo(tmp_path, options):
    path = tmp_path / "photo.hdr"
    write_hdr(path, np.ones((H, W, 3), np.float32), [], view=options)
    return path


def _kb_model():
    if not KB_FILE.is_file():
        pytest.skip(f"the lens calibration {KB_FILE} is not there")
    full = read_kannala_brandt(KB_FILE)
    f = W / full.width
    return replace(full, width=W, height=H, cx=full.cx * f, cy=full.cy * f, rx=full.rx * f,
                   ry=full.ry * f).with_orientation(axis=AXIS, up_hint=UP)


def _opencv_directions(model):
    """Directions of the model's pixel centres by OpenCV's Kannala-Brandt model (the
    calibration file's K and D scaled to the small picture), NaN beyond 75 degrees."""
    cv2 = pytest.importorskip("cv2")
    text = KB_FILE.read_text().replace(":", " : ").split()
    k = [float(v) for v in text[text.index("K") + 2:text.index("K") + 11]]
    d = np.array([float(v) for v in text[text.index("D") + 2:text.index("D") + 6]])
    f = W / 1640.0
    kmat = np.array([[k[0] * f, 0, (k[2] + 0.5) * f - 0.5], [0, k[4] * f, (k[5] + 0.5) * f - 0.5],
                     [0, 0, 1]])
    j, i = np.mgrid[0:H, 0:W].astype(np.float64)
    points = np.stack([i, j], axis=-1).reshape(-1, 1, 2)
    normalised = cv2.fisheye.undistortPoints(points, kmat, d).reshape(H, W, 2)
    cam = np.concatenate([normalised, np.ones((H, W, 1))], axis=-1)
    cam /= np.linalg.norm(cam, axis=-1)[..., None]
    right, up, axis = model.frame
    world = cam[..., :1] * right - cam[..., 1:2] * up + cam[..., 2:] * axis
    far = np.degrees(np.arccos(np.clip(cam[..., 2], -1, 1))) > 75
    world[far] = np.nan
    return world


def _equisolid_directions(model):
    """r = 2 f sin(theta / 2) with the circle at 90 degrees, in the model's frame."""
    j, i = np.mgrid[0:H, 0:W] + 0.5
    a, b = (i - model.cx) / model.rx, (model.cy - j) / model.ry
    rho = np.hypot(a, b)
    theta = 2 * np.arcsin(np.clip(rho * math.sin(math.pi / 4), 0, 1))
    psi = np.arctan2(b, a)
    right, up, axis = model.frame
    d = (np.cos(theta)[..., None] * axis + (np.sin(theta) * np.cos(psi))[..., None] * right
         + (np.sin(theta) * np.sin(psi))[..., None] * up)
    d[rho > 1 - 2 / model.rx] = np.nan
    return d


CASES = {
    # Radiance angular fisheye, 180 x 135 degrees: the circle spans the width, cut at the top
    # and bottom, shifted off the centre; the pose (-vp, -vd, -vu) from the header.
    "angular": "-vta -vp 1 2 3 -vd 0.3 -1 0.2 -vu 0 0 1 -vh 180 -vv 135 -vs 0.04 -vl -0.03",
    "perspective": "-vtv -vp 1 2 3 -vd 0.3 -1 0.2 -vu 0 0 1 -vh 60 -vv 46.826 -vs 0.1 -vl 0.05",
}


@pytest.mark.parametrize("case", ["angular", "perspective", "kannala_brandt", "equisolid"])
def test_matched_render_lands_on_the_photographs_pixels(tmp_path, case):
    """Every pixel of the matched render looks where the photograph's pixel does, by the
    peers of the module doc: mean error under 0.03 px, none over 0.2 px (a half-pixel shift
    or a flipped axis gives 0.5 px and more)."""
    scene = _direction_sky()
    if case in CASES:
        photo = _radiance_photo(tmp_path, CASES[case])
        expected, keep = _vwrays(CASES[case])
        model = None
    else:
        if case == "kannala_brandt":
            model = _kb_model()
        else:
            model = FisheyeModel(W, H, Projection("equisolid", 180), cx=43.3, cy=27.9, rx=26.0,
                                 ry=26.0, axis=AXIS, up_hint=UP)
        photo = tmp_path / "photo.hdr"
        write_hdr(photo, np.ones((H, W, 3), np.float32),
                  [fisheye_header_line(model, (1.0, 2.0, 3.0))])
        expected = (_opencv_directions(model) if case == "kannala_brandt"
                    else _equisolid_directions(model))
        keep = np.all(np.isfinite(expected), axis=-1)
    result = render_job.render_scene(scene, tmp_path / "out", samples=64, seed=1,
                                     match=PhotoMatch(str(photo)))
    rendered = _rendered_directions(tmp_path / "out")
    if case == "angular":   # not the pixels that straddle the image circle
        keep &= np.degrees(np.arccos(np.clip(expected @ np.array(AXIS) / np.linalg.norm(AXIS),
                                             -1, 1))) < 86
    errors = _errors_px(rendered, np.nan_to_num(expected), keep)
    match = result["summary"]["view"]["match"]
    print(f"{case}: mean {errors.mean():.4f} px, max {errors.max():.4f} px over {errors.size} "
          f"pixels; Cycles {match['cycles']['panorama_type'] or 'PERSP'}, resampled "
          f"{match['cycles']['resample']}")
    assert errors.size > 0.35 * W * H
    assert errors.mean() < 0.03 and errors.max() < 0.2
    assert match["cycles"]["resample"] == (case == "kannala_brandt")
    assert match["pose"] == "the photograph's header"
    # the render's own header is the photograph's geometry (Radiance's VIEW= where it has one)
    picture = read_image(tmp_path / "out" / "luminance.hdr")
    if case in CASES:
        assert "-vp 1 2 3" in picture.view
    else:
        assert any("position=1,2,3" in line for line in picture.header)
    assert not [o for o in scene.objects if o.type == "CAMERA"]   # the job's camera is gone


def test_pose_from_a_scene_camera_and_from_options(tmp_path):
    """The matched camera stands where --camera's camera stands and looks as it looks; given a
    position and direction it takes those (the summary's view records them)."""
    scene = _direction_sky()
    photo = _radiance_photo(tmp_path, CASES["angular"])
    eye = bpy.data.objects.new("eye", bpy.data.cameras.new("eye"))
    scene.collection.objects.link(eye)
    eye.location = (4.0, 5.0, 6.0)
    eye.rotation_euler = (math.radians(90), 0.0, math.radians(90))  # looking along -X
    result = render_job.render_scene(scene, tmp_path / "a", samples=1, camera_name="eye",
                                     match=PhotoMatch(str(photo)))
    view = result["summary"]["view"]
    np.testing.assert_allclose(view["position_m"], [4, 5, 6], atol=1e-6)
    np.testing.assert_allclose(view["direction"], [-1, 0, 0], atol=1e-6)
    np.testing.assert_allclose(view["up"], [0, 0, 1], atol=1e-6)
    assert view["match"]["pose"] == "camera eye"
    result = render_job.render_scene(scene, tmp_path / "b", samples=1, match=PhotoMatch(
        str(photo), position_m=(0.0, 0.0, 1.0), direction=(0.0, 1.0, 0.0)))
    view = result["summary"]["view"]
    np.testing.assert_allclose(view["position_m"], [0, 0, 1], atol=1e-6)
    np.testing.assert_allclose(view["direction"], [0, 1, 0], atol=1e-6)
    np.testing.assert_allclose(view["up"], [0, 0, 1], atol=1e-6)
    assert eye.data.type == "PERSP" and cameras.MATCH_KEY not in eye.data   # untouched


def test_operator_matches_the_scene_camera_and_keeps_the_match(tmp_path):
    """The Match photograph operator (background mode) gives the scene camera the
    photograph's lens and size and keeps its pose; a calibrated render of it has the
    photograph's geometry; a changed lens or another size is refused before rendering."""
    from skylight_addon.blender import match_ops, register_modules, unregister_modules

    scene = _direction_sky()
    eye = bpy.data.objects.new("eye", bpy.data.cameras.new("eye"))
    scene.collection.objects.link(eye)
    scene.camera = eye
    eye.location = (1.0, 2.0, 3.0)
    photo = _radiance_photo(tmp_path, CASES["angular"])
    register_modules([match_ops])
    try:
        assert bpy.ops.skylight.match_photograph(filepath=str(photo)) == {"FINISHED"}
    finally:
        unregister_modules([match_ops])
    assert (scene.render.resolution_x, scene.render.resolution_y) == (W, H)
    np.testing.assert_allclose(eye.location, (1, 2, 3))
    assert eye.data.type == "PANO" and cameras.MATCH_KEY in eye.data
    result = render_job.render_scene(scene, tmp_path / "out", samples=16, seed=1)
    picture = read_image(tmp_path / "out" / "luminance.hdr")
    assert result["summary"]["view"]["projection"] == "matched"
    assert "-vta" in picture.view and "-vh 180" in picture.view
    # the camera's own pose: at (1, 2, 3) looking down (-Z) with +Y at the top
    expected, keep = _vwrays("-vta -vp 1 2 3 -vd 0 0 -1 -vu 0 1 0 -vh 180 -vv 135 -vs 0.04 "
                             "-vl -0.03")
    keep &= expected[..., 2] < -math.cos(math.radians(86))
    errors = _errors_px(_rendered_directions(tmp_path / "out"), expected, keep)
    assert errors.mean() < 0.05 and errors.max() < 0.3
    with pytest.raises(SkylightError, match="render it at that size"):
        render_job.render_scene(scene, tmp_path / "size", samples=1, resolution=(40, 30))
    cameras.set_projection(eye, "fisheye-equidistant")
    with pytest.raises(SkylightError, match="changed"):
        render_job.render_scene(scene, tmp_path / "changed", samples=1)
    assert not (tmp_path / "size").exists() and not (tmp_path / "changed").exists()


def test_photographs_that_cannot_be_matched(tmp_path):
    """A picture without a VIEW= or FISHEYE= line (and no lens given), a mirrored one, and a
    photograph with --camera-projection are one-line errors; nothing is written."""
    scene = _direction_sky()
    bare = tmp_path / "bare.hdr"
    write_hdr(bare, np.ones((H, W, 3), np.float32), [])
    with pytest.raises(SkylightError, match="lens_calibration"):
        render_job.render_scene(scene, tmp_path / "a", samples=1,
                                match=PhotoMatch(str(bare), position_m=(0.0, 0.0, 0.0)))
    mirrored = FisheyeModel(W, H, Projection("equidistant", 180), mirrored=True)
    flipped = tmp_path / "mirrored.hdr"
    write_hdr(flipped, np.ones((H, W, 3), np.float32), [fisheye_header_line(mirrored)])
    with pytest.raises(SkylightError, match="mirrored"):
        render_job.render_scene(scene, tmp_path / "b", samples=1,
                                match=PhotoMatch(str(flipped), position_m=(0.0, 0.0, 0.0)))
    photo = _radiance_photo(tmp_path, CASES["angular"])
    with pytest.raises(SkylightError, match="--camera-projection"):
        render_job.render_scene(scene, tmp_path / "c", samples=1,
                                camera_projection="perspective",
                                match=PhotoMatch(str(photo)))
    assert not any((tmp_path / name).exists() for name in "abc")
