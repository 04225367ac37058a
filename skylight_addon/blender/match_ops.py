"""Match the scene camera to a photograph: the operator the Render panel calls.

``Match photograph`` gives the scene camera the projection, field of view, image circle and
orientation frame of a calibrated fisheye photograph (its ``VIEW=`` or ``FISHEYE=`` header, or
an OpenCV lens calibration for a photograph without one) and sets the render size to the
photograph's, so a calibrated render (the Render panel, ``skylight render``) lands on the
photograph pixel for pixel and its pictures carry the photograph's geometry. The camera keeps
where it stands and looks, or takes the pose the photograph's header gives (a Radiance
picture's ``-vp``, ``-vd``, ``-vu``). It is :func:`match_scene_camera`, the same matching as
``skylight render --match`` (``cameras.photograph_view``, ``core.compare.match``).
"""

import bpy
from bpy.props import BoolProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from ..core.compare.match import PhotoMatch, cycles_lens
from ..core.errors import SkylightError
from ..core.fisheye import LensGeometry
from . import cameras
from .reporting import reports_errors
from .user_paths import absolute_path


def match_scene_camera(scene, photograph, lens_calibration=None, photograph_pose=False):
    """Match ``scene``'s camera to ``photograph`` (a path) and set the render size to its own.

    Parameters
    ----------
    scene : bpy.types.Scene
    photograph : str
        A calibrated fisheye picture whose header describes its lens.
    lens_calibration : str, optional
        An OpenCV fisheye calibration for a photograph whose header does not.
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
    geometry = LensGeometry(lens_calibration=lens_calibration) if lens_calibration else None
    view = cameras.photograph_view(scene, PhotoMatch(photograph, geometry),
                                   None if photograph_pose else camera)
    lens = cycles_lens(view.model)
    cameras.match_camera(camera, view, lens)
    scene.render.resolution_x, scene.render.resolution_y = lens.width, lens.height
    scene.render.resolution_percentage = 100
    return camera, lens


class SKYLIGHT_OT_match_photograph(bpy.types.Operator, ImportHelper):
    """Give the scene camera a calibrated fisheye photograph's projection, field of view, image
    circle and size, so renders land on the photograph pixel for pixel"""

    bl_idname = "skylight.match_photograph"
    bl_label = "Match Photograph"
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: StringProperty(default="*.hdr;*.pic;*.exr;*.tif;*.tiff", options={"HIDDEN"})
    lens_calibration: StringProperty(
        name="Lens calibration", subtype="FILE_PATH",
        description="OpenCV fisheye calibration (image_size, K, D), for a photograph whose "
        "header has no VIEW= or FISHEYE= line")
    photograph_pose: BoolProperty(
        name="Pose from the photograph", default=False,
        description="Place and turn the camera as the photograph's header says (a Radiance "
        "picture's -vp, -vd, -vu); off: keep where the camera stands and looks")

    @reports_errors
    def execute(self, context):
        lens_file = absolute_path(self.lens_calibration) if self.lens_calibration else None
        camera, lens = match_scene_camera(context.scene, absolute_path(self.filepath),
                                          lens_file, self.photograph_pose)
        for note in lens.notes:
            self.report({"INFO"}, note)
        self.report({"INFO"}, f"camera {camera.name} matched to {self.filepath} "
                    f"({lens.width} x {lens.height})")
        return {"FINISHED"}


classes = (SKYLIGHT_OT_match_photograph,)
