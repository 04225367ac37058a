"""The words of a Radiance scene file, each with its line, and its ``!`` command lines.

A scene file is words separated by white space; ``#`` starts a comment that runs to the end of
its line; a word in double quotes may hold spaces. A line whose first non-blank character is
``!`` is a command (a backslash at the end of a line continues it on the next). The reader
yields ``Word`` and ``Command`` items in file order.
"""

import re
from dataclasses import dataclass

from ..errors import SkylightError

_WORD = re.compile(r'"[^"]*"|[^\s"]+|"')


@dataclass(frozen=True)
class Word:
    """One word of a primitive and the line it is on (counted from 1)."""

    text: str
    line: int


@dataclass(frozen=True)
class Command:
    """A ``!`` command line (without the ``!``, continuation lines joined) and its first line."""

    text: str
    line: int


def decode(data, name):
    """The text of a scene file's bytes: UTF-8, else Latin-1 (older files); a NUL byte is a
    binary file (an octree, a picture) and an error naming ``name``."""
    if b"\0" in data:
        raise SkylightError(f"{name}: this is a binary file, not a Radiance scene; give the "
                            ".rad text file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def items(text, name):
    """The ``Word`` and ``Command`` items of scene text ``text`` (``name`` for messages)."""
    lines = text.splitlines()
    number = 0
    while number < len(lines):
        line = lines[number]
        number += 1
        if line.lstrip().startswith("!"):
            first = number
            body = line.lstrip()[1:]
            while body.endswith("\\") and number < len(lines):
                body = body[:-1] + " " + lines[number]
                number += 1
            yield Command(body.strip(), first)
            continue
        for match in _WORD.finditer(line):
            word = match.group(0)
            if word.startswith("#"):
                break
            if word == '"':
                raise SkylightError(f"{name}:{number}: a quote is not closed on its line; "
                                    "close it or remove it")
            yield Word(word[1:-1] if word.startswith('"') else word, number)
