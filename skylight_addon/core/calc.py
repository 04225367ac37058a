"""Radiance's calc language, the subset ``.cal`` files use: parsed and evaluated, never executed.

A ``.cal`` file (``pcomb -f``, ``rcalc -f``) is a list of definitions, each ended by ``;``:

- ``name = expression`` or ``name : expression`` (a constant);
- ``name(a, b) = expression``: a function of its arguments;
- comments in braces ``{ ... }``, which nest.

Expressions have numbers (``2``, ``.5``, ``1e-3``), names, calls ``f(x, y)``, parentheses and the
operators ``+ - * / ^``. As in Radiance, ``^`` is right-associative (``2^3^2`` is 512), a
unary minus binds tighter than ``^`` (``-2^2`` is 4) and one sign at most stands before a
number, a name or a parenthesis (``--2`` is refused, ``-(-2)`` is 2). The functions:
``if(c, a, b)`` (``a`` where ``c > 0``, else ``b``), ``select(n, a1, a2, ...)`` (``a_n``, n
rounded to the nearest whole number; ``select(0, ...)`` the count),
``sqrt exp log log10 sin cos tan asin acos atan atan2 floor ceil min max``, and ``PI``. A
context gives further names (pcomb's ``x``, ``y``, ``xres``, ``ri(1)``, ...) as arrays or
callables. Values are numpy arrays, so one evaluation covers a whole block of pixels.

As in Radiance's ``calfunc.c``, ``if`` evaluates only the branch it takes and ``select`` only
the argument it chooses, so a function may call itself until its test ends the recursion
(``f(n) = if(n - 1, f(n - 1) * n, 1)``). Where the test differs from pixel to pixel both
branches are evaluated and each pixel takes its own. A variable's value is the same wherever
it is used within one evaluation, so each is evaluated once and kept (a chain of definitions
that each use the next twice costs one operation per definition, not two to the power of its
length).

Nothing in a file can run code: it is parsed into a tree of numbers, names, calls and operators,
and evaluated by this module's own loop, which keeps its own stack (no Python recursion, so no
file can exhaust Python's). The limits, each refused with one line naming it:

=====================  =========  ===================================================
limit                  value      what
=====================  =========  ===================================================
MAX_SOURCE_CHARS       65536      characters of a .cal text
MAX_DEFINITIONS        1000       definitions of one file
MAX_NESTING            100        parentheses and calls nested inside each other
MAX_DEPTH              1000       definitions and calls in progress at once (recursion)
MAX_OPERATIONS         10000      operations of one evaluation (all the names asked for)
=====================  =========  ===================================================

References
----------
1. Radiance ``src/common/calexpr.c`` and ``calfunc.c`` (the language, the lazy ``if`` and
   ``select``) and the ``pcomb`` and ``rcalc`` manual pages; checked against ``pcomb`` and
   ``rcalc`` themselves (``tests/test_vignetting_cal.py``, ``tests/test_reliability_cal.py``).
"""

import math
import re

import numpy as np

from .errors import SkylightError

#: Longest .cal text read [characters] (Radiance's own library files are a few KB).
MAX_SOURCE_CHARS = 1 << 16
#: Most definitions in one file.
MAX_DEFINITIONS = 1000
#: Deepest nesting of parentheses and calls in one expression.
MAX_NESTING = 100
#: Most definitions and function calls in progress at once during one evaluation.
MAX_DEPTH = 1000
#: Most operations (numbers, names, calls and operators evaluated) of one evaluation.
MAX_OPERATIONS = 10_000

_TOKEN = re.compile(r"(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)|"
                    r"(?P<name>[A-Za-z_][A-Za-z0-9_.]*)|(?P<op>[-+*/^(),;=:])")
_SPACE = re.compile(r"\s*")


def _where(text, pos):
    line = text.count("\n", 0, pos) + 1
    return f"line {line}"


def _strip_comments(text, source):
    """``text`` with its (nested) brace comments replaced by spaces (positions kept)."""
    out, depth, start = [], 0, 0
    for m in re.finditer(r"[{}]", text):
        i = m.start()
        if text[i] == "{":
            if depth == 0:
                out.append(text[start:i])
                start = i
            depth += 1
            continue
        if depth == 0:
            raise SkylightError(f"{source}, {_where(text, i)}: '}}' without '{{'")
        depth -= 1
        if depth == 0:
            out.append(re.sub(r"[^\n]", " ", text[start:i + 1]))
            start = i + 1
    if depth:
        raise SkylightError(f"{source}: a comment '{{' is never closed")
    out.append(text[start:])
    return "".join(out)


def _tokens(text, source):
    pos, out, end = 0, [], len(text)
    while True:
        pos = _SPACE.match(text, pos).end()
        if pos >= end:
            return out
        m = _TOKEN.match(text, pos)
        if not m:
            bad = text[pos:pos + 20]
            raise SkylightError(f"{source}, {_where(text, pos)}: cannot read {bad!r}; a .cal "
                                "file holds definitions such as 'ro = ri(1) * corr;'")
        kind = m.lastgroup
        out.append((kind, m.group(kind), pos))
        pos = m.end()


class _Num:
    __slots__ = ("value",)

    def __init__(self, value):
        self.value = value


class _Name:
    __slots__ = ("name",)

    def __init__(self, name):
        self.name = name


class _Call:
    __slots__ = ("name", "args")

    def __init__(self, name, args):
        self.name, self.args = name, tuple(args)


class _Neg:
    __slots__ = ("operand",)

    def __init__(self, operand):
        self.operand = operand


class _Chain:
    """Operands joined by operators of one precedence: ``ops[k]`` stands before
    ``operands[k + 1]``; ``^`` chains fold from the right, the others from the left."""

    __slots__ = ("ops", "operands")

    def __init__(self, ops, operands):
        self.ops, self.operands = tuple(ops), tuple(operands)


class Definition:
    """One definition of a .cal file: ``name(params) = body`` (``params`` empty for a
    variable); ``constant`` for the ``:`` form."""

    __slots__ = ("name", "params", "body", "constant")

    def __init__(self, name, params, body, constant):
        self.name, self.params, self.body, self.constant = name, tuple(params), body, constant


#: Binary operators by precedence, tightest first.
_LEVELS = (("^",), ("*", "/"), ("+", "-"))


def _grouped(operands, ops):
    """The tree of a flat ``operand op operand op ...`` list, by ``_LEVELS`` (no recursion)."""
    for level in _LEVELS:
        if not any(op in level for op in ops):
            continue
        new_operands, new_ops = [], []
        group, group_ops = [operands[0]], []
        for op, rhs in zip(ops, operands[1:]):
            if op in level:
                group.append(rhs)
                group_ops.append(op)
                continue
            new_operands.append(group[0] if len(group) == 1 else _Chain(group_ops, group))
            new_ops.append(op)
            group, group_ops = [rhs], []
        new_operands.append(group[0] if len(group) == 1 else _Chain(group_ops, group))
        operands, ops = new_operands, new_ops
    return operands[0]


class _Parser:
    """Recursive descent whose only recursion is a parenthesis or a call's argument (two
    frames per level, at most ``MAX_NESTING`` levels); operator chains are read by loops."""

    def __init__(self, tokens, text, source):
        self.tokens, self.i, self.text, self.source = tokens, 0, text, source
        self.nesting = 0

    def peek(self):
        return self.tokens[self.i] if self.i < len(self.tokens) else (None, None, len(self.text))

    def error(self, message):
        raise SkylightError(f"{self.source}, {_where(self.text, self.peek()[2])}: {message}")

    def take(self, value=None):
        kind, text, pos = self.peek()
        if kind is None or (value is not None and text != value):
            self.error(f"expected {value!r}" if value else "unexpected end of the file")
        self.i += 1
        return kind, text

    def definitions(self):
        defs = {}
        while self.peek()[0] is not None:
            if self.peek()[1] == ";":
                self.i += 1
                continue
            kind, name = self.take()
            if kind != "name":
                self.error(f"a definition starts with a name, not {name!r}")
            params = ()
            if self.peek()[1] == "(":
                self.take("(")
                names = []
                while True:
                    kind, param = self.take()
                    if kind != "name":
                        self.error(f"function {name}: parameters are names, not {param!r}")
                    names.append(param)
                    if self.peek()[1] == ",":
                        self.take(",")
                        continue
                    self.take(")")
                    break
                params = tuple(names)
            op = self.peek()[1]
            if op not in ("=", ":"):
                self.error(f"expected '=' or ':' after {name}")
            self.i += 1
            body = self.expression()
            if self.peek()[0] is not None:
                self.take(";")
            defs[name] = Definition(name, params, body, op == ":")
            if len(defs) > MAX_DEFINITIONS:
                self.error(f"more than {MAX_DEFINITIONS} definitions, more than a .cal file of "
                           "a correction holds; give the vignetting definitions alone")
        return defs

    def expression(self):
        operands, ops = [self.operand()], []
        while self.peek()[1] in ("+", "-", "*", "/", "^"):
            ops.append(self.take()[1])
            operands.append(self.operand())
        return _grouped(operands, ops)

    def operand(self):
        sign = self.peek()[1]
        if sign in ("+", "-"):
            self.take()
            if self.peek()[1] in ("+", "-"):
                self.error("two signs in a row; Radiance's calc takes one sign before a "
                           "number, a name or a parenthesis (write -(-x))")
        node = self.primary()
        return _Neg(node) if sign == "-" else node

    def nested(self):
        self.nesting += 1
        if self.nesting > MAX_NESTING:
            self.error(f"parentheses and calls nested more than {MAX_NESTING} deep; write "
                       "the expression as several definitions")
        node = self.expression()
        self.nesting -= 1
        return node

    def primary(self):
        kind, text = self.take()
        if kind == "num":
            return _Num(float(text))
        if kind == "name":
            if self.peek()[1] == "(":
                self.take("(")
                args = []
                if self.peek()[1] != ")":
                    while True:
                        args.append(self.nested())
                        if self.peek()[1] == ",":
                            self.take(",")
                            continue
                        break
                self.take(")")
                return _Call(text, args)
            return _Name(text)
        if text == "(":
            node = self.nested()
            self.take(")")
            return node
        self.i -= 1
        self.error(f"unexpected {text!r}")


def parse(text, source="the .cal file"):
    """The definitions of a .cal text, by name (a later definition replaces an earlier one).

    Parameters
    ----------
    text : str
        The file's text in Radiance's calc language.
    source : str
        The file, for the messages.

    Returns
    -------
    dict
        {name: Definition}, for an `Evaluator`.

    Raises
    ------
    SkylightError
        Not the calc language, or over a limit of the module docstring (one line).

    References
    ----------
    .. [1] Radiance's rcalc(1) and pcomb(1) manual pages; ``src/common/calexpr.c``.

    Examples
    --------
    >>> definitions = parse("{ falloff } ro = 1 - 2e-5 * r * r; r = 10; go = ro; bo = ro;")
    >>> sorted(definitions), float(Evaluator(definitions).value("ro"))
    (['bo', 'go', 'r', 'ro'], 0.998)
    """
    text = str(text)
    if len(text) > MAX_SOURCE_CHARS:
        raise SkylightError(f"{source}: {len(text)} characters, more than a .cal file holds "
                            f"({MAX_SOURCE_CHARS}); give the vignetting definitions alone")
    clean = _strip_comments(text, source)
    return _Parser(_tokens(clean, source), clean, source).definitions()


def _whole_choice(n, count, source):
    """``select``'s n rounded as Radiance rounds it (n + 0.5, truncated): an int array."""
    n = np.asarray(n, dtype=np.float64)
    if not np.all(np.isfinite(n)):
        raise SkylightError(f"{source}: select(n, ...) with n not a finite number; check the "
                            "expression that gives n")
    k = np.floor(n + 0.5)
    if np.any((k < 0) | (k > count)):
        raise SkylightError(f"{source}: select(n, ...) with n outside 0..{count} (it has "
                            f"{count} choices)")
    return k.astype(np.intp)


#: The built-in functions: name -> (function, number of arguments, None for any). ``if`` and
#: ``select`` are evaluated lazily by the evaluator itself.
BUILTINS = {
    "if": (None, 3), "select": (None, None), "sqrt": (np.sqrt, 1), "exp": (np.exp, 1),
    "log": (np.log, 1), "log10": (np.log10, 1), "sin": (np.sin, 1), "cos": (np.cos, 1),
    "tan": (np.tan, 1), "asin": (np.arcsin, 1), "acos": (np.arccos, 1), "atan": (np.arctan, 1),
    "atan2": (np.arctan2, 2), "floor": (np.floor, 1), "ceil": (np.ceil, 1),
    "min": (lambda *a: np.minimum.reduce(np.broadcast_arrays(*a)), None),
    "max": (lambda *a: np.maximum.reduce(np.broadcast_arrays(*a)), None),
}
#: The built-in constants.
CONSTANTS = {"PI": math.pi}

_BINARY = {"+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide, "^": np.power}


class Evaluator:
    """Evaluates the definitions of a .cal file in a context of further names.

    One evaluator is one evaluation: a variable is evaluated once and kept, and the operations
    of every :meth:`value` asked of it count against ``MAX_OPERATIONS``.

    Parameters
    ----------
    definitions : dict
        :func:`parse`'s result.
    context : dict
        Names the file may use: values (numbers or arrays), or callables taking the evaluated
        arguments (pcomb's ``ri(n)``).
    source : str
        The file, for the messages.
    """

    def __init__(self, definitions, context=None, source="the .cal file"):
        self.definitions, self.context, self.source = definitions, dict(context or {}), source
        self._values = {}
        self._busy = []
        self.operations = 0

    def value(self, name):
        """The value of the variable ``name`` (a definition without parameters)."""
        return self._run(_Name(name))

    # -- the loop: ``tasks`` is the stack of what is left to do, ``values`` that of results --
    def _run(self, node):
        tasks, values = [(self._eval, node, {})], []
        self._depth = 0
        with np.errstate(all="ignore"):
            while tasks:
                step, *args = tasks.pop()
                step(tasks, values, *args)
        return values.pop()

    def _count(self):
        self.operations += 1
        if self.operations > MAX_OPERATIONS:
            raise SkylightError(f"{self.source}: more than {MAX_OPERATIONS} operations in one "
                                "evaluation (a very long chain of operators, or a function "
                                "that calls itself many times); simplify the file")

    def _enter(self, what):
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise SkylightError(f"{self.source}: {what} nested deeper than {MAX_DEPTH} "
                                "definitions and calls (a recursion whose if() never ends "
                                "it?); check the file")

    def _eval(self, tasks, values, node, local):
        self._count()
        if isinstance(node, _Num):
            values.append(node.value)
        elif isinstance(node, _Name):
            self._name(tasks, values, node.name, local)
        elif isinstance(node, _Neg):
            tasks.append((self._negate,))
            tasks.append((self._eval, node.operand, local))
        elif isinstance(node, _Chain):
            if node.ops[0] == "^":  # right-associative: fold from the last operand
                tasks.append((self._fold_right, node, local, len(node.operands) - 1))
                tasks.append((self._eval, node.operands[-1], local))
            else:
                tasks.append((self._fold_left, node, local, 0))
                tasks.append((self._eval, node.operands[0], local))
        else:
            self._call(tasks, values, node, local)

    def _negate(self, tasks, values):
        values.append(-np.asarray(values.pop(), dtype=np.float64))

    def _fold_left(self, tasks, values, node, local, k):
        if k:
            b = values.pop()
            a = values.pop()
            values.append(_BINARY[node.ops[k - 1]](np.asarray(a, dtype=np.float64),
                                                   np.asarray(b, dtype=np.float64)))
        if k + 1 < len(node.operands):
            tasks.append((self._fold_left, node, local, k + 1))
            tasks.append((self._eval, node.operands[k + 1], local))

    def _fold_right(self, tasks, values, node, local, k):
        if k < len(node.operands) - 1:
            a = values.pop()
            b = values.pop()
            values.append(np.power(np.asarray(a, dtype=np.float64),
                                   np.asarray(b, dtype=np.float64)))
        if k > 0:
            tasks.append((self._fold_right, node, local, k - 1))
            tasks.append((self._eval, node.operands[k - 1], local))

    def _name(self, tasks, values, name, local):
        if name in local:
            values.append(local[name])
            return
        d = self.definitions.get(name)
        if d is not None:
            if d.params:
                raise SkylightError(f"{self.source}: {name} is a function of {len(d.params)} "
                                    f"argument(s); call it as {name}(...)")
            if name in self._values:
                values.append(self._values[name])
                return
            if name in self._busy:
                chain = " -> ".join(self._busy[self._busy.index(name):] + [name])
                raise SkylightError(f"{self.source}: {name} is defined through itself "
                                    f"({chain}); a variable needs a value that does not use it")
            self._busy.append(name)
            self._enter(name)
            tasks.append((self._keep, name))
            tasks.append((self._eval, d.body, {}))
            return
        if name in self.context and not callable(self.context[name]):
            values.append(self.context[name])
            return
        if name in CONSTANTS:
            values.append(CONSTANTS[name])
            return
        raise SkylightError(f"{self.source}: {name} is not defined; define it in the file or "
                            "use the names pcomb gives (x, y, xres, yres, ri(1), ...)")

    def _keep(self, tasks, values, name):
        self._values[name] = values[-1]
        self._busy.pop()
        self._depth -= 1

    def _leave(self, tasks, values):
        self._depth -= 1

    def _call(self, tasks, values, node, local):
        name, args = node.name, node.args
        d = self.definitions.get(name)
        user = d is not None and d.params
        if not user and not callable(self.context.get(name)):
            if name not in BUILTINS:
                raise SkylightError(f"{self.source}: {name}() is not a function of Radiance's "
                                    "calc language or of the file; skylight reads the "
                                    "functions " + ", ".join(sorted(BUILTINS)))
            count = BUILTINS[name][1]
            if count is not None and len(args) != count:
                raise SkylightError(f"{self.source}: {name}() takes {count} argument(s), given "
                                    f"{len(args)}")
            if count is None and (not args or (name == "select" and len(args) < 2)):
                raise SkylightError(f"{self.source}: {name}() needs arguments")
            if name == "if":
                tasks.append((self._branch, node, local))
                tasks.append((self._eval, args[0], local))
                return
            if name == "select":
                tasks.append((self._choose, node, local))
                tasks.append((self._eval, args[0], local))
                return
        tasks.append((self._apply, node, local))
        for arg in reversed(args):
            tasks.append((self._eval, arg, local))

    def _apply(self, tasks, values, node, local):
        name, count = node.name, len(node.args)
        given = values[len(values) - count:] if count else []
        del values[len(values) - count:]
        d = self.definitions.get(name)
        if d is not None and d.params:
            if count != len(d.params):
                raise SkylightError(f"{self.source}: {name} takes {len(d.params)} argument(s), "
                                    f"given {count}")
            self._enter(f"{name}()")
            tasks.append((self._leave,))
            tasks.append((self._eval, d.body, dict(zip(d.params, given))))
            return
        function = self.context.get(name)
        if not callable(function):
            function = BUILTINS[name][0]
        try:
            values.append(function(*given))
        except ValueError as err:  # arrays of shapes that do not broadcast
            raise SkylightError(f"{self.source}: {name}() of arguments that do not fit "
                                f"together ({err}); check the file") from None

    def _branch(self, tasks, values, node, local):
        """``if``: evaluate the branch taken (both where the test differs by pixel)."""
        test = np.asarray(values.pop()) > 0  # NaN takes the else branch, as in C
        _, then, other = node.args
        if np.all(test):
            tasks.append((self._eval, then, local))
        elif not np.any(test):
            tasks.append((self._eval, other, local))
        else:
            tasks.append((self._where, test))
            tasks.append((self._eval, other, local))
            tasks.append((self._eval, then, local))

    def _where(self, tasks, values, test):
        other = values.pop()
        then = values.pop()
        values.append(np.where(test, then, other))

    def _choose(self, tasks, values, node, local):
        """``select``: evaluate the argument chosen (each one chosen where n differs)."""
        choices = node.args[1:]
        k = _whole_choice(values.pop(), len(choices), self.source)
        if k.ndim == 0 or np.all(k == k.flat[0]):
            first = int(k.flat[0])
            if first == 0:
                values.append(float(len(choices)))
            else:
                tasks.append((self._eval, choices[first - 1], local))
            return
        taken = [int(v) for v in np.unique(k)]
        tasks.append((self._pick, k, taken, len(choices)))
        for v in reversed(taken):
            if v:
                tasks.append((self._eval, choices[v - 1], local))

    def _pick(self, tasks, values, k, taken, count):
        chosen = [v for v in taken if v]
        got = dict(zip(chosen, values[len(values) - len(chosen):]))
        del values[len(values) - len(chosen):]
        out = np.zeros(k.shape)
        for v in taken:
            out = np.where(k == v, got.get(v, float(count)), out)
        values.append(out)
