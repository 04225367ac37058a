"""The words of a Radiance scene file, each with its line, and its ``!`` command lines.

A scene file is words separated by white space; ``#`` starts a comment that runs to the end of
its line; a word in double quotes may hold spaces. A line whose first non-blank character is
``!`` is a command (a backslash at the end of a line continues it on the next).
``tokenize`` returns the words as flat lists (their text and line numbers) and the commands
with the number of words before each, so a reader walks the words by index.
"""

import bisect
import re
from dataclasses import dataclass

from ..errors import SkylightError

_QUOTED = re.compile(r'"[^"]*"|[^\s"]+|"')


@dataclass(frozen=True)
class Command:
    """A ``!`` command line (without the ``!``, continuation lines joined) and its first line."""

    text: str
    line: int


def decode(data, name):
    r"""The text of a scene file's bytes: UTF-8, else Latin-1 (older files).

    Parameters
    ----------
    data : bytes
        The file's contents.
    name : str
        The file, for messages.

    Returns
    -------
    str
        The decoded text.

    Raises
    ------
    SkylightError
        For a NUL byte: a binary file (an octree, a picture), not a scene.

    Examples
    --------
    >>> decode("void plastic white".encode(), "a.rad"), decode(b"caf\xe9", "b.rad")
    ('void plastic white', 'café')
    """
    if b"\0" in data:
        raise SkylightError(f"{name}: this is a binary file, not a Radiance scene; give the "
                            ".rad text file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def _line_words(line, name, number):
    if '"' not in line:
        return line.split("#", 1)[0].split()
    words = []
    for match in _QUOTED.finditer(line):
        word = match.group(0)
        if word.startswith("#"):
            break
        if word == '"':
            raise SkylightError(f"{name}:{number}: a quote is not closed on its line; close it "
                                "or remove it")
        words.append(word[1:-1] if word.startswith('"') else word)
    return words


class Lines:
    """The line (from 1) of each word, found from the running word count at each line's end."""

    def __init__(self, ends):
        self.ends = ends

    def __getitem__(self, k):
        return bisect.bisect_right(self.ends, k) + 1


def tokenize(text, name):
    r"""The words of Radiance scene text, each with its line, and its ``!`` command lines.

    Parameters
    ----------
    text : str
        The scene's text.
    name : str
        The file, for messages.

    Returns
    -------
    words : list of str
        The words, quotes removed, comments dropped.
    lines : Lines
        ``lines[k]`` is the line of word k (from 1).
    commands : list of (int, Command)
        Each command with the number of words that come before it.

    Raises
    ------
    SkylightError
        For a quote not closed on its line.

    References
    ----------
    .. [1] G. Ward, Radiance reference manual (``ray.html``), "Scene description": words, ``#``
       comments and ``!`` commands.

    Examples
    --------
    >>> words, lines, commands = tokenize('void plastic "white wall"\n# note\n!xform a.rad\n0 0 5',
    ...                                   "s.rad")
    >>> words, lines[3], [(k, c.text, c.line) for k, c in commands]
    (['void', 'plastic', 'white wall', '0', '0', '5'], 4, [(3, 'xform a.rad', 3)])
    """
    words, ends, commands = [], [], []
    source = text.splitlines()
    number = 0
    while number < len(source):
        line = source[number]
        number += 1
        if '"' in line or "#" in line or "!" in line:
            stripped = line.lstrip()
            if stripped.startswith("!"):
                first, body = number, stripped[1:]
                while body.endswith("\\") and number < len(source):
                    body = body[:-1] + " " + source[number]
                    ends.append(len(words))
                    number += 1
                commands.append((len(words), Command(body.strip(), first)))
                ends.append(len(words))
                continue
            words.extend(_line_words(line, name, number))
        else:
            words.extend(line.split())
        ends.append(len(words))
    return words, Lines(ends), commands
