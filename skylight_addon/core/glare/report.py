"""Glare results as records: one JSON object per picture and a CSV table for a series.

The CSV starts with ``#`` lines that record how it was made (skylight version, K, the settings
and the command); ``pandas.read_csv(path, comment="#")`` reads it. Its columns are the picture,
its time (the header's ``SKYLIGHT_TIME=`` of a render, else the ``CAPDATE=`` of a merge), the six
indices, the illuminances and luminances, and the number of sources.
"""

import csv
import io

from ..atomic import write_problem, write_text
from ..errors import SkylightError
from ..finite import cell
from ..provenance import as_provenance
from .evaluate import INDEX_NAMES

#: CSV columns after ``image`` and ``time`` (units in the names).
CSV_VALUES = (*INDEX_NAMES, "ev_lux", "ev_direct_lux", "background_luminance_cd_m2",
              "mean_luminance_cd_m2", "task_luminance_cd_m2", "threshold_cd_m2", "source_count")


def picture_time(header_lines):
    """The time a picture shows, from its header.

    Parameters
    ----------
    header_lines : iterable of str or None
        The picture's header lines.

    Returns
    -------
    str
        The value of a render's ``SKYLIGHT_TIME=``, else of a merge's or a camera's ``CAPDATE=``,
        else ''.

    Examples
    --------
    >>> picture_time(["FORMAT=32-bit_rle_rgbe", "CAPDATE= 2026:06:21 12:00:00"])
    '2026:06:21 12:00:00'
    """
    for key in ("SKYLIGHT_TIME=", "CAPDATE="):
        for line in header_lines or ():
            text = str(line)
            if text.startswith(key):
                return text[len(key):].strip()
    return ""


def result_record(result, image="", time=""):
    """The JSON-ready record of one picture's ``GlareResult``.

    Parameters
    ----------
    result : GlareResult
        The evaluation.
    image : str or path-like
        The picture.
    time : str
        The time it shows (`picture_time`).

    Returns
    -------
    dict
        ``image``, ``time`` and the result's fields (indices [-], illuminances [lx], luminances
        [cd/m2], sources).
    """
    record = {"image": str(image), "time": time}
    record.update(result.as_dict())
    return record


def csv_row(record):
    """The CSV cells of a `result_record`.

    Parameters
    ----------
    record : dict
        A `result_record`.

    Returns
    -------
    list
        The image, the time, then ``CSV_VALUES``; None or a non-finite value as an empty cell.
    """
    values = [record.get(name) for name in CSV_VALUES]
    return [record["image"], record["time"]] + [cell(v) for v in values]


def csv_text(records, provenance=None):
    """The CSV table of glare records, after ``#`` lines of the provenance record.

    Parameters
    ----------
    records : iterable of dict
        `result_record` of each picture.
    provenance : core.provenance.Provenance or None
        How the table was made (K and the version first).

    Returns
    -------
    str
        The table, which ``pandas.read_csv(text, comment="#")`` reads.
    """
    out = io.StringIO()
    out.writelines(line + "\n" for line in as_provenance(provenance, "csv_text").comment_lines())
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["image", "time", *CSV_VALUES])
    for record in records:
        writer.writerow(csv_row(record))
    return out.getvalue()


def write_csv(path, records, provenance=None, overwrite=False):
    """Write `csv_text` of the records to a file atomically.

    Parameters
    ----------
    path : str or path-like
        The CSV file.
    records : iterable of dict
        `result_record` of each picture.
    provenance : core.provenance.Provenance or None
        How the table was made.
    overwrite : bool
        Allow replacing an existing file.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    SkylightError
        With the system's reason when the write fails, or when the file exists (without
        ``overwrite``).
    """
    try:
        return write_text(path, csv_text(records, provenance), overwrite=overwrite)
    except OSError as err:  # a full disk, a folder made read-only
        raise SkylightError(write_problem(err, path)) from None
