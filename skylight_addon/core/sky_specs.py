"""The sky models of a sky spec's analytic kinds: ``cie:``, ``gensky:``, ``perez:``, ``epw:`` and
``wea:`` (their syntax is ``core.lighting``'s module doc), from a site and an instant.

``MODEL_MAKERS`` maps each prefix to its maker(argument, site, when, diffuse_horizontal_lux,
zenith_luminance) -> a ``core.sky`` model (with ``sun``, ``metadata``, ``description`` and
luminances); :func:`sky_model` reads a whole spec. The picture kinds (``hdr:``, ``fit:``) build
world lighting themselves and are ``core.lighting``'s.
"""

from .constants import K_LM_PER_W
from .errors import SkylightError
from .limits import require_number
from .site import require_aware
from .sky import CIESky, sky_type
from .sky.gensky import GenskySky, parse_gensky_options
from .sky.perez import PerezSky, parse_perez_options
from .solar import sun_position
from .weather import weather_model

VALID_SPECS = ("cie:1 .. cie:15, cie:overcast (optionally "
               "',turbidity=T,ground=RHO,en=LUX,sun=ALT,AZ'), "
               "gensky:\"OPTIONS\" (e.g. gensky:\"+s -t 2.45\"), "
               "perez:dni=W,dhi=W[,dew=C,ground=RHO] (or en=LUX,dv=LUX), "
               "epw:FILE[,ground=RHO,levels=illuminance], wea:FILE, "
               "hdr:IMAGE[,view=up,north=0,projection=equisolid,lux=E,...], "
               "fit:IMAGE[,sun=ALT:AZ,sun_mask=DEG,min_altitude=DEG,model=best|perez|cie:N]")


def _sun_angles(site, when):
    """(zenith, azimuth) of the sun [degrees] at ``site`` and ``when`` (core/solar.py, NREL SPA)."""
    if site is None or when is None:
        raise SkylightError("this sky needs a site and a time (--site LAT,LON --time ISO8601), "
                            "or its sun's position (cie:N,sun=ALT,AZ; gensky -ang ALT AZ)")
    require_aware(when)
    pos = sun_position(when, site.latitude, site.longitude, site.elevation)
    return float(pos.zenith), float(pos.azimuth)


def _cie_options(text):
    """The ``key=value`` options after a CIE sky's type; ``sun=ALT,AZ`` takes two numbers."""
    options = {}
    keys = {"turbidity": "turbidity", "ground": "ground_reflectance", "en": "direct_normal_lux"}
    items = [p.strip() for p in text.split(",") if p.strip()]
    while items:
        item = items.pop(0)
        key, sep, value = (part.strip() for part in item.partition("="))
        if sep and key == "sun" and items:
            options["sun"] = (require_number(value, f"CIE sky option {item!r}"),
                              require_number(items.pop(0), f"CIE sky option {item!r}"))
            continue
        if not sep or key not in keys:
            raise SkylightError(f"CIE sky option {item!r} is not one of turbidity=T, ground=RHO, "
                                f"en=LUX, sun=ALT,AZ; valid specs: {VALID_SPECS}")
        options[keys[key]] = require_number(value, f"CIE sky option {item!r}")
    return options


def _given_sun(altitude_deg, azimuth_deg):
    """(zenith, azimuth) [degrees] of a given sun altitude and azimuth, checked."""
    altitude_deg = require_number(altitude_deg, "the sun's altitude", -90.0, 90.0, "degrees")
    return 90.0 - altitude_deg, azimuth_deg % 360.0


def cie_model(argument, site, when, diffuse_horizontal_lux=None, zenith_luminance=None):
    """The ``CIESky`` of a ``cie:...`` spec's argument.

    A given sun needs no site or instant, nor does a sky that does not depend on the sun (1, 3,
    5, overcast) at a given level.

    Parameters
    ----------
    argument : str
        The spec after ``cie:``: ``12``, ``overcast,ground=0.3``, ``12,sun=40,180``.
    site : core.site.Site or None
        Where the sun is computed.
    when : datetime or None
        An aware instant.
    diffuse_horizontal_lux : float, optional
        The sky's level as its diffuse horizontal illuminance Dv [lx].
    zenith_luminance : float, optional
        The sky's level as its zenith luminance Lz [cd/m2].

    Returns
    -------
    core.sky.CIESky
        The sky, its sun at the given position or at the SPA's (core.solar).

    Raises
    ------
    SkylightError
        For an unknown sky type or option, or a sun-dependent sky without a site and a time.

    Examples
    --------
    A given sun needs no site or time:

    >>> sky = cie_model("12,sun=40,180", None, None)
    >>> sky.sun_zenith_deg, sky.sun_azimuth_deg
    (50.0, 180.0)
    """
    number, _, rest = argument.partition(",")
    try:
        kind = sky_type(number)
    except SkylightError:
        raise SkylightError(f"unknown CIE sky 'cie:{argument}'; valid: {VALID_SPECS}") from None
    options = _cie_options(rest)
    sun = options.pop("sun", None)
    if sun is not None:
        zenith, azimuth = _given_sun(*sun)
    elif (site is None or when is None) and not kind.depends_on_sun:
        zenith = azimuth = None  # checked by CIESky: a level given and no sun lamp
    else:
        zenith, azimuth = _sun_angles(site, when)
    return CIESky(kind, zenith, azimuth, zenith_luminance_cd_m2=zenith_luminance,
                  diffuse_horizontal_lux=diffuse_horizontal_lux,
                  day_of_year=when.timetuple().tm_yday if when is not None else None, **options)


def gensky_model(argument, site, when, diffuse_horizontal_lux=None, zenith_luminance=None):
    """The ``GenskySky`` of a ``gensky:...`` spec's option string.

    Parameters
    ----------
    argument : str
        gensky's options (``+s -t 2.45``; ``-ang ALT AZ`` gives the sun).
    site : core.site.Site or None
        Where the sun is computed.
    when : datetime or None
        An aware instant.
    diffuse_horizontal_lux : float, optional
        The sky's level as its diffuse horizontal illuminance Dv [lx].
    zenith_luminance : float, optional
        The sky's level as its zenith luminance Lz [cd/m2].

    Returns
    -------
    core.sky.gensky.GenskySky
        The sky, its sun from ``-ang`` or at the SPA's position (core.solar).

    Raises
    ------
    SkylightError
        For a level given both in the options (-b/-B) and as Dv/Lz, options gensky refuses, or
        no sun position without a site and a time.
    """
    opts = parse_gensky_options(argument)
    if diffuse_horizontal_lux is not None or zenith_luminance is not None:
        if opts.zenith_unit != 0:
            raise SkylightError("give the sky level either in the gensky options (-b/-B) or as "
                                "Dv/Lz, not both")
        if diffuse_horizontal_lux is not None:
            opts.zenith, opts.zenith_unit = float(diffuse_horizontal_lux) / K_LM_PER_W, -1
        else:
            opts.zenith, opts.zenith_unit = float(zenith_luminance) / K_LM_PER_W, 1
    if opts.angles is not None:
        return GenskySky(opts)
    zenith, azimuth = _sun_angles(site, when)
    return GenskySky(opts, 90.0 - zenith, azimuth)


def perez_model(argument, site, when, diffuse_horizontal_lux=None, zenith_luminance=None):
    """The ``PerezSky`` of a ``perez:...`` spec's options.

    Parameters
    ----------
    argument : str
        The spec after ``perez:``: ``dni=600,dhi=120`` [W/m2], ``en=LUX,dv=LUX`` [lx].
    site : core.site.Site or None
        Where the sun is computed.
    when : datetime or None
        An aware instant.
    diffuse_horizontal_lux : float, optional
        The sky's level as its diffuse horizontal illuminance Dv [lx].
    zenith_luminance : float, optional
        The sky's level as its zenith luminance Lz [cd/m2].
        Neither is taken: the Perez sky's level is its irradiance or illuminance.

    Returns
    -------
    core.sky.perez.PerezSky
        The sky, its sun at the SPA's position (core.solar).

    Raises
    ------
    SkylightError
        For Dv or Lz given, options the Perez sky refuses, or no site and time.
    """
    _no_level("perez", diffuse_horizontal_lux, zenith_luminance)
    options = parse_perez_options(argument)
    zenith, azimuth = _sun_angles(site, when)
    return PerezSky(zenith, azimuth, day_of_year=when.timetuple().tm_yday, **options)


def weather_file_model(kind):
    """The model maker of ``epw:`` or ``wea:`` specs (``core.weather.weather_model``).

    Parameters
    ----------
    kind : str
        ``"epw"`` or ``"wea"``.

    Returns
    -------
    callable
        maker(argument, site, when, diffuse_horizontal_lux, zenith_luminance) -> ``PerezSky``,
        refusing Dv and Lz (the file gives the level).
    """

    def make(argument, site, when, diffuse_horizontal_lux=None, zenith_luminance=None):
        _no_level(kind, diffuse_horizontal_lux, zenith_luminance)
        return weather_model(kind, argument, site, when)
    return make


def _no_level(kind, diffuse_horizontal_lux, zenith_luminance):
    if diffuse_horizontal_lux is not None or zenith_luminance is not None:
        raise SkylightError(f"the {kind}: sky takes its level from its irradiance or "
                            "illuminance; drop Dv/Lz (--dv, --lz)")


#: Spec prefix -> maker(argument, site, when, diffuse_horizontal_lux, zenith_luminance) -> model.
MODEL_MAKERS = {
    "cie": cie_model,
    "gensky": gensky_model,
    "perez": perez_model,
    "epw": weather_file_model("epw"),
    "wea": weather_file_model("wea"),
}


def sky_model(spec, site, when, diffuse_horizontal_lux=None, zenith_luminance=None):
    """The ``core.sky`` model of an analytic sky spec at a site and an instant.

    Parameters
    ----------
    spec : str
        ``cie:12``, ``gensky:+s``, ``perez:dni=600,dhi=120``, ``epw:FILE``, ``wea:FILE``.
    site : core.site.Site or None
        Where the sun is computed.
    when : datetime or None
        An aware instant.
    diffuse_horizontal_lux : float, optional
        The sky's level as its diffuse horizontal illuminance Dv [lx].
    zenith_luminance : float, optional
        The sky's level as its zenith luminance Lz [cd/m2].

    Returns
    -------
    core.sky model or None
        The sky (``MODEL_MAKERS``); None for a spec of another kind (``hdr:``, ``fit:`` or
        unknown).

    Raises
    ------
    SkylightError
        For what the spec's maker refuses.

    Examples
    --------
    >>> sky_model("hdr:sky.hdr", None, None) is None
    True
    """
    prefix, _, argument = str(spec).strip().partition(":")
    maker = MODEL_MAKERS.get(prefix.strip().lower())
    if maker is None or not argument.strip():
        return None
    return maker(argument.strip().strip('"').strip("'"), site, when, diffuse_horizontal_lux,
                 zenith_luminance)
