"""Radiance views read into fisheye models: ``VIEW=`` options parsed and turned into a model.

A model's own options are written by :mod:`.view_options` (``FisheyeModel.radiance_view``).

Radiance's image coordinates run over [0, 1] across the picture (plus the -vs, -vl shifts); the
horizontal field -vh spans the full width and -vv the full height. Options are applied in order,
as Radiance's ``sscanview`` does.

References
----------
1. Radiance ``src/common/image.c`` (``setview``, ``sscanview``, ``viewray``).
"""

import math
import re
from dataclasses import dataclass, replace

from ..errors import SkylightError
from .model import FisheyeModel
from .projection import RADIANCE_VIEW_TYPES, Projection


@dataclass
class RadianceView:
    """Radiance view parameters (``rpict``'s -v options) after cumulative parsing."""

    type: str = "v"
    vp: tuple = (0.0, 0.0, 0.0)
    vd: tuple = (0.0, 1.0, 0.0)
    vu: tuple = (0.0, 0.0, 1.0)
    vh: float = 45.0
    vv: float = 45.0
    vo: float = 0.0
    va: float = 0.0
    vs: float = 0.0
    vl: float = 0.0


_VIEW_ARGS = {"-vp": 3, "-vd": 3, "-vu": 3, "-vh": 1, "-vv": 1, "-vo": 1, "-va": 1, "-vs": 1,
              "-vl": 1}


def parse_radiance_view(text, base=None):
    """Apply Radiance view options (a ``VIEW=`` line or several) to ``base`` (Radiance's default).

    Options are applied in order as Radiance's ``sscanview`` does; unknown options raise.
    """
    view = replace(base) if base is not None else RadianceView()
    tokens = str(text).replace("VIEW=", " ").split()
    i = 0
    while i < len(tokens):
        tok = tokens[i]
        if re.fullmatch(r"-vt[a-z]", tok):
            view.type = tok[3]
            i += 1
            continue
        if tok in _VIEW_ARGS:
            n = _VIEW_ARGS[tok]
            try:
                vals = [float(v) for v in tokens[i + 1:i + 1 + n]]
            except ValueError as err:
                raise SkylightError(f"VIEW: bad number after {tok} in {text!r}; fix the header "
                                    "line or override it with --projection and --fov") from err
            if len(vals) != n:
                raise SkylightError(f"VIEW: {tok} needs {n} value(s) in {text!r}; fix the header "
                                    "line or override it with --projection and --fov")
            setattr(view, tok[1:], tuple(vals) if n == 3 else vals[0])
            i += 1 + n
            continue
        if tok == "-vf":
            raise SkylightError("VIEW: -vf (a view file) cannot be followed from a header; give "
                                "the view with --projection, --fov and --view instead")
        raise SkylightError(f"VIEW: unknown option {tok!r} in {text!r}; fix the header line "
                            "or override it with --projection and --fov")
    return view


def model_from_view(view, width, height, source="VIEW= header"):
    """The FisheyeModel of a Radiance view for a ``width`` x ``height`` picture.

    Radiance's image coordinates run over [0, 1] across the picture (plus -vs, -vl shifts); the
    horizontal field -vh spans the full width and -vv the full height.
    """
    if isinstance(view, str):
        view = parse_radiance_view(view)
    if view.type not in RADIANCE_VIEW_TYPES:
        raise SkylightError(f"Radiance view type -vt{view.type} is not a fisheye or perspective "
                            "view; skylight imports -vta, -vth, -vts and -vtv pictures")
    name = RADIANCE_VIEW_TYPES[view.type]
    hh, vv = math.radians(view.vh) / 2, math.radians(view.vv) / 2
    if name == "perspective":
        # the "circle" of a perspective picture passes through its corners
        t_h, t_v = math.tan(hh), math.tan(vv)
        t_d = math.hypot(t_h, t_v)
        return FisheyeModel(width, height, Projection(name, 2 * math.degrees(math.atan(t_d))),
                            cx=width * (0.5 - view.vs), cy=height * (0.5 + view.vl),
                            rx=width / 2.0 * t_d / t_h, ry=height / 2.0 * t_d / t_v,
                            axis=view.vd, up_hint=view.vu, mirrored=False, source=source)
    projection = Projection(name, view.vh)
    ratio = {"equidistant": vv / hh,
             "orthographic": math.sin(vv) / math.sin(hh),
             "stereographic": math.tan(vv / 2) / math.tan(hh / 2)}[name]
    return FisheyeModel(width, height, projection,
                        cx=width * (0.5 - view.vs), cy=height * (0.5 + view.vl),
                        rx=width / 2.0, ry=height / 2.0 / ratio,
                        axis=view.vd, up_hint=view.vu, mirrored=False, source=source)
