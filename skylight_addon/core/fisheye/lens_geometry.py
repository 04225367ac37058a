"""A picture's lens geometry as it is stated: the one value every step that needs a picture's
directions takes (import, merge, glare, illuminance, compare, match, capture).

A :class:`LensGeometry` holds what is known of a lens: the user's options (projection, field
of view, polynomial coefficients, image circle, view direction, north, mirroring, an OpenCV
lens calibration), the picture's own header lines (skylight's ``FISHEYE=`` line, Radiance's
``VIEW=`` options) and, where neither fixes the circle, the circle found in the picture's
pixels. It is made once, from the options (the constructor) and from a picture
(:func:`core.fisheye.picture.read_lens`), and turned into the ``FisheyeModel`` of a picture
of a given size by :func:`core.fisheye.picture.model_for_image`. The word *projection* here is
always the lens projection r(theta) (:mod:`.projection`).
"""

from dataclasses import dataclass, replace

from ..errors import SkylightError
from ..limits import require_number
from .projection import canonical_projection

#: An image circle's radius [px]: at least a pixel, at most a picture's side (2^28 pixels).
RADIUS_RANGE_PX = (1.0, 1e6)
#: An image circle's centre [px]: within a radius's reach of the picture's corner.
CENTRE_RANGE_PX = (-RADIUS_RANGE_PX[1], RADIUS_RANGE_PX[1])


@dataclass(frozen=True)
class LensGeometry:
    """What is known of a picture's lens (module doc); None: not stated, from the header or
    the default.

    Parameters
    ----------
    projection : str, optional
        The lens projection (``core.fisheye.PROJECTIONS`` or an alias; kept canonical).
    fov_deg : float, optional
        Full field of view across the image circle [deg].
    coefficients : tuple of float
        A polynomial lens's c1, c2, ... of r/R = sum c_k theta^k [1/rad^k].
    centre_px : (float, float), optional
        Image circle centre (x, y) [px from the picture's left and top edges].
    radius_px : float, optional
        Image circle radius [px].
    view : str, optional
        Which way the lens looks: 'up', 'down' or a compass azimuth ('west', '270').
    north_deg : float, optional
        The compass azimuth at the top of an upward picture [deg clockwise from north].
    mirrored : bool, optional
        True when the picture is left-right flipped relative to a view through the lens.
    lens_calibration : str, optional
        An OpenCV fisheye (Kannala-Brandt) calibration file giving projection and circle.
    header : tuple of str
        The picture's header lines (a ``FISHEYE=`` line among them).
    radiance_view : str, optional
        The picture's Radiance view options (its ``VIEW=`` lines).
    found_circle : (float, float, float), optional
        The image circle (x, y, radius) [px] found in the picture's pixels, used where neither
        the header nor the options fix the circle.
    found_in : str
        Where that circle was found ('' for the picture itself, else a frame's name).
    found_snapped : bool
        True when the circle found was snapped to the picture's inscribed circle.
    """

    projection: str = None
    fov_deg: float = None
    coefficients: tuple = ()
    centre_px: tuple = None
    radius_px: float = None
    view: str = None
    north_deg: float = None
    mirrored: bool = None
    lens_calibration: str = None
    header: tuple = ()
    radiance_view: str = None
    found_circle: tuple = None
    found_in: str = ""
    found_snapped: bool = False

    def __post_init__(self):
        if self.projection is not None:
            object.__setattr__(self, "projection", canonical_projection(self.projection))
        # the field of view and north are checked where they are used (the projection's own
        # range, ``oriented``), whose messages name the projection
        object.__setattr__(self, "coefficients", tuple(float(c) for c in self.coefficients))
        if self.centre_px is not None:
            centre = tuple(self.centre_px)
            if len(centre) != 2:
                raise SkylightError(f"the image circle centre needs 2 numbers X,Y [pixels], got "
                                    f"{len(centre)}")
            object.__setattr__(self, "centre_px", tuple(
                require_number(v, "image circle centre (--centre)", *CENTRE_RANGE_PX, "px")
                for v in centre))
        if self.radius_px is not None:
            object.__setattr__(self, "radius_px", require_number(
                self.radius_px, "image circle radius (--radius)", *RADIUS_RANGE_PX, "px"))
        if self.mirrored is not None:
            object.__setattr__(self, "mirrored", bool(self.mirrored))
        if self.view is not None:
            object.__setattr__(self, "view", str(self.view))
        object.__setattr__(self, "header", tuple(str(line) for line in self.header))
        if self.found_circle is not None:
            object.__setattr__(self, "found_circle", tuple(float(v) for v in self.found_circle))

    @property
    def given(self):
        """True when the options state the lens (projection, field of view, coefficients,
        circle or a lens calibration), apart from what a header says."""
        return bool(self.lens_calibration or self.projection or self.fov_deg is not None
                    or self.coefficients or self.centre_px is not None
                    or self.radius_px is not None)

    @property
    def circle_given(self):
        """True when the options give both the circle's centre and its radius."""
        return self.centre_px is not None and self.radius_px is not None

    def with_picture(self, header=(), radiance_view=None):
        """A copy holding a picture's header lines and ``VIEW=`` options (the options kept)."""
        return replace(self, header=tuple(header), radiance_view=radiance_view or None)

    def with_found_circle(self, cx, cy, radius, found_in="", snapped=False):
        """A copy with the image circle found in the pixels: centre (``cx``, ``cy``) and
        ``radius`` [px], where it was found (a frame's name, or '') and whether it was snapped
        to the inscribed circle."""
        return replace(self, found_circle=(cx, cy, radius), found_in=str(found_in),
                       found_snapped=bool(snapped))


#: The ``KEY=VALUE`` options of a picture spec (``hdr:IMAGE,...``, ``--match PHOTO,...``)
#: that describe its lens: the LensGeometry field and the type of each (``centre=X:Y`` and
#: ``mirror`` alone, meaning mirror=1, besides).
LENS_SPEC_KEYS = {"projection": ("projection", str), "fov": ("fov_deg", float),
                  "view": ("view", str), "north": ("north_deg", float),
                  "mirror": ("mirrored", bool), "radius": ("radius_px", float),
                  "centre": ("centre_px", tuple), "center": ("centre_px", tuple),
                  "lens_calibration": ("lens_calibration", str)}


def spec_value(key, kind, sep, value, what="hdr:"):
    """The value of one ``KEY=VALUE`` spec option as ``kind`` (str, float, bool, or tuple for
    a centre X:Y [px]); ``sep`` is '' for a key given alone (a bool's True). SkylightError
    naming the option (``what`` the spec's kind) when it does not read."""
    if kind is bool:
        return (not sep) or value.strip().lower() in ("1", "true", "yes", "on")
    try:
        if kind is tuple:
            return tuple(float(v) for v in value.split(":"))
        return kind(value)
    except ValueError as err:
        if kind is tuple:
            raise SkylightError(f"{what} centre must be X:Y pixels, got {value!r}") from err
        raise SkylightError(f"{what} option {key} needs a {kind.__name__}, got "
                            f"{value!r}") from err


def parse_lens_spec(text, what="--match"):
    """A picture and its lens options from one spec, ``PICTURE[,KEY=VALUE...]``.

    Parameters
    ----------
    text : str
        The spec, keys in LENS_SPEC_KEYS (``centre=X:Y`` [px], ``fov`` [deg], ``north``
        [deg], ``radius`` [px], ``mirror`` alone for 1).
    what : str
        The option the spec was given to, for the messages.

    Returns
    -------
    (str, LensGeometry)
        The picture's path and the lens the keys state.

    Raises
    ------
    SkylightError
        For a key that is no lens option, or a value that does not read.
    """
    parts = [p.strip() for p in str(text).split(",")]
    given = {}
    for part in parts[1:]:
        key, sep, value = part.partition("=")
        key = key.strip().lower().replace("-", "_")
        if key not in LENS_SPEC_KEYS:
            raise SkylightError(f"{what}: {key!r} is not a lens option; give "
                                "PHOTO[,KEY=VALUE...] with keys among lens_calibration, "
                                "projection, fov, centre, radius, view, north, mirror")
        name, kind = LENS_SPEC_KEYS[key]
        given[name] = spec_value(key, kind, sep, value, what)
    return parts[0], LensGeometry(**given)


def parse_lens_text(text):
    """The deprecated 'PROJECTION[:FOV_DEG]' lens text (an earlier release's ``--lens``, and
    its saved settings) -> (projection, fov_deg [deg])."""
    name, _, fov = str(text).partition(":")
    try:
        return canonical_projection(name.strip()), float(fov) if fov else 180.0
    except (ValueError, SkylightError) as err:
        raise SkylightError(f"lens {text!r}: expected PROJECTION[:FOV_DEG], e.g. "
                            "equidistant:180") from err
