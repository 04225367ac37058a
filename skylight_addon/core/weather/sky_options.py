"""How a weather sky is made to match a modeller's: the precipitable water and the sun's time.

Precipitable water W [cm] sets the Perez 1990 luminous efficacies (``core.sky.perez``). By
default it comes from the record's dew point Td, W = exp(0.07 Td - 0.075) (Perez et al. 1990,
eq. 3): 4.3 cm at 22 deg C. Radiance's gendaylit and gendaymtx instead fix it at 2 cm (their dew
point of 10.97 and 11 deg C), which lowers a humid hour's diffuse efficacy (114 against
127 lm/W in one such hour). ``water=CM`` in a sky spec (``--water CM`` on the command line, the
Sky panel's Precipitable Water) fixes it; ``water=dew`` is the default, said in the output.

The sun's time. A weather record stands for an interval: an EPW record holds means over the
hour ending at its stamp, and skylight puts the sun at the interval's middle (where epw2wea
puts it). Some files' irradiances were made with the sun at the stamp instead: their global
horizontal irradiance closes, GHI = DNI cos Z + DHI, with the sun's zenith Z at the stamp and not
at the middle. ``sun_at=middle|stamp`` in a weather spec (``--sun-at``) puts the sun of the
record at either; without it the sun is at the time asked for (``--time``, or the middle of
``--hour N``). :func:`closure_check` tells which convention a file's irradiances close with:
the root mean square of GHI - (DNI cos Z + DHI) [W/m2] over the records with the sun above 5
degrees, for the sun at the stamp and at the middle.

References
----------
1. R. Perez, P. Ineichen, R. Seals, J. Michalsky, R. Stewart, "Modeling daylight availability
   and irradiance components from direct and global irradiance", Solar Energy 44(5), 271-289,
   1990 (eq. 3, the precipitable water).
2. G. Ward, gendaylit(1) and gendaymtx(1), Radiance 5 (the dew point they assume).
3. EnergyPlus Auxiliary Programs, "EPW data dictionary" (an EPW record's interval).
"""

import datetime as _dt
import math

import numpy as np

from ..errors import SkylightError
from ..solar import sun_position

#: Where the sun of a record goes (module doc).
SUN_AT = ("middle", "stamp")
#: Radiance's gendaylit/gendaymtx precipitable water [cm].
RADIANCE_WATER_CM = 2.0
#: Records whose sun is lower take no part in the closure check [deg].
CLOSURE_MIN_ALTITUDE_DEG = 5.0
#: A convention closes better when its RMS is below this share of the other's.
CLOSURE_MARGIN = 0.75


def parse_sun_at(value, name="sun_at"):
    """Where a weather record's sun goes: ``middle`` or ``stamp`` (module docstring).

    Parameters
    ----------
    value : str
        The option's value (any case, spaces ignored).
    name : str
        The option's name in an error message.

    Returns
    -------
    str
        ``"middle"`` or ``"stamp"``.

    Raises
    ------
    SkylightError
        For any other value.

    Examples
    --------
    >>> parse_sun_at(" Stamp ")
    'stamp'
    """
    text = str(value).strip().lower()
    if text not in SUN_AT:
        raise SkylightError(f"{name}={value}: the sun of a weather record is at its interval's "
                            "middle or at its stamp: give middle or stamp")
    return text


def water_statement(water_cm, dew_point_c):
    """One phrase saying where the precipitable water came from, for outputs.

    Parameters
    ----------
    water_cm : None or float
        The fixed precipitable water [cm], or None when it comes from the dew point.
    dew_point_c : None or float
        The record's dew point [deg C], or None where the file has none.

    Returns
    -------
    str
        The phrase, with the water [cm] derived by Perez et al. 1990, eq. 3 [1]_.

    References
    ----------
    .. [1] R. Perez et al., Solar Energy 44(5), 271-289, 1990.

    Examples
    --------
    Perez's W = exp(0.07 Td - 0.075) is 4.33 cm at a dew point of 22 deg C:

    >>> water_statement(None, 22.0)[:48]
    "4.33 cm from the record's dew point 22 deg C (Pe"
    """
    if water_cm is not None:
        same = " as Radiance's gendaylit/gendaymtx" if water_cm == RADIANCE_WATER_CM else ""
        return f"fixed at {water_cm:g} cm{same} (water={water_cm:g})"
    if dew_point_c is None:
        return (f"{RADIANCE_WATER_CM:g} cm: no dew point (gendaylit's; the file has none for "
                "this record)")
    water = math.exp(0.07 * dew_point_c - 0.075)
    return (f"{water:.2f} cm from the record's dew point {dew_point_c:g} deg C (Perez 1990 eq. "
            f"3; gendaylit and gendaymtx use {RADIANCE_WATER_CM:g} cm: water=2 or --water 2)")


def stamp_instant(data, i):
    """The instant of record ``i``'s stamp: its interval's end (EPW) or its time (WEA).

    Parameters
    ----------
    data : WeatherData
        The weather file's records.
    i : int
        0-based record index.

    Returns
    -------
    datetime
        Aware, local standard time.
    """
    start, end = data.interval(i)
    return end if data.hour_ending else start + (end - start) / 2


def record_sun_instant(data, i, sun_at):
    """The instant of record ``i``'s sun: its interval's middle or its stamp.

    Parameters
    ----------
    data : WeatherData
        The weather file's records.
    i : int
        0-based record index.
    sun_at : str
        ``"middle"`` or ``"stamp"``.

    Returns
    -------
    datetime
        Aware, local standard time.
    """
    return data.sun_instant(i) if sun_at == "middle" else stamp_instant(data, i)


def closure_check(data, site=None):
    """Which sun time a file's irradiances close with (module docstring).

    Parameters
    ----------
    data : WeatherData
        The weather file's records.
    site : Site or None
        Where the sun is computed; None takes the file's site.

    Returns
    -------
    dict
        ``rms_w_m2`` {"stamp": float, "middle": float} [W/m2] over ``records`` records,
        ``closes_with`` ("stamp", "middle", "either" or None when the file cannot say: no
        global horizontal irradiance, or no daylight record), and ``text``, one sentence.
    """
    site = site or data.site
    key = (id(data), site.latitude, site.longitude, site.elevation)
    if key not in _CLOSURES:
        if len(_CLOSURES) >= 8:
            _CLOSURES.pop(next(iter(_CLOSURES)))
        _CLOSURES[key] = (data, dict(_closure(data, *key[1:])))
    return dict(_CLOSURES[key][1])


#: (id of the data, site) -> (the data, kept so that its id stays its own; the check).
_CLOSURES = {}


def known_closure(data, site=None):
    """`closure_check`'s result where it was made already, else None.

    For a panel, which must not wait for the check.

    Parameters
    ----------
    data : WeatherData
        The weather file's records.
    site : Site or None
        The site of the check; None takes the file's site.

    Returns
    -------
    dict or None
        As `closure_check` returns, or None when no sky of the file was made yet.
    """
    site = site or data.site
    known = _CLOSURES.get((id(data), site.latitude, site.longitude, site.elevation))
    return None if known is None else dict(known[1])


def _closure(data, latitude, longitude, elevation):
    values = data.values
    needed = ("global_horizontal_irradiance_w_m2", "direct_normal_irradiance_w_m2",
              "diffuse_horizontal_irradiance_w_m2")
    if not all(k in values for k in needed):
        return tuple({"closes_with": None, "rms_w_m2": None, "records": 0,
                      "text": f"{data.format} has no global horizontal irradiance to check "
                              "which sun time its irradiances close with"}.items())
    ghi, dni, dhi = (np.asarray(values[k], dtype=np.float64) for k in needed)
    rms, count = {}, 0
    for convention in SUN_AT:
        instants = [record_sun_instant(data, i, convention) for i in range(len(data))]
        zenith = np.atleast_1d(np.asarray(sun_position(instants, latitude, longitude,
                                                       elevation).zenith, dtype=np.float64))
        rms[convention] = zenith
    low = np.radians(90.0 - CLOSURE_MIN_ALTITUDE_DEG)
    keep = (np.isfinite(ghi) & np.isfinite(dni) & np.isfinite(dhi)
            & (np.radians(rms["stamp"]) < low) & (np.radians(rms["middle"]) < low))
    count = int(keep.sum())
    if count == 0:
        return tuple({"closes_with": None, "rms_w_m2": None, "records": 0,
                      "text": "no daylight record to check which sun time the file's "
                              "irradiances close with"}.items())
    for convention in SUN_AT:
        residual = ghi[keep] - (dni[keep] * np.cos(np.radians(rms[convention][keep]))
                                + dhi[keep])
        rms[convention] = float(np.sqrt(np.mean(residual ** 2)))
    best = min(SUN_AT, key=rms.get)
    other = "middle" if best == "stamp" else "stamp"
    closes = best if rms[best] < CLOSURE_MARGIN * rms[other] else "either"
    text = (f"{data.path}: GHI = DNI cos Z + DHI closes to {rms['stamp']:.1f} W/m2 RMS with the "
            f"sun at the records' stamps and {rms['middle']:.1f} W/m2 at their middles "
            f"({count} records with the sun above {CLOSURE_MIN_ALTITUDE_DEG:g} deg): ")
    text += ({"stamp": "its irradiances were made with the sun at the stamp (--sun-at stamp)",
              "middle": "its irradiances were made with the sun at the middle (--sun-at "
                        "middle)",
              "either": "neither convention closes clearly better"}[closes])
    return tuple({"closes_with": closes, "rms_w_m2": rms, "records": count,
                  "text": text}.items())


def with_options(spec, water=None, sun_at=None):
    """A sky spec with the command line's ``--water`` and ``--sun-at`` added as its options.

    Parameters
    ----------
    spec : str
        The sky spec; ``perez:`` takes water, ``epw:`` and ``wea:`` both.
    water : None or str or float
        Precipitable water [cm] or ``dew``; None adds nothing.
    sun_at : None or str
        ``middle`` or ``stamp``; None adds nothing.

    Returns
    -------
    str
        The spec with ``,water=...`` and ``,sun_at=...`` appended (quotes around its argument
        removed), or ``spec`` itself when neither is given.

    Raises
    ------
    SkylightError
        For an option that the spec's sky does not take, or a ``sun_at`` that is not one.

    Examples
    --------
    >>> with_options("epw:chicago.epw", water=2, sun_at="stamp")
    'epw:chicago.epw,water=2,sun_at=stamp'
    """
    text = str(spec).strip()
    prefix = text.partition(":")[0].strip().lower()
    extra = []
    if water is not None:
        if prefix not in ("perez", "epw", "wea"):
            raise SkylightError("--water sets a Perez sky's precipitable water: use it with a "
                                "perez:, epw: or wea: sky")
        extra.append(f"water={water}")
    if sun_at is not None:
        if prefix not in ("epw", "wea"):
            raise SkylightError("--sun-at places the sun of a weather record: use it with an "
                                "epw: or wea: sky")
        extra.append(f"sun_at={parse_sun_at(sun_at, '--sun-at')}")
    if not extra:
        return spec
    prefix, _, argument = text.partition(":")
    return f"{prefix}:{argument.strip().strip(chr(34)).strip(chr(39))}," + ",".join(extra)


def sun_at_instant(data, index, when, sun_at):
    """The sun's instant for a record: the instant asked for, or the record's middle or stamp.

    Parameters
    ----------
    data : WeatherData
        The weather file's records.
    index : int
        0-based record index.
    when : datetime
        The instant asked for.
    sun_at : None or str
        ``"middle"`` or ``"stamp"``; None returns ``when``.

    Returns
    -------
    datetime
        The sun's instant, in ``when``'s time zone.
    """
    if sun_at is None:
        return when
    instant = record_sun_instant(data, index, sun_at)
    return instant.astimezone(when.tzinfo) if isinstance(when, _dt.datetime) else instant
