"""The documented limits on sizes a file or an option declares, checked before allocating.

A picture's header (RGBE, EXR, TIFF, JPEG, PNG, a camera RAW) states its own size, and a few
bytes can state a size that would take many GiB of memory; options such as ``--width`` and
``--resolution`` do the same. Every such size is checked here against a limit that no real use
meets (the largest camera frames are about 150 Mpixel, 12 000 x 12 000), before any memory is
taken, and refused with a :class:`~core.errors.SkylightError` that names the limit. Float
options and header numbers are checked finite and in range by ``core.limits``.

Limits (the manual, docs/reliability.md):

=========================  ================  =============================================
limit                      value             what
=========================  ================  =============================================
MAX_IMAGE_SIDE_PX          32768             a picture's width or height read from a file
MAX_IMAGE_PIXELS           2**28             a picture's pixels (3 GiB as float32 RGB)
MAX_TEXTURE_WIDTH_PX       16384             a sky texture's width (height half of it), a
                                             fisheye sky picture's side
MAX_RENDER_SIDE_PX         16384             a render's width or height
MAX_SAMPLES                2**24             camera or sensor samples (Cycles' own maximum)
MAX_SEED                   2**31 - 1         a Cycles noise seed (Cycles' own maximum)
MAX_PIXEL_RADIANCE         1e15 W/(sr m2)    a pixel of a picture (10^8 x the sun)
MAX_ILLUMINANCE_LUX        1e6 lx            a meter reading that calibrates a picture; a
                                             sky's ``--dv``
MAX_LUMINANCE_CD_M2        1e10 cd/m2        a luminance reading that calibrates a picture;
                                             a sky's ``--lz``
MAX_CALIBRATION_FACTOR     1e12              a calibration factor (``merge --scale``)
=========================  ================  =============================================
"""

from .errors import SkylightError
from .limits import require_positive, require_whole

#: Largest width or height of a picture read from a file [px].
MAX_IMAGE_SIDE_PX = 32768
#: Most pixels of a picture read from a file (268 million; 3 GiB as float32 RGB).
MAX_IMAGE_PIXELS = 2 ** 28
#: Largest sky texture width [px] (the height is half of it); also a fisheye sky's side.
MAX_TEXTURE_WIDTH_PX = 16384
#: Largest render width or height [px].
MAX_RENDER_SIDE_PX = 16384
#: Most samples per pixel or per sensor (Cycles' own maximum, 16 777 216).
MAX_SAMPLES = 2 ** 24
#: Largest pixel radiance of a picture [W/(sr m2)]: L = K * 1e15 = 1.8e17 cd/m2, 10^8 times
#: the sun's luminance (1.6e9 cd/m2); sums of such pixels stay far inside float32's range.
MAX_PIXEL_RADIANCE = 1e15
#: Largest meter illuminance that calibrates a picture, and largest ``--dv`` of a sky [lx] (sun
#: and sky at noon: ~1.5e5 lx).
MAX_ILLUMINANCE_LUX = 1e6
#: Largest meter luminance that calibrates a picture, and largest ``--lz`` of a sky [cd/m2]
#: (the sun's disk: ~1.6e9 cd/m2).
MAX_LUMINANCE_CD_M2 = 1e10
#: Largest calibration factor a user gives (``merge --scale``) [-].
MAX_CALIBRATION_FACTOR = 1e12
#: Largest Cycles noise seed (Cycles' own maximum; the seed is a signed 32-bit integer).
MAX_SEED = 2 ** 31 - 1


def check_image_size(width, height, source, channels=3):
    """Refuse a picture whose declared size exceeds the limits, before its pixels are read.

    Parameters
    ----------
    width, height : int
        The size the file declares [px].
    source : str or Path
        The file, named in the message.
    channels : int
        Channels the file declares (named in the message only).

    Returns
    -------
    width, height : int
        The size [px].

    Raises
    ------
    SkylightError
        A side not in 1..MAX_IMAGE_SIDE_PX, or more than MAX_IMAGE_PIXELS pixels.
    """
    width, height = int(width), int(height)
    if width < 1 or height < 1:
        raise SkylightError(f"{source}: declares an empty picture ({width} x {height} px); "
                            "the file is damaged: copy it again or write it anew")
    if width > MAX_IMAGE_SIDE_PX or height > MAX_IMAGE_SIDE_PX:
        raise SkylightError(f"{source}: declares {width} x {height} px, over skylight's limit "
                            f"of {MAX_IMAGE_SIDE_PX} px a side; the file is damaged, or "
                            "scale the picture down first")
    if width * height > MAX_IMAGE_PIXELS:
        raise SkylightError(f"{source}: declares {width} x {height} px ({width * height} "
                            f"pixels, {channels} channels), over skylight's limit of "
                            f"{MAX_IMAGE_PIXELS} pixels; scale the picture down first")
    return width, height


def check_texture_width(width, option="--width"):
    """A sky texture's width, checked: a whole number in 8..MAX_TEXTURE_WIDTH_PX.

    Parameters
    ----------
    width : int, float or str
        The width given [px].
    option : str
        What the user knows it by.

    Returns
    -------
    int
        The width [px].

    Raises
    ------
    SkylightError
        Not a whole number, or out of range.

    Examples
    --------
    >>> check_texture_width("2048")
    2048
    """
    return require_whole(width, option, 8, MAX_TEXTURE_WIDTH_PX, "px wide (skylight's limit)")


def check_render_size(width, height, option="--resolution"):
    """A render's size, checked: each side a whole number in 1..MAX_RENDER_SIDE_PX.

    Parameters
    ----------
    width, height : int, float or str
        The size given [px].
    option : str
        What the user knows it by.

    Returns
    -------
    width, height : int
        The size [px].

    Raises
    ------
    SkylightError
        Not whole numbers, or a side out of range; the message names the size given.
    """
    size = f"{option} {width}x{height}: the side"
    return tuple(require_whole(side, size, 1, MAX_RENDER_SIDE_PX, "px a side (skylight's limit)")
                 for side in (width, height))


def check_samples(samples, option="--samples"):
    """A sample count, checked: a whole number in 1..MAX_SAMPLES.

    Parameters
    ----------
    samples : int, float or str
        Samples per pixel or per sensor.
    option : str
        What the user knows it by.

    Returns
    -------
    int
        The count.

    Raises
    ------
    SkylightError
        Not a whole number, or out of range (Cycles' limit).
    """
    return require_whole(samples, option, 1, MAX_SAMPLES, "samples (Cycles' limit)")


def check_seed(seed, option="--seed"):
    """A Cycles noise seed, checked: a whole number in 0..MAX_SEED.

    Parameters
    ----------
    seed : int, float or str
        The seed given.
    option : str
        What the user knows it by.

    Returns
    -------
    int
        The seed.

    Raises
    ------
    SkylightError
        Not a whole number, or out of range (Cycles' limit).
    """
    return require_whole(seed, option, 0, MAX_SEED, "(Cycles' limit)")


def check_sky_level(option, value):
    """A sky's level, checked positive and finite and at most daylight's.

    Parameters
    ----------
    option : str
        ``--dv`` (horizontal diffuse illuminance, up to MAX_ILLUMINANCE_LUX [lx]) or an option
        ending in ``lz`` (zenith luminance, up to MAX_LUMINANCE_CD_M2 [cd/m2]).
    value : float or str
        The level given.

    Returns
    -------
    float
        The level [lx or cd/m2].

    Raises
    ------
    SkylightError
        Not a positive finite number, or above the limit.
    """
    if option.endswith("lz"):
        return require_positive(value, option, MAX_LUMINANCE_CD_M2, "cd/m2")
    return require_positive(value, option, MAX_ILLUMINANCE_LUX, "lx")
