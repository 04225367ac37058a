"""Old spellings kept for one release: one way to say that one is deprecated.

The command line prints the note as one line on stderr, the operators report it as a warning,
and the Python API raises a ``DeprecationWarning``; each names the spelling to use instead. The
The manual (docs/deprecations.md) lists every old spelling still accepted.
"""

import warnings

#: The last release that accepts the old spellings.
LAST_RELEASE = "0.2"


def deprecation_note(old, new):
    """The one-line note for ``old`` (a flag, a setting or a name) replaced by ``new``."""
    return f"{old} is deprecated (accepted until skylight {LAST_RELEASE}); use {new}"


def warn_deprecated(old, new, stacklevel=3):
    """Raise a ``DeprecationWarning`` for a Python API spelling; returns its note (see
    :func:`deprecation_note`), for callers that also report it."""
    note = deprecation_note(old, new)
    warnings.warn(note, DeprecationWarning, stacklevel=stacklevel)
    return note
