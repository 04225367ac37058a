"""How an output was made: one record, which every format's writer puts into its file.

DESIGN.md: every output records its sky, site, time, K, inputs, settings and the skylight version
(as Radiance's tools record the command line, the version and the inputs in their headers). A
:class:`Provenance` holds them; the writers render it in their format's own way:

==================  ==========================================================================
format              what the record becomes
==================  ==========================================================================
Radiance .hdr       header lines ``SOFTWARE= skylight V``, ``SKYLIGHT_K= 179 lm/W ...``, and
                    ``SKYLIGHT_<NAME>= value`` for the command, sky, site, time, inputs and
                    each setting (``core.imageio.write_hdr``)
OpenEXR             attributes ``skylight:version``, ``skylight:K_lm_per_W`` and
                    ``skylight:<name>`` for the rest, details included (``write_exr``)
PNG                 text chunks ``Software`` and ``skylight`` (the JSON record, ``write_png``)
JSON                the record's keys at the top of the document (``core.atomic.write_json``)
==================  ==========================================================================

A value is written as text when it is text, else as compact JSON. The site is ``LAT,LON,ELEV``
as ``--site`` takes it (``core.site.Site.as_text``), the time ISO 8601 with its UTC offset.
``details`` are bulky facts (a merge's per-frame records) that JSON, PNG and EXR carry and a
Radiance header leaves to the JSON sidecar beside the picture.
"""

import datetime as _dt
import math
from dataclasses import dataclass, field, replace

import numpy as np

from .constants import K_LM_PER_W, SKYLIGHT_VERSION
from .deprecation import warn_deprecated
from .finite import json_text


def plain(value):
    """A value with plain JSON types only.

    Numpy scalars and arrays become numbers and lists, a non-finite number None (NaN is not JSON),
    datetimes ISO 8601 text, anything else its text.

    Parameters
    ----------
    value : object
        A tree of dicts, lists, tuples, arrays and scalars.

    Returns
    -------
    object
        The same tree in dicts, lists, str, int, float, bool and None.

    Examples
    --------
    >>> import numpy as np
    >>> plain({"lux": np.float32(512.0), "u0": float("nan"), "grid": np.arange(3)})
    {'lux': 512.0, 'u0': None, 'grid': [0, 1, 2]}
    """
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (_dt.datetime, _dt.date)):
        return value.isoformat()
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    return str(value)


def result_line(obj):
    """A command's one-line JSON result, its unknown figures as null.

    Parameters
    ----------
    obj : object
        The result (`plain` makes it JSON-ready).

    Returns
    -------
    str
        One line of JSON, never NaN (``core.finite.json_text``).

    Examples
    --------
    >>> result_line({"uniformity": float("nan"), "mean_lux": 312.5})
    '{"uniformity": null, "mean_lux": 312.5}'
    """
    return json_text(plain(obj), "the result line")


def as_provenance(record, where):
    """A record as a Provenance: itself, an empty one for None, or a dict's settings.

    A dict of metadata, the earlier release's spelling, is accepted for one release with a
    DeprecationWarning, as the settings.

    Parameters
    ----------
    record : Provenance or dict or None
        What the caller gave.
    where : str
        The function it was given to, for the warning.

    Returns
    -------
    Provenance
        The record.
    """
    if record is None or isinstance(record, Provenance):
        return record if record is not None else Provenance()

    warn_deprecated(f"{where} with a dict of metadata", f"{where} with a core.provenance."
                    "Provenance", stacklevel=4)
    return Provenance(settings=dict(record))


def as_text(value):
    """A value as header text: itself when text, else compact JSON.

    Parameters
    ----------
    value : object
        Text or a JSON-like tree.

    Returns
    -------
    str
        One line.

    Examples
    --------
    >>> as_text("cie:12"), as_text({"samples": 64})
    ('cie:12', '{"samples": 64}')
    """
    if isinstance(value, str):
        return value
    return json_text(plain(value), "a record", separators=(", ", ": "))


@dataclass(frozen=True)
class Provenance:
    """How an output was made (module doc).

    Attributes
    ----------
    command : str
        The command line or the operator that made it.
    sky : str or None
        The sky spec (``cie:12``, ``hdr:sky.hdr,...``) or the sky's description.
    site : str or None
        ``LAT,LON,ELEV`` [deg, deg, m].
    time : str or None
        ISO 8601 with the UTC offset.
    inputs : tuple of str
        The input files.
    settings : dict
        The other settings the output depends on (render settings, calibration, K excepted).
    details : dict
        Bulky facts kept in JSON, PNG and EXR but not in a Radiance header.
    """

    command: str = ""
    sky: str = None
    site: str = None
    time: str = None
    inputs: tuple = ()
    settings: dict = field(default_factory=dict)
    details: dict = field(default_factory=dict)

    @classmethod
    def of(cls, command="", sky=None, site=None, when=None, inputs=(), settings=None,
           details=None):
        """A record from a ``core.site.Site`` and an aware datetime (either may be None)."""
        return cls(command=command or "", sky=None if sky is None else str(sky),
                   site=None if site is None else site.as_text(),
                   time=None if when is None else when.isoformat(),
                   inputs=tuple(str(p) for p in inputs), settings=dict(settings or {}),
                   details=dict(details or {}))

    def with_settings(self, **settings):
        """A copy with more settings (the same name replaces)."""
        return replace(self, settings={**self.settings, **settings})

    def _named(self):
        """(name, value) of the record's parts that are set, in writing order."""
        parts = [("command", self.command), ("sky", self.sky), ("site", self.site),
                 ("time", self.time), ("inputs", list(self.inputs))]
        return [(k, v) for k, v in parts if v not in (None, "", [])] + list(self.settings.items())

    def as_record(self):
        """The record as a JSON-ready dict, K and the version first."""
        record = {"skylight_version": SKYLIGHT_VERSION, "K_lm_per_W": K_LM_PER_W}
        record.update(self._named())
        record.update(self.details)
        return plain(record)

    def radiance_lines(self):
        """Radiance header lines (module doc); details are left out."""
        lines = [f"SOFTWARE= skylight {SKYLIGHT_VERSION}",
                 f"SKYLIGHT_K= {K_LM_PER_W:g} lm/W (pixel x {K_LM_PER_W:g} = cd/m2)"]
        for name, value in self._named():
            if value is not None:
                text = as_text(value).replace("\n", " ")
                lines.append(f"SKYLIGHT_{name.upper()}= {text}")
        return lines

    def exr_attributes(self):
        """OpenEXR header attributes (module doc), details included."""
        attributes = {"skylight:version": SKYLIGHT_VERSION,
                      "skylight:K_lm_per_W": as_text(K_LM_PER_W)}
        for name, value in self._named() + list(self.details.items()):
            if value is not None:
                attributes[f"skylight:{name}"] = as_text(value)
        return attributes

    def comment_lines(self):
        """The record as ``# name: value`` lines, K and the version first, for the head of a
        CSV table (``pandas.read_csv(path, comment="#")`` skips them)."""
        return [f"# {key}: {value if isinstance(value, str) else json_text(value, 'a record')}"
                for key, value in self.as_record().items()]

    def png_text_chunks(self):
        """PNG text chunks: ``Software`` and ``skylight`` holding the JSON record (Latin-1, so
        ASCII-escaped)."""
        return {"Software": f"skylight {SKYLIGHT_VERSION}",
                "skylight": json_text(self.as_record(), "a record", ensure_ascii=True,
                                         sort_keys=True)}
