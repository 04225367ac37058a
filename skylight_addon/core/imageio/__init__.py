"""Reading and writing HDR images: Radiance RGBE, OpenEXR (all parts), float TIFF.

``read_image(path)`` dispatches on the file's suffix and returns pixels as Blender scene-linear
Rec.709 radiance [W/(sr m2)] (luminance = K * Y, DESIGN.md).
"""

from .radiance_hdr import RadianceImage, read_hdr, write_hdr, REC709_PRIMARIES
from .exr import read_exr, write_exr
from .image import HdrImage, read_image

__all__ = ["RadianceImage", "read_hdr", "write_hdr", "REC709_PRIMARIES", "read_exr",
           "write_exr", "HdrImage", "read_image"]
