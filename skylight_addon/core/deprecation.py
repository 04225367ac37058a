"""Old spellings kept for one release: one way to say that one is deprecated.

The command line prints the note as one line on stderr, the operators report it as a warning,
and the Python API raises a ``DeprecationWarning``; each names the spelling to use instead.
The manual (docs/deprecations.md) lists every old spelling still accepted.
"""

import warnings

#: The last release that accepts the old spellings.
LAST_RELEASE = "0.2"


def deprecation_note(old, new):
    """The one-line note for an old spelling replaced by a new one.

    Parameters
    ----------
    old : str
        The old flag, setting or name.
    new : str
        What to use instead.

    Returns
    -------
    str
        The note, naming the last release that accepts ``old``.

    Examples
    --------
    >>> deprecation_note("--out-dir", "--out")
    '--out-dir is deprecated (accepted until skylight 0.2); use --out'
    """
    return f"{old} is deprecated (accepted until skylight {LAST_RELEASE}); use {new}"


def warn_deprecated(old, new, stacklevel=3):
    """Warn of a Python API spelling with a ``DeprecationWarning``.

    Parameters
    ----------
    old : str
        The old spelling.
    new : str
        What to use instead.
    stacklevel : int
        ``warnings.warn``'s: 3 names the caller of the function that warns.

    Returns
    -------
    str
        The note (`deprecation_note`), for callers that also report it.
    """
    note = deprecation_note(old, new)
    warnings.warn(note, DeprecationWarning, stacklevel=stacklevel)
    return note
