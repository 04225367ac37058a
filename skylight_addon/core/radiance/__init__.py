"""Radiance scene descriptions read as data: primitives, transforms, geometry and materials.

Nothing here runs a program or imports bpy. ``scene.read_scene`` reads ``.rad`` files (with
``!xform`` lines evaluated in-process, and no other command ever run) into surfaces with their
resolved materials; ``geometry`` turns each surface into polygons to a stated chord tolerance;
``materials`` turns each Radiance material into the parameters of skylight's equivalent
(``glass`` with its angular transmittance and reflectance); ``points`` reads sensor files.

References
----------
1. G. Ward Larson, R. Shakespeare, *Rendering with Radiance*, Morgan Kaufmann 1998, ch. 1 and
   the reference manual ``ray.html`` (primitive syntax, materials, ``xform``).
"""

from .geometry import DEFAULT_TOLERANCE_M, surface_polygons
from .materials import MaterialSpec, glass_reflectance, glass_transmittance, material_spec
from .points import read_points
from .scene import ReadLimits, Scene, read_scene

__all__ = ["DEFAULT_TOLERANCE_M", "surface_polygons", "MaterialSpec", "glass_reflectance",
           "glass_transmittance", "material_spec", "read_points", "ReadLimits", "Scene",
           "read_scene"]
