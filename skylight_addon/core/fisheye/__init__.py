"""The fisheye camera model: projections, image circle, orientation, per-pixel geometry.

One topic per module:

- :mod:`.projection`: the lens projections r(theta) (equidistant, equisolid, orthographic,
  stereographic, perspective, calibrated polynomial) and their Radiance view types;
- :mod:`.model`: ``FisheyeModel``, a picture's size, projection, circle and orientation, with
  the world direction of every pixel;
- :mod:`.geometry`: exact per-pixel solid angles and direction moments (Green's theorem);
- :mod:`.illuminance`: the illuminance a picture gives a sensor (the seed paper's Eq. 1);
- :mod:`.circle`: the image circle found in a picture;
- :mod:`.lens_geometry`: ``LensGeometry``, what is known of a picture's lens (the options,
  its header, the circle found in it), the one value every caller passes;
- :mod:`.radiance_view`: Radiance ``VIEW=`` options read into a model;
- :mod:`.view_options`: a model's Radiance view options;
- :mod:`.headers`: skylight's ``FISHEYE=`` header line, and which lines a picture's geometry
  takes;
- :mod:`.orientation`: view direction ('up', a compass azimuth) and north;
- :mod:`.lens`: lens calibrations (OpenCV's Kannala-Brandt fisheye model);
- :mod:`.picture`: a picture's ``LensGeometry`` read from its header and pixels, and the
  model it gives;
- :mod:`.working`: a picture's image circle cut out and reduced, with its model.

Every name below is importable from ``core.fisheye`` itself. Calibration to a meter reading
is :mod:`core.calibration`'s (it uses this package; this package never uses it).
"""

from ..photometry import relative_luminance as luminance_image
from .circle import Circle, detect_circle
from .geometry import solid_angle_density
# the per-pixel geometry caches, by the names benchmarks clear them by
from .geometry import local_geometry as _local_geometry  # noqa: F401
from .geometry import world_geometry as _world_geometry  # noqa: F401
from .headers import (FISHEYE_HEADER, fisheye_header_line, geometry_header, header_position,
                      parse_fisheye_header)
from .illuminance import default_normal, front_coverage, illuminance_lux
from .lens import model_from_kannala_brandt, read_kannala_brandt
from .lens_geometry import LENS_SPEC_KEYS, LensGeometry, parse_lens_spec, parse_lens_text
from .model import FisheyeModel
from .orientation import oriented, parse_view_direction
from .picture import check_pixels, describes_lens, model_for_image, picture_model, read_lens
from .projection import (PROJECTION_ALIASES, PROJECTIONS, RADIANCE_VIEW_TYPES, Projection,
                         canonical_projection)
from .radiance_view import RadianceView, model_from_view, parse_radiance_view
from .view_options import enclosing_view_options, view_options

__all__ = [
    "FISHEYE_HEADER",
    "LENS_SPEC_KEYS",
    "PROJECTIONS",
    "PROJECTION_ALIASES",
    "RADIANCE_VIEW_TYPES",
    "Circle",
    "FisheyeModel",
    "LensGeometry",
    "Projection",
    "RadianceView",
    "canonical_projection",
    "check_pixels",
    "default_normal",
    "describes_lens",
    "detect_circle",
    "enclosing_view_options",
    "fisheye_header_line",
    "front_coverage",
    "geometry_header",
    "header_position",
    "illuminance_lux",
    "luminance_image",
    "model_for_image",
    "model_from_kannala_brandt",
    "model_from_view",
    "oriented",
    "parse_fisheye_header",
    "parse_lens_spec",
    "parse_lens_text",
    "parse_radiance_view",
    "parse_view_direction",
    "picture_model",
    "read_kannala_brandt",
    "read_lens",
    "solid_angle_density",
    "view_options",
]
