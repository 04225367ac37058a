"""Radiance-equivalent materials in Cycles: one shader node group per Radiance material type.

The groups ``Radiance plastic``, ``Radiance metal``, ``Radiance trans``, ``Radiance glass``,
``Radiance mirror`` and ``Radiance light`` take Radiance's own arguments as inputs (colour,
specularity, roughness, transmissivity ...) and compute, per shading point, the split Radiance
makes (``core.radiance.materials`` and its references):

- glass: Radiance's thin pane. The angle of incidence comes from the ray and the normal
  (|Incoming . Normal| of the Geometry node), and a chain of Math nodes computes the pane's
  transmittance T(theta) and reflectance R(theta) per colour channel (Fresnel at the group's
  refractive index, one pass's transmissivity raised to 1 / cos of the angle inside, the
  reflections between the two faces). T feeds a Transparent BSDF (straight through, as
  Radiance's glass does not refract, so the sun and the sky reach a room as shadow rays), R a
  sharp Glossy BSDF.
- plastic and metal: a Lambertian part of colour C (1 - r_s) plus a specular part r_s (white
  for plastic, C r_s for metal) with Radiance's Fresnel estimate r_s + (1 - r_s)
  (exp(-5.85 cos) - 0.0029) where the roughness is 0 and r_s >= 0.018; the specular lobe is a
  Beckmann microfacet of slope alpha = Radiance's roughness (Cycles roughness sqrt(alpha)),
  the Gaussian Ward's isotropic model is the small-angle form of.
- trans: plastic's reflection with the rest split as Radiance's trans does: transmitted
  t_d (1 - r_s), of which t_s is specular (a Transparent BSDF, straight through) and the rest
  diffuse (a Translucent BSDF), all of colour C.
- mirror: a sharp Glossy BSDF of colour C. light: an Emission of radiance C [W/(sr m2)] (the
  value a Radiance ``light``/``glow`` gives, Cycles' units: DESIGN.md's K).

A user picks one from the material slots' menu (Add Radiance Material, which makes a material
around the group on the active object), or from the shader editor's Add > Group menu once a
group is in the file; ``radiance_material`` builds a material around one for the importer and
the sample office.
"""

import bpy
from bpy.props import EnumProperty

from ..core.radiance.materials import (FRESNEL_OFFSET, FRESNEL_THRESHOLD, GLASS_INDEX,
                                       MaterialSpec)

#: Name of each kind's node group.
GROUP_NAMES = {kind: f"Radiance {kind}" for kind in
               ("plastic", "metal", "trans", "glass", "mirror", "light")}
#: Custom property on a node group: the build of its node setup (rebuilt when it differs).
VERSION_KEY = "skylight_radiance_group"
VERSION = 1
_CHANNEL_GROUP = "Radiance glass channel"
#: Smallest incidence cosine used (keeps the Fresnel terms finite at grazing incidence).
_MIN_COS = 1e-6


class _Graph:
    """Adds nodes to a node tree and wires values (a socket, or a number to set)."""

    def __init__(self, tree):
        self.nodes, self.links = tree.nodes, tree.links

    def wire(self, socket, value):
        if isinstance(value, bpy.types.NodeSocket):
            self.links.new(value, socket)
        elif isinstance(value, (tuple, list)):
            socket.default_value = value
        else:
            socket.default_value = float(value)

    def node(self, kind, **inputs):
        node = self.nodes.new(kind)
        for key, value in inputs.items():
            self.wire(node.inputs[key], value)
        return node

    def math(self, operation, a, b=0.0):
        node = self.nodes.new("ShaderNodeMath")
        node.operation = operation
        self.wire(node.inputs[0], a)
        self.wire(node.inputs[1], b)
        return node.outputs[0]

    def scale(self, color, factor):
        """``color`` (a colour or vector) times the number ``factor``, as a vector."""
        node = self.nodes.new("ShaderNodeVectorMath")
        node.operation = "SCALE"
        self.wire(node.inputs[0], color)
        self.wire(node.inputs["Scale"], factor)
        return node.outputs[0]

    def add(self, a, b):
        node = self.nodes.new("ShaderNodeVectorMath")
        node.operation = "ADD"
        self.wire(node.inputs[0], a)
        self.wire(node.inputs[1], b)
        return node.outputs[0]

    def cosine(self):
        """|cos| of the angle between the incoming ray and the shading normal."""
        geometry = self.nodes.new("ShaderNodeNewGeometry")
        dot = self.nodes.new("ShaderNodeVectorMath")
        dot.operation = "DOT_PRODUCT"
        self.links.new(geometry.outputs["Incoming"], dot.inputs[0])
        self.links.new(geometry.outputs["Normal"], dot.inputs[1])
        return self.math("MAXIMUM", self.math("ABSOLUTE", dot.outputs["Value"]), _MIN_COS)

    def shader_sum(self, shaders):
        total = shaders[0]
        for shader in shaders[1:]:
            node = self.nodes.new("ShaderNodeAddShader")
            self.links.new(total, node.inputs[0])
            self.links.new(shader, node.inputs[1])
            total = node.outputs[0]
        return total


def _new_group(name, inputs, outputs):
    """An empty shader node group with the interface ``inputs`` (name, socket type, default)
    and ``outputs``; returns (group, _Graph, group input node, group output node)."""
    group = bpy.data.node_groups.get(name)
    if group is None:
        group = bpy.data.node_groups.new(name, "ShaderNodeTree")
    group.nodes.clear()
    group.interface.clear()
    for socket_name, socket_type, default in inputs:
        socket = group.interface.new_socket(socket_name, in_out="INPUT", socket_type=socket_type)
        if default is not None:
            socket.default_value = default
        if socket_type == "NodeSocketFloat":
            socket.min_value = 0.0
    for socket_name, socket_type in outputs:
        group.interface.new_socket(socket_name, in_out="OUTPUT", socket_type=socket_type)
    graph = _Graph(group)
    group_in = graph.nodes.new("NodeGroupInput")
    group_out = graph.nodes.new("NodeGroupOutput")
    group[VERSION_KEY] = VERSION
    return group, graph, group_in.outputs, group_out.inputs


def _glass_channel():
    """One colour channel of the thin pane: (cos, transmissivity, index) -> (T, R)."""
    group, g, i, o = _new_group(_CHANNEL_GROUP,
                                [("Cosine", "NodeSocketFloat", 1.0),
                                 ("Transmissivity", "NodeSocketFloat", 0.96),
                                 ("Index", "NodeSocketFloat", GLASS_INDEX)],
                                [("Transmittance", "NodeSocketFloat"),
                                 ("Reflectance", "NodeSocketFloat")])
    c, t, n = i["Cosine"], i["Transmissivity"], i["Index"]
    n2 = g.math("MULTIPLY", n, n)
    c2 = g.math("SQRT", g.math("ADD", 1.0, g.math("DIVIDE", g.math("SUBTRACT",
                                                                  g.math("MULTIPLY", c, c), 1.0),
                                                     n2)))
    d = g.math("POWER", t, g.math("DIVIDE", 1.0, c2))
    d2 = g.math("MULTIPLY", d, d)
    n_c2, n_c = g.math("MULTIPLY", n, c2), g.math("MULTIPLY", n, c)
    r_s = g.math("POWER", g.math("DIVIDE", g.math("SUBTRACT", c, n_c2), g.math("ADD", c, n_c2)),
                 2.0)
    r_p = g.math("POWER", g.math("DIVIDE", g.math("SUBTRACT", c2, n_c), g.math("ADD", c2, n_c)),
                 2.0)
    transmitted, reflected = [], []
    for r in (r_s, r_p):
        denominator = g.math("SUBTRACT", 1.0, g.math("MULTIPLY", g.math("MULTIPLY", r, r), d2))
        one_minus = g.math("SUBTRACT", 1.0, r)
        transmitted.append(g.math("DIVIDE", g.math("MULTIPLY", g.math("MULTIPLY", one_minus,
                                                                      one_minus), d),
                                  denominator))
        grow = g.math("ADD", 1.0, g.math("MULTIPLY", g.math("SUBTRACT", 1.0,
                                                            g.math("MULTIPLY", 2.0, r)), d2))
        reflected.append(g.math("DIVIDE", g.math("MULTIPLY", r, grow), denominator))
    g.wire(o["Transmittance"], g.math("MULTIPLY", 0.5, g.math("ADD", *transmitted)))
    g.wire(o["Reflectance"], g.math("MULTIPLY", 0.5, g.math("ADD", *reflected)))
    return group


def _glass():
    channel = _glass_channel()
    group, g, i, o = _new_group(GROUP_NAMES["glass"],
                                [("Transmissivity", "NodeSocketColor", (0.96, 0.96, 0.96, 1.0)),
                                 ("Refractive Index", "NodeSocketFloat", GLASS_INDEX)],
                                [("BSDF", "NodeSocketShader")])
    cos = g.cosine()
    split = g.node("ShaderNodeSeparateColor", Color=i["Transmissivity"])
    t_rgb = g.nodes.new("ShaderNodeCombineColor")
    r_rgb = g.nodes.new("ShaderNodeCombineColor")
    for k in range(3):
        node = g.nodes.new("ShaderNodeGroup")
        node.node_tree = channel
        g.wire(node.inputs["Cosine"], cos)
        g.wire(node.inputs["Transmissivity"], split.outputs[k])
        g.wire(node.inputs["Index"], i["Refractive Index"])
        g.wire(t_rgb.inputs[k], node.outputs["Transmittance"])
        g.wire(r_rgb.inputs[k], node.outputs["Reflectance"])
    transparent = g.node("ShaderNodeBsdfTransparent", Color=t_rgb.outputs[0])
    glossy = _glossy(g, r_rgb.outputs[0], 0.0)
    g.wire(o["BSDF"], g.shader_sum([transparent.outputs[0], glossy]))
    return group


def _glossy(g, color, roughness):
    node = g.nodes.new("ShaderNodeBsdfGlossy")
    node.distribution = "BECKMANN"
    g.wire(node.inputs["Color"], color)
    g.wire(node.inputs["Roughness"], roughness)
    return node.outputs[0]


def _specular_fraction(g, specularity, roughness):
    """Radiance's specular fraction with its Fresnel estimate (pure specular surfaces only),
    and the estimate itself."""
    pure = g.math("MULTIPLY", g.math("LESS_THAN", roughness, 1e-6),
                  g.math("GREATER_THAN", specularity, FRESNEL_THRESHOLD))
    fresnel = g.math("MULTIPLY", pure,
                     g.math("SUBTRACT", g.math("EXPONENT", g.math("MULTIPLY", -5.85, g.cosine())),
                            FRESNEL_OFFSET))
    return g.math("ADD", specularity, g.math("MULTIPLY", fresnel,
                                             g.math("SUBTRACT", 1.0, specularity))), fresnel


_SURFACE_INPUTS = [("Color", "NodeSocketColor", (0.5, 0.5, 0.5, 1.0)),
                   ("Specularity", "NodeSocketFloat", 0.0),
                   ("Roughness", "NodeSocketFloat", 0.0)]


def _plastic_or_metal(kind):
    group, g, i, o = _new_group(GROUP_NAMES[kind], _SURFACE_INPUTS, [("BSDF", "NodeSocketShader")])
    r_s, fresnel = _specular_fraction(g, i["Specularity"], i["Roughness"])
    diffuse = g.node("ShaderNodeBsdfDiffuse", Color=g.scale(i["Color"], g.math("SUBTRACT", 1.0,
                                                                             r_s)))
    diffuse.inputs["Roughness"].default_value = 0.0
    if kind == "plastic":
        specular_color = g.scale((1.0, 1.0, 1.0), r_s)
    else:
        specular_color = g.add(g.scale((1.0, 1.0, 1.0), fresnel),
                               g.scale(i["Color"], g.math("MULTIPLY", r_s,
                                                          g.math("SUBTRACT", 1.0, fresnel))))
    glossy = _glossy(g, specular_color, g.math("SQRT", i["Roughness"]))
    g.wire(o["BSDF"], g.shader_sum([diffuse.outputs[0], glossy]))
    return group


def _trans():
    group, g, i, o = _new_group(GROUP_NAMES["trans"],
                                _SURFACE_INPUTS + [("Transmissivity", "NodeSocketFloat", 0.0),
                                                   ("Transmitted Specular", "NodeSocketFloat",
                                                    0.0)],
                                [("BSDF", "NodeSocketShader")])
    r_s, _ = _specular_fraction(g, i["Specularity"], i["Roughness"])
    trans = g.math("MULTIPLY", i["Transmissivity"], g.math("SUBTRACT", 1.0, r_s))
    t_spec = g.math("MULTIPLY", trans, i["Transmitted Specular"])
    t_diff = g.math("SUBTRACT", trans, t_spec)
    r_diff = g.math("SUBTRACT", g.math("SUBTRACT", 1.0, trans), r_s)
    diffuse = g.node("ShaderNodeBsdfDiffuse", Color=g.scale(i["Color"], r_diff))
    translucent = g.node("ShaderNodeBsdfTranslucent", Color=g.scale(i["Color"], t_diff))
    transparent = g.node("ShaderNodeBsdfTransparent", Color=g.scale(i["Color"], t_spec))
    glossy = _glossy(g, g.scale((1.0, 1.0, 1.0), r_s), g.math("SQRT", i["Roughness"]))
    g.wire(o["BSDF"], g.shader_sum([diffuse.outputs[0], translucent.outputs[0],
                                    transparent.outputs[0], glossy]))
    return group


def _mirror():
    group, g, i, o = _new_group(GROUP_NAMES["mirror"],
                                [("Color", "NodeSocketColor", (0.9, 0.9, 0.9, 1.0))],
                                [("BSDF", "NodeSocketShader")])
    g.wire(o["BSDF"], _glossy(g, i["Color"], 0.0))
    return group


def _light():
    group, g, i, o = _new_group(GROUP_NAMES["light"],
                                [("Radiance", "NodeSocketColor", (1.0, 1.0, 1.0, 1.0))],
                                [("Emission", "NodeSocketShader")])
    g.wire(o["Emission"], g.node("ShaderNodeEmission", Color=i["Radiance"], Strength=1.0)
           .outputs[0])
    return group


_BUILDERS = {"plastic": lambda: _plastic_or_metal("plastic"),
             "metal": lambda: _plastic_or_metal("metal"), "trans": _trans, "glass": _glass,
             "mirror": _mirror, "light": _light}


def node_group(kind):
    """The node group of a Radiance material ``kind`` (made, or remade when its build is
    older than this module's), kept in the file with a fake user so a user can pick it."""
    group = bpy.data.node_groups.get(GROUP_NAMES[kind])
    if group is None or group.get(VERSION_KEY) != VERSION:
        group = _BUILDERS[kind]()
    group.use_fake_user = True
    return group


def radiance_material(spec, name=None):
    """A Cycles material around the node group of ``spec`` (core.radiance.MaterialSpec),
    with its inputs set from Radiance's arguments; named ``name`` or ``spec.name``."""
    material = bpy.data.materials.new(name or spec.name)
    if bpy.app.version < (5, 0, 0):
        material.use_nodes = True
    tree = material.node_tree
    tree.nodes.clear()
    group_node = tree.nodes.new("ShaderNodeGroup")
    group_node.node_tree = node_group(spec.kind)
    output = tree.nodes.new("ShaderNodeOutputMaterial")
    output.location = (300, 0)
    tree.links.new(group_node.outputs[0], output.inputs["Surface"])
    color = (*spec.color, 1.0)
    inputs = group_node.inputs
    if spec.kind == "glass":
        inputs["Transmissivity"].default_value = color
        inputs["Refractive Index"].default_value = spec.index
        material.diffuse_color = (0.6, 0.8, 0.9, 0.3)
    elif spec.kind == "light":
        inputs["Radiance"].default_value = color
        material.diffuse_color = (1.0, 1.0, 0.8, 1.0)
    else:
        inputs["Color"].default_value = color
        material.diffuse_color = color
        if spec.kind != "mirror":
            inputs["Specularity"].default_value = spec.specularity
            inputs["Roughness"].default_value = spec.roughness
        if spec.kind == "trans":
            inputs["Transmissivity"].default_value = spec.transmissivity
            inputs["Transmitted Specular"].default_value = spec.transmitted_specular
    material["skylight_radiance"] = spec.kind
    return material


#: What Add Radiance Material makes of each kind: Radiance's arguments of a typical surface.
_STARTING_POINTS = {
    "plastic": MaterialSpec("plastic", "Radiance plastic", (0.5, 0.5, 0.5)),
    "metal": MaterialSpec("metal", "Radiance metal", (0.8, 0.8, 0.8), 0.9, 0.05),
    "trans": MaterialSpec("trans", "Radiance trans", (0.8, 0.8, 0.8), 0.0, 0.0, 0.5, 0.5),
    "glass": MaterialSpec("glass", "Radiance glass", (0.96, 0.96, 0.96)),
    "mirror": MaterialSpec("mirror", "Radiance mirror", (0.9, 0.9, 0.9)),
    "light": MaterialSpec("light", "Radiance light", (10.0, 10.0, 10.0)),
}


class SKYLIGHT_OT_add_radiance_material(bpy.types.Operator):
    """Add a material built on a Radiance node group to the active object (its inputs are
    Radiance's arguments)"""

    bl_idname = "skylight.add_radiance_material"
    bl_label = "Add Radiance Material"
    bl_options = {"REGISTER", "UNDO"}

    kind: EnumProperty(
        name="Material", default="plastic",
        items=[("plastic", "Plastic", "Diffuse and specular, Radiance's plastic"),
               ("metal", "Metal", "Specular part coloured, Radiance's metal"),
               ("trans", "Trans", "Translucent, Radiance's trans"),
               ("glass", "Glass", "Thin pane with Radiance's angular transmittance"),
               ("mirror", "Mirror", "Sharp reflection, Radiance's mirror"),
               ("light", "Light", "An emitter of Radiance's radiance")])

    @classmethod
    def poll(cls, context):
        obj = context.object
        if obj is None or obj.type != "MESH":
            cls.poll_message_set("Select a mesh object to give the material to")
            return False
        return True

    def execute(self, context):
        material = radiance_material(_STARTING_POINTS[self.kind])
        obj = context.object
        obj.data.materials.append(material)
        obj.active_material_index = len(obj.material_slots) - 1
        self.report({"INFO"}, f"Added {material.name}: set Radiance's arguments in its node")
        return {"FINISHED"}


def _menu(self, context):
    self.layout.operator_menu_enum(SKYLIGHT_OT_add_radiance_material.bl_idname, "kind",
                                   text="Add Radiance Material")


classes = (SKYLIGHT_OT_add_radiance_material,)


def register_extra():
    bpy.types.MATERIAL_MT_context_menu.append(_menu)


def unregister_extra():
    bpy.types.MATERIAL_MT_context_menu.remove(_menu)
