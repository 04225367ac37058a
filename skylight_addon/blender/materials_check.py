"""The daylight-materials check in Blender: each material's nodes read into
``core.materials_check.MaterialFacts``, its faces into ``SurfaceFacts``, the check run, and IES
LM-83's default reflectances applied on request; the "Check Materials" and "Apply LM-83
Reflectances" operators and the Daylight tab's Materials panel.

What is read of a material: the shader node feeding its active Material Output's Surface
(Principled, Diffuse, Glossy, Transparent, Glass, Refraction, Translucent or Emission BSDF; a Mix
Shader is read as its heavier part, with a note). A colour socket linked to an Image Texture
gives the image's mean (scene-linear: an sRGB image is decoded first); one linked to a Multiply
mix of a texture and a colour (what the glTF importer makes of a texture and its factor) gives
their product; any other link is not read and its default value is used, with a flag. A material
without nodes is its viewport colour. A group node of skylight's Radiance materials
(``blender.materials``: the material's ``skylight_radiance`` kind, or the group's name) is read
from the group node's inputs, Radiance's own arguments (colour, specularity, roughness,
transmissivity, transmitted specularity, refractive index, radiance); LM-83 sets its Color.
Models that arrive through Blender's own importers (OBJ: ``wm.obj_import``; glTF:
``import_scene.gltf``; IFC through the Bonsai extension, saved as a .blend) carry Principled
BSDFs, which this reads.
"""

import addon_utils
import bpy
import numpy as np

from ..core.errors import SkylightError
from ..core.materials_check import (LM83_REFLECTANCE, MaterialFacts, SurfaceFacts,
                                    check_materials, lm83_applies, lm83_colour, lm83_role,
                                    role_shares)
from ..core.radiance.materials import GLASS_INDEX
from .materials import GROUP_NAMES
from .reporting import reports_errors
from .sensor_grids import is_sensor_grid
from .sidebar import DaylightPanel, order_of

_SHADERS = {"ShaderNodeBsdfPrincipled": "principled", "ShaderNodeBsdfDiffuse": "diffuse",
            "ShaderNodeBsdfGlossy": "glossy", "ShaderNodeBsdfAnisotropic": "glossy",
            "ShaderNodeBsdfTransparent": "transparent", "ShaderNodeBsdfGlass": "glass",
            "ShaderNodeBsdfRefraction": "refraction", "ShaderNodeBsdfTranslucent": "translucent",
            "ShaderNodeEmission": "emission"}
#: Most pixels of an image read for its mean (a larger one is read with a stride).
MAX_IMAGE_PIXELS = 1 << 20


def _srgb_to_linear(v):
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def _image_mean(image):
    """Mean scene-linear RGB of an image (None when it has no pixels)."""
    width, height = image.size
    if width * height == 0:
        return None
    pixels = np.empty(width * height * image.channels, dtype=np.float32)
    image.pixels.foreach_get(pixels)
    pixels = pixels.reshape(-1, image.channels)
    stride = max(1, len(pixels) // MAX_IMAGE_PIXELS)
    rgb = pixels[::stride, :3].astype(np.float64)
    if image.colorspace_settings.name.lower().startswith("srgb") and not image.is_float:
        rgb = _srgb_to_linear(rgb)
    return tuple(float(v) for v in rgb.mean(axis=0))


def _colour(socket, seen=0):
    """(RGB, source) of a colour socket: its value, an image's mean, a product, or not read."""
    if not socket.is_linked:
        return tuple(float(v) for v in socket.default_value[:3]), "value"
    node = socket.links[0].from_node
    if node.bl_idname == "ShaderNodeTexImage" and node.image is not None:
        mean = _image_mean(node.image)
        if mean is not None:
            return mean, "image"
    if seen < 4 and node.bl_idname in ("ShaderNodeMix", "ShaderNodeMixRGB") and getattr(
            node, "blend_type", "") == "MULTIPLY":
        colours = [s for s in node.inputs if s.type == "RGBA" and s.enabled]
        factor = next((s for s in node.inputs if s.name in ("Factor", "Fac") and s.enabled), None)
        if len(colours) == 2 and factor is not None and not factor.is_linked:
            (a, sa), (b, sb) = _colour(colours[0], seen + 1), _colour(colours[1], seen + 1)
            f = float(factor.default_value)
            rgb = tuple(x * (1 - f + f * y) for x, y in zip(a, b))
            return rgb, "image" if "image" in (sa, sb) else ("not read" if "not read" in (sa, sb)
                                                             else "value")
    return tuple(float(v) for v in socket.default_value[:3]), "not read"


def _value(node, *names, default=0.0):
    for name in names:
        socket = node.inputs.get(name)
        if socket is not None:
            return float(socket.default_value)
    return default


def _surface_node(material):
    tree = material.node_tree
    outputs = [n for n in tree.nodes if n.bl_idname == "ShaderNodeOutputMaterial"]
    output = next((n for n in outputs if n.is_active_output), outputs[0] if outputs else None)
    if output is None or not output.inputs["Surface"].is_linked:
        return None
    return output.inputs["Surface"].links[0].from_node


def _radiance_kind(material, node):
    """The Radiance kind of a group node (None for any other node): by the group's name
    (``Radiance metal``, ``Radiance metal.001``), or else by the material's
    ``skylight_radiance`` property where the group has that kind's inputs (a renamed group)."""
    if node is None or node.bl_idname != "ShaderNodeGroup" or node.node_tree is None:
        return None
    name = node.node_tree.name
    for kind, group in GROUP_NAMES.items():
        if name == group or name.startswith(group + "."):
            return kind
    kind = material.get("skylight_radiance")
    wanted = {"glass": "Transmissivity", "light": "Radiance"}.get(kind, "Color")
    return kind if kind in GROUP_NAMES and node.inputs.get(wanted) is not None else None


def _radiance_facts(material, node, kind, notes):
    """``MaterialFacts`` of a Radiance group node from its inputs (Radiance's arguments)."""
    colour_socket = node.inputs.get({"glass": "Transmissivity",
                                     "light": "Radiance"}.get(kind, "Color"))
    colour, source = _colour(colour_socket)
    facts = MaterialFacts(material.name, f"radiance {kind}", colour, colour_source=source,
                          notes=notes, roughness=_value(node, "Roughness"),
                          ior=_value(node, "Refractive Index", default=GLASS_INDEX),
                          specularity=_value(node, "Specularity"))
    if kind == "trans":
        facts.transmissivity = _value(node, "Transmissivity")
        facts.transmitted_specular = _value(node, "Transmitted Specular")
    if kind == "light":
        facts.emission = colour
    return facts


def material_facts(material):
    """``MaterialFacts`` of a Blender material (module doc)."""
    if material.node_tree is None or (bpy.app.version < (5, 0, 0) and not material.use_nodes):
        return MaterialFacts(material.name, "diffuse", tuple(material.diffuse_color[:3]))
    node, notes = _surface_node(material), []
    if node is not None and node.bl_idname == "ShaderNodeMixShader":
        fac = node.inputs[0]
        weight = 0.5 if fac.is_linked else float(fac.default_value)
        side = 2 if weight >= 0.5 else 1
        notes.append(f"mixed shader: read as its {'second' if side == 2 else 'first'} part "
                     f"(weight {max(weight, 1 - weight):.2f})")
        linked = node.inputs[side].links
        node = linked[0].from_node if linked else None
    kind = _radiance_kind(material, node)
    if kind is not None:
        return _radiance_facts(material, node, kind, notes)
    if node is None or node.bl_idname not in _SHADERS:
        name = "nothing" if node is None else node.bl_label
        return MaterialFacts(material.name, "unknown", (0.0, 0.0, 0.0), notes=notes + [
            f"surface is {name}: not read (no reflectance known)"])
    shader = _SHADERS[node.bl_idname]
    colour_socket = node.inputs.get("Base Color") or node.inputs.get("Color")
    colour, source = _colour(colour_socket)
    facts = MaterialFacts(material.name, shader, colour, colour_source=source, notes=notes,
                          roughness=_value(node, "Roughness"), ior=_value(node, "IOR", default=1.5))
    if shader == "principled":
        facts.metallic = _value(node, "Metallic")
        facts.transmission = _value(node, "Transmission Weight", "Transmission")
        facts.alpha = _value(node, "Alpha", default=1.0)
        facts.specular_level = _value(node, "Specular IOR Level", default=0.5)
        emission_colour, _ = _colour(node.inputs.get("Emission Color") or node.inputs["Emission"])
        strength = _value(node, "Emission Strength", default=1.0)
        facts.emission = tuple(strength * v for v in emission_colour)
    elif shader == "emission":
        facts.emission = tuple(_value(node, "Strength", default=1.0) * v for v in colour)
    if shader in ("transparent", "glass", "refraction", "translucent", "emission"):
        facts.roughness = _value(node, "Roughness")
    return facts


def surface_facts(scene):
    """{material name: SurfaceFacts} of the scene's renderable meshes (world-space areas and
    normals of their triangles); sensor grids are left out."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    parts = {}
    for instance in depsgraph.object_instances:
        obj = instance.object
        if obj.type != "MESH" or is_sensor_grid(obj.original) or obj.original.hide_render:
            continue
        slots = [s.material.name if s.material is not None else None for s in obj.material_slots]
        if not any(slots):
            continue
        mesh = obj.to_mesh()
        try:
            mesh.calc_loop_triangles()
            count = len(mesh.loop_triangles)
            co = np.empty(len(mesh.vertices) * 3)
            mesh.vertices.foreach_get("co", co)
            tris = np.empty(count * 3, dtype=np.int64)
            mesh.loop_triangles.foreach_get("vertices", tris)
            index = np.empty(count, dtype=np.int64)
            mesh.loop_triangles.foreach_get("material_index", index)
        finally:
            obj.to_mesh_clear()
        matrix = np.array(instance.matrix_world, dtype=np.float64)
        world = co.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3]
        a, b, c = (world[tris.reshape(-1, 3)[:, k]] for k in range(3))
        cross = np.cross(b - a, c - a)
        area = 0.5 * np.linalg.norm(cross, axis=1)
        nz = np.where(area > 0, cross[:, 2] / np.maximum(2 * area, 1e-30), 0.0)
        index = np.clip(index, 0, len(slots) - 1)
        for k, name in enumerate(slots):
            if name is None:
                continue
            mine = index == k
            if np.any(mine):
                entry = parts.setdefault(name, ([], [], set()))
                entry[0].append(nz[mine])
                entry[1].append(area[mine])
                entry[2].add(obj.original.name)
    facts = {}
    for name, (nzs, areas, objects) in parts.items():
        nz, area = np.concatenate(nzs), np.concatenate(areas)
        down, up, side = role_shares(nz, area)
        facts[name] = SurfaceFacts(float(area.sum()), down, up, side, tuple(sorted(objects)))
    return facts


def _scene_materials(scene, surfaces):
    """The materials the scene's meshes use (sensor grids' left out), by name."""
    return [bpy.data.materials[name] for name in sorted(surfaces)
            if name in bpy.data.materials]


def check_scene(scene):
    """``core.materials_check.check_materials`` of the materials the scene's meshes use."""
    surfaces = surface_facts(scene)
    materials = _scene_materials(scene, surfaces)
    if not materials:
        raise SkylightError(f"scene {scene.name!r} has no meshes with materials to check; "
                            "import or model the building first")
    return check_materials([material_facts(m) for m in materials], surfaces)


def _set_colour(material, rgb):
    node = _surface_node(material)
    if node.bl_idname == "ShaderNodeMixShader":
        return False
    socket = node.inputs.get("Base Color") or node.inputs.get("Color")
    if socket.is_linked:
        material.node_tree.links.remove(socket.links[0])
    socket.default_value = (*rgb, 1.0)
    return True


def apply_lm83(scene):
    """Give each opaque material of a ceiling, wall or floor LM-83's default reflectance (the
    grey base colour that makes it so under its specular coat, ``core.materials_check
    .lm83_colour``; a texture is unlinked); returns [{"name", "role", "reflectance",
    "base_colour"}] of those changed."""
    surfaces = surface_facts(scene)
    changed = []
    for material in _scene_materials(scene, surfaces):
        facts = material_facts(material)
        role = lm83_role(material.name, surfaces.get(material.name))
        if role is None or not lm83_applies(facts) or material.node_tree is None:
            continue
        grey = lm83_colour(facts, role)
        if _set_colour(material, grey):
            if "skylight_diffuse_reflectance" in material:  # the stated value follows
                if facts.specularity == 0.0:
                    material["skylight_diffuse_reflectance"] = LM83_REFLECTANCE[role]
                else:
                    del material["skylight_diffuse_reflectance"]
            changed.append({"name": material.name, "role": role,
                            "reflectance": LM83_REFLECTANCE[role], "base_colour": grey[0]})
    return changed


def import_model(path):
    """Import an OBJ (``wm.obj_import``) or glTF (``import_scene.gltf``, the add-on enabled
    where it is not) model into the current scene with Blender's own importers."""
    suffix = str(path).lower().rsplit(".", 1)[-1]
    try:
        if suffix == "obj":
            result = bpy.ops.wm.obj_import(filepath=str(path))
        else:
            if not hasattr(bpy.ops.import_scene, "gltf") or not bpy.ops.import_scene.gltf.poll():
                addon_utils.enable("io_scene_gltf2", default_set=False)
            result = bpy.ops.import_scene.gltf(filepath=str(path))
    except RuntimeError as err:
        reason = str(err).strip().splitlines()[-1] if str(err).strip() else "unreadable"
        raise SkylightError(f"Blender's importer cannot read {path} ({reason}); check the file "
                            "opens in Blender") from None
    if "FINISHED" not in result:
        raise SkylightError(f"Blender's importer read nothing from {path}; check the file opens "
                            "in Blender")


#: The last check of each scene, for the panel (by scene name).
_last_check = {}


class _NeedsScene:
    """Mix-in of the materials operators: they need a scene, and say so."""

    @classmethod
    def poll(cls, context):
        if context.scene is None:
            cls.poll_message_set("No scene")
            return False
        return True


class SKYLIGHT_OT_check_materials(_NeedsScene, bpy.types.Operator):
    """Check every material's visible reflectance and transmittance for a daylight study"""

    bl_idname = "skylight.check_materials"
    bl_label = "Check Materials"
    bl_options = {"REGISTER"}

    @reports_errors
    def execute(self, context):
        report = check_scene(context.scene)
        _last_check[context.scene.name] = report
        flags = report["flagged"] + len(report["flags"])
        self.report({"WARNING"} if flags else {"INFO"},
                    f"{len(report['materials'])} materials checked, {report['flagged']} flagged"
                    + (f"; {report['flags'][0]}" if report["flags"] else ""))
        return {"FINISHED"}


class SKYLIGHT_OT_apply_lm83(_NeedsScene, bpy.types.Operator):
    """Give ceilings, walls and floors IES LM-83's default reflectances (80, 50 and 20 %)"""

    bl_idname = "skylight.apply_lm83_reflectances"
    bl_label = "Apply LM-83 Reflectances"
    bl_options = {"REGISTER", "UNDO"}

    @reports_errors
    def execute(self, context):
        changed = apply_lm83(context.scene)
        _last_check[context.scene.name] = check_scene(context.scene)
        if not changed:
            self.report({"WARNING"}, "no opaque ceiling, wall or floor material found (named so "
                        "or facing so); nothing changed")
            return {"CANCELLED"}
        self.report({"INFO"}, "LM-83 reflectances: " + ", ".join(
            f"{c['name']} {c['role']} {c['reflectance']:.0%}" for c in changed))
        return {"FINISHED"}


class SKYLIGHT_PT_materials_check(DaylightPanel, bpy.types.Panel):
    """The Daylight tab's Materials panel: the buttons and the last check's table."""

    bl_label = "Materials"
    bl_idname = "SKYLIGHT_PT_materials_check"
    bl_order = order_of("SKYLIGHT_PT_materials_check")
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        row = layout.row(align=True)
        row.operator(SKYLIGHT_OT_check_materials.bl_idname, icon="MATERIAL")
        row.operator(SKYLIGHT_OT_apply_lm83.bl_idname, icon="BRUSH_DATA", text="LM-83")
        report = _last_check.get(context.scene.name)
        if report is None:
            layout.label(text="Not checked yet")
            return
        for flag in report["flags"]:
            layout.label(text=flag.split(":")[0], icon="ERROR")
        column = layout.column(align=True)
        for record in report["materials"]:
            rho, tau = record["reflectance"], record["transmittance"]
            text = (f"{record['name']}: \u03c4 {tau['blender_rec709']:.2f}" if record["glazing"]
                    else f"{record['name']}: \u03c1 {rho['blender_rec709']:.2f} "
                    f"(Radiance {rho['radiance']:.2f})")
            column.label(text=text, icon="ERROR" if record["flags"] else "CHECKMARK")
            for flag in record["flags"]:
                column.label(text="    " + flag.split(":")[0])


classes = (SKYLIGHT_OT_check_materials, SKYLIGHT_OT_apply_lm83, SKYLIGHT_PT_materials_check)
