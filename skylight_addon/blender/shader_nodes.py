"""Small node trees made in code: one shader into the output of a new material or world."""

import bpy

#: The white of these trees' shaders, RGBA.
WHITE = (1.0, 1.0, 1.0, 1.0)


def one_shader(block, shader, output, inputs):
    """Give a new material or world a node tree of one shader node into its output node.

    Parameters
    ----------
    block : bpy.types.Material or bpy.types.World
        The new data-block; its node tree is emptied first (node use switched on before
        Blender 5.0, where it is always on).
    shader : str
        The shader node's type, e.g. ``"ShaderNodeBsdfDiffuse"``; its first output is linked.
    output : str
        The output node's type (``"ShaderNodeOutputMaterial"`` or ``"ShaderNodeOutputWorld"``).
    inputs : dict
        Default values of the shader's inputs by name.

    Returns
    -------
    shader_node, output_node : bpy.types.Node
        The two nodes.
    """
    if bpy.app.version < (5, 0, 0):
        block.use_nodes = True
    tree = block.node_tree
    tree.nodes.clear()
    node = tree.nodes.new(shader)
    for name, value in inputs.items():
        node.inputs[name].default_value = value
    out = tree.nodes.new(output)
    tree.links.new(node.outputs[0], out.inputs["Surface"])
    return node, out


def white_lambertian(name):
    """A new material of a white (reflectance 1) Lambertian diffuse BSDF.

    Parameters
    ----------
    name : str
        The material's name.

    Returns
    -------
    bpy.types.Material
        The material.
    """
    material = bpy.data.materials.new(name)
    one_shader(material, "ShaderNodeBsdfDiffuse", "ShaderNodeOutputMaterial",
               {"Color": WHITE, "Roughness": 0.0})
    return material
