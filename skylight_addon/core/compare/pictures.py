"""The pictures of a comparison: one captured (a calibrated HDR photograph) and the renders
made to match it, read with their geometry onto the captured picture's grid.

Every picture is pixel x K = luminance [cd/m2] (``core.imageio``: Radiance pictures, EXR,
skylight's renders and merges). The captured picture's geometry is its header's, or the lens
options given (as ``skylight glare`` and ``import-hdr`` take them); a render's is its own
header's (a matched render has the photograph's), else the captured picture's. All must be the
same size: a render made with ``skylight render --match CAPTURED`` is.
"""

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SkylightError
from ..fisheye import check_pixels, describes_lens, illuminance_lux, picture_model
from ..imageio import read_image
from ..photometry import luminance_cd_m2

#: A render whose circle is farther than this from the captured one's gets a note [px].
GEOMETRY_TOLERANCE_PX = 0.5


@dataclass
class ComparedPicture:
    """One picture of a comparison.

    Attributes
    ----------
    label : str
        Its column's name in the table and figures.
    path : str
    rgb : ndarray (H, W, 3)
        Scene-linear Rec.709 radiance [W/(sr m2)].
    model : core.fisheye.FisheyeModel
        Its own geometry.
    captured : bool
        True for the captured picture.
    """
    label: str
    path: str
    rgb: np.ndarray
    model: object
    captured: bool = False
    notes: list = field(default_factory=list)

    @property
    def luminance(self):
        """Luminance [cd/m2], (H, W)."""
        return luminance_cd_m2(self.rgb)

    def illuminance_at_lens_lux(self):
        """The illuminance on a plane facing the optical axis at the lens [lx] (the seed
        paper's Eq. 1 on the picture's exact pixel moments): the vertical illuminance of a
        horizontal view."""
        return illuminance_lux(self.model, self.rgb, self.model.axis)


def picture_labels(paths, labels=None):
    """Labels of the compared pictures: those given, else the files' stems.

    Where two share a stem (``luminance`` of several renders) their folders' names are used, and
    where those agree too, a number is added.

    Parameters
    ----------
    paths : sequence of str or path-like
        The pictures, the captured one first.
    labels : sequence of str or None
        One per picture.

    Returns
    -------
    list of str
        One per picture.

    Raises
    ------
    SkylightError
        For a number of labels other than the pictures'.

    Examples
    --------
    >>> picture_labels(["photo.hdr", "cycles/luminance.exr", "radiance/luminance.exr"])
    ['photo', 'cycles', 'radiance']
    """
    if labels:
        if len(labels) != len(paths):
            raise SkylightError(f"{len(labels)} labels for {len(paths)} pictures; give one "
                                "label per picture, the captured one first")
        return [str(v) for v in labels]
    stems = [Path(p).stem for p in paths]
    names = [Path(p).parent.name if stems.count(s) > 1 and Path(p).parent.name else s
             for p, s in zip(paths, stems)]
    return [n if names.count(n) == 1 else f"{n} {k + 1}" for k, n in enumerate(names)]


def read_pictures(captured, simulated, labels=None, geometry=None):
    """The captured picture and the renders as ComparedPictures, the captured first.

    Parameters
    ----------
    captured : path
        The calibrated photograph (pixel x K = luminance [cd/m2]).
    simulated : sequence of path
        The renders to compare with it, of its size.
    labels : sequence of str, optional
        One per picture, the captured one's first (default: ``picture_labels``' names).
    geometry : core.fisheye.LensGeometry, optional
        Lens options for the captured picture (else its header, or its detected circle).

    Returns
    -------
    list of ComparedPicture
        The captured picture (``captured=True``) with its geometry, then each render with its
        own header's geometry (else the captured one's) and notes where the two differ by
        more than ``GEOMETRY_TOLERANCE_PX`` [px] or in projection.

    Raises
    ------
    SkylightError
        Without a simulated picture, for labels that are not one per picture, or a render
        whose size is not the captured picture's (and from ``core.imageio.read_image`` and
        ``core.fisheye.check_pixels`` for a picture that does not read, or whose pixels are
        NaN, infinite, negative, all zero or over skylight's limit).
    """
    paths = [str(captured)] + [str(p) for p in simulated]
    if len(paths) < 2:
        raise SkylightError("give the captured picture and at least one simulated picture")
    names = picture_labels(paths, labels)
    first = read_image(captured)
    check_pixels(first.rgb)
    model = picture_model(first, geometry)
    pictures = [ComparedPicture(names[0], paths[0], first.rgb, model, captured=True)]
    for path, name in zip(paths[1:], names[1:]):
        picture = read_image(path)
        check_pixels(picture.rgb)
        if picture.rgb.shape != first.rgb.shape:
            raise SkylightError(f"{path} is {picture.rgb.shape[1]} x {picture.rgb.shape[0]} "
                                f"pixels, the captured picture {first.rgb.shape[1]} x "
                                f"{first.rgb.shape[0]}; render it with --match {captured}")
        own = _header_model(picture)
        notes = []
        if own is None:
            own = model
            notes.append(f"{name}: no VIEW= or FISHEYE= header; taken to have the captured "
                         "picture's geometry")
        else:
            off = math.hypot(own.cx - model.cx, own.cy - model.cy) + abs(
                0.5 * (own.rx + own.ry - model.rx - model.ry))
            if own.projection.name != model.projection.name or off > GEOMETRY_TOLERANCE_PX:
                notes.append(f"{name}: its geometry ({own.projection.name}, circle at "
                             f"{own.cx:.1f},{own.cy:.1f} r {own.rx:.1f}) is not the captured "
                             f"picture's ({model.projection.name}, {model.cx:.1f},"
                             f"{model.cy:.1f} r {model.rx:.1f}); render it with --match")
        pictures.append(ComparedPicture(name, path, picture.rgb, own, notes=notes))
    return pictures


def _header_model(picture):
    """A picture's geometry from its VIEW= or FISHEYE= header, or None without one."""
    if not describes_lens(picture.header, picture.view):
        return None
    return picture_model(picture)
