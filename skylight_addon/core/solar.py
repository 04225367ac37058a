"""Solar position by the NREL Solar Position Algorithm (SPA), vectorised over instants and places.

``sun_position`` follows Reda and Andreas [1]_ step by step (heliocentric position from the
truncated VSOP87 series, nutation, aberration, apparent sidereal time, topocentric parallax,
refraction), with their stated uncertainty of +/- 0.0003 degrees for the years -2000..6000.
Delta T (TT - UT) comes from the Espenak and Meeus polynomials [2]_ unless given.

The periodic series are evaluated for blocks of instants at once as matrix products, and every
sine and cosine comes from one tangent of the half angle (``cos x = (1 - t^2) / (1 + t^2)``,
``sin x = 2 t / (1 + t^2)``, ``t = tan(x / 2)``), which numpy evaluates with SIMD in float64.

The sun's apparent geocentric position depends on time alone, so for many instants in a span
(at least `INSTANTS_PER_NODE_MIN` per node) it is evaluated exactly at nodes every
`NODE_SPACING_DAYS` and interpolated by cubics between them, as ephemerides are (`_Ephemeris`:
within about 2e-9 deg of the exact series); the sidereal time and everything that depends on
the place are computed per instant. Sparse instants (few per node) take the exact path.

References
----------
.. [1] I. Reda and A. Andreas, "Solar Position Algorithm for Solar Radiation Applications",
   NREL/TP-560-34302, National Renewable Energy Laboratory, 2003 (revised January 2008).
.. [2] F. Espenak and J. Meeus, "Five Millennium Canon of Solar Eclipses: -1999 to +3000",
   NASA/TP-2006-214141, 2006; polynomial expressions for Delta T, NASA eclipse web site.
"""

import datetime as _dt
from dataclasses import dataclass
from functools import partial

import numpy as np

from .equirect import direction_from_angles
from .errors import SkylightError
from .site import require_aware
from .solar_tables import (
    EARTH_LATITUDE,
    EARTH_LONGITUDE,
    EARTH_RADIUS,
    NUTATION_COEFFICIENTS,
    NUTATION_MULTIPLES,
)

ATMOS_REFRACT_DEG = 0.5667
"""Refraction at sunrise and sunset [deg] assumed by SPA when deciding whether to correct."""

SUN_RADIUS_DEG = 0.26667
"""Apparent radius of the sun [deg] in SPA's refraction switch."""

_US_PER_DAY = 86_400_000_000
_US_AT_J2000 = 10957 * _US_PER_DAY + _US_PER_DAY // 2  # 2000-01-01T12:00 UT since 1970 [us]
_UTC_EPOCH = _dt.datetime(1970, 1, 1, tzinfo=_dt.timezone.utc)
_BLOCK = 4096  # instants per block of the whole computation
_CHUNK = 512  # instants per block of the periodic series (its work arrays stay in the CPU cache)


@dataclass(frozen=True)
class SunPosition:
    """Topocentric position of the sun's centre.

    Attributes
    ----------
    zenith : float or ndarray
        Zenith angle [deg], refracted unless asked otherwise; above 90 below the horizon.
    azimuth : float or ndarray
        Azimuth [deg] clockwise from north, 0..360.
    delta_t : float or ndarray
        Delta T = TT - UT used [s].
    """

    zenith: float | np.ndarray
    azimuth: float | np.ndarray
    delta_t: float | np.ndarray

    @property
    def elevation(self):
        """Elevation angle above the horizon [deg], 90 - zenith."""
        return 90.0 - self.zenith

    @property
    def direction(self):
        """Unit vector toward the sun in world axes (+X east, +Y north, +Z up), shape (..., 3)."""
        return direction_from_angles(self.zenith, self.azimuth)


def sun_position(when, latitude, longitude, elevation=0.0, pressure=1013.25, temperature=12.0,
                 refraction=True, delta_t=None):
    """Position of the sun seen from a place on Earth, by NREL's SPA [1]_.

    Parameters
    ----------
    when : datetime or sequence of datetime or ndarray of datetime64
        Instants. Datetimes must carry a UTC offset; a ``numpy.datetime64`` array is read as UTC.
        Dates are proleptic Gregorian (as Python and numpy count them).
    latitude : float or array_like
        Latitude [deg north], -90..90.
    longitude : float or array_like
        Longitude [deg east] (Seattle is -122.3).
    elevation : float or array_like
        Height of the observer above sea level [m].
    pressure : float or array_like
        Mean local air pressure [hPa] (= mbar), for refraction.
    temperature : float or array_like
        Mean local air temperature [deg C], for refraction.
    refraction : bool
        Apply SPA's atmospheric refraction (when the geometric elevation is at least
        -(0.26667 + 0.5667) deg); False gives the geometric position.
    delta_t : None, float or array_like
        TT - UT [s]; None computes it from each instant's year and month (`delta_t_seconds`).

    Returns
    -------
    SunPosition
        Floats for a scalar input, arrays of the broadcast shape of ``when`` and the site otherwise.
        It agrees with pvlib's ``spa_python`` to about 1e-7 deg (tests/test_solar.py), whether
        the instants are dense enough to be interpolated between nodes (`_Ephemeris`) or not.

    Raises
    ------
    SkylightError
        A naive datetime, something that is not a datetime, or a latitude outside -90..90.

    References
    ----------
    .. [1] I. Reda and A. Andreas, NREL/TP-560-34302, 2003 (revised 2008).

    Examples
    --------
    The report's worked example (its appendix): Golden, Colorado, 17 October 2003 at
    12:30:30 local standard time (UTC-7), 1830.14 m, 820 mbar, 11 deg C, Delta T = 67 s, where
    SPA gives the topocentric zenith 50.11162 deg and azimuth 194.34024 deg:

    >>> import datetime as dt
    >>> when = dt.datetime(2003, 10, 17, 12, 30, 30, tzinfo=dt.timezone(dt.timedelta(hours=-7)))
    >>> sun = sun_position(when, 39.742476, -105.1786, elevation=1830.14, pressure=820.0,
    ...                    temperature=11.0, delta_t=67.0)
    >>> f"{sun.zenith:.5f} {sun.azimuth:.5f}"
    '50.11162 194.34024'
    """
    microseconds = _utc_microseconds(when)
    scalar = microseconds.ndim == 0
    # UT days since J2000.0 (to 1 us within 285 years of 2000, 10 us over -2000..6000)
    days_j2000 = (microseconds - _US_AT_J2000).astype(np.float64) / _US_PER_DAY

    if delta_t is None:
        delta_t = _monthly_delta_t(microseconds)
    dt_s = np.asarray(delta_t, dtype=np.float64)
    time_shape = np.broadcast_shapes(dt_s.shape, days_j2000.shape)

    lat = np.asarray(latitude, dtype=np.float64)
    if np.any(np.abs(lat) > 90.0):
        raise SkylightError("latitude must be within -90..90 degrees north")
    site = [lat] + [np.asarray(v, dtype=np.float64)
                    for v in (longitude, elevation, pressure, temperature)]
    shape = np.broadcast_shapes(time_shape, *(v.shape for v in site))

    ephemeris = None
    n_instants = int(np.prod(time_shape))
    if n_instants > 1:
        first_day = days_j2000.min() + dt_s.min() / 86400.0
        last_day = days_j2000.max() + dt_s.max() / 86400.0
        n_nodes = (last_day - first_day) / NODE_SPACING_DAYS + 4.0
        if n_nodes * INSTANTS_PER_NODE_MIN <= n_instants:
            ephemeris = _Ephemeris(first_day, last_day)
    geocentric = _in_blocks(partial(_geocentric_sun, ephemeris=ephemeris), time_shape,
                            (days_j2000, dt_s), 4)
    zenith, azimuth = _in_blocks(partial(_topocentric, refraction=bool(refraction)), shape,
                                 [g.reshape(time_shape) for g in geocentric] + site, 2)
    zenith, azimuth = zenith.reshape(shape), azimuth.reshape(shape)
    if scalar and zenith.ndim == 0:
        return SunPosition(float(zenith), float(azimuth), float(dt_s))
    return SunPosition(zenith, azimuth, np.array(np.broadcast_to(dt_s, shape)))


def _utc_microseconds(when):
    """Microseconds since 1970-01-01T00:00Z of each instant, int64 array of ``when``'s shape."""
    if isinstance(when, _dt.datetime):
        return np.asarray(_datetime_microseconds(when), dtype=np.int64)
    if isinstance(when, (str, bytes, _dt.date)):
        raise SkylightError(
            f"time {when!r} is not a datetime with a UTC offset; give one, e.g. "
            "datetime(2026, 3, 21, 15, 0, tzinfo=timezone(timedelta(hours=-8)))"
        )
    items = np.asarray(when) if isinstance(when, (list, tuple, np.ndarray, np.datetime64)) \
        else np.asarray(when, dtype=object)
    if items.dtype.kind == "M":
        stamps = items.astype("datetime64[us]")
        if np.any(np.isnat(stamps)):
            raise SkylightError("a time is NaT (not a time); give every instant")
        return stamps.astype(np.int64)
    flat = [_datetime_microseconds(item) for item in items.ravel()]
    return np.array(flat, dtype=np.int64).reshape(items.shape)


def _datetime_microseconds(when):
    if not isinstance(when, _dt.datetime):
        raise SkylightError(
            f"time {when!r} is not a datetime; give aware datetimes or a numpy datetime64 array "
            "in UTC"
        )
    span = require_aware(when) - _UTC_EPOCH
    return (span.days * 86400 + span.seconds) * 1_000_000 + span.microseconds


def _in_blocks(func, shape, inputs, n_outputs):
    """Apply ``func`` to blocks of the inputs broadcast to ``shape`` (flattened); 1-D outputs.

    Working block by block keeps the intermediate arrays in the CPU cache. Inputs of size 1 are
    passed as scalars when there are several elements.
    """
    n = int(np.prod(shape))
    flat = [x.reshape(()) if x.size == 1 and n > 1
            else x.ravel() if x.shape == shape else np.broadcast_to(x, shape).ravel()
            for x in inputs]
    outputs = [np.empty(n) for _ in range(n_outputs)]
    for start in range(0, n, _BLOCK):
        block = slice(start, min(start + _BLOCK, n))
        results = func(*(x if x.ndim == 0 else x[block] for x in flat))
        for out, result in zip(outputs, results):
            out[block] = result
    return outputs


def _wrap_deg(angle_deg):
    """Angle reduced to 0..360 [deg] (a faster equivalent of np.mod(angle, 360))."""
    return angle_deg - 360.0 * np.floor(angle_deg / 360.0)


def _sincos(angle_rad):
    """(sin, cos) of an angle [rad] from one tangent of the half angle (fast in float64)."""
    t = np.tan(0.5 * angle_rad)
    w = 1.0 / (1.0 + t * t)
    return 2.0 * t * w, 2.0 * w - 1.0


def _build_series():
    """Layout of the periodic terms for `_periodic_terms`.

    Rows of the half-argument matrix are the Earth terms whose argument moves (C != 0), series by
    series, then the 63 nutation terms; its columns multiply [1, tau, X0..X4]. Since
    A cos(x) = 2 A w - A with w = 1 / (1 + tan^2(x / 2)), each Earth series is the sum of
    2 A w over its rows plus a constant, which also holds its terms with C = 0.
    """
    rows, spans, constants = [], [], []
    start = 0
    for j, block in enumerate(EARTH_LONGITUDE + EARTH_LATITUDE + EARTH_RADIUS):
        moving, fixed = block[block[:, 2] != 0.0], block[block[:, 2] == 0.0]
        constants.append(np.sum(fixed[:, 0] * np.cos(fixed[:, 1])) - np.sum(moving[:, 0]))
        if len(moving):
            spans.append((j, start, start + len(moving), 2.0 * moving[:, 0]))
            rows.append(np.column_stack((0.5 * moving[:, 1:3], np.zeros((len(moving), 5)))))
            start += len(moving)
    k_nut = len(NUTATION_MULTIPLES)
    rows.append(np.column_stack((np.zeros((k_nut, 2)), NUTATION_MULTIPLES * (np.pi / 360.0))))
    c_d = NUTATION_COEFFICIENTS[:, 2:].T
    constants.extend(-np.sum(c_d, axis=1))
    return (np.vstack(rows), tuple(spans), start, 2.0 * c_d, 2.0 * NUTATION_COEFFICIENTS[:, :2].T,
            np.array(constants))


_HALF_ARGS, _SERIES_SPANS, _K_SUN, _NUT_COS_WEIGHTS, _NUT_SIN_WEIGHTS, _SERIES_CONSTANTS = \
    _build_series()
_SERIES_SPLIT = np.cumsum([len(EARTH_LONGITUDE), len(EARTH_LATITUDE), len(EARTH_RADIUS)])

# Lunisolar arguments X0..X4 [deg] as cubic polynomials of the Julian ephemeris century (ascending).
_NUTATION_ARGUMENTS = np.array([
    (297.85036, 445267.111480, -0.0019142, 1.0 / 189474.0),   # mean elongation of the moon
    (357.52772, 35999.050340, -0.0001603, -1.0 / 300000.0),   # mean anomaly of the sun
    (134.96298, 477198.867398, 0.0086972, 1.0 / 56250.0),     # mean anomaly of the moon
    (93.27191, 483202.017538, -0.0036825, 1.0 / 327270.0),    # moon's argument of latitude
    (125.04452, -1934.136261, 0.0020708, 1.0 / 450000.0),     # longitude of the ascending node
])

# Mean obliquity of the ecliptic [arcsec] in U = JME / 10, highest power first.
_OBLIQUITY_ARCSEC = (2.45, 5.79, 27.87, 7.12, -39.05, -249.67, -51.38, 1999.25, -1.55, -4680.93,
                     84381.448)


def _horner(coefficients_high_first, x):
    result = np.zeros_like(x) + coefficients_high_first[0]
    for c in coefficients_high_first[1:]:
        result = result * x + c
    return result


def _periodic_terms(jme, jce):
    """Sums of SPA's periodic series for 1-D arrays of JME and JCE.

    Returns
    -------
    ndarray, shape (17, n)
        Earth's heliocentric L0..L5, B0..B1 [1e-8 rad] and R0..R4 [1e-8 AU]; then the nutation sums
        of c cos, d cos, a sin and b sin over the 63 terms [1e-4 arcsec].
    """
    n = jme.size
    k_all = len(_HALF_ARGS)
    k_series = len(_SERIES_CONSTANTS) - 2
    sums = np.zeros((k_series + 4, n))
    c = jce[None, :]
    coefficients = _NUTATION_ARGUMENTS.T[:, :, None]
    x_deg = _wrap_deg(((coefficients[3] * c + coefficients[2]) * c + coefficients[1]) * c
                      + coefficients[0])
    chunk = min(n, _CHUNK)
    design = np.empty((7, chunk))
    design[0] = 1.0
    buffer = np.empty(k_all * chunk)
    for start in range(0, n, chunk):
        stop = min(start + chunk, n)
        m = stop - start
        d = design[:, :m]
        d[1] = jme[start:stop]
        d[2:] = x_deg[:, start:stop]
        w = buffer[:k_all * m].reshape(k_all, m)
        np.matmul(_HALF_ARGS, d, out=w)
        np.tan(w, out=w)  # t = tan(x / 2)
        nut_t = w[_K_SUN:].copy()
        np.multiply(w, w, out=w)
        w += 1.0
        np.reciprocal(w, out=w)  # w = 1 / (1 + t^2)
        for j, first, last, weights in _SERIES_SPANS:
            np.dot(weights, w[first:last], out=sums[j, start:stop])
        nut_w = w[_K_SUN:]
        sums[k_series:k_series + 2, start:stop] = _NUT_COS_WEIGHTS @ nut_w
        nut_t *= nut_w
        sums[k_series + 2:, start:stop] = _NUT_SIN_WEIGHTS @ nut_t
    sums[:-2] += _SERIES_CONSTANTS[:, None]
    return sums


def _apparent_sun(jde_days):
    """Apparent geocentric position of the sun at TT instants (1-D), by SPA steps 3.2-3.8 [1]_.

    Parameters
    ----------
    jde_days : ndarray
        Terrestrial Time [days] since J2000.0 (JDE - 2451545).

    Returns
    -------
    tuple of ndarray
        Apparent right ascension [rad] (-pi..pi), declination [rad], equation of the equinoxes
        (nutation in longitude times the cosine of the true obliquity) [deg] and Earth-sun
        distance [AU].
    """
    jce = jde_days / 36525.0
    jme = jce / 10.0
    l_sums, b_sums, r_sums, nutation = np.split(_periodic_terms(jme, jce), _SERIES_SPLIT)

    def series(s):  # sum of s[k] * jme^k
        total = s[-1]
        for k in range(len(s) - 2, -1, -1):
            total = total * jme + s[k]
        return total * 1e-8

    helio_lon_deg = np.degrees(series(l_sums))
    helio_lat_deg = np.degrees(series(b_sums))
    radius_au = series(r_sums)
    sun_lon_deg = _wrap_deg(helio_lon_deg + 180.0)  # geocentric longitude
    beta_rad = np.radians(-helio_lat_deg)  # geocentric latitude

    deps_deg = (nutation[0] + jce * nutation[1]) / 36e6
    dpsi_deg = (nutation[2] + jce * nutation[3]) / 36e6
    eps_deg = _horner(_OBLIQUITY_ARCSEC, jme / 10.0) / 3600.0 + deps_deg
    aberration_deg = -20.4898 / (3600.0 * radius_au)
    lambda_rad = np.radians(sun_lon_deg + dpsi_deg + aberration_deg)

    sin_eps, cos_eps = _sincos(np.radians(eps_deg))
    sin_lam, cos_lam = _sincos(lambda_rad)
    sin_beta, cos_beta = _sincos(beta_rad)
    alpha_rad = np.arctan2(sin_lam * cos_eps - np.tan(beta_rad) * sin_eps, cos_lam)
    delta_rad = np.arcsin(sin_beta * cos_eps + cos_beta * sin_eps * sin_lam)
    return alpha_rad, delta_rad, dpsi_deg * cos_eps, radius_au


NODE_SPACING_DAYS = 0.25
"""Spacing [days of TT] of the exactly evaluated nodes of the interpolated path (`_Ephemeris`)."""

INSTANTS_PER_NODE_MIN = 4
"""The interpolated path is taken when the instants are at least this many times its nodes."""

# Power-basis coefficients (rows: u^0..u^3) of the cubic through the values at u = -1, 0, 1, 2
# (columns): Lagrange interpolation on the segment 0 <= u <= 1 between the middle two nodes.
_CUBIC_FROM_NODES = np.array([
    (0.0, 1.0, 0.0, 0.0),
    (-1.0 / 3.0, -0.5, 1.0, -1.0 / 6.0),
    (0.5, -1.0, 0.5, 0.0),
    (-1.0 / 6.0, 0.5, -0.5, 1.0 / 6.0),
])


class _Ephemeris:
    """Cubic interpolation of `_apparent_sun` over a span of TT, for many instants at once.

    The apparent right ascension (unwrapped), declination, equation of the equinoxes and distance
    are evaluated exactly at nodes every h = `NODE_SPACING_DAYS` days, from one node before the
    span to two after it, and each segment between two nodes holds the cubic through its four
    nearest nodes, so instants at the ends of the span are interpolated as well as inside it.

    Error bound: Lagrange's remainder on the middle segment of four equally spaced nodes is at
    most (9/16) / 4! h^4 max|f^(4)| = (3/128) h^4 max|f^(4)|. Bounding f^(4) by sum(A w^4) over
    SPA's periodic terms (amplitude A, angular rate w [rad/day]) gives 5.9e-6 deg/day^4 for
    Earth's longitude (its 29.5-day lunar term leads), 8.2e-6 deg/day^4 for the nutation in
    longitude and 3.4e-6 deg/day^4 for the one in obliquity (their 13.66-day term leads), so
    with h = 0.25 day each interpolated angle is within about 1.5e-9 deg of the exact series.
    The fourth differences of the exact quantities at that spacing (2026..2045) agree: they bound
    the errors by 1.3e-9 deg in right ascension, 0.6e-9 deg in declination, 0.6e-9 deg in the
    equation of the equinoxes and 1e-11 AU in distance, hence about 2e-9 deg in the sun's
    position (1.1e-9 deg in zenith angle measured against the exact path).
    """

    def __init__(self, first_day, last_day):
        """Nodes covering TT days since J2000.0 from ``first_day`` to ``last_day``."""
        self.first_day = first_day
        self.n_segments = max(1, int(np.ceil((last_day - first_day) / NODE_SPACING_DAYS)))
        nodes = first_day + NODE_SPACING_DAYS * np.arange(-1, self.n_segments + 2)
        alpha, delta, eqeq, radius = _in_blocks(_apparent_sun, nodes.shape, (nodes,), 4)
        values = np.stack((np.unwrap(alpha), delta, eqeq, radius))
        windows = np.lib.stride_tricks.sliding_window_view(values, 4, axis=1)
        # (power of u, quantity, segment)
        self.coefficients = np.einsum("pk,qsk->pqs", _CUBIC_FROM_NODES, windows)

    def __call__(self, jde_days):
        """`_apparent_sun` at TT days since J2000.0 within the span (1-D), right ascension
        unwrapped."""
        x = (jde_days - self.first_day) * (1.0 / NODE_SPACING_DAYS)
        segment = np.clip(x.astype(np.intp), 0, self.n_segments - 1)
        u = x - segment
        c = self.coefficients.take(segment, axis=2)
        value = c[3] * u
        for power in (2, 1):
            value += c[power]
            value *= u
        value += c[0]
        return tuple(value)


def _geocentric_sun(days_j2000, delta_t_s, ephemeris=None):
    """Apparent right ascension [rad], declination [rad], apparent sidereal time [deg] and distance
    [AU] of the sun for days since J2000.0 [UT days] and Delta T [s] (1-D, or a scalar Delta T):
    exact, or interpolated by ``ephemeris`` (an `_Ephemeris` covering the instants)."""
    jd = days_j2000
    jde = jd + delta_t_s / 86400.0
    alpha_rad, delta_rad, eqeq_deg, radius_au = \
        _apparent_sun(jde) if ephemeris is None else ephemeris(jde)
    jc = jd / 36525.0
    nu0_deg = _wrap_deg(280.46061837 + 360.98564736629 * jd
                        + jc * jc * (0.000387933 - jc / 38710000.0))
    return alpha_rad, delta_rad, nu0_deg + eqeq_deg, radius_au


def _topocentric(alpha_rad, delta_rad, nu_deg, radius_au, lat_deg, lon_deg, height_m,
                 pressure_hpa, temperature_c, refraction):
    """Topocentric zenith and azimuth [deg] of the sun for observers (broadcast)."""
    hour_angle_rad = np.radians(nu_deg + lon_deg) - alpha_rad
    xi_rad = np.radians(8.794 / (3600.0 * radius_au))  # equatorial horizontal parallax
    lat_rad = np.radians(lat_deg)
    sin_lat, cos_lat = _sincos(lat_rad)
    u = np.arctan(0.99664719 * np.tan(lat_rad))
    sin_u, cos_u = _sincos(u)
    x = cos_u + height_m / 6378140.0 * cos_lat
    y = 0.99664719 * sin_u + height_m / 6378140.0 * sin_lat
    sin_xi = _sincos(xi_rad)[0]
    sin_h, cos_h = _sincos(hour_angle_rad)
    sin_d, cos_d = _sincos(delta_rad)
    denominator = cos_d - x * sin_xi * cos_h
    dalpha_rad = np.arctan2(-x * sin_xi * sin_h, denominator)
    sin_da, cos_da = _sincos(dalpha_rad)
    delta_p_rad = np.arctan2((sin_d - y * sin_xi) * cos_da, denominator)
    sin_hp, cos_hp = _sincos(hour_angle_rad - dalpha_rad)
    sin_dp, cos_dp = _sincos(delta_p_rad)
    e0_deg = np.degrees(np.arcsin(sin_lat * sin_dp + cos_lat * cos_dp * cos_hp))
    if refraction:
        with np.errstate(divide="ignore", invalid="ignore"):
            de_deg = (pressure_hpa / 1010.0 * (283.0 / (273.0 + temperature_c)) * 1.02
                      / (60.0 * np.tan(np.radians(e0_deg + 10.3 / (e0_deg + 5.11)))))
        e_deg = e0_deg + np.where(e0_deg >= -(SUN_RADIUS_DEG + ATMOS_REFRACT_DEG), de_deg, 0.0)
    else:
        e_deg = e0_deg
    gamma_rad = np.arctan2(sin_hp, cos_hp * sin_lat - sin_dp / cos_dp * cos_lat)
    azimuth_deg = _wrap_deg(np.degrees(gamma_rad) + 180.0)
    return 90.0 - e_deg, azimuth_deg


# Espenak and Meeus polynomials: (first year, origin year, scale [years], coefficients ascending).
_DELTA_T_PIECES = (
    (-np.inf, 1820.0, 100.0, (-20.0, 0.0, 32.0)),
    (-500.0, 0.0, 100.0, (10583.6, -1014.41, 33.78311, -5.952053, -0.1798452, 0.022174192,
                          0.0090316521)),
    (500.0, 1000.0, 100.0, (1574.2, -556.01, 71.23472, 0.319781, -0.8503463, -0.005050998,
                            0.0083572073)),
    (1600.0, 1600.0, 1.0, (120.0, -0.9808, -0.01532, 1.0 / 7129.0)),
    (1700.0, 1700.0, 1.0, (8.83, 0.1603, -0.0059285, 0.00013336, -1.0 / 1174000.0)),
    (1800.0, 1800.0, 1.0, (13.72, -0.332447, 0.0068612, 0.0041116, -0.00037436, 0.0000121272,
                           -0.0000001699, 0.000000000875)),
    (1860.0, 1860.0, 1.0, (7.62, 0.5737, -0.251754, 0.01680668, -0.0004473624, 1.0 / 233174.0)),
    (1900.0, 1900.0, 1.0, (-2.79, 1.494119, -0.0598939, 0.0061966, -0.000197)),
    (1920.0, 1920.0, 1.0, (21.20, 0.84493, -0.076100, 0.0020936)),
    (1941.0, 1950.0, 1.0, (29.07, 0.407, -1.0 / 233.0, 1.0 / 2547.0)),
    (1961.0, 1975.0, 1.0, (45.45, 1.067, -1.0 / 260.0, -1.0 / 718.0)),
    (1986.0, 2000.0, 1.0, (63.86, 0.3345, -0.060374, 0.0017275, 0.000651814, 0.00002373599)),
    (2005.0, 2000.0, 1.0, (62.92, 0.32217, 0.005589)),
    # -20 + 32 u^2 - 0.5628 (2150 - y), u = (y - 1820) / 100, expanded in u
    (2050.0, 1820.0, 100.0, (-20.0 - 0.5628 * 330.0, 56.28, 32.0)),
    (2150.0, 1820.0, 100.0, (-20.0, 0.0, 32.0)),
)
_DT_STARTS = np.array([p[0] for p in _DELTA_T_PIECES[1:]])
_DT_ORIGINS = np.array([p[1] for p in _DELTA_T_PIECES])
_DT_SCALES = np.array([p[2] for p in _DELTA_T_PIECES])
_DT_COEFFS = np.zeros((len(_DELTA_T_PIECES), max(len(p[3]) for p in _DELTA_T_PIECES)))
for _i, _piece in enumerate(_DELTA_T_PIECES):
    _DT_COEFFS[_i, :len(_piece[3])] = _piece[3]


def _monthly_delta_t(microseconds):
    """Delta T [s] of each instant's calendar month (UTC microseconds since 1970).

    Delta T is one value per month, so it is evaluated once per month in the span of the
    instants and looked up, not once per instant.
    """
    months = microseconds.astype("datetime64[us]").astype("datetime64[M]").astype(np.int64)
    if months.ndim == 0:
        return delta_t_seconds(months // 12 + 1970, months % 12 + 1)
    first = int(months.min())
    span = np.arange(first, int(months.max()) + 1)
    table = np.asarray(delta_t_seconds(span // 12 + 1970, span % 12 + 1))
    return table[months - first]


def delta_t_seconds(year_fraction_or_year, month=None):
    """Delta T = TT - UT [s] by the Espenak and Meeus polynomials [1]_.

    Parameters
    ----------
    year_fraction_or_year : float or array_like
        The decimal year (2026.5 is mid-2026) when ``month`` is None, else the calendar year
        (astronomical numbering: 0 is 1 BC).
    month : None, int or array_like
        Month 1..12; the polynomials are then evaluated at ``year + (month - 0.5) / 12`` in the
        piece of ``year``, as the NASA eclipse site (and pvlib) do.

    Returns
    -------
    float or ndarray
        Delta T [s]. The polynomials hold for -1999..3000; outside, this is their long-term
        parabola ``-20 + 32 ((y - 1820) / 100)^2``.

    References
    ----------
    .. [1] F. Espenak and J. Meeus, NASA/TP-2006-214141, 2006, and the NASA eclipse web site,
       "Polynomial expressions for Delta T".

    Examples
    --------
    The 1986-2005 polynomial is 63.86 s at its origin, the year 2000.0:

    >>> round(delta_t_seconds(2000.0), 2)
    63.86
    """
    year = np.asarray(year_fraction_or_year, dtype=np.float64)
    if month is None:
        y = year
    else:
        y = year + (np.asarray(month, dtype=np.float64) - 0.5) / 12.0
        year = np.broadcast_to(year, y.shape)
    piece = np.searchsorted(_DT_STARTS, year, side="right")
    t = (y - _DT_ORIGINS[piece]) / _DT_SCALES[piece]
    coeffs = _DT_COEFFS[piece]
    result = coeffs[..., -1]
    for k in range(coeffs.shape[-1] - 2, -1, -1):
        result = result * t + coeffs[..., k]
    return float(result) if result.ndim == 0 else result
