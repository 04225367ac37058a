"""Add Eye Camera: a 180-degree fisheye at a person's eye, for glare (DGP and its peers).

Glare indices are evaluated on a hemispherical view from the eye (EN 17037 and the DGP study:
the eye 1.2 m above the floor seated, 1.6 m standing, looking horizontally). The operator puts
such a camera above the 3D cursor (placed on the floor), looking along a compass azimuth that
the scene's north offset turns into the world (``core.sun_path.site_to_world``, the same turn
the Sun lamps get), as an equidistant fisheye (Radiance's -vta, evalglare's own view) made by
``blender.cameras.set_projection``, and makes it the scene's camera with a square resolution.
"""

import math

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty
from mathutils import Vector

from ..core.sun_path import site_to_world
from .cameras import set_projection

#: Eye heights above the floor [m] by posture.
EYE_HEIGHTS_M = {"SEATED": 1.2, "STANDING": 1.6}


def eye_direction(azimuth_deg, north_offset_deg):
    """The world direction of a horizontal line of sight toward a compass azimuth [degrees
    clockwise from true north], under the scene's north offset [degrees]."""
    a = math.radians(azimuth_deg)
    return Vector(tuple(site_to_world((math.sin(a), math.cos(a), 0.0), north_offset_deg)))


class SKYLIGHT_OT_add_eye_camera(bpy.types.Operator):
    """Add a 180-degree fisheye camera at eye height above the 3D cursor, looking horizontally
    toward a compass direction, for glare"""

    bl_idname = "skylight.add_eye_camera"
    bl_label = "Add Eye Camera"
    bl_options = {"REGISTER", "UNDO"}

    posture: EnumProperty(
        name="Posture", description="Whose eye: its height above the 3D cursor",
        items=(("SEATED", "Seated", "Eye 1.2 m above the floor"),
               ("STANDING", "Standing", "Eye 1.6 m above the floor"),
               ("CUSTOM", "Custom", "The height below")),
        default="SEATED")
    height: FloatProperty(name="Height", description="Eye height above the 3D cursor",
                          default=1.2, min=0.0, soft_max=3.0, subtype="DISTANCE", unit="LENGTH")
    azimuth: FloatProperty(
        name="Looking", description="Compass direction of the line of sight, clockwise from "
        "true north", default=math.radians(270.0), min=0.0, max=2 * math.pi,
        subtype="ANGLE", unit="ROTATION")
    camera_projection: EnumProperty(
        name="Camera Projection", description="The eye camera's projection",
        items=(("fisheye-equidistant", "Equidistant", "Angular fisheye (Radiance -vta), as "
                "evalglare reads it"),
               ("fisheye-equisolid", "Equisolid", "Equal-area fisheye")),
        default="fisheye-equidistant")
    resolution: IntProperty(name="Resolution", description="Width and height of the picture "
                            "[px]", default=800, min=64, max=8192, subtype="PIXEL")

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        layout.prop(self, "posture")
        row = layout.row()
        row.active = self.posture == "CUSTOM"
        row.prop(self, "height")
        layout.prop(self, "azimuth")
        layout.prop(self, "camera_projection")
        layout.prop(self, "resolution")

    def execute(self, context):
        scene = context.scene
        height = self.height if self.posture == "CUSTOM" else EYE_HEIGHTS_M[self.posture]
        site = getattr(scene, "skylight_site", None)
        north = math.degrees(site.north_offset) if site is not None else 0.0
        data = bpy.data.cameras.new(f"skylight eye ({self.posture.lower()})")
        camera = bpy.data.objects.new(data.name, data)
        scene.collection.objects.link(camera)
        camera.location = scene.cursor.location + Vector((0.0, 0.0, height))
        # A camera looks along its local -Z with +Y up: the eye's line of sight, the sky up.
        sight = eye_direction(math.degrees(self.azimuth), north)
        camera.rotation_euler = sight.to_track_quat("-Z", "Y").to_euler()
        set_projection(camera, self.camera_projection)
        scene.camera = camera
        scene.render.resolution_x = scene.render.resolution_y = int(self.resolution)
        scene.render.resolution_percentage = 100
        self.report({"INFO"}, f"{camera.name} at {height:g} m, looking "
                    f"{math.degrees(self.azimuth):.0f} deg from north")
        return {"FINISHED"}


classes = (SKYLIGHT_OT_add_eye_camera,)
