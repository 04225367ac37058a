"""Reading and writing HDR images: Radiance RGBE, OpenEXR (all parts), float TIFF.

``read_image(path)`` dispatches on the file's suffix and returns pixels as Blender scene-linear
Rec.709 radiance [W/(sr m2)] (luminance = K * Y, DESIGN.md).
"""

from .exr import read_exr, write_exr
from .image import HdrImage, read_image
from .radiance_hdr import REC709_PRIMARIES, RadianceImage, read_hdr, write_hdr

__all__ = [
           "REC709_PRIMARIES",
           "HdrImage",
           "RadianceImage",
           "read_exr",
           "read_hdr",
           "read_image",
           "write_exr",
           "write_hdr",
]
