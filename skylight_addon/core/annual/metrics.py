"""Annual daylight metrics of hourly illuminance at a grid of sensors.

Occupied hours are LM-83's, 8:00 to 18:00 local standard time every day of the year [1]; the
metrics below count the records whose interval starts in them (3650 of a year's 8760).

Per sensor, over the occupied hours:

* DA (daylight autonomy, Reinhart and Walkenhorst [2]): the fraction with E >= 300 lx;
* cDA (continuous daylight autonomy, Rogers [3]): the mean of min(E / 300 lx, 1);
* UDI (useful daylight illuminance, Nabil and Mardaljevic [4]): the fractions below 100 lx
  (fell short), from 100 to 300 lx (supplementary), from 300 to 3000 lx (autonomous) and above
  3000 lx (exceeded); ``useful`` is 100 to 3000 lx;
* hours of direct sun at or above 1000 lx (from the direct sun alone, no interreflection [1]).

Of the grid [1]: sDA 300/50 % is the percentage of sensors whose DA is at least 50 %; ASE
1000/250 h the percentage of sensors with direct sun of at least 1000 lx for more than 250
occupied hours. LM-83's operated blinds are not modelled: the sDA here is that of a room without
blinds.

EN 17037's daylight provision [5] counts "daylight hours", the 4380 records of the year with the
most diffuse horizontal illuminance: the minimum level asks for 300 lx over 50 % of the
reference plane (the target) and 100 lx over 95 % of it (the minimum target), each for at least
50 % of those hours. Reported are the fraction of daylight hours meeting each and whether both
reach 50 %.

References
----------
.. [1] IES LM-83-12, "Approved method: IES spatial daylight autonomy (sDA) and annual sunlight
   exposure (ASE)", Illuminating Engineering Society, 2012.
.. [2] C. F. Reinhart, O. Walkenhorst, "Validation of dynamic RADIANCE-based daylight
   simulations for a test office with external blinds", Energy and Buildings 33(7), 683-697,
   2001.
.. [3] Z. Rogers, "Daylighting metric development using daylight autonomy calculations in the
   sensor placement optimization tool", Architectural Energy Corporation, 2006.
.. [4] A. Nabil, J. Mardaljevic, "Useful daylight illuminances: a replacement for daylight
   factors", Energy and Buildings 38(7), 905-913, 2006.
.. [5] EN 17037:2018, "Daylight in buildings", CEN, 2018, clause 5.2 and Annex A.
"""

import numpy as np

#: LM-83's occupied hours [h of the day, local standard time] and thresholds.
OCCUPIED_HOURS = (8, 18)
DA_LUX = 300.0
SDA_FRACTION = 0.5
ASE_LUX = 1000.0
ASE_HOURS = 250
UDI_BANDS_LUX = (100.0, 300.0, 3000.0)
#: EN 17037: daylight hours, target and minimum target illuminance, plane fractions.
EN17037_DAYLIGHT_HOURS = 4380
EN17037_TARGET = (300.0, 0.5)
EN17037_MINIMUM = (100.0, 0.95)
EN17037_TIME_FRACTION = 0.5


def occupied(start_hours):
    """Which records are occupied (LM-83: 8:00 to 18:00 local standard time).

    Parameters
    ----------
    start_hours : array_like (records,)
        Each record's interval's starting hour of the day [h, local standard time].

    Returns
    -------
    ndarray of bool (records,)
        True for a start in [8, 18).

    References
    ----------
    .. [1] IES LM-83-12, Illuminating Engineering Society, 2012.

    Examples
    --------
    A year of hourly records has 3650 occupied hours:

    >>> import numpy as np
    >>> int(occupied(np.tile(np.arange(24), 365)).sum())
    3650
    """
    start = np.asarray(start_hours)
    return (start >= OCCUPIED_HOURS[0]) & (start < OCCUPIED_HOURS[1])


def daylight_hours(diffuse_horizontal_lux, count=EN17037_DAYLIGHT_HOURS):
    """EN 17037's daylight hours: the records with the most diffuse horizontal illuminance.

    Parameters
    ----------
    diffuse_horizontal_lux : array_like (records,)
        Each record's diffuse horizontal illuminance [lx].
    count : int
        How many (4380, half the year's hours).

    Returns
    -------
    ndarray of bool (records,)
        The mask; ties keep the earlier record.

    References
    ----------
    .. [1] EN 17037:2018, "Daylight in buildings", CEN, Annex A.
    """
    dv = np.asarray(diffuse_horizontal_lux, dtype=np.float64)
    mask = np.zeros(dv.size, dtype=bool)
    mask[np.argsort(-dv, kind="stable")[:min(count, dv.size)]] = True
    return mask


def sensor_metrics(total_lux, direct_sun_lux, occupied_mask):
    """Per-sensor metrics (module docstring) over the occupied records.

    Parameters
    ----------
    total_lux, direct_sun_lux : array (records, sensors) [lx]
        Each record's illuminance at each sensor, and the direct sun's part of it (no
        interreflection).
    occupied_mask : array (records,) of bool
        The occupied records (`occupied`).

    Returns
    -------
    dict of str -> array (sensors,)
        ``da``, ``cda``, ``udi_fell_short``, ``udi_supplementary``, ``udi_autonomous``,
        ``udi_useful``, ``udi_exceeded`` (fractions 0..1) and ``direct_sun_hours`` (hours).

    References
    ----------
    .. [1] IES LM-83-12 (DA, direct sun); C. F. Reinhart, O. Walkenhorst, Energy and Buildings
       33(7), 683-697, 2001 (DA); Z. Rogers, 2006 (cDA); A. Nabil, J. Mardaljevic, Energy and
       Buildings 38(7), 905-913, 2006 (UDI).

    Examples
    --------
    One sensor at 200, 400 and 4000 lx in three occupied hours:

    >>> import numpy as np
    >>> m = sensor_metrics([[200.0], [400.0], [4000.0]], np.zeros((3, 1)), np.ones(3, bool))
    >>> [round(float(m[k][0]), 4) for k in ("da", "cda", "udi_useful", "udi_exceeded")]
    [0.6667, 0.8889, 0.6667, 0.3333]
    """
    e = np.asarray(total_lux, dtype=np.float64)[occupied_mask]
    sun = np.asarray(direct_sun_lux, dtype=np.float64)[occupied_mask]
    low, mid, high = UDI_BANDS_LUX
    hours = max(len(e), 1)
    fraction = lambda mask: mask.sum(axis=0) / hours  # noqa: E731
    return {"da": fraction(e >= DA_LUX), "cda": np.minimum(e / DA_LUX, 1.0).sum(axis=0) / hours,
            "udi_fell_short": fraction(e < low),
            "udi_supplementary": fraction((e >= low) & (e < mid)),
            "udi_autonomous": fraction((e >= mid) & (e <= high)),
            "udi_useful": fraction((e >= low) & (e <= high)),
            "udi_exceeded": fraction(e > high),
            "direct_sun_hours": (sun >= ASE_LUX).sum(axis=0).astype(np.float64)}


def grid_metrics(per_sensor, total_lux, daylight_mask):
    """sDA, ASE (percent of sensors) and EN 17037's provision of a grid (module docstring).

    Parameters
    ----------
    per_sensor : dict
        `sensor_metrics`'s result.
    total_lux : array (records, sensors)
        Each record's illuminance at each sensor [lx].
    daylight_mask : array (records,) of bool
        EN 17037's daylight hours (`daylight_hours`).

    Returns
    -------
    dict
        ``sda_percent``, ``ase_percent`` [%], ``mean_da``, ``mean_cda``, ``mean_udi_useful`` [-],
        ``en17037_target_hours_fraction``, ``en17037_minimum_hours_fraction`` [-] and
        ``en17037_minimum_level_met``.

    References
    ----------
    .. [1] IES LM-83-12 (sDA 300/50 %, ASE 1000/250 h); EN 17037:2018, clause 5.2.
    """
    e = np.asarray(total_lux, dtype=np.float64)[daylight_mask]
    hours = max(len(e), 1)
    target = np.mean(e >= EN17037_TARGET[0], axis=1) >= EN17037_TARGET[1]
    minimum = np.mean(e >= EN17037_MINIMUM[0], axis=1) >= EN17037_MINIMUM[1]
    target_share, minimum_share = target.sum() / hours, minimum.sum() / hours
    return {"sda_percent": 100.0 * float(np.mean(per_sensor["da"] >= SDA_FRACTION)),
            "ase_percent": 100.0 * float(np.mean(per_sensor["direct_sun_hours"] > ASE_HOURS)),
            "mean_da": float(np.mean(per_sensor["da"])),
            "mean_cda": float(np.mean(per_sensor["cda"])),
            "mean_udi_useful": float(np.mean(per_sensor["udi_useful"])),
            "en17037_target_hours_fraction": float(target_share),
            "en17037_minimum_hours_fraction": float(minimum_share),
            "en17037_minimum_level_met": bool(target_share >= EN17037_TIME_FRACTION
                                              and minimum_share >= EN17037_TIME_FRACTION)}
