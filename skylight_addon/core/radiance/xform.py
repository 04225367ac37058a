"""Radiance's ``xform`` arguments as 4 x 4 matrices, one per arrayed copy.

``xform [-n name] [-m mod] [-c|-e] transform... file...`` with the transforms ``-t x y z``
(translate [scene units]), ``-rx -ry -rz deg`` (right-handed rotation about the axis
[degrees]), ``-s f`` (uniform scale), ``-mx -my -mz`` (mirror in the plane normal to the axis),
``-i N`` (the transforms up to the next ``-i`` or ``-a`` repeated N times) and ``-a N`` (N copies,
copy k with the following transforms repeated k times; several ``-a`` make a grid of copies).
Transforms apply in the order given. Copies are named as ``xform`` names them: ``name.k``
(``name.k.l`` for nested arrays), or ``ak`` / ``ak.l`` without ``-n``.
"""

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..errors import SkylightError
from ..limits import require_number, require_whole

#: Options of xform that change only how it prints, not the geometry.
_PRINT_OPTIONS = {"-c", "-e"}


@dataclass(frozen=True)
class XformCall:
    """One ``!xform`` line read: its copies as (name prefix or None, matrix (4, 4)), the
    modifier that replaces every surface's (``-m``) or None, and the files it transforms."""

    copies: list
    modifier: str
    files: list


def _rotation(axis, degrees):
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.identity(4)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def _mirror(axis):
    m = np.identity(4)
    m[axis, axis] = -1.0
    return m


def parse_xform(args, where, max_copies):
    """The ``XformCall`` of xform's argument words ``args`` (after the program name).

    Parameters
    ----------
    args : list of str
        xform's options and file names, as the scene's ``!xform`` line gives them.
    where : str
        ``file:line`` for messages.
    max_copies : int
        Most copies its arrays may make.

    Returns
    -------
    XformCall
        The copies (name prefix or None, 4 x 4 matrix applied to column vectors), the ``-m``
        modifier or None, and the files.

    Raises
    ------
    SkylightError
        An option xform does not have (or skylight does not read), a bad number, no file, or
        more copies than ``max_copies``.

    References
    ----------
    .. [1] Radiance's xform(1) manual page: the transforms apply in the order given, ``-i`` and
       ``-a`` repeat those before them.

    Examples
    --------
    A quarter turn about z, then a shift along x, of one file:

    >>> call = parse_xform(["-rz", "90", "-t", "2", "0", "0", "room.rad"], "scene.rad:1", 10)
    >>> call.files, len(call.copies)
    (['room.rad'], 1)
    >>> [round(float(v), 6) + 0.0 for v in call.copies[0][1] @ [1.0, 0.0, 0.0, 1.0]]
    [2.0, 1.0, 0.0, 1.0]
    """
    words = _Words(args, where)
    name, modifier, groups = _read_options(words, max_copies)
    files = list(args[words.i:])
    if not files:
        raise SkylightError(f"{where}: this !xform names no file (it would read its standard "
                            "input); name the .rad file it transforms")
    return XformCall(_copies(groups, name, where, max_copies), modifier, files)


class _Words:
    """xform's argument words read one after another from ``i``; ``where`` names the line."""

    def __init__(self, args, where):
        self.args, self.where, self.i = args, where, 0

    def option(self):
        """The next option (a word starting with '-'), or None at the first file."""
        if self.i < len(self.args) and self.args[self.i].startswith("-") and \
                len(self.args[self.i]) > 1:
            self.i += 1
            return self.args[self.i - 1]
        return None

    def numbers(self, count, option):
        """The next ``count`` words as numbers (``core.limits``)."""
        if self.i + count > len(self.args):
            raise SkylightError(f"{self.where}: xform {option} needs {count} number(s); give them")
        values = [require_number(a, f"{self.where}: xform {option}")
                  for a in self.args[self.i:self.i + count]]
        self.i += count
        return values

    def word(self, missing):
        """The next word; ``missing`` is the message's end when there is none."""
        if self.i >= len(self.args):
            raise SkylightError(f"{self.where}: {missing}")
        self.i += 1
        return self.args[self.i - 1]


def _transform(option, words):
    """The matrix of a transform option (-t, -rx/-ry/-rz, -s, -mx/-my/-mz), its numbers read
    from ``words``; None for another option."""
    if option == "-t":
        m = np.identity(4)
        m[:3, 3] = words.numbers(3, option)
        return m
    if option in ("-rx", "-ry", "-rz"):
        return _rotation("xyz".index(option[2]), words.numbers(1, option)[0])
    if option == "-s":
        m = np.identity(4)
        factor = words.numbers(1, option)[0]
        if factor == 0.0:
            raise SkylightError(f"{words.where}: xform -s 0 collapses the scene; give a non-zero "
                                "scale")
        m[:3, :3] *= factor
        return m
    if option in ("-mx", "-my", "-mz"):
        return _mirror("xyz".index(option[2]))
    return None


def _read_options(words, max_copies):
    """(the -n name or None, the -m modifier or None, the groups) of xform's options; a group
    is [kind ('iterate' for the first and each -i, 'array' for each -a), count, the matrices of
    its transforms in order]."""
    name, modifier = None, None
    groups = [["iterate", 1, []]]
    where = words.where
    while (option := words.option()) is not None:
        matrix = _transform(option, words)
        if matrix is not None:
            groups[-1][2].append(matrix)
        elif option in ("-i", "-a"):
            text = words.word(f"xform {option} needs a count; give one")
            count = require_whole(text, f"{where}: xform {option}", 0 if option == "-i" else 1,
                                  max_copies)
            groups.append(["iterate" if option == "-i" else "array", count, []])
        elif option == "-n":
            if any(g[0] == "array" for g in groups):
                raise SkylightError(f"{where}: xform -n needs a name, before any -a; give one")
            name = words.word("xform -n needs a name, before any -a; give one")
        elif option == "-m":
            modifier = words.word("xform -m needs a modifier; give one")
        elif option not in _PRINT_OPTIONS:
            raise SkylightError(f"{where}: xform option {option} is not read by skylight (it "
                                "reads -t -rx -ry -rz -s -mx -my -mz -i -a -n -m); transform "
                                "the file with xform yourself and import the result")
    return name, modifier, groups


def _copies(groups, name, where, max_copies):
    """Every copy's (name prefix or None, matrix (4, 4)): the groups' transforms composed in
    order, an -i group's to its count, an -a group's to the copy's index in that array."""
    arrays = [g[1] for g in groups if g[0] == "array"]
    total = math.prod(arrays) if arrays else 1
    if total > max_copies:
        raise SkylightError(f"{where}: xform's arrays make {total:,} copies, more than the "
                            f"{max_copies:,} allowed; split the array")
    copies = []
    for indices in itertools.product(*(range(n) for n in arrays)):
        matrix = np.identity(4)
        k = iter(indices)
        for kind, count, matrices in groups:
            step = np.identity(4)
            for m in matrices:
                step = m @ step
            power = next(k) if kind == "array" else count
            matrix = np.linalg.matrix_power(step, power) @ matrix
        copies.append((_copy_name(name, indices), matrix))
    return copies


def _copy_name(name, indices):
    """The prefix xform gives a copy's primitives' names (None: names unchanged)."""
    if not indices:
        return name
    tail = ".".join(str(k) for k in indices)
    return f"{name}.{tail}" if name else f"a{tail}"
