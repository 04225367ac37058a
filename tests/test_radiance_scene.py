"""Reading Radiance scenes: skylight's reader against Radiance's own xform, the geometry against
analytic surfaces, and hostile files.

References: Radiance's ``xform`` program (pyradiance) expands the same ``!xform`` lines and
prints the primitives it makes; the reader must give the same surfaces (names, modifiers,
coordinates). Tessellation is checked against the analytic sphere, cone and ring.
"""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from skylight_addon.core.errors import SkylightError
from skylight_addon.core.radiance import (MaterialSpec, ReadLimits, material_spec, read_points,
                                          read_scene, surface_polygons)
from skylight_addon.core.radiance.geometry import meshes_by_material, segments_for
from scripts.validation.rooms import write_room


def _radiance_bin():
    from scripts.validation.radiance import radiance_dir

    folder = radiance_dir()
    if folder is None:
        pytest.skip("pyradiance is not installed")
    return folder / "bin"


def _radiance_surfaces(text):
    """(type, name, modifier, reals) of each surface in Radiance's printed primitives."""
    words = [w for line in text.splitlines() if not line.startswith("#") for w in line.split()]
    out, i = [], 0
    while i < len(words):
        modifier, kind, name = words[i:i + 3]
        i += 3
        if kind == "alias":
            i += 1
            continue
        n = int(words[i]); i += 1 + n
        n = int(words[i]); i += 1 + n
        n = int(words[i])
        reals = np.array(words[i + 1:i + 1 + n], dtype=float)
        i += 1 + n
        if kind in ("polygon", "sphere", "bubble", "cone", "cup", "cylinder", "tube", "ring"):
            out.append((kind, name, modifier, reals))
    return out


@pytest.mark.parametrize("case", ["glass_metal", "trans_mirror"])
def test_scene_matches_radiance_xform(tmp_path, case):
    """The hand-made multi-file room read by skylight equals Radiance's own expansion of it
    (``xform scene.rad`` runs its !xform lines): the same surfaces in the same order, names,
    modifiers and coordinates to 1e-9 m."""
    folder = _radiance_bin()
    scene_rad, _ = write_room(tmp_path, case)
    env = dict(os.environ, PATH=os.pathsep.join((str(folder), os.environ.get("PATH", ""))))
    text = subprocess.run([str(folder / "xform"), "scene.rad"], cwd=tmp_path, env=env,
                          check=True, capture_output=True, text=True).stdout
    theirs = _radiance_surfaces(text)
    ours = read_scene([scene_rad]).surfaces
    assert [(s.type, s.name, s.material.name) for s in ours] == \
        [(t[0], t[1], t[2]) for t in theirs]
    for s, t in zip(ours, theirs):
        np.testing.assert_allclose(s.reals, t[3], atol=1e-9)


def test_xform_options_match_radiance_xform(tmp_path):
    """Arrays (nested), iterations, rotations about each axis, scale, mirrors, -n and -m:
    the same surfaces as Radiance's xform prints for the same arguments."""
    folder = _radiance_bin()
    (tmp_path / "part.rad").write_text(
        "void plastic m 0 0 5 .5 .5 .5 0 0\nvoid plastic other 0 0 5 .2 .2 .2 0 0\n"
        "m polygon p 0 0 12 0 0 0 1 0 0 1 2 0 0 2 0.5\nm sphere s 0 0 4 1 2 3 0.5\n"
        "m cone c 0 0 8 0 0 0 0 0 1 0.5 0.2\nm ring r 0 0 8 1 1 1 0 0 1 0.1 0.3\n")
    cases = [["-n", "a", "-a", "3", "-t", "1", "0", "0", "-a", "2", "-rz", "30", "-i", "2",
              "-rx", "15"],
             ["-mx", "-s", "2", "-ry", "40", "-t", "0.5", "-1", "2"],
             ["-m", "other", "-my", "-mz", "-rz", "-75", "-s", "0.3"]]
    for args in cases:
        text = subprocess.run([str(folder / "xform"), *args, "part.rad"], cwd=tmp_path,
                              check=True, capture_output=True, text=True).stdout
        (tmp_path / "top.rad").write_text("!xform " + " ".join(args) + " part.rad\n"
                                          "void plastic other 0 0 5 .2 .2 .2 0 0\n")
        ours = read_scene([tmp_path / "top.rad"]).surfaces
        theirs = _radiance_surfaces(text)
        assert [(s.type, s.name, s.material.name) for s in ours] == \
            [(t[0], t[1], t[2]) for t in theirs], args
        for s, t in zip(ours, theirs):
            np.testing.assert_allclose(s.reals, t[3], atol=1e-6, err_msg=str(args))


def test_syntax_comments_continuations_alias_and_void(tmp_path):
    """Comments, several primitives on a line, a continued command line, quoted strings,
    aliases (the latest definition wins) and void surfaces (left out with a note)."""
    (tmp_path / "b.rad").write_text("m polygon q 0 0 9 0 0 0 1 0 0 0 1 0\n")
    (tmp_path / "a.rad").write_text(
        "# materials\nvoid plastic m 0 0 5 .1 .1 .1 0 0  # first\n"
        "void plastic m 0 0 5 .3 .3 .3 0 0\nvoid alias wall m\n"
        "wall polygon p 0 0 9 0 0 0 1 0 0 0 1 0 void sphere v 0 0 4 0 0 0 1\n"
        "!xform -t 1 2 \\\n 3 b.rad\n"
        'void mirror shiny 1 "alt mat" 0 3 .9 .9 .9\nshiny ring disk 0 0 8 0 0 0 0 0 1 0 1\n')
    scene = read_scene([tmp_path / "a.rad"])
    assert [(s.name, s.material.name) for s in scene.surfaces] == \
        [("p", "wall"), ("q", "m"), ("disk", "shiny")]
    assert scene.surfaces[0].material.reals[0] == 0.3
    np.testing.assert_allclose(scene.surfaces[1].reals[:3], [1, 2, 3])
    assert scene.surfaces[2].material.strings == ("alt mat",)
    assert any("void" in note and "v" in note for note in scene.notes)


def test_no_other_command_is_run(tmp_path):
    """A command other than !xform is never run: one note names it and says why, and the file
    it would have made does not appear."""
    marker = tmp_path / "ran"
    (tmp_path / "a.rad").write_text(f"!touch {marker}\n!genbox m box 1 1 1 | xform -t 1 0 0\n"
                                    "void plastic m 0 0 5 .5 .5 .5 0 0\n")
    scene = read_scene([tmp_path / "a.rad"])
    assert not marker.exists()
    assert len(scene.notes) == 2
    assert scene.notes[0].startswith("a.rad:1: the command '!touch") and "not run" in \
        scene.notes[0]
    assert scene.notes[1].startswith("a.rad:2:")


@pytest.mark.parametrize("text, message", [
    ("void plastic m 0 0 5 .5 .5 .5 0\n", "a.rad:1: the primitive begun on line 1 ends"),
    ("void plastic m 0 0 5 .5 .5 nan 0 0\n", "a.rad:1: 'nan' is no finite number"),
    ("void plastic m 0 0 x\n", "a.rad:1: 'x' is no count"),
    ("m polygon p 0 0 9 0 0 0 1 0 0 0 1 0\n", "a.rad:1: p uses the modifier m, which is not"),
    ("void plastic m 0 0 5 .5 .5 .5 0 0\nm polygon p 0 0 6 0 0 0 1 0 0\n",
     "a.rad:2: polygon p has 6 real arguments"),
    ("void plastic m 0 0 5 .5 .5 .5 0 0\nm instance i 1 x.oct 0 0\n",
     "a.rad:2: instance i refers to an octree"),
    ("!xform -t 1 2 a.rad\n", "a.rad:1: xform -t a.rad: give a finite number"),
    ("!xform -t 0 0 0 a.rad\n", "includes itself"),
    ("!xform -q a.rad\n", "a.rad:1: xform option -q is not read"),
    ("!xform -t 0 0 0\n", "a.rad:1: this !xform names no file"),
    ("!xform -a 200 -t 1 0 0 -a 200 -t 0 1 0 b.rad\n", "a.rad:1: xform's arrays make 40,000"),
    ("!xform ../outside.rad\n", "is outside the scene's folder"),
    ("!xform missing.rad\n", "a.rad:1: scene file"),
    ('void plastic "m 0 0 5\n', "a.rad:1: a quote is not closed"),
])
def test_hostile_files_are_one_line_errors(tmp_path, text, message):
    """Each bad file is one SkylightError on one line that names the file and line."""
    (tmp_path / "scene").mkdir()
    (tmp_path / "outside.rad").write_text("")
    path = tmp_path / "scene" / "a.rad"
    path.write_text(text)
    (tmp_path / "scene" / "b.rad").write_text("")
    with pytest.raises(SkylightError) as err:
        read_scene([path])
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_limits_bound_size_count_and_depth(tmp_path):
    """Primitives, file size, the bytes read in all (an array reading a file again and again)
    and !xform nesting are bounded by ReadLimits."""
    (tmp_path / "a.rad").write_text("void plastic m 0 0 5 .5 .5 .5 0 0\n" * 5)
    with pytest.raises(SkylightError, match="more than 3 primitives"):
        read_scene([tmp_path / "a.rad"], ReadLimits(max_primitives=3))
    with pytest.raises(SkylightError, match="larger than"):
        read_scene([tmp_path / "a.rad"], ReadLimits(max_file_bytes=2 ** 20 // 2 ** 20 * 10))
    for k in range(6):
        (tmp_path / f"d{k}.rad").write_text(f"!xform -t 1 0 0 d{k + 1}.rad\n")
    (tmp_path / "d6.rad").write_text("")
    with pytest.raises(SkylightError, match="nests deeper than 3"):
        read_scene([tmp_path / "d0.rad"], ReadLimits(max_depth=3))
    (tmp_path / "part.rad").write_text("void plastic m 0 0 5 .5 .5 .5 0 0\n" * 40)
    (tmp_path / "array.rad").write_text("!xform -a 1000 -t 1 0 0 part.rad\n")
    with pytest.raises(SkylightError, match="array.rad:1.*pass 1 MiB in all"):
        read_scene([tmp_path / "array.rad"], ReadLimits(max_total_bytes=2 ** 20))
    (tmp_path / "bin.rad").write_bytes(b"#?RADIANCE\0\0\x01")
    with pytest.raises(SkylightError, match="binary file"):
        read_scene([tmp_path / "bin.rad"])


def test_named_files_outside_the_folder_are_read(tmp_path):
    """A file outside the scene's folder is read when it is named by the caller."""
    (tmp_path / "lib").mkdir()
    (tmp_path / "model").mkdir()
    (tmp_path / "lib" / "mat.rad").write_text("void plastic m 0 0 5 .5 .5 .5 0 0\n")
    (tmp_path / "model" / "room.rad").write_text("m sphere s 0 0 4 0 0 0 1\n")
    (tmp_path / "model" / "top.rad").write_text("!xform ../lib/mat.rad\n!xform room.rad\n")
    with pytest.raises(SkylightError, match="outside the scene's folder"):
        read_scene([tmp_path / "model" / "top.rad"])
    scene = read_scene([tmp_path / "model" / "top.rad", tmp_path / "lib" / "mat.rad"])
    assert [s.name for s in scene.surfaces] == ["s"]


def _surface(kind, reals):
    from skylight_addon.core.radiance.scene import Modifier, Surface

    return Surface(kind, "x", Modifier("plastic", "m", "void", (), (0.5,) * 3 + (0, 0), "t"),
                   (), np.asarray(reals, float), "t:1")


@pytest.mark.parametrize("tolerance", [0.01, 0.001])
def test_tessellation_within_chord_tolerance(tolerance):
    """Sphere, cone and ring facets lie within the tolerance of the analytic surface (vertices
    on it, face centres at most the tolerance inside), faces facing out (bubble and cup in)."""
    centre, radius = np.array([1.0, 2.0, 3.0]), 0.7
    for kind, sign in (("sphere", 1), ("bubble", -1)):
        vertices, faces = surface_polygons(_surface(kind, [*centre, radius]), tolerance)
        np.testing.assert_allclose(np.linalg.norm(vertices - centre, axis=1), radius)
        for face in faces:
            v = vertices[face]
            gap = radius - np.linalg.norm(v.mean(axis=0) - centre)
            assert -1e-12 <= gap <= tolerance
            normal = np.cross(v[1] - v[0], v[2] - v[0]) if len(set(map(tuple, v[:3]))) == 3 \
                else np.cross(v[2] - v[1], v[3] - v[1])
            assert sign * normal @ (v.mean(axis=0) - centre) > 0
    vertices, faces = surface_polygons(_surface("cone", [0, 0, 0, 0, 0, 2, 0.5, 0.25]),
                                       tolerance)
    n = segments_for(0.5, tolerance)
    assert 0.5 * (1 - np.cos(np.pi / n)) <= tolerance
    for face in faces:
        v = vertices[face]
        normal = np.cross(v[1] - v[0], v[2] - v[0])
        assert normal[:2] @ v.mean(axis=0)[:2] > 0
    vertices, faces = surface_polygons(_surface("ring", [0, 0, 1, 0, 0, 1, 0.2, 0.6]),
                                       tolerance)
    for face in faces:
        v = vertices[face]
        assert np.cross(v[1] - v[0], v[2] - v[0])[2] > 0
    with pytest.raises(SkylightError, match="coarser tolerance"):
        meshes_by_material([_surface("sphere", [0, 0, 0, 10.0])] * 3, 1e-5, max_faces=10000)


def test_material_specs_and_refusals():
    """Each Radiance material type maps to its kind with Radiance's arguments; emitters are
    refused by default, patterns noted, unknown types refused with a message."""
    from skylight_addon.core.radiance.scene import Modifier

    def mod(kind, reals, strings=()):
        return Modifier(kind, "x", "void", strings, tuple(reals), "f.rad:3")

    spec = material_spec(mod("trans", [0.5, 0.6, 0.7, 0.04, 0.1, 0.6, 0.5]))
    assert (spec.kind, spec.color, spec.specularity, spec.roughness, spec.transmissivity,
            spec.transmitted_specular) == ("trans", (0.5, 0.6, 0.7), 0.04, 0.1, 0.6, 0.5)
    assert material_spec(mod("glass", [0.9, 0.9, 0.9, 1.4])).index == 1.4
    assert material_spec(mod("dielectric", [0.9, 0.9, 0.9, 1.5, 0])).kind == "glass"
    assert material_spec(mod("metal", [0.8, 0.8, 0.8, 0.9, 0.05])).kind == "metal"
    assert material_spec(mod("mirror", [0.9, 0.9, 0.9])).kind == "mirror"
    with pytest.raises(SkylightError, match="f.rad:3: light x is a light source"):
        material_spec(mod("light", [10, 10, 10]))
    assert material_spec(mod("light", [10, 10, 10]), emitters="skip") is None
    assert material_spec(mod("glow", [1, 1, 1, 0]), emitters="emit").kind == "light"
    noted = material_spec(mod("plastic", [0.5] * 3 + [0, 0]), ["brightfunc dirt"])
    assert "brightfunc dirt left out" in noted.notes[0]
    with pytest.raises(SkylightError, match="does not evaluate patterns"):
        material_spec(mod("plastic", [0.5] * 3 + [0, 0]), ["brightfunc dirt"],
                      on_pattern="refuse")
    with pytest.raises(SkylightError, match="f.rad:3: BSDF x is a measured BSDF"):
        material_spec(mod("BSDF", [0]))
    with pytest.raises(SkylightError, match="has 4 real arguments"):
        material_spec(mod("plastic", [0.5, 0.5, 0.5, 0]))
    with pytest.raises(SkylightError, match="colour 1.5 is outside"):
        material_spec(mod("plastic", [1.5, 0.5, 0.5, 0, 0]))
    assert isinstance(spec, MaterialSpec)


def test_sensor_files(tmp_path):
    """.pts files: six numbers a line (spaces or commas, # comments); directions normalised;
    bad lines name the file and line."""
    path = tmp_path / "grid.pts"
    path.write_text("# grid\n1 2 0.8 0 0 2\n3,4,0.8, 0,1,0\n\n")
    points, normals = read_points(path)
    np.testing.assert_allclose(points, [[1, 2, 0.8], [3, 4, 0.8]])
    np.testing.assert_allclose(normals, [[0, 0, 1], [0, 1, 0]])
    for text, message in (("1 2 3 0 0\n", "grid.pts:1: expected six numbers"),
                          ("1 2 3 0 0 0\n", "grid.pts:1: the direction is zero"),
                          ("1 2 3 0 0 inf\n", "grid.pts:1: expected six"), ("", "no sensor")):
        path.write_text(text)
        with pytest.raises(SkylightError, match=message):
            read_points(path)
    with pytest.raises(SkylightError, match="not found"):
        read_points(Path(tmp_path / "none.pts"))
