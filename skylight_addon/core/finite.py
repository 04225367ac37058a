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
    """``json.dumps(obj, allow_nan=False, **kwargs)``; a SkylightError naming the field and
    ``what`` where ``obj`` holds a NaN or an infinity (nothing is written then)."""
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
    """Raise a SkylightError naming ``what`` when ``array`` holds a NaN or an infinity."""
    values = np.asarray(array)
    if values.dtype.kind in "fc" and not np.all(np.isfinite(values)):
        bad = int(np.size(values) - np.count_nonzero(np.isfinite(values)))
        raise SkylightError(f"{what}: {bad} value(s) are NaN or infinite; nothing was written: "
                            "check the inputs that give them")
    return array


def cell(value, spec=".6g"):
    """A table cell: ``value`` formatted with ``spec``, or empty where it is None or not a
    finite number (an unknown figure)."""
    if value is None or (isinstance(value, (float, np.floating)) and not np.isfinite(value)):
        return ""
    return format(value, spec)


def check_csv_text(text, what):
    """Raise a SkylightError naming ``what`` and the line when a cell of the table ``text``
    (``#`` lines are comments) is a NaN or an infinity."""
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
