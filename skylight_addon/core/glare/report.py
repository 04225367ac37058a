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
    """The time a picture shows, from its header (a render's ``SKYLIGHT_TIME=``, a merge's or a
    camera's ``CAPDATE=``), or '' when it names none."""
    for key in ("SKYLIGHT_TIME=", "CAPDATE="):
        for line in header_lines or ():
            text = str(line)
            if text.startswith(key):
                return text[len(key):].strip()
    return ""


def result_record(result, image="", time=""):
    """The JSON-ready record of one picture's ``GlareResult``."""
    record = {"image": str(image), "time": time}
    record.update(result.as_dict())
    return record


def csv_row(record):
    """The CSV cells of a ``result_record`` (None or a non-finite value as an empty cell)."""
    values = [record.get(name) for name in CSV_VALUES]
    return [record["image"], record["time"]] + [cell(v) for v in values]


def csv_text(records, provenance=None):
    """The CSV table of ``records`` with ``#`` lines of the provenance record (a
    ``core.provenance.Provenance``: K and the version first)."""
    out = io.StringIO()
    out.writelines(line + "\n" for line in as_provenance(provenance, "csv_text").comment_lines())
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["image", "time", *CSV_VALUES])
    for record in records:
        writer.writerow(csv_row(record))
    return out.getvalue()


def write_csv(path, records, provenance=None, overwrite=False):
    """Write ``csv_text`` of ``records`` to ``path`` atomically (SkylightError with the
    system's reason when the write fails)."""
    try:
        return write_text(path, csv_text(records, provenance), overwrite=overwrite)
    except OSError as err:  # a full disk, a folder made read-only
        raise SkylightError(write_problem(err, path)) from None
