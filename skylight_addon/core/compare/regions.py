"""Regions of a compared picture: the task surface, the window, the walls.

A region is a set of pixels with a name, from

- a mask picture (PNG or any picture Pillow reads, of the captured picture's size): the pixels
  brighter than half its range, or opaque where it has an alpha channel;
- a rectangle ``X,Y,W,H`` [px]: its left and top edges from the picture's top-left corner, its
  width and height (as ``--region`` of the calibrations);
- scene objects seen through the matched camera: the pixels whose ray meets one of them first
  (``blender.scene_regions`` casts the rays; this module names its label map).

Specs on the command line are ``[NAME=]MASK.png``, ``[NAME=]X,Y,W,H`` or ``[NAME=]OBJECT[+OBJECT
...]``; a folder stands for every PNG in it, each named by its file's stem.
"""

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import SkylightError

#: Where a region's pixels are counted: on the captured picture's grid, or on the camera's (a
#: matched render's) grid, which an alignment moves onto the captured one.
FRAMES = ("captured", "camera")
_RECTANGLE = re.compile(r"^\s*-?\d+(\.\d*)?(\s*,\s*-?\d+(\.\d*)?){3}\s*$")


@dataclass
class Region:
    """A named set of pixels (``mask``, (H, W) bool) and what it came from (``source``)."""

    name: str
    mask: np.ndarray
    source: str
    frame: str = "captured"


@dataclass(frozen=True)
class RegionSpec:
    """A region as the command line names it: ``kind`` 'mask', 'rectangle' or 'objects'."""

    name: str
    kind: str
    value: object


def parse_region_specs(texts):
    """The RegionSpecs of ``--regions`` arguments (module docstring), folders expanded.

    Parameters
    ----------
    texts : iterable of str
        ``NAME=MASK.png``, ``NAME=X,Y,W,H`` [px], ``NAME=OBJECT[+OBJECT...]`` or a folder of PNG
        masks (each named by its file); ``NAME=`` may be left out.

    Returns
    -------
    list of RegionSpec
        In the order given, names unique.

    Raises
    ------
    SkylightError
        For a folder with a name or without masks, a mask that does not exist, an empty value, or
        a name given twice.

    Examples
    --------
    >>> desk, window = parse_region_specs(["desk=10,20,30,40", "glazing+frame"])
    >>> desk.kind, desk.value, window.name, window.kind, window.value
    ('rectangle', (10.0, 20.0, 30.0, 40.0), 'glazing+frame', 'objects', ('glazing', 'frame'))
    """
    specs = []
    for text in texts:
        name, sep, value = str(text).partition("=")
        if not sep:
            name, value = "", name
        value = value.strip()
        path = Path(value)
        if path.is_dir():
            if name:
                raise SkylightError(f"--regions {text!r}: a folder of masks names its regions "
                                    "by their files; leave out the NAME=")
            masks = sorted(p for p in path.iterdir() if p.suffix.lower() == ".png")
            if not masks:
                raise SkylightError(f"--regions {value}: the folder holds no PNG masks")
            specs += [RegionSpec(p.stem, "mask", str(p)) for p in masks]
        elif _RECTANGLE.match(value):
            rect = tuple(float(v) for v in value.split(","))
            specs.append(RegionSpec(name or "rectangle " + value, "rectangle", rect))
        elif path.suffix.lower() in (".png", ".tif", ".tiff", ".jpg", ".jpeg", ".bmp"):
            if not path.is_file():
                raise SkylightError(f"--regions {text!r}: mask {path} does not exist")
            specs.append(RegionSpec(name or path.stem, "mask", str(path)))
        elif value:
            objects = tuple(v.strip() for v in value.split("+") if v.strip())
            specs.append(RegionSpec(name or "+".join(objects), "objects", objects))
        else:
            raise SkylightError(f"--regions {text!r}: give NAME=MASK.png, NAME=X,Y,W,H or "
                                "NAME=OBJECT[+OBJECT...]")
    names = [s.name for s in specs]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise SkylightError(f"two regions are named {twice[0]!r}; give each its own NAME=")
    return specs


def mask_region(name, path, shape):
    """The region of a mask picture (module doc) for pictures of a shape.

    Parameters
    ----------
    name : str
        The region's name.
    path : str or path-like
        The mask (PNG or any picture Pillow reads): the pixels above half its range of values
        are in, or, with an alpha channel, those above half its range of opacity.
    shape : tuple of int
        The pictures' (H, W) [px].

    Returns
    -------
    Region
        Its mask (H, W) and its source, ``mask PATH``.

    Raises
    ------
    SkylightError
        When the mask cannot be read, is not of ``shape``, or is one flat value.
    """
    from PIL import Image  # optional wheel (core.optional)

    try:
        with Image.open(path) as picture:
            bands = picture.getbands()
            if "A" in bands:
                values = np.asarray(picture.getchannel("A"), dtype=np.float64)
            else:
                values = np.asarray(picture.convert("F"), dtype=np.float64)
    except OSError as err:
        raise SkylightError(f"cannot read the region mask {path}: {err}") from None
    if values.shape != tuple(shape):
        raise SkylightError(f"region mask {path} is {values.shape[1]} x {values.shape[0]} "
                            f"pixels, the pictures {shape[1]} x {shape[0]}; draw it on the "
                            "captured picture at its full size")
    low, high = float(values.min()), float(values.max())
    if high <= low:
        raise SkylightError(f"region mask {path} is one flat value; paint the region white "
                            "(or opaque) on black (or transparent)")
    return Region(name, values > (low + high) / 2, f"mask {path}")


def rectangle_region(name, rect, shape):
    """The region of a rectangle in pictures of a shape: the pixels whose centres lie inside it.

    Parameters
    ----------
    name : str
        The region's name.
    rect : tuple of float
        (x, y, w, h) [px], x to the right and y down from the top left corner.
    shape : tuple of int
        The pictures' (H, W).

    Returns
    -------
    Region
        Its mask (H, W).

    Raises
    ------
    SkylightError
        For a width or height that is not positive.

    Examples
    --------
    >>> int(rectangle_region("desk", (1.0, 0.0, 2.0, 1.0), (3, 4)).mask.sum())
    2
    """
    x, y, w, h = (float(v) for v in rect)
    if not (w > 0 and h > 0):
        raise SkylightError(f"region {name!r}: a rectangle needs a positive width and height, "
                            f"got {w:g} x {h:g}")
    rows = (np.arange(shape[0]) + 0.5)[:, None]
    cols = (np.arange(shape[1]) + 0.5)[None, :]
    mask = (cols >= x) & (cols < x + w) & (rows >= y) & (rows < y + h)
    return Region(name, mask, f"rectangle {x:g},{y:g},{w:g},{h:g}")


def label_regions(labels, names, source):
    """Regions of a label map, label k + 1 being ``names[k]``, counted on the camera's grid.

    Parameters
    ----------
    labels : array_like of int (H, W)
        The label map (0: no region).
    names : sequence of str
        The regions' names.
    source : str
        Where the labels come from, for the record.

    Returns
    -------
    list of Region
        One per name, in the camera's frame.
    """
    return [Region(name, np.asarray(labels) == k + 1, source, frame="camera")
            for k, name in enumerate(names)]


def outline(mask):
    """The pixels of a mask that touch a pixel outside it (4-neighbours).

    Parameters
    ----------
    mask : array_like of bool (H, W)
        The region.

    Returns
    -------
    ndarray of bool (H, W)
        Its outline; the picture's border counts as outside.

    Examples
    --------
    >>> import numpy as np
    >>> ring = outline(np.ones((3, 3), dtype=bool))
    >>> int(ring.sum()), bool(ring[1, 1])
    (8, False)
    """
    mask = np.asarray(mask, dtype=bool)
    padded = np.pad(mask, 1, constant_values=False)
    inner = (padded[:-2, 1:-1] & padded[2:, 1:-1] & padded[1:-1, :-2] & padded[1:-1, 2:])
    return mask & ~inner
