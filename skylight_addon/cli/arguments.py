"""What every subcommand's arguments share: the parser that takes a negative number list for
a value, and the files a command reads and writes, for the check that no output is an input.

argparse takes a token that starts with ``-`` for an option unless it is one plain negative
number, so ``--site -33.87,151.21`` (a southern site) and ``--centre -10,20`` were refused as
"expected one argument"; :class:`SkylightParser` takes any token that reads as a list of
numbers (``-33.87,151.21``, ``-1e-3,2,3``, ``-inf``) for a value. The options stay as they are:
no option of skylight looks like a number. A mistake argparse finds is one line too, as every
other error of the command line (:meth:`SkylightParser.error`).
"""

import argparse
import math
import os
import re
from pathlib import Path

from ..core.errors import SkylightError
from ..core.limits import require_number

#: One number as a user types it: 12, -3.5, .5, 1e-3, inf, nan (any case).
_NUMBER = r"[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf(?:inity)?|nan)"
#: A negative number, or a list of numbers that starts with one (comma, colon, x or / between).
NUMBER_LIST = re.compile(rf"^-(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf(?:inity)?|nan)"
                         rf"(?:[,:x/]{_NUMBER})*$", re.IGNORECASE)


class SkylightParser(argparse.ArgumentParser):
    """An ArgumentParser (and its subcommands' parsers) that takes a negative number list
    for an option's value: ``--site -33.87,151.21`` as ``--site=-33.87,151.21``."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NUMBER_LIST

    def error(self, message):
        """A mistake in the arguments as one line (argparse prints its usage first), exit 2."""
        self.exit(2, f"{self.prog}: error: {one_line(message)} (see {self.prog} --help)\n")


def one_line(text):
    """``text`` on one line: each character that breaks a line or controls the terminal
    (``\\r``, ``\\x1b``, U+2028 ...) written as its escape, as a value given may hold them."""
    return "".join(ch if ch.isprintable() or ch == " " else ascii(ch)[1:-1]
                   for ch in str(text))


#: Coordinates of a direction or position an option takes [m or -].
COORDINATE_RANGE = (-1e9, 1e9)

#: Entries of a folder given as an input that are checked against the outputs, at most.
FOLDER_ENTRIES = 10_000
#: Arguments that are no file: argparse's and the parser's own.
_NOT_FILES = {"func", "outputs", "command", "meter_command"}


def _candidates(text):
    """The paths a value may name: itself, and its parts after ``KIND:`` and ``NAME=`` and
    between commas (``hdr:sky.hdr,view=up``, ``desk=desk.png``, ``photo.hdr,lens_calibration=
    kb.txt``)."""
    yield text
    for part in text.split(","):
        for piece in (part, part.partition("=")[2], part.partition(":")[2]):
            if piece:
                yield piece


def input_files(args, outputs):
    """The existing files the arguments ``args`` name, outside the output options
    ``outputs`` (their dests): files given, and the files directly in a folder given."""
    found = []
    for dest, value in vars(args).items():
        if dest in _NOT_FILES or dest in outputs:
            continue
        values = value if isinstance(value, (list, tuple)) else [value]
        for text in (v for v in values if isinstance(v, str) and v):
            for path in _candidates(text):
                if os.path.isfile(path):
                    found.append(path)
                elif os.path.isdir(path):
                    found.extend(_folder_files(path))
    return list(dict.fromkeys(found))


def _folder_files(folder):
    files = []
    try:
        with os.scandir(folder) as entries:
            for count, entry in enumerate(entries):
                if count >= FOLDER_ENTRIES:
                    break
                if entry.is_file():
                    files.append(entry.path)
    except OSError:
        pass
    return files


def output_files(option, folder, names):
    """``(option, path)`` for each of ``names`` in the output folder ``folder``."""
    return [(option, str(Path(folder) / name)) for name in names]


def number_list(text, option, count=None, low=-math.inf, high=math.inf, unit="", example=""):
    """The comma-separated numbers of ``option``'s value ``text``, each finite and in
    ``low``..``high`` (``core.limits``), ``count`` of them when given; SkylightError naming
    the option, what to give and ``example``."""
    parts = str(text).split(",")
    if count is not None and len(parts) != count:
        what = f"{count} numbers" if count > 1 else "a number"
        raise SkylightError(f"{option} {str(text)[:40]!r}: give {what} separated by commas"
                            f"{', e.g. ' + example if example else ''}")
    return tuple(require_number(part.strip(), f"{option} {str(text)[:40]!r}: value",
                                low, high, unit) for part in parts)
