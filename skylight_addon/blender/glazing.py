"""Which materials let light through: glazing (a Transparent, Glass or Refraction BSDF, or a
Principled BSDF with transmission, node groups included), for the sensors' ray caster and the
bake's window portals.
"""

def transmits(material):
    """Whether a material lets light through (a Transparent, Glass or Refraction BSDF, or a
    Principled BSDF with transmission): glazing."""
    if material is None or material.node_tree is None:
        return False
    return _tree_transmits(material.node_tree)


def _tree_transmits(tree, depth=0):
    """Whether a node tree (or a node group inside it, 8 levels deep) transmits light."""
    for node in tree.nodes:
        if node.bl_idname in _TRANSMITTING_NODES:
            return True
        if (node.bl_idname == "ShaderNodeGroup" and node.node_tree is not None and depth < 8
                and _tree_transmits(node.node_tree, depth + 1)):
            return True
        if node.bl_idname == "ShaderNodeBsdfPrincipled":
            weight = node.inputs.get("Transmission Weight") or node.inputs.get("Transmission")
            if weight is not None and (weight.is_linked or weight.default_value > 0.0):
                return True
    return False


_TRANSMITTING_NODES = {"ShaderNodeBsdfTransparent", "ShaderNodeBsdfGlass",
                       "ShaderNodeBsdfRefraction"}


def glazing_slots(obj):
    """Whether each material slot of ``obj`` transmits light (``transmits``)."""
    return [transmits(slot.material) for slot in obj.material_slots]
