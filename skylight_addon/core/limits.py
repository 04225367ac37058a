"""The numbers a user or a file gives, checked finite and inside a documented range.

Every option, panel field and header number that sets a quantity goes through
:func:`require_number`, :func:`require_positive` or :func:`require_whole` with the range
it documents, so a NaN, an
infinity or an out-of-range value is one SkylightError that names the quantity and gives the
range, before anything is connected, allocated or written. The ranges of a weather file's
fields and of a Perez sky's numbers are kept here too (docs/reliability.md).
"""

import math
import numbers

from .errors import SkylightError

# -- the ranges of a weather file's fields and of a Perez sky's numbers (docs/reliability.md) --
#: Years a weather record may be dated in (those of Python's datetime).
YEAR_RANGE = (1, 9999)
#: Offsets of local standard time from UTC [h] (the Pacific's -12 to Kiribati's +14).
UTC_OFFSET_RANGE_H = (-12.0, 14.0)
#: A WEA's ``time_zone``: the standard meridian [deg west] of those offsets (15 deg per hour).
WEA_MERIDIAN_RANGE_DEG = (-15.0 * UTC_OFFSET_RANGE_H[1], -15.0 * UTC_OFFSET_RANGE_H[0])
#: Largest irradiance a record or a ``perez:`` spec gives [W/m2]: 1.4 times the extraterrestrial
#: irradiance at perihelion (1414 W/m2), above every measured ground value (cloud enhancement
#: included, ~1800 W/m2 global).
MAX_IRRADIANCE_W_M2 = 2000.0
#: Dew points a record or a ``perez:`` spec gives [deg C] (the EPW data dictionary's range).
DEW_POINT_RANGE_C = (-70.0, 70.0)
#: Largest weather file read [bytes]: above a leap year of one-minute EPW records (60-100 MB).
MAX_WEATHER_FILE_BYTES = 128 * 2 ** 20
#: Longest line of a weather file [characters] (an EPW line is about 150).
MAX_WEATHER_LINE_CHARS = 4096
#: Most records of one weather file: a leap year of one-minute records.
MAX_WEATHER_RECORDS = 366 * 24 * 60


def _range_text(low, high, unit):
    """How the message gives the range: ``from 0 to 10 s``, ``up to 60 s``, ``of at least 1``,
    or nothing when the number need only be finite."""
    def shown(end):
        return f"{end:,}" if isinstance(end, int) else f"{end:g}"

    suffix = f" {unit}" if unit else ""
    if math.isinf(low) and math.isinf(high):
        return ""
    if math.isinf(high):
        return f" of at least {shown(low)}{suffix}"
    if math.isinf(low):
        return f" up to {shown(high)}{suffix}"
    return f" from {shown(low)} to {shown(high)}{suffix}"


def _number(value):
    """``value`` as a float; NaN when it is no number (a bool, a str of no number)."""
    try:
        return float(value) if not isinstance(value, bool) else math.nan
    except (TypeError, ValueError, OverflowError):
        return math.nan


def require_number(value, name, low=-math.inf, high=math.inf, unit=""):
    """``value`` as a float when it is a finite number with ``low <= value <= high``.

    Parameters
    ----------
    value : float or int (a str of a number is accepted)
        The value given.
    name : str
        What the user knows it by (``--step``, ``step_stops in manifest.json``).
    low, high : float
        The documented range, ends included [``unit``]; unbounded by default (finite only).
    unit : str
        Unit named in the message (``"s"``, ``"stops"``).

    Returns
    -------
    float
        The number.

    Raises
    ------
    SkylightError
        Not a number, not finite or outside the range: the message gives the range.

    Examples
    --------
    >>> require_number("2.5", "--step", 0.5, 4.0, "stops")
    2.5
    >>> require_number(float("nan"), "--step", 0.5, 4.0, "stops")
    Traceback (most recent call last):
        ...
    skylight_addon.core.errors.SkylightError: --step nan: give a number from 0.5 to 4 stops
    """
    number = _number(value)
    if not (math.isfinite(number) and low <= number <= high):
        # a range open at one end or both says "finite": an infinity is what it refuses there
        kind = "a finite number" if math.isinf(low) or math.isinf(high) else "a number"
        raise SkylightError(f"{name} {_shown(value)}: give {kind}{_range_text(low, high, unit)}")
    return number


def require_positive(value, name, high=math.inf, unit=""):
    """A value as a float when it is a finite number with 0 < value <= high.

    Parameters
    ----------
    value : float or int (a str of a number is accepted)
        The value given.
    name : str
        What the user knows it by.
    high : float
        The documented top, included [``unit``]; unbounded by default (finite only).
    unit : str
        Unit named in the message.

    Returns
    -------
    float
        The number.

    Raises
    ------
    SkylightError
        Not a number, not finite, not positive or above ``high``: the message gives the range.

    Examples
    --------
    >>> require_positive(0, "--dv", 1e6, "lx")
    Traceback (most recent call last):
        ...
    skylight_addon.core.errors.SkylightError: --dv 0: give a positive ...
    """
    number = _number(value)
    if not (math.isfinite(number) and 0 < number <= high):
        kind = "a positive finite number" if math.isinf(high) else "a positive number"
        raise SkylightError(f"{name} {_shown(value)}: give {kind}"
                            f"{_range_text(-math.inf, high, unit)}")
    return number


def whole_number(value, name):
    """A value as an int when it is a whole number (an int, a whole float, or a str of one).

    Parameters
    ----------
    value : int, float or str
        The value given.
    name : str
        What the user knows it by.

    Returns
    -------
    int
        The number.

    Raises
    ------
    SkylightError
        Naming ``name``, for anything else (a bool, a fraction, text of no number).

    Examples
    --------
    >>> whole_number("12", "--samples"), whole_number(64.0, "--samples")
    (12, 64)
    """
    whole = None
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        whole = int(value)
    elif isinstance(value, str) and value.strip().lstrip("+-").isdigit() \
            and len(value.strip()) <= 20:
        whole = int(value)
    elif isinstance(value, (str, float)) and not isinstance(value, bool):
        try:
            number = float(value)
        except (ValueError, OverflowError):
            number = math.nan
        if math.isfinite(number) and number == int(number):
            whole = int(number)
    if whole is None:
        raise SkylightError(f"{name} {_shown(value)}: give a whole number")
    return whole


def file_number(text, path, line, field):
    """The number a text file's field writes, as a float when it is a finite one.

    The field's range is checked after, with :func:`require_number`; EPW and WEA files read
    their fields through it.

    Parameters
    ----------
    text : str
        The field as the file writes it.
    path : str or path-like
        The file, named in the message.
    line : int
        The field's line in the file (1-based), named in the message.
    field : str
        What the field holds, named in the message.

    Returns
    -------
    float
        The number [the field's unit].

    Raises
    ------
    SkylightError
        ``PATH line LINE: FIELD 'TEXT' is not a number`` for text that is no finite number.

    Examples
    --------
    >>> file_number(" 101325 ", "site.epw", 9, "the pressure [Pa]")
    101325.0
    """
    value = _number(text)
    if not math.isfinite(value):
        raise SkylightError(f"{path} line {line}: {field} {str(text).strip()!r} is not a number")
    return value


def require_non_negative(value, name, high=math.inf, unit=""):
    """A quantity that may be zero, as a float: finite, with ``0 <= value <= high``.

    Parameters
    ----------
    value : float, int, str or None
        The value given; None stays None (a quantity not given).
    name : str
        What the user knows it by.
    high : float
        The documented top, included [``unit``]; unbounded by default (finite only).
    unit : str
        Unit named in the message.

    Returns
    -------
    float or None
        The number [``unit``], or None.

    Raises
    ------
    SkylightError
        Not a number, not finite, or outside 0..high: the message gives the range.

    Examples
    --------
    >>> require_non_negative("0", "--ground-reflectance", 1.0), require_non_negative(None, "x")
    (0.0, None)
    """
    return None if value is None else require_number(value, name, 0.0, high, unit)


def require_turbidity(value, name="the turbidity"):
    """A luminous turbidity as a float: positive and finite (the sky models' one check of it).

    Parameters
    ----------
    value : float, int or str
        The turbidity given [-] (clear skies are about 2-6).
    name : str
        What the user knows it by.

    Returns
    -------
    float
        The turbidity [-].

    Raises
    ------
    SkylightError
        Not a number, not finite, or not above 0.

    Examples
    --------
    >>> require_turbidity(2.45)
    2.45
    """
    return require_positive(value, f"{name} (clear skies are about 2-6)")


def require_between(value, name, low, high, unit=""):
    """A value as a float when it is a number in an open range, ``low < value < high``.

    Both ends are excluded: a fraction that is neither 0 nor 1, say.

    Parameters
    ----------
    value : float, int or str
        The value given.
    name : str
        What the user knows it by.
    low, high : float
        The range's ends, both excluded [``unit``].
    unit : str
        Unit named in the message.

    Returns
    -------
    float
        The number [``unit``].

    Raises
    ------
    SkylightError
        Not a number, not finite, or outside the open range: the message gives the range.

    Examples
    --------
    >>> require_between("0.02", "the precision", 0.0, 1.0)
    0.02
    """
    number = _number(value)
    if not (math.isfinite(number) and low < number < high):
        raise SkylightError(f"{name} {_shown(value)}: give a number between {low:g} and "
                            f"{high:g}{' ' + unit if unit else ''}, both excluded")
    return number


def require_whole(value, name, low, high, unit=""):
    """A value as an int when it is a whole number with low <= value <= high.

    Parameters
    ----------
    value : int, float or str
        The value given.
    name : str
        What the user knows it by.
    low, high : int or float
        The documented range, ends included [``unit``].
    unit : str
        Unit named in the message.

    Returns
    -------
    int
        The number.

    Raises
    ------
    SkylightError
        Not a whole number or outside the range: the message gives the range.

    Examples
    --------
    >>> require_whole("3", "--passes", 1, 64)
    3
    """
    try:
        whole = whole_number(value, name)
    except SkylightError:
        whole = None
    if whole is None or not low <= whole <= high:
        raise SkylightError(f"{name} {_shown(value)}: give a whole number"
                            f"{_range_text(low, high, unit)}")
    return whole


def _shown(value):
    """The value as the message shows it: short, on one line."""
    text = value if isinstance(value, str) else repr(value)
    text = text.replace("\n", " ").replace("\r", " ")
    return text if len(text) <= 40 else text[:37] + "..."

