"""The daylight-materials check, against Cycles itself and the files of other tools.

References: Cycles' own furnace (a sensor facing down 1 m over an endless floor of the material
under a uniform sky of radiance 1 reads pi K rho, rho the floor's hemispherical-hemispherical
albedo, by reciprocity), so a reflectance the check states is the one the renderer uses; the
analytic Fresnel average of a dielectric (0.0918 at n = 1.5) for the smooth coat; Radiance's and
Rec.709's published luminance weights; an OBJ (with its MTL) and a glTF written here and read
by Blender's own importers (wm.obj_import, import_scene.gltf), with the flags their materials
must raise; IES LM-83's 80/50/20 % read back by the furnace after they are applied. skylight's
Radiance node groups against Radiance itself (rtrace, from pyradiance, on a plate of the same
material line under a uniform sky, and a ray through a glass pane at normal incidence), against
the sample office's measured reflectances and glazing transmittance (its spec) and in Cycles'
furnace; Radiance rooms imported by skylight and checked against rtrace on their materials.
"""

import base64
import json
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

from skylight_addon.core.constants import K_LM_PER_W
from skylight_addon.core.materials_check import (MaterialFacts, SurfaceFacts, check_material,
                                                 check_materials, coat_albedo,
                                                 fresnel_hemispherical, lm83_role)


def test_weightings_coat_and_roles_against_published_values():
    """A saturated red's reflectance by Radiance's weights 0.265/0.670/0.065 and Rec.709's
    0.2126/0.7152/0.0722; the smooth coat's albedo equals the Fresnel average at n = 1.5
    (0.0918, e.g. Walter et al. 2007's tables) and falls with roughness; roles from IFC class
    names and from orientation."""
    red = check_material(MaterialFacts("red", "diffuse", (0.6, 0.1, 0.05)))
    assert red["reflectance"]["radiance"] == pytest.approx(0.265 * 0.6 + 0.67 * 0.1 + 0.065 * 0.05)
    assert red["reflectance"]["blender_rec709"] == pytest.approx(
        0.2126 * 0.6 + 0.7152 * 0.1 + 0.0722 * 0.05)
    assert fresnel_hemispherical(1.5) == pytest.approx(0.0918, abs=2e-4)
    assert coat_albedo(0.0, 1.5) == pytest.approx(fresnel_hemispherical(1.5), rel=1e-3)
    assert coat_albedo(1.0, 1.5) < coat_albedo(0.5, 1.5) < coat_albedo(0.1, 1.5)
    assert lm83_role("IfcWallStandardCase:Basic Wall", None) == "wall"
    assert lm83_role("IfcSlab Floor:Generic 300mm", None) == "floor"
    assert lm83_role("Paint 7", SurfaceFacts(20.0, 0.9, 0.0, 0.1)) == "ceiling"
    assert lm83_role("Paint 7", SurfaceFacts(20.0, 0.4, 0.4, 0.2)) is None


def test_flags_a_daylight_study_questions():
    """Emission, a reflectance over 0.9, rough or refracting glass, a glass-named opaque
    material, and a scene without glazing are each flagged; a clear Transparent pane is not."""
    report = check_materials([
        MaterialFacts("lamp", "emission", (1, 1, 1), emission=(3, 3, 3)),
        MaterialFacts("snow", "diffuse", (0.95, 0.95, 0.95)),
        MaterialFacts("Glass", "principled", (1, 1, 1), transmission=1.0, roughness=0.3),
        MaterialFacts("pane", "glass", (1, 1, 1), roughness=0.0, ior=1.52),
        MaterialFacts("window pane", "diffuse", (0.3, 0.3, 0.3))])
    flags = {r["name"]: " ".join(r["flags"]) for r in report["materials"]}
    assert "emits light" in flags["lamp"] and "above 0.9" in flags["snow"]
    assert "glossy glass" in flags["Glass"] and "refracts" in flags["pane"]
    assert "named like glazing but opaque" in flags["window pane"]
    assert report["flags"] == []
    clear = check_materials([MaterialFacts("clear", "transparent", (0.8, 0.8, 0.8)),
                             MaterialFacts("wall", "diffuse", (0.5, 0.5, 0.5))])
    assert clear["flagged"] == 0 and clear["glazing"] == ["clear"]
    assert clear["materials"][0]["transmittance"]["blender_rec709"] == pytest.approx(0.8)
    opaque = check_materials([MaterialFacts("wall", "diffuse", (0.5, 0.5, 0.5))])
    assert "missing glazing" in opaque["flags"][0]


def _furnace(bpy, material):
    """Cycles' reading of ``material``'s reflectance: a sensor 1 m over a 4 km floor of it
    under a uniform world of radiance 1 reads pi K rho (the scene's other objects hidden)."""
    from skylight_addon.blender.render_setup import configure_measurement_render
    from skylight_addon.blender.sensor_bake import measure_illuminance

    scene = bpy.context.scene
    for obj in scene.objects:
        obj.hide_render = obj.name != "furnace floor"
    if scene.world is None:
        scene.world = bpy.data.worlds.new("uniform")
    if bpy.app.version < (5, 0, 0):
        scene.world.use_nodes = True
    background = scene.world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    background.inputs["Strength"].default_value = 1.0
    configure_measurement_render(scene, 16, seed=3)
    floor = bpy.data.objects.get("furnace floor")
    if floor is None:
        mesh = bpy.data.meshes.new("furnace floor")
        mesh.from_pydata([(-2e3, -2e3, 0), (2e3, -2e3, 0), (2e3, 2e3, 0), (-2e3, 2e3, 0)], [],
                         [(0, 1, 2, 3)])
        floor = bpy.data.objects.new("furnace floor", mesh)
        scene.collection.objects.link(floor)
    floor.data.materials.clear()
    floor.data.materials.append(material)
    lux = measure_illuminance(scene, [(0.0, 0.0, 1.0)], [(0.0, 0.0, -1.0)], samples=4096)[0]
    return lux / (np.pi * K_LM_PER_W)


@pytest.mark.blender
@pytest.mark.parametrize("base, roughness, level, metallic", [
    ((0.5, 0.5, 0.5), 0.5, 0.5, 0.0), ((0.2, 0.2, 0.2), 0.1, 0.5, 0.0),
    ((0.7, 0.3, 0.1), 1.0, 0.5, 0.0), ((0.8, 0.8, 0.8), 0.5, 0.0, 0.0),
    ((0.6, 0.6, 0.6), 0.3, 1.0, 0.0)])
def test_reflectance_is_what_cycles_reflects(blank_blender, base, roughness, level, metallic):
    """Principled BSDFs of several bases, roughnesses and specular levels: the check's
    Rec.709 reflectance equals Cycles' furnace reading within 1 % (its noise at 4096 samples
    is 0.1 %)."""
    from skylight_addon.blender.materials_check import material_facts

    bpy = blank_blender
    material = bpy.data.materials.new("principled")
    if bpy.app.version < (5, 0, 0):
        material.use_nodes = True
    node = material.node_tree.nodes["Principled BSDF"]
    node.inputs["Base Color"].default_value = (*base, 1.0)
    node.inputs["Roughness"].default_value = roughness
    node.inputs["Specular IOR Level"].default_value = level
    node.inputs["Metallic"].default_value = metallic
    stated = check_material(material_facts(material))["reflectance"]["blender_rec709"]
    assert stated == pytest.approx(_furnace(bpy, material), rel=0.01)


def _obj_model(folder):
    """A 4 x 4 x 3 m room as an OBJ (Y up, as OBJ files are) with its MTL: a tiled floor, a
    ceiling painted 0.95 (too bright), grey walls, a window of d 0.2 and a glowing panel."""
    vertices = [(0, 0, 0), (4, 0, 0), (4, 0, -4), (0, 0, -4), (0, 3, 0), (4, 3, 0), (4, 3, -4),
                (0, 3, -4), (1, 1, 0), (3, 1, 0), (3, 2, 0), (1, 2, 0), (1.5, 2.9, -1.5),
                (2.5, 2.9, -1.5), (2.5, 2.9, -2.5), (1.5, 2.9, -2.5)]
    faces = {"Floor_Tile": [(1, 4, 3, 2)], "ceiling_paint": [(5, 6, 7, 8)],
             "WhiteWall": [(1, 2, 6, 5), (2, 3, 7, 6), (3, 4, 8, 7), (4, 1, 5, 8)],
             "window_glass": [(9, 10, 11, 12)], "lamp": [(13, 16, 15, 14)]}
    lines = ["mtllib room.mtl"] + [f"v {x} {y} {z}" for x, y, z in vertices] + ["o room"]
    for name, quads in faces.items():
        lines.append(f"usemtl {name}")
        lines += ["f " + " ".join(map(str, q)) for q in quads]
    (folder / "room.obj").write_text("\n".join(lines) + "\n")
    (folder / "room.mtl").write_text(
        "newmtl Floor_Tile\nKd 0.3 0.25 0.2\nnewmtl ceiling_paint\nKd 0.95 0.95 0.95\n"
        "newmtl WhiteWall\nKd 0.6 0.6 0.6\nnewmtl window_glass\nKd 0.9 0.9 0.9\nd 0.2\n"
        "illum 4\nNi 1.52\nnewmtl lamp\nKd 0.8 0.8 0.8\nKe 5 5 5\n")
    return folder / "room.obj"


def _gltf_model(folder):
    """A glTF 2.0 file (one buffer, embedded) of three quads: a wall of base colour factor
    (0.4, 0.45, 0.5), a glass of KHR_materials_transmission 0.9 and roughness 0.3, and an
    emissive sign."""
    quads = [[(0, 0, 0), (4, 0, 0), (4, 3, 0), (0, 3, 0)],          # wall facing +z (glTF Y up)
             [(1, 1, 0.01), (3, 1, 0.01), (3, 2, 0.01), (1, 2, 0.01)],
             [(0, 2.5, 0.02), (0.5, 2.5, 0.02), (0.5, 2.9, 0.02), (0, 2.9, 0.02)]]
    blob, views, accessors, primitives = b"", [], [], []
    for k, quad in enumerate(quads):
        positions = struct.pack("<12f", *[c for v in quad for c in v])
        indices = struct.pack("<6H", 0, 1, 2, 0, 2, 3)
        for data, target in ((positions, 34962), (indices, 34963)):
            views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data),
                          "target": target})
            blob += data + b"\0" * (-len(data) % 4)
        lo, hi = np.min(quad, axis=0).tolist(), np.max(quad, axis=0).tolist()
        accessors += [{"bufferView": 2 * k, "componentType": 5126, "count": 4, "type": "VEC3",
                       "min": lo, "max": hi},
                      {"bufferView": 2 * k + 1, "componentType": 5123, "count": 6,
                       "type": "SCALAR"}]
        primitives.append({"attributes": {"POSITION": 2 * k}, "indices": 2 * k + 1,
                           "material": k})
    materials = [
        {"name": "Concrete wall", "pbrMetallicRoughness": {
            "baseColorFactor": [0.4, 0.45, 0.5, 1.0], "metallicFactor": 0.0,
            "roughnessFactor": 0.9}},
        {"name": "Glazing", "pbrMetallicRoughness": {
            "baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0,
            "roughnessFactor": 0.3},
         "extensions": {"KHR_materials_transmission": {"transmissionFactor": 0.9}}},
        {"name": "Exit sign", "emissiveFactor": [0.0, 1.0, 0.0],
         "pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.1, 0.1, 1.0],
                                  "metallicFactor": 0.0}}]
    document = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
                "nodes": [{"mesh": 0, "name": "facade"}],
                "meshes": [{"primitives": primitives}], "materials": materials,
                "extensionsUsed": ["KHR_materials_transmission"],
                "buffers": [{"byteLength": len(blob), "uri": "data:application/octet-stream;"
                             "base64," + base64.b64encode(blob).decode()}],
                "bufferViews": views, "accessors": accessors}
    path = folder / "facade.gltf"
    path.write_text(json.dumps(document))
    return path


def _check(capsys, *argv):
    from skylight_addon.cli import main as cli_main

    status = cli_main(["check-materials", *map(str, argv)])
    out, err = capsys.readouterr()
    return status, (json.loads(out.strip().splitlines()[-1]) if status == 0 else None), err


@pytest.mark.blender
def test_obj_through_blender_s_importer(blank_blender, tmp_path, capsys):
    """The OBJ read by wm.obj_import: each Kd's reflectance (the importer gives no specular
    coat: Kd itself, by both weightings), the 0.95 ceiling and the lamp's Ke (where the
    importer makes it emit) flagged, the d 0.2
    window transmitting 0.8 by its alpha (flagged a cut-out), roles from names and faces; with
    --apply-lm83 the saved scene's ceiling, walls and floor read 0.8, 0.5 and 0.2 in Cycles'
    furnace (1 %)."""
    model = _obj_model(tmp_path)
    status, report, err = _check(capsys, model)
    assert status == 0
    by_name = {r["name"]: r for r in report["materials"]}
    floor = by_name["Floor_Tile"]
    assert floor["reflectance"]["radiance"] == pytest.approx(0.265 * 0.3 + 0.67 * 0.25
                                                             + 0.065 * 0.2, abs=1e-6)
    assert floor["role"] == "floor" and by_name["WhiteWall"]["role"] == "wall"
    assert by_name["ceiling_paint"]["role"] == "ceiling"
    assert "above 0.9" in " ".join(by_name["ceiling_paint"]["flags"])
    # Blender 5's importer makes Ke emit (strength 1); 4.2's sets the colour at strength 0
    lamp = blank_blender.data.materials["lamp"].node_tree.nodes["Principled BSDF"]
    emits = lamp.inputs["Emission Strength"].default_value > 0
    assert ("emits light" in " ".join(by_name["lamp"]["flags"])) == emits
    assert ("emits light" in err) == emits and "ceiling_paint" in err
    window = by_name["window_glass"]
    assert window["glazing"] and window["transmittance"]["blender_rec709"] == pytest.approx(0.8)
    out = tmp_path / "lm83.blend"
    status, applied, _ = _check(capsys, model, "--apply-lm83", "--out", out)
    assert status == 0 and out.is_file()
    roles = {c["name"]: c["role"] for c in applied["lm83_applied"]}
    assert roles == {"Floor_Tile": "floor", "ceiling_paint": "ceiling", "WhiteWall": "wall",
                     **({} if emits else {"lamp": "ceiling"})}  # a panel facing down
    bpy = blank_blender
    bpy.ops.wm.open_mainfile(filepath=str(out))
    for name, rho in (("ceiling_paint", 0.8), ("WhiteWall", 0.5), ("Floor_Tile", 0.2)):
        assert _furnace(bpy, bpy.data.materials[name]) == pytest.approx(rho, rel=0.01), name


@pytest.mark.blender
def test_gltf_through_blender_s_importer(blank_blender, tmp_path, capsys):
    """The glTF read by import_scene.gltf: the wall's base colour factor as its base under the
    importer's specular coat (Cycles' furnace agrees within 1 %), the rough transmission 0.9
    flagged glossy glass, the emissive sign flagged."""
    status, report, _ = _check(capsys, _gltf_model(tmp_path))
    assert status == 0
    by_name = {r["name"]: r for r in report["materials"]}
    assert "glossy glass" in " ".join(by_name["Glazing"]["flags"])
    assert by_name["Glazing"]["glazing"]
    assert "emits light" in " ".join(by_name["Exit sign"]["flags"])
    wall = by_name["Concrete wall"]
    assert wall["role"] == "wall" and not wall["flags"]
    bpy = blank_blender
    assert _furnace(bpy, bpy.data.materials["Concrete wall"]) == pytest.approx(
        wall["reflectance"]["blender_rec709"], rel=0.01)


@pytest.mark.blender
def test_operators_and_panel(blank_blender, tmp_path):
    """Check Materials fills the panel's table; Apply LM-83 (undoable) changes the walls; a
    scene without materials is a reported error, not a traceback."""
    from skylight_addon.blender import materials_check, register_modules, unregister_modules

    bpy = blank_blender
    register_modules([materials_check])
    try:
        with pytest.raises(RuntimeError, match="no meshes with materials"):  # its ERROR report
            bpy.ops.skylight.check_materials()
        bpy.ops.wm.obj_import(filepath=str(_obj_model(tmp_path)))
        assert bpy.ops.skylight.check_materials() == {"FINISHED"}
        table = materials_check._last_check[bpy.context.scene.name]
        assert len(table["materials"]) == 5
        assert bpy.ops.skylight.apply_lm83_reflectances() == {"FINISHED"}
        node = bpy.data.materials["WhiteWall"].node_tree.nodes["Principled BSDF"]
        assert node.inputs["Base Color"].default_value[0] == pytest.approx(0.5)
        assert "SKYLIGHT_PT_materials_check" in dir(bpy.types)
    finally:
        unregister_modules([materials_check])


@pytest.mark.blender
def test_command_line_refuses_what_would_lose_input(tmp_path, capsys):
    """--apply-lm83 without --out, --out over the input, and a suffix no importer reads: exit 2,
    one line each, nothing written."""
    model = _obj_model(tmp_path)
    for argv, text in (([model, "--apply-lm83"], "give --out"),
                       ([tmp_path / "room.blend", "--apply-lm83", "--out", tmp_path / "room.blend"],
                        "is the input"),
                       ([tmp_path / "room.ifc"], ".blend, .obj, .gltf or .glb")):
        (tmp_path / "room.blend").touch()
        status, _, err = _check(capsys, *argv)
        assert status == 2 and text in err and len(err.strip().splitlines()) == 1


ROOT = Path(__file__).resolve().parents[1]
#: Radiance material lines checked against rtrace: pure and rough plastic, rough and pure metal,
#: trans with a pure specular part (Radiance's Fresnel estimate), mirror, glass at n = 1.52
#: (coloured) and at n = 1.7.
RADIANCE_LINES = ["plastic 0 0 5 0.22 0.2 0.18 0.02 0.05", "plastic 0 0 5 0.5 0.45 0.4 0.05 0",
                  "metal 0 0 5 0.8 0.8 0.75 0.9 0", "metal 0 0 5 0.8 0.8 0.82 0.9 0.2",
                  "trans 0 0 7 0.8 0.8 0.8 0.04 0 0.6 0.5", "mirror 0 0 3 0.85 0.85 0.85",
                  "glass 0 0 3 0.88 0.88 0.88", "glass 0 0 3 0.96 0.9 0.8",
                  "glass 0 0 4 0.9 0.9 0.9 1.7"]


def _rtrace_plate(line, folder):
    """Radiance's (reflectance, transmittance) of a 1 km plate of the material ``line``, by its
    0.265/0.670/0.065 weighting: for glass a ray at normal incidence reflected from the pane
    under a uniform sky of radiance 1 (black below) and one through it; otherwise the
    irradiance 0.5 m above (facing down) and below (facing up) over pi (rtrace -I -ab 2)."""
    radiance = pytest.importorskip("scripts.validation.radiance")
    if radiance.radiance_dir() is None:
        pytest.skip("pyradiance is not installed")
    kind, rest = line.split()[0], " ".join(line.split()[1:])
    (folder / "plate.rad").write_text(
        "void glow sky_glow 0 0 4 1 1 1 0\nsky_glow source sky 0 0 4 0 0 1 180\n"
        f"void {kind} plate_mat {rest}\n"
        "plate_mat polygon plate 0 0 12 -500 -500 0 500 -500 0 500 500 0 -500 500 0\n")
    octree = radiance.oconv([folder / "plate.rad"], folder / "plate.oct")
    glass = kind == "glass"
    rays = "0 0 1 0 0 -1\n0 0 -1 0 0 1\n" if glass else "0 0 0.5 0 0 -1\n0 0 -0.5 0 0 1\n"
    options = ["-ab", "0"] if glass else ["-I", "-ab", "2", "-ad", "8192", "-aa", "0"]
    out = subprocess.run([radiance.radiance_tool("rtrace"), "-h", *options, "-lw", "1e-6",
                          "-u+", str(octree)], input=rays, capture_output=True, text=True,
                         check=True, env=radiance.radiance_env()).stdout
    e = np.array(out.split(), dtype=float).reshape(-1, 3) @ np.array([0.265, 0.670, 0.065])
    return tuple(e) if glass else tuple(e / np.pi)


def _spec_of(line, name):
    from skylight_addon.core.radiance import MaterialSpec

    words = line.split()
    kind, r = words[0], [float(w) for w in words[4:]]
    if kind == "glass":
        return MaterialSpec("glass", name, tuple(r[:3]), index=r[3] if len(r) == 4 else 1.52)
    if kind == "mirror":
        return MaterialSpec("mirror", name, tuple(r[:3]))
    return MaterialSpec(kind, name, tuple(r[:3]), *r[3:])


@pytest.mark.blender
def test_radiance_groups_read_as_rtrace_reads_them(blank_blender, tmp_path):
    """Each Radiance node group, read from its group node's inputs, states Radiance's own
    numbers (rtrace on the same material line, Radiance's weighting): the hemispherical
    reflectance (and a trans's transmittance) within 0.003; a glass's normal-incidence
    transmittance and reflectance within 1e-4 (rtrace traces them exactly). A rough metal's
    Cycles lobe (single-scattering Beckmann) keeps 98 % of Radiance's: within 2 %, and the
    furnace test below pins Cycles' value. Glass and trans are glazing, never flagged; a
    renamed group is still known by the material's kind."""
    from skylight_addon.blender.materials import radiance_material
    from skylight_addon.blender.materials_check import material_facts

    for k, line in enumerate(RADIANCE_LINES):
        record = check_material(material_facts(radiance_material(_spec_of(line, f"m{k}"))))
        rho, tau = record["reflectance"]["radiance"], record["transmittance"]["radiance"]
        theirs = _rtrace_plate(line, tmp_path)
        if line.startswith("glass"):
            assert (rho, tau) == pytest.approx(theirs, abs=1e-4), line
        elif line.startswith("metal") and not line.endswith(" 0"):
            assert rho == pytest.approx(theirs[0], rel=0.02), line
        else:
            assert (rho, tau) == pytest.approx(theirs, abs=3e-3), line
        assert record["glazing"] == line.startswith(("glass", "trans")), line
        assert record["flags"] == [], line
        assert record["shader"] == "radiance " + line.split()[0]
    blank_blender.data.node_groups["Radiance glass"].name = "Pane"  # known by its property
    pane = check_material(material_facts(blank_blender.data.materials["m6"]))
    assert pane["glazing"] and pane["transmittance"]["radiance"] == pytest.approx(0.8078, abs=1e-4)


@pytest.mark.blender
def test_radiance_groups_in_cycles_furnace_and_lm83(blank_blender):
    """Cycles' furnace on the group materials reads the check's Rec.709 reflectance within 1 %
    (a rough metal, whose Beckmann lobe loses 1.8 %; a pure plastic with Radiance's Fresnel
    estimate); Apply LM-83 sets a specular plastic wall's Color input (darker than 0.5, under
    its specular part) so that the furnace reads 0.5, a light is flagged and kept."""
    from skylight_addon.blender.materials import radiance_material
    from skylight_addon.blender.materials_check import apply_lm83, check_scene, material_facts
    from skylight_addon.core.radiance import MaterialSpec

    bpy = blank_blender
    for line in ("metal 0 0 5 0.8 0.8 0.82 0.9 0.2", "plastic 0 0 5 0.5 0.45 0.4 0.05 0"):
        material = radiance_material(_spec_of(line, line.split()[0]))
        stated = check_material(material_facts(material))["reflectance"]["blender_rec709"]
        assert _furnace(bpy, material) == pytest.approx(stated, rel=0.01), line
    bpy.data.objects.remove(bpy.data.objects["furnace floor"])
    wall = radiance_material(MaterialSpec("plastic", "wall paint", (0.7, 0.6, 0.5), 0.05, 0.0))
    lamp = radiance_material(MaterialSpec("light", "panel", (5.0, 5.0, 5.0)), "lamp")
    for name, material in (("wall", wall), ("panel", lamp)):
        mesh = bpy.data.meshes.new(name)
        mesh.from_pydata([(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)], [], [(0, 1, 2, 3)])
        mesh.materials.append(material)
        bpy.context.scene.collection.objects.link(bpy.data.objects.new(name, mesh))
    report = {r["name"]: r for r in check_scene(bpy.context.scene)["materials"]}
    assert "emits light" in " ".join(report["lamp"]["flags"]) and report["lamp"]["role"] is None
    changed = apply_lm83(bpy.context.scene)
    assert [c["name"] for c in changed] == ["wall paint"]
    colour = wall.node_tree.nodes["Group"].inputs["Color"].default_value
    assert colour[0] == colour[1] == colour[2] < 0.5
    assert _furnace(bpy, wall) == pytest.approx(0.5, rel=0.01)


@pytest.mark.blender
def test_sample_office_states_its_spec(blank_blender, tmp_path, capsys):
    """check-materials on the committed sample office: every material's reflectance is the
    spec's measured diffuse reflectance (Lambertian plastic, both weightings), the glazing is
    found with the spec's visible transmittance 0.73 and nothing is flagged; after
    --apply-lm83 the ceiling tiles read 0.8 in Cycles' furnace (1 %)."""
    spec = json.loads((ROOT / "scripts" / "office_spec.json").read_text())
    office = ROOT / "sample_blends" / "office.blend"
    status, report, _ = _check(capsys, office)
    assert status == 0 and report["flags"] == [] and report["flagged"] == 0
    assert report["glazing"] == ["glazing"]
    tau = spec["window"]["glazing"]["visible_transmittance"]
    for record in report["materials"]:
        if record["name"] == "glazing":
            expected = {"reflectance": 0.0, "transmittance": tau}
        else:
            rho = spec["materials"][record["name"]]["diffuse"]
            expected = {"reflectance": rho, "transmittance": 0.0}
        for key, value in expected.items():
            for weighting in ("blender_rec709", "radiance"):
                assert record[key][weighting] == pytest.approx(value, abs=1e-6), record["name"]
    out = tmp_path / "lm83.blend"
    status, applied, _ = _check(capsys, office, "--apply-lm83", "--out", out)
    roles = {c["name"]: c["role"] for c in applied["lm83_applied"]}
    assert status == 0 and roles["ceiling_tiles"] == "ceiling" and roles["floor"] == "floor"
    assert "glazing" not in roles
    bpy = blank_blender
    bpy.ops.wm.open_mainfile(filepath=str(out))
    ceiling = bpy.data.materials["ceiling_tiles"]
    assert ceiling["skylight_diffuse_reflectance"] == pytest.approx(0.8)
    assert _furnace(bpy, ceiling) == pytest.approx(0.8, rel=0.01)


@pytest.mark.blender
@pytest.mark.parametrize("case", ["glass_metal", "trans_mirror"])
def test_imported_radiance_room(blank_blender, tmp_path, capsys, case):
    """A Radiance room (scripts/validation/rooms.py) imported by skylight and saved, then
    check-materials: the glass or trans pane is the scene's glazing, and every material states
    what rtrace reads of a plate of its own line in the room's materials.rad (as in the test
    above: 0.003, a rough metal's Cycles lobe within 2 %)."""
    from skylight_addon.blender.radiance_import import import_radiance
    from scripts.validation.rooms import write_room

    scene_rad, points = write_room(tmp_path / "room", case)
    bpy = blank_blender
    import_radiance(bpy.context.scene, [str(scene_rad)], [str(points)])
    saved = tmp_path / "room.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(saved))
    status, report, _ = _check(capsys, saved)
    assert status == 0 and report["glazing"] == ["pane_mat"] and report["flags"] == []
    words = (scene_rad.parent / "materials.rad").read_text().split()
    lines = {}
    for k, word in enumerate(words):
        if word in ("plastic", "metal", "trans", "glass", "mirror") and words[k - 1] == "void":
            count = int(words[k + 4])
            lines[words[k + 1]] = " ".join([word, "0 0"] + words[k + 4:k + 5 + count])
    by_name = {r["name"]: r for r in report["materials"]}
    assert set(by_name) <= set(lines) | {"shelf_mat"}
    for name, record in by_name.items():
        line = lines.get(name, lines.get("fin_mat"))
        theirs = _rtrace_plate(line, tmp_path)
        rho, tau = record["reflectance"]["radiance"], record["transmittance"]["radiance"]
        if line.startswith("glass"):
            assert (rho, tau) == pytest.approx(theirs, abs=1e-4), name
        elif line.startswith("metal"):
            assert rho == pytest.approx(theirs[0], rel=0.02), name
        else:
            assert (rho, tau) == pytest.approx(theirs, abs=3e-3), name
