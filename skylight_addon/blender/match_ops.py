"""Match the scene camera to a photograph: the operator the Render panel calls.

``Match photograph`` gives the scene camera the projection, field of view, image circle and
orientation frame of a calibrated fisheye photograph (its ``VIEW=`` or ``FISHEYE=`` header, or
an OpenCV lens calibration for a photograph without one) and sets the render size to the
photograph's, so a calibrated render (the Render panel, ``skylight render``) lands on the
photograph pixel for pixel and its pictures carry the photograph's geometry. A photograph whose
header does not say its lens takes it from the operator's lens settings (``use_file_lens`` off),
those every lens option shares (``blender.lens.LensSettings``): projection and field of view or
an OpenCV lens calibration, and an image circle where its radius is above 0. The camera keeps
where it stands and looks, or takes the pose the photograph's header gives (a Radiance
picture's ``-vp``, ``-vd``, ``-vu``). It is :func:`match_scene_camera`, the same matching as
``skylight render --match`` (``cameras.photograph_view``, ``core.compare.match``).
"""

import bpy
from bpy.props import BoolProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from ..core.compare.match import PhotoMatch, cycles_lens
from ..core.errors import SkylightError
from . import cameras
from .lens import (LensSettings, draw_from_file, draw_lens, ignored_lens_settings,
                   lens_geometry)
from .reporting import reports_errors
from .user_paths import absolute_path


def match_scene_camera(scene, photograph, lens=None, photograph_pose=False):
    """Match ``scene``'s camera to ``photograph`` (a path) and set the render size to its own.

    Parameters
    ----------
    scene : bpy.types.Scene
    photograph : str
        A calibrated fisheye picture whose header describes its lens.
    lens : core.fisheye.LensGeometry, optional
        The lens (projection and field of view, or an OpenCV lens calibration; the image
        circle) of a photograph whose header does not say it; None: the header's.
    photograph_pose : bool
        Place and turn the camera as the photograph's header says, instead of keeping its pose.

    Returns
    -------
    (bpy.types.Object, core.compare.match.CyclesLens)
        The camera and its lens (whose ``notes`` say when renders are resampled).
    """
    camera = scene.camera
    if camera is None:
        raise SkylightError("the scene has no camera to match; add a camera where the "
                            "photograph was taken and make it the scene camera")
    geometry = lens if lens is not None and lens.given else None
    view = cameras.photograph_view(scene, PhotoMatch(photograph, geometry),
                                   None if photograph_pose else camera)
    lens = cycles_lens(view.model)
    cameras.match_camera(camera, view, lens)
    scene.render.resolution_x, scene.render.resolution_y = lens.width, lens.height
    scene.render.resolution_percentage = 100
    return camera, lens


class SKYLIGHT_OT_match_photograph(LensSettings, bpy.types.Operator, ImportHelper):
    """Give the scene camera a calibrated fisheye photograph's projection, field of view, image
    circle and size, so renders land on the photograph pixel for pixel"""

    bl_idname = "skylight.match_photograph"
    bl_label = "Match Photograph"
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: StringProperty(default="*.hdr;*.pic;*.exr;*.tif;*.tiff", options={"HIDDEN"})
    use_file_lens: BoolProperty(
        name="Lens from File", default=True, description="Projection and field of view from "
        "the photograph's VIEW= or FISHEYE= header (off: the lens below)")
    photograph_pose: BoolProperty(
        name="Pose from the photograph", default=False,
        description="Place and turn the camera as the photograph's header says (a Radiance "
        "picture's -vp, -vd, -vu); off: keep where the camera stands and looks")

    @classmethod
    def poll(cls, context):
        if context.scene is None or context.scene.camera is None:
            cls.poll_message_set("The scene has no camera to match: add a camera where the "
                                 "photograph was taken and make it the scene camera")
            return False
        return True

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        draw_from_file(layout, self, "use_file_lens", circle=False, orientation=False,
                       calibration=True)
        draw_lens(layout, self, projection=False, orientation=False)
        layout.prop(self, "photograph_pose")

    @reports_errors
    def execute(self, context):
        for note in ignored_lens_settings(self, orientation=False):
            self.report({"WARNING"}, note)
        given = lens_geometry(self, lens=not self.use_file_lens, orientation=False)
        camera, lens = match_scene_camera(context.scene, absolute_path(self.filepath),
                                          given, self.photograph_pose)
        for note in lens.notes:
            self.report({"INFO"}, note)
        self.report({"INFO"}, f"camera {camera.name} matched to {self.filepath} "
                    f"({lens.width} x {lens.height})")
        return {"FINISHED"}


classes = (SKYLIGHT_OT_match_photograph,)
