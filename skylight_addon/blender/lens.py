"""What every panel and operator with lens options shares: one definition of the lens
settings, :class:`LensSettings`, drawn by :func:`draw_lens` and read as one
``core.fisheye.LensGeometry`` by :func:`lens_geometry`, and settings saved in a .blend under the
names of an earlier release.

The panels hold the settings as one ``SkylightLensGeometry`` property group
(``Scene.skylight_hdr.lens_geometry``, ``Scene.skylight_capture.lens_geometry``); both list it in
their ``classes``, and ``blender.register_modules`` registers it once for both. The operators
with lens options (Import Fisheye HDR, Fit Sky, Match Photograph) take :class:`LensSettings`
as their own properties, as Blender's importers take their options: a script passes them as
keywords on every Blender skylight runs in (Blender 4.2's ``bpy.ops`` takes no dictionary for
a property group), and the file browser's side panel, the redo panel and the operator presets
show and keep them.
"""

import math
from dataclasses import replace

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, FloatVectorProperty, StringProperty

from ..core.deprecation import deprecation_note
from ..core.fisheye import LensGeometry, parse_lens_text
from .user_paths import absolute_path

#: The fisheye projections a panel offers (``core.fisheye.PROJECTIONS``, Radiance's view types).
PROJECTION_ITEMS = (
    ("equidistant", "Equidistant", "r = theta (Radiance -vta)"),
    ("equisolid", "Equisolid", "r = sin(theta/2), equal-area lenses"),
    ("orthographic", "Orthographic", "r = sin(theta) (Radiance -vth)"),
    ("stereographic", "Stereographic", "r = tan(theta/2) (Radiance -vts)"),
)

VIEW_ITEMS = (("UP", "Sky Dome", "Optical axis at the zenith"),
              ("HORIZONTAL", "Horizontal", "A vertical fisheye facing an azimuth (a window view)"))

#: Angles are read in degrees to this many decimals: a float property holds a float32, whose
#: step near 360 degrees is 2e-5 degrees (so 180 degrees reads 180, not 180.000005).
_DEGREE_DECIMALS = 4


class LensSettings:
    """A fisheye lens as the panels and operators set it: projection and field of view (or a
    lens calibration file), image circle, view direction, north and mirroring (units in the
    descriptions). The one definition of every lens setting: the panels' property group and
    the operators take these annotations as theirs."""

    projection: EnumProperty(name="Projection", items=PROJECTION_ITEMS, default="equidistant",
                             description="The fisheye's projection")
    field_of_view: FloatProperty(name="Field of View", default=math.pi, min=math.radians(10.0),
                                 max=2 * math.pi, subtype="ANGLE", unit="ROTATION",
                                 description="Full field across the image circle")
    radius_px: FloatProperty(name="Radius", default=0.0, min=0.0, subtype="PIXEL",
                             description="Radius of the fisheye's image circle [px] "
                                         "(0: from the picture, its header or its pixels)")
    centre_px: FloatVectorProperty(name="Centre", size=2, default=(0.0, 0.0), subtype="XYZ",
                                   description="Centre x, y of the image circle from the "
                                   "picture's left and top edges [px] (with a radius above 0)")
    view_mode: EnumProperty(name="View", items=VIEW_ITEMS, default="UP",
                            description="Where the lens looks")
    view_azimuth: FloatProperty(name="Facing", default=math.radians(270.0), min=0.0,
                                max=2 * math.pi, subtype="ANGLE", unit="ROTATION",
                                description="Compass azimuth a vertical fisheye faces "
                                "(clockwise from north)")
    north: FloatProperty(name="North at Top", default=0.0, min=-2 * math.pi, max=2 * math.pi,
                         subtype="ANGLE", unit="ROTATION",
                         description="Compass azimuth at the top of an upward (sky-dome) "
                         "picture")
    mirrored: BoolProperty(name="Mirrored", default=False,
                           description="The picture is flipped left to right (east on the "
                           "right of an upward picture with north at the top); off: as its "
                           "header says, else not flipped")
    lens_calibration: StringProperty(name="Lens Calibration", subtype="FILE_PATH",
                                     description="OpenCV fisheye (Kannala-Brandt) calibration "
                                     "file (image_size, K, D): gives the projection and the "
                                     "circle in place of Projection")


class SkylightLensGeometry(LensSettings, bpy.types.PropertyGroup):
    """The panels' lens settings (:class:`LensSettings`) as one property group."""


def _deg(radians):
    return round(math.degrees(radians), _DEGREE_DECIMALS)


def lens_geometry(props, *, lens=True, circle=True, orientation=True):
    """The ``core.fisheye.LensGeometry`` of lens settings ``props`` (a ``SkylightLensGeometry``
    or an operator with :class:`LensSettings`), the parts asked for
    (the rest None: from the picture's header or the default): projection and field of view
    [deg] where ``lens`` (a lens calibration file, where one is named, in place of the
    projection); the image circle [px] where ``circle`` and a radius above 0 are given; the
    view, north [deg] and mirroring where ``orientation`` (Mirrored off states nothing, as the
    command line without ``--mirror``). The one mapping of every panel and operator, as
    ``cli.arguments.lens_from_arguments`` is the command line's."""
    fields = {}
    if lens and props.lens_calibration.strip():
        fields.update(lens_calibration=absolute_path(props.lens_calibration),
                      fov_deg=_deg(props.field_of_view))
    elif lens:
        fields.update(projection=props.projection, fov_deg=_deg(props.field_of_view))
    if circle and props.radius_px > 0:
        fields.update(centre_px=tuple(props.centre_px), radius_px=props.radius_px)
    if orientation:
        fields.update(view="up" if props.view_mode == "UP"
                      else f"{_deg(props.view_azimuth):.6g}",
                      north_deg=_deg(props.north), mirrored=props.mirrored or None)
    return LensGeometry(**fields)


def draw_lens(layout, props, projection=True, circle=True, orientation=True, view=True,
              calibration=False):
    """The lens settings of ``props`` in a panel or an operator's options, those asked for:
    projection and field of view (and the lens calibration file where ``calibration``), the
    image circle, the orientation (the view where ``view``, else north alone: an upward
    picture's)."""
    if projection:
        row = layout.row()
        row.active = not (calibration and props.lens_calibration.strip())
        row.prop(props, "projection")
        layout.prop(props, "field_of_view")
        if calibration:
            layout.prop(props, "lens_calibration")
    if circle:
        column = layout.column(align=True)
        column.prop(props, "radius_px")
        row = column.row()
        row.active = props.radius_px > 0
        row.prop(props, "centre_px")
    if orientation:
        if view:
            layout.prop(props, "view_mode")
        upward = not view or props.view_mode == "UP"
        layout.prop(props, "north" if upward else "view_azimuth")
        if view:
            layout.prop(props, "mirrored")


def draw_from_file(layout, op, toggle, **parts):
    """An operator's "from File" ``toggle`` (``use_file_lens`` or ``use_file_view``), then the
    lens settings ``parts`` (as :func:`draw_lens` takes them) greyed out while it is on."""
    layout.prop(op, toggle)
    column = layout.column()
    column.active = not getattr(op, toggle)
    draw_lens(column, op, **parts)


#: The lens settings an operator's Lens from File (``use_file_lens``) and View from File
#: (``use_file_view``) stand for.
_FROM_FILE = {"use_file_lens": ("projection", "field_of_view", "lens_calibration"),
              "use_file_view": ("view_mode", "view_azimuth", "north", "mirrored")}


def ignored_lens_settings(operator, orientation=True):
    """Notes on the lens settings a caller set on ``operator`` (or its ``OperatorProperties``:
    a script's keywords, the redo panel) that its Lens from File or View from File leaves
    unused (``orientation``: View from File's too), one per toggle, saying how to use them."""
    props = getattr(operator, "properties", operator)
    notes = []
    for toggle, names in _FROM_FILE.items():
        if toggle not in props.bl_rna.properties or not getattr(operator, toggle):
            continue
        if toggle == "use_file_view" and not orientation:
            continue
        given = [name for name in names if props.is_property_set(name)]
        if given:
            label = props.bl_rna.properties[toggle].name
            notes.append(f"{', '.join(given)} given but {label} is on, so the picture's own are "
                         f"used; turn {label} off ({toggle}=False) to use them")
    return notes


def saved_under_old_name(settings, old_name):
    """The value a .blend saved by an earlier release holds under a setting's old name (kept
    in the file as an unregistered property), or None."""
    value = settings.get(old_name)
    if hasattr(value, "to_list"):
        value = value.to_list()
    return value


#: The lens settings an earlier release kept on the panels' own settings, before the shared
#: group: each one's name there and how its stored value reads (an enum is stored as its index).
_FLAT_SETTINGS = {"projection": lambda v: PROJECTION_ITEMS[int(v)][0],
                  "field_of_view": float, "radius_px": float,
                  "centre_px": lambda v: tuple(float(x) for x in v),
                  "view_mode": lambda v: VIEW_ITEMS[int(v)][0],
                  "view_azimuth": float, "north": float}


def lens_of_settings(settings, what, old_text, notes=None, circle=True, orientation=True):
    """The ``LensGeometry`` of a panel's settings (``settings.lens_geometry``), with the
    settings a .blend of an earlier release holds under old names used instead (each with a
    deprecation note appended to ``notes``): the flat ``projection``, ``field_of_view``, ...
    of the settings themselves (moved into the group), and the text 'PROJECTION:FOV' under
    ``old_text`` (``lens`` for the HDR settings, ``lens_projection`` for the Capture
    settings). ``what`` names the panel in the notes."""
    props = settings.lens_geometry
    flat = {name: read(settings[name]) for name, read in _FLAT_SETTINGS.items()
            if name in settings}
    if flat:
        for name, value in flat.items():
            setattr(props, name, value)
        del_names = list(flat)
        for name in del_names:   # moved into the group once, so the note is said once
            del settings[name]
        if notes is not None:
            notes.append(deprecation_note(f"the {what} settings {', '.join(del_names)}",
                                          "the Lens settings of the panel"))
    lens = lens_geometry(props, circle=circle, orientation=orientation)
    old = saved_under_old_name(settings, old_text)
    if old:
        projection, fov = parse_lens_text(old)
        lens = replace(lens, projection=projection, fov_deg=fov)
        if notes is not None:
            notes.append(deprecation_note(f"the {what} setting Lens 'PROJECTION:FOV'",
                                          "Projection and Field of view"))
    return lens


classes = (SkylightLensGeometry,)
