"""The pixels of a render camera's view: which direction each pixel of a ``width`` x ``height``
picture looks, as a ``core.fisheye.FisheyeModel``.

A camera view is the dict a render job records (``core.outputs.render``, module doc):
``projection`` ("perspective", "fisheye-equidistant", "fisheye-equisolid" or "matched"),
``position_m``, ``direction``, ``up``, ``hfov_deg``, ``vfov_deg`` and the lens shift; a camera
matched to a photograph (``core.compare.match``) carries its ``match`` record, whose ``fisheye``
line is the photograph's geometry.
"""

from pathlib import Path

from .errors import SkylightError
from .fisheye import FisheyeModel, Projection, model_from_view, parse_fisheye_header
from .fisheye.radiance_view import RadianceView


def camera_model(view, width, height):
    """The ``core.fisheye.FisheyeModel`` of a camera view rendered at a size.

    Cycles' image right is the camera's +X = direction x up, so the picture is not mirrored.

    Parameters
    ----------
    view : dict
        The camera view a render job records (module doc): ``projection``, ``position_m``,
        ``direction``, ``up``, ``hfov_deg``, ``vfov_deg`` [deg], the lens shift, and ``match``
        for a camera matched to a photograph.
    width, height : int
        The picture's size [px].

    Returns
    -------
    core.fisheye.FisheyeModel
        The picture's pixel directions, image circle and Radiance view.

    Raises
    ------
    SkylightError
        For an unknown camera projection.
    """
    kind = view["projection"]
    if kind == "matched":
        return model_of_record(view["match"], width, height, view["direction"], view["up"])
    if kind == "fisheye-equisolid":  # Radiance has no view type for it
        return FisheyeModel(int(width), int(height), Projection("equisolid", view["hfov_deg"]),
                            axis=tuple(view["direction"]), up_hint=tuple(view["up"]),
                            mirrored=False, source="skylight render")
    if kind not in ("perspective", "fisheye-equidistant"):
        raise SkylightError(f"unknown camera projection {kind!r}")
    radiance = RadianceView(type="v" if kind == "perspective" else "a",
                            vp=tuple(view["position_m"]), vd=tuple(view["direction"]),
                            vu=tuple(view["up"]), vh=view["hfov_deg"], vv=view["vfov_deg"],
                            vs=view.get("shift_x", 0.0), vl=view.get("shift_y", 0.0))
    return model_from_view(radiance, int(width), int(height), source="skylight render")


def model_of_record(record, width, height, axis, up):
    """The photograph's geometry of a ``match`` record, oriented as the camera looks.

    Parameters
    ----------
    record : dict
        The ``match`` record of a camera matched to a photograph (``core.compare.match``):
        its ``fisheye`` header line and its ``photograph``.
    width, height : int
        The picture's size [px].
    axis, up : sequence of float
        The camera's view direction and up vector (world axes).

    Returns
    -------
    core.fisheye.FisheyeModel
        The photograph's lens, oriented by ``axis`` and ``up``.
    """
    model = parse_fisheye_header(record["fisheye"], int(width), int(height))
    return model.with_orientation(axis=tuple(axis), up_hint=tuple(up),
                                  source=f"matched to {Path(record['photograph']).name}")

