"""No NaN or infinity in an output: the check every writer makes before it writes.

JSON has no NaN or infinity (RFC 8259), and a table or a picture holding one passes a defect on
to whoever reads it. So every writer checks what it is about to write: the JSON documents and
the one-line results (:func:`json_text`, ``allow_nan=False``), the tables (:func:`check_csv_text`)
and the pictures (:func:`check_finite`, OpenEXR; Radiance's RGBE has its own check). A figure
that is unknown by design (a uniformity of no light, an error that was not estimated) is given
as ``null`` in JSON (``core.provenance.plain`` makes it so) and as an empty cell in a table.
Anything else non-finite is a SkylightError naming the value, and nothing is written.
"""

import csv
import json
import math
import re

import numpy as np

from .errors import SkylightError

#: Cells a CSV reader (numpy, pandas, Python's float) takes for a non-finite number.
_NON_FINITE_CELLS = {"nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity", "+infinity",
                     "-infinity"}

#: Text without which no cell can be non-finite (the quick test of a large table).
_MAYBE_NON_FINITE = re.compile(r"nan|inf", re.IGNORECASE)


def _first_non_finite(value, where="the document"):
    """Where in ``value`` (a JSON-like tree) the first non-finite number is, or None."""
    pending = [(value, where)]
    while pending:
        item, path = pending.pop()
        if isinstance(item, float) and not math.isfinite(item):
            return path, item
        if isinstance(item, dict):
            pending.extend((v, f"{path}.{k}") for k, v in item.items())
        elif isinstance(item, (list, tuple)):
            pending.extend((v, f"{path}[{i}]") for i, v in enumerate(item))
    return None


def json_text(obj, what="the output", **kwargs):
    """JSON text of a document, refusing a NaN or an infinity.

    Parameters
    ----------
    obj : object
        A JSON-like tree (dicts, lists, strings, numbers, None).
    what : str
        The output, for the message.
    **kwargs
        Further ``json.dumps`` options (``indent``, ``sort_keys``, ...).

    Returns
    -------
    str
        ``json.dumps(obj, allow_nan=False, **kwargs)``.

    Raises
    ------
    SkylightError
        Naming the field and ``what`` where ``obj`` holds a NaN or an infinity (RFC 8259 [1]_ has
        neither); nothing is written then.

    References
    ----------
    .. [1] T. Bray (ed.), "The JavaScript Object Notation (JSON) Data Interchange Format",
       RFC 8259, 2017, section 6.

    Examples
    --------
    >>> json_text({"lux": 512.0})
    '{"lux": 512.0}'
    >>> json_text({"lux": float("nan")}, "result.json")
    Traceback (most recent call last):
        ...
    skylight_addon.core.errors.SkylightError: result.json: the document.lux would be nan, ...
    """
    try:
        return json.dumps(obj, allow_nan=False, **kwargs)
    except ValueError:
        found = _first_non_finite(obj)
        if found is None:
            raise
        path, value = found
        raise SkylightError(f"{what}: {path} would be {value}, which is not a number JSON can "
                            "hold; nothing was written: check the inputs that give it") from None


def check_finite(array, what):
    """Refuse an array that holds a NaN or an infinity.

    Parameters
    ----------
    array : array_like
        The values about to be written.
    what : str
        The output, for the message.

    Returns
    -------
    array_like
        ``array`` itself.

    Raises
    ------
    SkylightError
        Naming ``what`` and the count of non-finite values.
    """
    values = np.asarray(array)
    if values.dtype.kind in "fc" and not np.all(np.isfinite(values)):
        bad = int(np.size(values) - np.count_nonzero(np.isfinite(values)))
        raise SkylightError(f"{what}: {bad} value(s) are NaN or infinite; nothing was written: "
                            "check the inputs that give them")
    return array


def cell(value, spec=".6g"):
    """A table cell: a value formatted, or empty where it is unknown.

    Parameters
    ----------
    value : float or None
        The figure.
    spec : str
        ``format``'s spec.

    Returns
    -------
    str
        The text; '' for None or a number that is not finite.

    Examples
    --------
    >>> cell(1234.5678), cell(None), cell(float("inf"))
    ('1234.57', '', '')
    """
    if value is None or (isinstance(value, (float, np.floating)) and not np.isfinite(value)):
        return ""
    return format(value, spec)


def check_csv_text(text, what):
    r"""Refuse a table with a NaN or infinite cell.

    Parameters
    ----------
    text : str
        The CSV table; ``#`` lines are comments.
    what : str
        The output, for the message.

    Returns
    -------
    str
        ``text`` itself.

    Raises
    ------
    SkylightError
        Naming ``what`` and the line of the first such cell.

    Examples
    --------
    >>> check_csv_text("# made by skylight\nx,lux\n1,inf\n", "table.csv")
    Traceback (most recent call last):
        ...
    skylight_addon.core.errors.SkylightError: table.csv line 3: a cell would be inf, ...
    """
    if not _MAYBE_NON_FINITE.search(text):
        return text
    for number, line in enumerate(text.splitlines(), 1):
        if line.startswith("#") or not line:
            continue
        for cell in next(csv.reader([line])):
            if cell.strip().lower() in _NON_FINITE_CELLS:
                raise SkylightError(f"{what} line {number}: a cell would be {cell.strip()}, "
                                    "not a finite number; nothing was written: check the "
                                    "inputs that give it")
    return text
