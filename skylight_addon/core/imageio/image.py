"""One entry point for HDR pictures: ``read_image(path)`` for .hdr/.pic, .exr, .tif/.tiff."""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SkylightError
from .exr import read_exr
from .radiance_hdr import read_hdr

_COLOUR_LAYERS = ("", "Combined.", "ViewLayer.Combined.", "RenderLayer.Combined.")


@dataclass
class HdrImage:
    """Pixels as Blender scene-linear Rec.709 radiance [W/(sr m2)] plus what the file said.

    ``rgb`` float32 (H, W, 3), row 0 at the top; ``view`` a Radiance view string (all of a
    picture's ``VIEW=`` lines in order) or None;
    ``channels`` other channels of an EXR (e.g. a saturation mask); ``metadata`` header facts.
    """

    rgb: np.ndarray
    path: str = ""
    format: str = ""
    header: tuple = ()
    view: str = None
    exposure: float = 1.0
    channels: dict = field(default_factory=dict)
    metadata: dict = field(default_factory=dict)


def _rgb_from_channels(channels, path):
    for prefix in _COLOUR_LAYERS:
        keys = [prefix + c for c in "RGB"]
        if all(k in channels for k in keys):
            return np.stack([channels[k] for k in keys], axis=-1), keys
    for key in channels:  # any layer with .R .G .B
        if key.endswith(".R"):
            base = key[:-1]
            keys = [base + c for c in "RGB"]
            if all(k in channels for k in keys):
                return np.stack([channels[k] for k in keys], axis=-1), keys
    if "Y" in channels:
        y = channels["Y"]
        return np.stack([y, y, y], axis=-1), ["Y"]
    raise SkylightError(f"{path}: no R, G, B (or Y) channels found; channels are "
                        f"{sorted(channels)[:12]}; give a picture with R, G and B channels")


def read_image(path):
    """Read an HDR picture by its suffix as an ``HdrImage``.

    Parameters
    ----------
    path : str or path-like
        A Radiance picture (.hdr, .pic, .rgbe) or an OpenEXR or TIFF file (.exr, .tif, .tiff).

    Returns
    -------
    HdrImage
        Scene-linear RGB (H, W, 3) float32 [W/(sr m2) for a calibrated picture], the header and
        view, the exposure and the channels other than R, G, B (or Y) and A.

    Raises
    ------
    SkylightError
        For a missing file, another suffix, a file that does not read, or no R, G, B (or Y)
        channels.
    """
    path = Path(path)
    if not path.is_file():
        raise SkylightError(f"image {path} does not exist; check the path")
    suffix = path.suffix.lower()
    if suffix in (".hdr", ".pic", ".rgbe"):
        img = read_hdr(path)
        # VIEW= lines apply one after the other, as Radiance's -vf reads them
        view = " ".join(img.views) if img.views else None
        return HdrImage(rgb=img.rgb, path=str(path), format="radiance", header=img.header,
                        view=view, exposure=img.exposure, metadata=img.metadata)
    if suffix in (".exr", ".tif", ".tiff"):
        channels, meta = read_exr(path)
        rgb, used = _rgb_from_channels(channels, path)
        extra = {k: v for k, v in channels.items() if k not in used and not k.endswith(".A")
                 and k != "A"}
        view = meta.get("radiance:view") or meta.get("skylight:view")
        if view is not None and not str(view).lstrip().startswith("-"):
            view = None   # not Radiance view options (a render's skylight:view is a JSON record)
        # a Radiance-style header kept as one attribute, lines joined by " | " (e.g. the
        # FISHEYE= line of an equisolid fisheye, which has no Radiance view)
        header = tuple(str(meta.get("skylight:header", "")).split(" | ")) \
            if meta.get("skylight:header") else ()
        return HdrImage(rgb=np.ascontiguousarray(rgb, dtype=np.float32), path=str(path),
                        format="exr" if suffix == ".exr" else "tiff", header=header, view=view,
                        channels=extra, metadata=meta)
    raise SkylightError(f"{path}: unsupported image type {suffix!r}; use .hdr, .pic, .exr or .tif")
