"""``skylight illuminance``: the illuminance at the lens from a calibrated fisheye picture.

    skylight illuminance view.hdr
    skylight illuminance sky.hdr --direction west
    skylight illuminance photo.hdr --projection equisolid --fov 186 --direction 0,0,1

Prints one JSON line per picture: the illuminance [lx] on a plane facing the direction (by
default the lens axis: the vertical illuminance at the eye of a horizontal view, what
``evalglare -V`` prints; the horizontal illuminance of a sky dome looking up).
"""

import argparse
import sys

import numpy as np

from ..core.constants import K_LM_PER_W
from ..core.fisheye import check_pixels, front_coverage, illuminance_lux, picture_model
from ..core.fisheye.model import normalise
from ..core.imageio import read_image
from ..core.provenance import Provenance
from .arguments import add_lens_arguments, lens_from_arguments
from .glare import line_of_sight
from .output import emit

_DESCRIPTION = """\
The illuminance [lx] a calibrated fisheye picture (pixel x 179 = luminance in cd/m2) gives a
plane at the lens: the seed paper's Eq. 1, E = K sum_i Y_i omega_i cos(eta_i), with each pixel's
exact direction moment (the integral of its directions over its solid angle) from the lens
geometry, over the half-space in front of the plane."""

_EPILOG = """\
geometry: the picture's FISHEYE= or VIEW= header (skylight merge writes it) or the options, as
skylight import-hdr reads them; what is assumed (no header) is said on stderr and printed.
direction: the plane's normal: the lens axis by default; up, down, a compass azimuth (west, 250)
or X,Y,Z in world axes (+X east, +Y north, +Z up).
exit status: 0 done (warnings on stderr), 2 bad arguments or input (one-line message)."""

#: Below this share of the half-space in front of the plane, the picture misses light: warned.
MIN_COVERAGE = 0.99


def add_parser(subparsers):
    p = subparsers.add_parser(
        "illuminance", help="illuminance at the lens from a calibrated fisheye picture (Eq. 1)",
        description=_DESCRIPTION, epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("images", nargs="+", metavar="IMAGE",
                   help="calibrated fisheye HDR pictures (.hdr, .pic, .exr, .tif)")
    p.add_argument("--direction", metavar="DIR",
                   help="normal of the plane: up, down, a compass azimuth or X,Y,Z (default: "
                   "the lens axis)")
    add_lens_arguments(p)
    p.set_defaults(func=run)
    return p


def run(args):
    lens = lens_from_arguments(args)
    direction = line_of_sight(args.direction, "--direction")
    for image in args.images:
        picture = read_image(image)
        check_pixels(picture.rgb)
        model = picture_model(picture, lens)
        if model.assumed:
            print(f"skylight illuminance: note: {image}: {model.assumption_note()}",
                  file=sys.stderr)
        normal = np.asarray(model.axis) if direction is None else normalise(direction)
        lux = illuminance_lux(model, picture.rgb, normal)
        coverage = front_coverage(model, normal)
        if coverage < MIN_COVERAGE:
            print(f"skylight illuminance: warning: {image}: the picture covers "
                  f"{100 * coverage:.1f} % of the half-space in front of the plane; the "
                  "illuminance misses the light from the rest", file=sys.stderr)
        record = Provenance.of(inputs=[image]).as_record()
        record.update({"image": str(image), "illuminance_lux": lux,
                       "direction": [float(v) for v in normal], "coverage": coverage,
                       "geometry_from": model.source, "geometry_assumed": list(model.assumed),
                       "geometry": model.describe(), "K_lm_per_W": K_LM_PER_W})
        emit(record)
    return 0
