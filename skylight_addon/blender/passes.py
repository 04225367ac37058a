"""Calibrated passes in Blender's render result: ``Luminance`` [cd/m2] and ``Illuminance`` [lx].

- ``Illuminance`` is a Cycles AOV (a value pass): sensor grid faces write their last measured lux
  (``sensor_grids.LUX_ATTRIBUTE``) into it while staying transparent, so the pass shows lux on the
  sensor surfaces and 0 elsewhere.
- ``Luminance`` is made by the compositor from the render's Image: K * (0.2126 R + 0.7152 G +
  0.0722 B) (``core.constants``), sent to the Viewer (so the Image Editor's Viewer Node samples
  cd/m2) and, with the Image and the Illuminance pass, to a File Output node that saves a
  multilayer float EXR (``//skylight_passes/``) on every render from the UI. The composite
  output stays the plain Image, so the picture shown and saved is unchanged.

Blender 5.0 keeps the compositor in a node group (with a Group Output instead of the Composite node
and shared Math nodes): 5.3 holds it in the scene's active compositor effect
(``scene.compositor_effects``), 5.0 to 5.2 in ``scene.compositing_node_group``; 4.2 uses
``scene.node_tree`` with ``scene.use_nodes``. All are handled.
"""

import bpy

from ..core.constants import K_LM_PER_W, LUMINANCE_WEIGHTS
from . import sensor_grids

#: Name prefix of the compositor nodes this module owns (replaced on each set-up).
PREFIX = "skylight "
LUMINANCE_PASS = "Luminance"
DEFAULT_DIRECTORY = "//skylight_passes/"

_NEW_API = bpy.app.version >= (5, 0, 0)


def _compositor_tree(scene):
    if hasattr(scene, "compositor_effects"):  # Blender 5.3+
        effects = scene.compositor_effects
        effect = next((e for e in effects if e.is_active), None) or effects.new(name="skylight")
        if effect.node_group is None:
            effect.node_group = bpy.data.node_groups.new("skylight compositor",
                                                         "CompositorNodeTree")
        return effect.node_group
    if _NEW_API:
        tree = scene.compositing_node_group
        if tree is None:
            tree = bpy.data.node_groups.new("skylight compositor", "CompositorNodeTree")
            scene.compositing_node_group = tree
        return tree
    scene.use_nodes = True
    return scene.node_tree


def _node(tree, kinds, name):
    for kind in kinds:
        try:
            node = tree.nodes.new(kind)
        except RuntimeError:
            continue
        node.name = node.label = PREFIX + name
        return node
    raise RuntimeError(f"none of the node types {kinds} exist in this Blender")


def _math(tree, operation, name, value=None):
    node = _node(tree, ("ShaderNodeMath", "CompositorNodeMath"), name)
    node.operation = operation
    if value is not None:
        node.inputs[1].default_value = value
    return node


def _composite_input(tree):
    """The socket the final image goes to: Group Output "Image" (5.0) or the Composite node."""
    if _NEW_API:
        if not any(i.in_out == "OUTPUT" and i.name == "Image" for i in tree.interface.items_tree):
            tree.interface.new_socket("Image", in_out="OUTPUT", socket_type="NodeSocketColor")
        outputs = [n for n in tree.nodes if n.bl_idname == "NodeGroupOutput"]
        node = outputs[0] if outputs else _node(tree, ("NodeGroupOutput",), "output")
        return node.inputs["Image"]
    composites = [n for n in tree.nodes if n.bl_idname == "CompositorNodeComposite"]
    node = composites[0] if composites else _node(tree, ("CompositorNodeComposite",), "composite")
    return node.inputs["Image"]


def _file_output(tree, directory, names):
    node = _node(tree, ("CompositorNodeOutputFile",), "passes")
    fmt = node.format
    if hasattr(fmt, "media_type"):
        fmt.media_type = "MULTI_LAYER_IMAGE"
    fmt.file_format = "OPEN_EXR_MULTILAYER"
    fmt.color_depth = "32"
    if _NEW_API:
        node.directory = directory
        node.file_name = "passes"
        node.file_output_items.clear()
        for name, kind in names:
            node.file_output_items.new("RGBA" if kind == "COLOR" else "FLOAT", name)
    else:
        node.base_path = directory
        node.layer_slots.clear()
        for name, _ in names:
            node.layer_slots.new(name)
    return node


def setup_calibrated_passes(scene, directory=DEFAULT_DIRECTORY):
    """Add the Illuminance AOV and the compositor's Luminance pass to ``scene`` (idempotent)."""
    view_layer = scene.view_layers[0]
    sensor_grids.ensure_illuminance_aov(view_layer)
    tree = _compositor_tree(scene)
    for node in [n for n in tree.nodes if n.name.startswith(PREFIX)]:
        tree.nodes.remove(node)
    layers = [n for n in tree.nodes if n.bl_idname == "CompositorNodeRLayers"]
    render_layers = layers[0] if layers else _node(tree, ("CompositorNodeRLayers",), "render layers")
    render_layers.scene = scene
    render_layers.layer = view_layer.name
    links = tree.links
    separate = _node(tree, ("CompositorNodeSeparateColor",), "separate")
    links.new(render_layers.outputs["Image"], separate.inputs[0])
    terms = []
    for channel, weight in zip(range(3), LUMINANCE_WEIGHTS):
        term = _math(tree, "MULTIPLY", f"K w{channel}", K_LM_PER_W * weight)
        links.new(separate.outputs[channel], term.inputs[0])
        terms.append(term)
    partial = _math(tree, "ADD", "sum rg")
    links.new(terms[0].outputs[0], partial.inputs[0])
    links.new(terms[1].outputs[0], partial.inputs[1])
    luminance = _math(tree, "ADD", LUMINANCE_PASS)
    links.new(partial.outputs[0], luminance.inputs[0])
    links.new(terms[2].outputs[0], luminance.inputs[1])
    viewer = _node(tree, ("CompositorNodeViewer",), "luminance viewer")
    links.new(luminance.outputs[0], viewer.inputs[0])
    composite = _composite_input(tree)
    if not composite.is_linked:
        links.new(render_layers.outputs["Image"], composite)
    out = _file_output(tree, directory, [("Image", "COLOR"), (LUMINANCE_PASS, "VALUE"),
                                         (sensor_grids.ILLUMINANCE_AOV, "VALUE")])
    links.new(render_layers.outputs["Image"], out.inputs["Image"])
    links.new(luminance.outputs[0], out.inputs[LUMINANCE_PASS])
    aov = render_layers.outputs.get(sensor_grids.ILLUMINANCE_AOV)
    if aov is not None:
        links.new(aov, out.inputs[sensor_grids.ILLUMINANCE_AOV])
    scene.render.use_compositing = True
    return tree


class SKYLIGHT_OT_calibrated_passes(bpy.types.Operator):
    """Add the Luminance [cd/m2] and Illuminance [lx] passes to renders (compositor and AOV)"""

    bl_idname = "skylight.calibrated_passes"
    bl_label = "Add Calibrated Passes"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        setup_calibrated_passes(context.scene)
        self.report({"INFO"}, "Luminance (cd/m2) in the Viewer and passes EXR, Illuminance (lx) AOV")
        return {"FINISHED"}


classes = (SKYLIGHT_OT_calibrated_passes,)
