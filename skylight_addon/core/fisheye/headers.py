"""skylight's ``FISHEYE=`` header line: the geometry of pictures Radiance has no view type for.

Equisolid and polynomial (calibrated) fisheyes have no Radiance ``-vt`` type, so their pictures
carry this line instead of ``VIEW=`` (a Radiance header line, or an EXR's ``skylight:header``
attribute); :func:`core.fisheye.model_for_image` reads it back. A circular fisheye narrower than
its picture (a full-frame camera's) carries both: ``VIEW=`` with the angular view that encloses
the picture, which Radiance's programs read, and this line with the exact circle, which skylight
prefers. The line records the picture size it was written for (``size=WxH``); a picture resized
since (Radiance's ``pfilt`` keeps header lines) has its circle scaled with it.
"""

from ..errors import SkylightError
from .model import FisheyeModel
from .projection import Projection
from .view_options import enclosing_view_options

#: Header line skylight writes for projections Radiance has no view type for (equisolid,
#: polynomial): ``FISHEYE= projection=equisolid fov=180 axis=0,0,1 up=0,1,0 mirrored=0``, and
#: where the picture was taken from when known (``position=X,Y,Z`` [m], as Radiance's -vp).
FISHEYE_HEADER = "FISHEYE="


def fisheye_header_line(model, position=None):
    """The ``FISHEYE=`` header line describing ``model`` (projection, field, orientation) and,
    when given, the ``position`` [m] it was taken from."""
    p = model.projection
    coeffs = ",".join(f"{c:.9g}" for c in p.coefficients)
    parts = [f"projection={p.name}", f"fov={p.fov_deg:.9g}",
             "axis=" + ",".join(f"{v:.9g}" for v in model.axis),
             "up=" + ",".join(f"{v:.9g}" for v in model.up_hint),
             f"mirrored={int(model.mirrored)}",
             f"centre={model.cx:.9g},{model.cy:.9g}", f"radius={model.rx:.9g},{model.ry:.9g}",
             f"size={model.width}x{model.height}"]
    if coeffs:
        parts.append(f"coefficients={coeffs}")
    if position is not None:
        parts.append("position=" + ",".join(f"{float(v) + 0.0:.9g}" for v in position))
    return FISHEYE_HEADER + " " + " ".join(parts)


def parse_fisheye_header(line, width, height):
    """The FisheyeModel of a ``FISHEYE=`` line for a ``width`` x ``height`` picture."""
    fields = dict(tok.split("=", 1) for tok in line[len(FISHEYE_HEADER):].split() if "=" in tok)
    try:
        vec = lambda k, d: tuple(float(v) for v in fields[k].split(",")) if k in fields else d
        coeffs = vec("coefficients", ())
        projection = Projection(fields.get("projection", "equidistant"),
                                float(fields.get("fov", 180.0)), coeffs)
        centre = vec("centre", (width / 2.0, height / 2.0))
        radius = vec("radius", (min(width, height) / 2.0,) * 2)
        if "size" in fields:
            w0, h0 = (int(v) for v in fields["size"].lower().split("x"))
            sx, sy = width / w0, height / h0
            centre, radius = (centre[0] * sx, centre[1] * sy), (radius[0] * sx, radius[1] * sy)
        return FisheyeModel(width, height, projection, cx=centre[0], cy=centre[1],
                            rx=radius[0], ry=radius[1], axis=vec("axis", (0.0, 0.0, 1.0)),
                            up_hint=vec("up", (0.0, 1.0, 0.0)),
                            mirrored=fields.get("mirrored", "0") not in ("0", "false"),
                            source="FISHEYE= header")
    except (ValueError, KeyError, ZeroDivisionError) as err:
        raise SkylightError(f"unreadable {FISHEYE_HEADER} header line {line!r}; fix the line "
                            "or override it with --projection, --fov, --centre and "
                            "--radius") from err


def header_position(header, radiance_view=None):
    """Where a picture was taken from [m] by its header: the ``-vp`` of its Radiance view
    options, else the ``position=`` of its ``FISHEYE=`` line; None when neither says."""
    tokens = str(radiance_view or "").replace("VIEW=", " ").split()
    position = None
    for i, token in enumerate(tokens):   # the last -vp wins, as Radiance applies them in order
        if token == "-vp":
            position = tokens[i + 1:i + 4]
    if position is None:
        lines = [ln for ln in header if str(ln).startswith(FISHEYE_HEADER)]
        fields = dict(tok.split("=", 1) for tok in lines[-1][len(FISHEYE_HEADER):].split()
                      if "=" in tok) if lines else {}
        position = fields["position"].split(",") if "position" in fields else None
    if position is None:
        return None
    try:
        values = tuple(float(v) for v in position)
    except ValueError:
        values = ()
    if len(values) != 3:
        raise SkylightError(f"unreadable position {' '.join(position)!r} in the picture's "
                            "header; fix its VIEW= -vp or FISHEYE= position= (three numbers)")
    return values


def geometry_header(model):
    """How a picture of ``model`` says its geometry: (Radiance view options or None, extra
    header lines). ``VIEW=`` alone where it gives the geometry exactly; otherwise the
    ``FISHEYE=`` line, with the enclosing ``VIEW=`` where Radiance has a view type (module
    doc)."""
    view = model.radiance_view()
    if view is not None:
        return view, []
    return enclosing_view_options(model), [fisheye_header_line(model)]
