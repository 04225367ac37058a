"""From a sky spec, a site and an instant to a ``WorldLighting`` (texture plus sun lamps).

Specs (the ``--sky`` argument and the sky settings of a scene):

* ``cie:1`` .. ``cie:15`` -- the CIE general skies (CIE S 011/E:2003); ``cie:overcast`` -- the
  traditional CIE overcast sky. Optional ``,key=value`` options after the type:
  ``turbidity=T`` (luminous turbidity of the default level and sun models, default 2.45),
  ``ground=RHO`` (ground reflectance, default 0.2), ``en=LUX`` (the sun's direct normal
  illuminance; 0 removes the sun), ``sun=ALT,AZ`` (the sun's altitude and azimuth clockwise
  from north [degrees], instead of its position at the site and instant). E.g.
  ``cie:12,turbidity=3.5,ground=0.3`` or ``cie:12,sun=40,180``.
  The level is ``diffuse_horizontal_lux`` (Dv) or ``zenith_luminance`` (Lz) when given, otherwise
  the default of ``core/sky/levels.py`` (gensky's zenith luminance formulas for the sky's
  category); the sun of the types with a visible sun follows the luminous turbidity model there.
* ``gensky:OPTIONS`` -- Radiance gensky's skies, e.g. ``gensky:+s -t 2.45``
  (``core/sky/gensky.py``);
  the sun's position comes from the site and instant unless the options hold ``-ang ALT AZ``.
  A given Dv or Lz becomes gensky's ``-B Dv/K`` or ``-b Lz/K``.
* ``perez:dni=W,dhi=W[,dew=C,ground=RHO]`` (or ``perez:en=LUX,dv=LUX,...``) -- the Perez
  all-weather sky of a direct normal and diffuse horizontal irradiance (or illuminance), the sun
  at the site and instant (``core/sky/perez.py``).
* ``fit:IMAGE[,options]`` -- the CIE (or Perez) sky fitted to a calibrated fisheye sky picture,
  with its sun (``core/skyfit/world.py``).
* ``epw:FILE[,ground=RHO,levels=illuminance]``, ``wea:FILE[,...]`` -- the Perez sky of the
  weather file's record that holds the instant (``core/weather``); the site defaults to the
  file's.

Each kind of spec has one builder in ``BUILDERS`` (the dispatch point for further kinds).
"""

import numpy as np

from .constants import K_LM_PER_W
from .errors import SkylightError
from .site import require_aware
from .sky import CIESky, sky_texture, sky_type
from .sky.gensky import GenskySky, parse_gensky_options
from .world import WorldLighting
from .ibl.importer import hdr_lighting
from .sky.perez import PerezSky, parse_perez_options
from .skyfit.world import fit_lighting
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
            options["sun"] = (_number(item, value), _number(item, items.pop(0)))
            continue
        if not sep or key not in keys:
            raise SkylightError(f"CIE sky option {item!r} is not one of turbidity=T, ground=RHO, "
                                f"en=LUX, sun=ALT,AZ; valid specs: {VALID_SPECS}")
        options[keys[key]] = _number(item, value)
    return options


def _number(item, text):
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not np.isfinite(value):
        raise SkylightError(f"CIE sky option {item!r} needs a finite number, got {text!r}")
    return value


def _given_sun(altitude_deg, azimuth_deg):
    """(zenith, azimuth) [degrees] of a given sun altitude and azimuth, checked."""
    if not -90.0 <= altitude_deg <= 90.0:
        raise SkylightError(f"sun altitude {altitude_deg:g} is not within -90..90 degrees")
    return 90.0 - altitude_deg, azimuth_deg % 360.0


def cie_model(argument, site, when, diffuse_horizontal_lux=None, zenith_luminance=None):
    """The ``CIESky`` of a ``cie:...`` spec's argument (``12``, ``overcast,ground=0.3``,
    ``12,sun=40,180``); a given sun needs no site or instant, nor does a sky that does not
    depend on the sun (1, 3, 5, overcast) at a given level."""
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
    """The ``GenskySky`` of a ``gensky:...`` spec's option string."""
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
    """The ``PerezSky`` of a ``perez:...`` spec's options (``dni=600,dhi=120``)."""

    _no_level("perez", diffuse_horizontal_lux, zenith_luminance)
    options = parse_perez_options(argument)
    zenith, azimuth = _sun_angles(site, when)
    return PerezSky(zenith, azimuth, day_of_year=when.timetuple().tm_yday, **options)


def weather_file_model(kind):
    """The model maker of ``epw:``/``wea:`` specs (``core.weather.weather_model``)."""

    def make(argument, site, when, diffuse_horizontal_lux=None, zenith_luminance=None):
        _no_level(kind, diffuse_horizontal_lux, zenith_luminance)
        return weather_model(kind, argument, site, when)
    return make


def _no_level(kind, diffuse_horizontal_lux, zenith_luminance):
    if diffuse_horizontal_lux is not None or zenith_luminance is not None:
        raise SkylightError(f"the {kind}: sky takes its level from its irradiance or "
                            "illuminance; drop Dv/Lz (--dv, --lz)")


def _model_lighting(make_model):
    def build(argument, site, when, diffuse_horizontal_lux, zenith_luminance, width,
              north_offset_deg):
        model = make_model(argument, site, when, diffuse_horizontal_lux, zenith_luminance)
        suns = [model.sun] if model.sun is not None else []
        metadata = dict(model.metadata)
        metadata["description"] = model.description
        return WorldLighting(sky_texture(model, width), suns, metadata, float(north_offset_deg))
    return build


def _hdr_lighting(*args):
    """``hdr:IMAGE[,options]``: a fisheye HDR picture (core/ibl/importer.py)."""

    return hdr_lighting(*args)


def _fit_lighting(*args):
    """``fit:IMAGE[,options]``: the sky fitted to a fisheye HDR picture (core/skyfit/world.py)."""

    return fit_lighting(*args)


#: Spec prefix -> builder(argument, site, when, diffuse_horizontal_lux, zenith_luminance, width,
#: north_offset_deg) -> WorldLighting. Further kinds of sky register here.
BUILDERS = {
    "cie": _model_lighting(cie_model),
    "gensky": _model_lighting(gensky_model),
    "perez": _model_lighting(perez_model),
    "epw": _model_lighting(weather_file_model("epw")),
    "wea": _model_lighting(weather_file_model("wea")),
    "hdr": _hdr_lighting,
    "fit": _fit_lighting,
}


def world_from_spec(spec, site, when, diffuse_horizontal_lux=None, zenith_luminance=None,
                    width=2048, north_offset_deg=0.0):
    """World lighting for a sky spec (module docstring) at a site and an instant.

    Parameters
    ----------
    spec : str
        ``cie:N``, ``cie:overcast``, ``gensky:OPTIONS``, ``perez:...``, ``epw:FILE`` ... (see
        the module docstring).
    site : core.site.Site
        Latitude [deg north], longitude [deg east], elevation [m].
    when : datetime.datetime
        The instant, timezone-aware.
    diffuse_horizontal_lux, zenith_luminance : float, optional
        The sky's level: Dv [lx] or Lz [cd/m2] (not both).
    width : int
        Texture width [pixels] (height width / 2).
    north_offset_deg : float
        Angle from the scene's +Y to true north, counter-clockwise seen from above [degrees].

    Returns
    -------
    core.world.WorldLighting
        Texture of L / K, the sun lamp if the sky has one, metadata (spec, model parameters,
        Lz, Dv, E_n, ground luminance, K, site, time, version).
    """
    if diffuse_horizontal_lux is not None and zenith_luminance is not None:
        raise SkylightError("give either the diffuse horizontal illuminance or the zenith "
                            "luminance, not both")
    if not np.isfinite(float(north_offset_deg)):
        raise SkylightError(f"north offset {north_offset_deg} must be a finite angle in degrees")
    for name, value in (("diffuse horizontal illuminance [lx]", diffuse_horizontal_lux),
                        ("zenith luminance [cd/m2]", zenith_luminance)):
        if value is not None and not (np.isfinite(float(value)) and float(value) >= 0.0):
            raise SkylightError(f"the {name} {value} must be a finite non-negative number")
    text = str(spec).strip()
    prefix, sep, argument = text.partition(":")
    builder = BUILDERS.get(prefix.strip().lower())
    if not sep or builder is None or not argument.strip():
        raise SkylightError(f"unknown sky {spec!r}; valid: {VALID_SPECS}")
    lighting = builder(argument.strip().strip('"').strip("'"), site, when, diffuse_horizontal_lux,
                       zenith_luminance, width, north_offset_deg)
    lighting.metadata.update({
        "spec": text,
        "site": site.as_text() if site is not None else None,
        "time": when.isoformat() if when is not None else None,
        "north_offset_deg": float(north_offset_deg),
        "texture_width": int(np.shape(lighting.texture)[1]),
    })
    return lighting
