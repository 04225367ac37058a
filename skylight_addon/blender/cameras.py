"""Measurement cameras: perspective and 180-degree fisheyes, and their Radiance ``VIEW=`` options.

Cycles' panoramic settings live on the camera data in Blender 5.0 (``camera.data.panorama_type``,
``fisheye_fov``, ``fisheye_lens``) and on ``camera.data.cycles`` in older releases; both are
handled here.

Projections (theta = angle from the view direction, r = distance from the image centre, with
r = 1 at the edge of a square image):

- ``perspective``: Radiance ``-vtv`` with the horizontal and vertical field of view.
- ``fisheye-equidistant``: r = theta / (fov / 2); Radiance's angular fisheye ``-vta``
  (-vh 180 -vv 180 for a 180-degree image).
- ``fisheye-equisolid``: r = sin(theta / 2) / sin(fov / 4), the projection of most fisheye
  lenses used for sky photographs. Radiance has no view type for it (``-vth`` is the
  orthographic r = sin(theta) projection, ``-vts`` the stereographic one), so its .hdr carries no
  ``VIEW=`` line but skylight's own ``FISHEYE=`` line (``core.fisheye``; the one
  ``skylight sky --format fisheye`` writes), from which ``import-hdr`` reads the geometry back;
  evaluate glare with Radiance's tools on equidistant renders.

A camera matched to a photograph (``core.compare.match``) carries the match in its data
(``MATCH_KEY``: the photograph, its lens and the Cycles settings), so that whatever renders it
(``skylight render --match``, the Render panel) writes pictures with the photograph's geometry.

What a view means for the picture (its pixel directions, image circle and Radiance ``VIEW=``) is
``core.camera_view.camera_model``'s; this module only reads and sets Blender cameras.
"""

import json
import math
from pathlib import Path

import bpy
from mathutils import Matrix, Vector

from ..core.camera_view import model_of_record
from ..core.compare.match import CyclesLens, cycles_lens, matched_view, read_photograph_lens
from ..core.errors import SkylightError

PROJECTIONS = ("perspective", "fisheye-equidistant", "fisheye-equisolid")
_PANORAMA_TYPES = {"fisheye-equidistant": "FISHEYE_EQUIDISTANT",
                   "fisheye-equisolid": "FISHEYE_EQUISOLID"}


def panorama_settings(camera_data):
    """The object holding ``panorama_type`` etc.: the camera data (5.0) or its ``cycles`` (4.x)."""
    if hasattr(camera_data, "panorama_type"):
        return camera_data
    return camera_data.cycles


def set_projection(camera, projection, fov_deg=180.0):
    """Make ``camera`` (object) a ``projection`` camera; fisheyes get a square 180-degree view,
    centred (no lens shift: Cycles would move the image circle off the picture's centre).

    Returns the resolution constraint: "square" for fisheyes, None for perspective.
    """
    if projection not in PROJECTIONS:
        raise SkylightError(f"unknown projection {projection!r}; use one of {', '.join(PROJECTIONS)}")
    data = camera.data
    if projection == "perspective":
        data.type = "PERSP"
        return None
    data.type = "PANO"
    data.shift_x = data.shift_y = 0.0
    pano = panorama_settings(data)
    pano.panorama_type = _PANORAMA_TYPES[projection]
    fov = math.radians(fov_deg)
    pano.fisheye_fov = fov
    data.sensor_fit = "AUTO"
    if projection == "fisheye-equisolid":
        # Cycles: r_mm = 2 f sin(theta / 2); the image circle (theta = fov / 2) spans the sensor.
        pano.fisheye_lens = data.sensor_width / (4.0 * math.sin(fov / 4.0))
    return "square"


def projection_state(camera):
    """The camera settings :func:`set_projection` changes, for :func:`restore_projection`."""
    data = camera.data
    pano = panorama_settings(data)
    return {"type": data.type, "sensor_fit": data.sensor_fit, "panorama_type": pano.panorama_type,
            "fisheye_fov": pano.fisheye_fov, "fisheye_lens": pano.fisheye_lens,
            "shift": (data.shift_x, data.shift_y)}


def restore_projection(camera, state):
    """Put back the settings saved by :func:`projection_state`."""
    data = camera.data
    pano = panorama_settings(data)
    data.type, data.sensor_fit = state["type"], state["sensor_fit"]
    pano.panorama_type = state["panorama_type"]
    pano.fisheye_fov, pano.fisheye_lens = state["fisheye_fov"], state["fisheye_lens"]
    data.shift_x, data.shift_y = state["shift"]


def projection_of(camera):
    """The projection name of ``camera`` (object), or SkylightError for unsupported cameras."""
    data = camera.data
    if data.type == "PERSP":
        return "perspective"
    if data.type == "PANO":
        kind = panorama_settings(data).panorama_type
        for name, value in _PANORAMA_TYPES.items():
            if kind == value:
                return name
    raise SkylightError(f"camera {camera.name!r} is {data.type}"
                        f"{'/' + panorama_settings(data).panorama_type if data.type == 'PANO' else ''};"
                        " use a perspective or fisheye (equidistant / equisolid) camera")


def _fit(camera, width, height):
    """The frame dimension the sensor size applies to: "HORIZONTAL" or "VERTICAL" (as Blender
    resolves AUTO: the larger of the two)."""
    fit = camera.data.sensor_fit
    if fit == "AUTO":
        fit = "HORIZONTAL" if width >= height else "VERTICAL"
    return fit


def _shift(camera, width, height):
    """The camera's lens shift as Radiance's ``-vs`` / ``-vl`` [fractions of the image width and
    height]. Blender counts shift in units of the fitted frame dimension (the width for a
    horizontal fit, the height for a vertical one)."""
    data = camera.data
    size = width if _fit(camera, width, height) == "HORIZONTAL" else height
    return data.shift_x * size / width, data.shift_y * size / height


def _fov_deg(camera, width, height):
    """Horizontal and vertical field of view [degrees] of a perspective camera (unshifted frame)."""
    data = camera.data
    fit = _fit(camera, width, height)
    sensor = data.sensor_width if (data.sensor_fit == "AUTO" or fit == "HORIZONTAL") else data.sensor_height
    half = math.atan(0.5 * sensor / data.lens)
    if fit == "HORIZONTAL":
        h = half
        v = math.atan(math.tan(half) * height / width)
    else:
        v = half
        h = math.atan(math.tan(half) * width / height)
    return math.degrees(2 * h), math.degrees(2 * v)


def camera_view(camera, width, height):
    """The camera's view as a dict: projection, position [m], direction, up, fov [degrees] and,
    for perspective cameras, the lens shift (``shift_x``, ``shift_y`` [fractions of the image
    width and height], Radiance's ``-vs`` / ``-vl``). A camera matched to a photograph has the
    projection "matched" and its ``match`` record (:func:`match_camera`).

    Direction is the camera's -Z axis, up its +Y axis, both in world space.
    """
    if MATCH_KEY in camera.data:
        return _matched_view(camera, width, height)
    projection = projection_of(camera)
    rot = camera.matrix_world.to_3x3().normalized()
    vd = rot @ Vector((0.0, 0.0, -1.0))
    vu = rot @ Vector((0.0, 1.0, 0.0))
    view = {
        "projection": projection,
        "position_m": list(camera.matrix_world.translation),
        "direction": list(vd.normalized()),
        "up": list(vu.normalized()),
    }
    if projection == "perspective":
        view["hfov_deg"], view["vfov_deg"] = _fov_deg(camera, width, height)
        view["shift_x"], view["shift_y"] = _shift(camera, width, height)
    else:
        if width != height:
            raise SkylightError(f"fisheye renders must be square, got {width}x{height}")
        if camera.data.shift_x or camera.data.shift_y:
            raise SkylightError(f"fisheye camera {camera.name!r} has a lens shift, which moves "
                                "the image circle off the picture's centre; set its Shift X and "
                                "Y to 0")
        fov = math.degrees(panorama_settings(camera.data).fisheye_fov)
        view["hfov_deg"] = view["vfov_deg"] = fov
    return view


#: The camera data's custom property holding a match to a photograph (JSON).
MATCH_KEY = "skylight_match"


def photograph_view(scene, match, camera=None):
    """Where ``match`` (``core.compare.match.PhotoMatch``) puts its photograph in ``scene``:
    a ``MatchedView``.

    The position is the one given, else ``camera``'s, else the photograph header's, else the
    scene camera's; the direction (and up) the ones given, else that camera's, else the
    header's.
    """


    model, header_position = read_photograph_lens(match.photograph, match.geometry)
    position, pose = match.position_m, "given"
    if position is None and camera is None and header_position is not None:
        position, pose = header_position, "the photograph's header"
    elif position is None:
        camera = camera or scene.camera
        if camera is None:
            raise SkylightError(f"where was {match.photograph} taken? Its header does not say "
                                "and the scene has no camera: give a camera position")
    direction, up = match.direction, match.up
    if camera is not None:
        bpy.context.view_layer.update()
        rot = camera.matrix_world.to_3x3().normalized()
        if position is None:
            position, pose = tuple(camera.matrix_world.translation), f"camera {camera.name}"
        if direction is None:
            direction = tuple(rot @ Vector((0.0, 0.0, -1.0)))
            up = up or tuple(rot @ Vector((0.0, 1.0, 0.0)))
    return matched_view(match.photograph, model, position, direction, up, pose)


def match_camera(camera, view, lens):
    """Make ``camera`` (object) the camera of ``view`` (``core.compare.match.MatchedView``):
    placed and turned as the view, its lens ``lens`` (``core.compare.match.CyclesLens``), the
    match kept in its data. The scene must render it at the photograph's size."""
    right, up, axis = (Vector(v) for v in view.model.frame)
    camera.matrix_world = Matrix.Translation(Vector(view.position_m)) @ Matrix(
        (right, up, -axis)).transposed().to_4x4()
    data = camera.data
    data.sensor_fit = "AUTO"
    data.sensor_width = lens.sensor_width_mm
    data.shift_x, data.shift_y = lens.shift_x, lens.shift_y
    if lens.camera_type == "PERSP":
        data.type = "PERSP"
        data.lens_unit = "FOV"
        data.sensor_fit = "HORIZONTAL"
        data.angle = lens.angle_rad
    else:
        data.type = "PANO"
        pano = panorama_settings(data)
        pano.panorama_type = lens.panorama_type
        if lens.panorama_type == "FISHEYE_EQUISOLID":
            pano.fisheye_fov = lens.fisheye_fov_rad
            pano.fisheye_lens = lens.fisheye_lens_mm
        else:
            for k, value in enumerate(lens.polynomial):
                setattr(pano, f"fisheye_polynomial_k{k}", value)
    data[MATCH_KEY] = json.dumps({**view.record(), "cycles": lens.as_dict()}, sort_keys=True)
    return camera


def add_matched_camera(scene, match, camera=None):
    """A new camera object in ``scene`` matched to ``match`` (``core.compare.match.PhotoMatch``)
    by :func:`match_camera`, posed as :func:`photograph_view` says (by ``camera`` if given)."""


    view = photograph_view(scene, match, camera)
    name = f"matched to {Path(view.photograph).name}"
    new = bpy.data.objects.new(name, bpy.data.cameras.new(name))
    new.data.clip_start = 0.01
    scene.collection.objects.link(new)
    return match_camera(new, view, cycles_lens(view.model))


def matched_size(camera):
    """(width, height) [px] of the photograph a matched camera renders."""
    record = json.loads(camera.data[MATCH_KEY])
    return int(record["cycles"]["width"]), int(record["cycles"]["height"])


def remove_camera(camera):
    """Delete a camera object and its data (a job's temporary camera)."""
    data = camera.data
    bpy.data.objects.remove(camera)
    if data.users == 0:
        bpy.data.cameras.remove(data)


def _lens_settings(camera):
    """The camera's settings that a match sets, as numbers (for the check it still holds)."""
    data = camera.data
    pano = panorama_settings(data)
    values = [data.sensor_width, data.shift_x, data.shift_y]
    if data.type == "PERSP":
        return ("PERSP", None, values + [data.angle])
    kind = pano.panorama_type
    if kind == "FISHEYE_EQUISOLID":
        return ("PANO", kind, values + [pano.fisheye_fov, pano.fisheye_lens])
    return ("PANO", kind, values + [getattr(pano, f"fisheye_polynomial_k{k}") for k in range(5)])


def _matched_view(camera, width, height):
    """camera_view of a matched camera: its pose, and the photograph's geometry and lens, after
    checking that its lens and the picture size are still the match's."""
    record = json.loads(camera.data[MATCH_KEY])
    lens = CyclesLens.from_dict(record["cycles"])
    values = [lens.sensor_width_mm, lens.shift_x, lens.shift_y]
    if lens.camera_type == "PERSP":
        expected = ("PERSP", None, values + [lens.angle_rad])
    elif lens.panorama_type == "FISHEYE_EQUISOLID":
        expected = ("PANO", lens.panorama_type, values + [lens.fisheye_fov_rad,
                                                          lens.fisheye_lens_mm])
    else:
        expected = ("PANO", lens.panorama_type, values + list(lens.polynomial))
    actual = _lens_settings(camera)
    same = actual[:2] == expected[:2] and all(
        math.isclose(a, b, rel_tol=1e-5, abs_tol=1e-7) for a, b in zip(actual[2], expected[2]))
    photograph = record["photograph"]
    if not same:
        raise SkylightError(f"camera {camera.name!r} was matched to {photograph}, but its lens "
                            "settings have changed since (a projection override?); match it "
                            "again, or delete its custom property " + MATCH_KEY)
    if (int(width), int(height)) != (lens.width, lens.height):
        raise SkylightError(f"camera {camera.name!r} is matched to {photograph} of "
                            f"{lens.width} x {lens.height} pixels; render it at that size, not "
                            f"{width} x {height}")
    rot = camera.matrix_world.to_3x3().normalized()
    direction = rot @ Vector((0.0, 0.0, -1.0))
    up = rot @ Vector((0.0, 1.0, 0.0))

    model = model_of_record(record, width, height, direction, up)
    return {"projection": "matched", "position_m": list(camera.matrix_world.translation),
            "direction": list(direction.normalized()), "up": list(up.normalized()),
            "hfov_deg": model.projection.fov_deg, "vfov_deg": model.projection.fov_deg,
            "match": record}
