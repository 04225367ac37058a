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

import math

import numpy as np

from .errors import SkylightError
from .ibl.importer import hdr_lighting
from .limits import require_number
from .sky import sky_texture
from .sky_specs import MODEL_MAKERS, VALID_SPECS
from .skyfit.world import fit_lighting
from .world import WorldLighting


def _model_lighting(make_model):
    def build(argument, site, when, diffuse_horizontal_lux, zenith_luminance, width,
              north_offset_deg):
        model = make_model(argument, site, when, diffuse_horizontal_lux, zenith_luminance)
        suns = [model.sun] if model.sun is not None else []
        metadata = dict(model.metadata)
        metadata["description"] = model.description
        return WorldLighting(sky_texture(model, width), suns, metadata, float(north_offset_deg))
    return build


#: Spec prefix -> builder(argument, site, when, diffuse_horizontal_lux, zenith_luminance, width,
#: north_offset_deg) -> WorldLighting: the analytic skies of ``core.sky_specs``, a fisheye HDR
#: picture (``hdr:``, core/ibl/importer.py) and the sky fitted to one (``fit:``,
#: core/skyfit/world.py). Further kinds of sky register here.
BUILDERS = {**{prefix: _model_lighting(make) for prefix, make in MODEL_MAKERS.items()},
            "hdr": hdr_lighting,
            "fit": fit_lighting}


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

    Raises
    ------
    SkylightError
        For both levels, a level or north offset that is not a finite number in range, an
        unknown spec, or what the sky's builder refuses.
    """
    if diffuse_horizontal_lux is not None and zenith_luminance is not None:
        raise SkylightError("give either the diffuse horizontal illuminance or the zenith "
                            "luminance, not both")
    north_offset_deg = require_number(north_offset_deg, "the north offset", unit="degrees")
    for name, value, unit in (("the diffuse horizontal illuminance", diffuse_horizontal_lux, "lx"),
                              ("the zenith luminance", zenith_luminance, "cd/m2")):
        if value is not None:
            require_number(value, name, 0.0, math.inf, unit)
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
