"""A site and an instant: parsing of ``--site LAT,LON[,ELEV]`` and ``--time`` (ISO 8601 with offset)."""

import datetime as _dt
import math
from dataclasses import dataclass

from .errors import SkylightError


@dataclass(frozen=True)
class Site:
    """A place on Earth. Latitude [deg north], longitude [deg east], elevation [m].

    Latitude -90..90, longitude -180..180 (west negative), elevation -500..9000 m above sea
    level; anything else is a SkylightError.
    """

    latitude: float
    longitude: float
    elevation: float = 0.0
    name: str = ""

    def __post_init__(self):
        if not -90.0 <= self.latitude <= 90.0:
            raise SkylightError(f"latitude {self.latitude} is outside -90..90 degrees north; "
                                "give LAT,LON in degrees (Seattle is 47.6,-122.3)")
        if not -180.0 <= self.longitude <= 180.0:
            raise SkylightError(f"longitude {self.longitude} is outside -180..180 degrees east; "
                                "give LAT,LON in degrees, west negative (Seattle is 47.6,-122.3)")
        if not (math.isfinite(self.elevation) and -500.0 <= self.elevation <= 9000.0):
            raise SkylightError(f"elevation {self.elevation} m is outside -500..9000 m above sea "
                                "level; give LAT,LON,ELEV with the elevation in metres")

    def as_text(self):
        """``LAT,LON,ELEV`` as ``--site`` takes it, every digit given kept (degrees, degrees, m)."""
        return ",".join(f"{float(v):.12g}" for v in (self.latitude, self.longitude,
                                                    self.elevation))

    def as_metadata(self):
        return {"latitude_deg": self.latitude, "longitude_deg": self.longitude,
                "elevation_m": self.elevation, "name": self.name}


def parse_site(text):
    """The ``Site`` of ``--site LAT,LON[,ELEV]`` (longitude east positive).

    Parameters
    ----------
    text : str
        ``"47.6,-122.3"`` or ``"47.6,-122.3,56"``: degrees north, degrees east, metres.

    Returns
    -------
    Site
        The place.

    Raises
    ------
    SkylightError
        For text that is not two or three numbers, or a value out of its range.

    Examples
    --------
    >>> parse_site("47.6, -122.3, 56")
    Site(latitude=47.6, longitude=-122.3, elevation=56.0, name='')
    """
    parts = [p.strip() for p in str(text).split(",")]
    try:
        numbers = [float(p) for p in parts]
    except ValueError:
        numbers = []
    if len(numbers) not in (2, 3):
        raise SkylightError(
            f"site {text!r} is not LAT,LON[,ELEV] in degrees north, degrees east and metres "
            "(Seattle is 47.6,-122.3)"
        )
    return Site(*numbers)


def parse_time(text):
    """The aware datetime of an ISO 8601 date and time with a UTC offset.

    Parameters
    ----------
    text : str
        E.g. ``2026-03-21T15:00-08:00``.

    Returns
    -------
    datetime.datetime
        With its offset.

    Raises
    ------
    SkylightError
        For text that is not ISO 8601, or a time without a UTC offset.

    Examples
    --------
    >>> parse_time("2026-03-21T15:00-08:00").isoformat()
    '2026-03-21T15:00:00-08:00'
    """
    try:
        when = _dt.datetime.fromisoformat(str(text).strip())
    except ValueError:
        raise SkylightError(
            f"time {text!r} is not ISO 8601; write it like 2026-03-21T15:00-08:00"
        ) from None
    return require_aware(when)


def require_aware(when):
    """A datetime that carries a UTC offset, as it is.

    Parameters
    ----------
    when : datetime.datetime
        The instant.

    Returns
    -------
    datetime.datetime
        ``when``.

    Raises
    ------
    SkylightError
        For a naive datetime, saying how to give the offset.
    """
    if when.tzinfo is None or when.utcoffset() is None:
        raise SkylightError(
            f"time {when.isoformat()} has no UTC offset; give one, e.g. "
            f"{when.isoformat()}-08:00 for Pacific standard time or +00:00 for UTC"
        )
    return when
