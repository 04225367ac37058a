"""Every public function of core/ has a numpydoc docstring.

The reference is the numpydoc docstring standard (numpydoc.readthedocs.io, "Style guide"), which
the manual's API pages render (mkdocstrings, numpy style): a one-line summary, then sections whose
headers are underlined by as many dashes. Checked from the source (ast), without importing:

- a summary of one line, followed by a blank line or nothing;
- a Parameters section naming every parameter of the signature (but ``self`` and ``cls``), and no
  name that is not one;
- a Returns (or Yields) section when the function returns a value;
- a Raises section naming SkylightError when the function raises it itself;
- only the standard section names, each underlined to its length.

Public means a module-level function whose name has no leading underscore, defined in the module.
"""

import ast
import pathlib
import re

import pytest

CORE = pathlib.Path(__file__).resolve().parent.parent / "skylight_addon" / "core"

PENDING = set()
"""Modules (paths under core/, or a package as ``name/``) whose docstrings are still being
brought to the standard."""

SECTIONS = {"Parameters", "Returns", "Yields", "Receives", "Other Parameters", "Raises", "Warns",
            "Warnings", "See Also", "Notes", "References", "Examples", "Attributes", "Methods"}


def _modules():
    return sorted(str(p.relative_to(CORE)) for p in CORE.rglob("*.py"))


def _public_functions(tree):
    return [node for node in tree.body
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            and not node.name.startswith("_")]


def _parameters(func):
    args = func.args
    names = [a.arg for a in args.posonlyargs + args.args + args.kwonlyargs]
    if args.vararg:
        names.append(args.vararg.arg)
    if args.kwarg:
        names.append(args.kwarg.arg)
    return [n for n in names if n not in ("self", "cls")]


def _own_nodes(func):
    """The nodes of a function's body, not descending into nested functions or classes."""
    stack = list(func.body)
    while stack:
        node = stack.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            if not isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda,
                                      ast.ClassDef)):
                stack.append(child)


def _returns_value(func):
    return any(isinstance(n, ast.Return) and n.value is not None
               and not (isinstance(n.value, ast.Constant) and n.value.value is None)
               for n in _own_nodes(func))


def _yields(func):
    return any(isinstance(n, (ast.Yield, ast.YieldFrom)) for n in _own_nodes(func))


def _raises_skylight_error(func):
    for node in _own_nodes(func):
        if isinstance(node, ast.Raise) and node.exc is not None:
            exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
            if isinstance(exc, ast.Name) and exc.id == "SkylightError":
                return True
    return False


def _sections(doc):
    """{section name: its text} of a cleaned docstring, and a list of malformed headers."""
    lines = doc.splitlines()
    sections, problems, current = {}, [], None
    for i, line in enumerate(lines):
        below = lines[i + 1] if i + 1 < len(lines) else ""
        if re.fullmatch(r"-{3,}", below.strip()) and line.strip():
            name = line.strip()
            if name not in SECTIONS:
                problems.append(f"unknown section {name!r}")
            elif len(below.strip()) != len(name):
                problems.append(f"section {name!r} underlined with {len(below.strip())} dashes")
            current = name
            sections[current] = []
        elif current is not None and not re.fullmatch(r"-{3,}", line.strip()):
            sections[current].append(line)
    return {k: "\n".join(v) for k, v in sections.items()}, problems


def _documented_parameters(text):
    """Names at the head of the Parameters section's entries (``name : type`` or ``name``)."""
    names = []
    for line in text.splitlines():
        if line and not line[0].isspace():
            head = line.split(" : ")[0].strip()
            names.extend(n.strip().lstrip("*") for n in head.split(","))
    return names


def problems_of(func):
    """What the docstring of ``func`` (an ast node) lacks, as short sentences."""
    doc = ast.get_docstring(func, clean=True)
    if not doc:
        return ["no docstring"]
    found = []
    paragraphs = doc.split("\n\n")
    if "\n" in paragraphs[0].strip():
        found.append("the summary is more than one line")
    sections, malformed = _sections(doc)
    found += malformed
    params = _parameters(func)
    if params:
        if "Parameters" not in sections:
            found.append("no Parameters section")
        else:
            documented = _documented_parameters(sections["Parameters"])
            missing = [p for p in params if p not in documented]
            extra = [d for d in documented if d not in params]
            if missing:
                found.append(f"parameters not documented: {missing}")
            if extra:
                found.append(f"documented but not parameters: {extra}")
    if _returns_value(func) and not ({"Returns", "Yields"} & sections.keys()):
        found.append("returns a value but has no Returns section")
    if _yields(func) and "Yields" not in sections:
        found.append("yields but has no Yields section")
    if _raises_skylight_error(func) and "SkylightError" not in sections.get("Raises", ""):
        found.append("raises SkylightError but its Raises section does not say so")
    return found


def _module_problems(relative):
    tree = ast.parse((CORE / relative).read_text(encoding="utf-8"))
    return {f"{func.name} (line {func.lineno})": problems
            for func in _public_functions(tree) if (problems := problems_of(func))}


def _pending_entry(relative):
    """The PENDING entry that covers a module (itself, or its package's ``name/``), or None."""
    if relative in PENDING:
        return relative
    return next((e for e in PENDING if e.endswith("/") and relative.startswith(e)), None)


@pytest.mark.parametrize("relative", _modules())
def test_public_functions_have_numpydoc(relative):
    """Each public function of the module has a numpydoc docstring (the standard's sections)."""
    problems = _module_problems(relative)
    if _pending_entry(relative) == relative:
        assert problems, f"{relative} meets the standard now: remove it from PENDING"
    if _pending_entry(relative) is not None:
        pytest.skip(f"{relative}: docstrings pending ({len(problems)} functions)")
    assert not problems, "\n".join(f"{k}: {'; '.join(v)}" for k, v in problems.items())


def test_pending_entries_exist():
    """The allow-list names only modules that are there, and packages that hold a pending one."""
    modules = _modules()
    for entry in PENDING:
        if entry.endswith("/"):
            covered = [m for m in modules if m.startswith(entry)]
            assert covered, f"PENDING names {entry}, which holds no module"
            assert any(_module_problems(m) for m in covered), \
                f"every module of {entry} meets the standard now: remove it from PENDING"
        else:
            assert entry in modules, f"PENDING names {entry}, which is no module of core/"


def test_checker_finds_a_missing_section():
    """The checker is not blind: a docstring without Parameters is reported (a known bad case)."""
    func = ast.parse('def f(x):\n    """Summary."""\n    return x\n').body[0]
    assert problems_of(func) == ["no Parameters section",
                                 "returns a value but has no Returns section"]
    good = ast.parse('def f(x):\n    """Summary.\n\n    Parameters\n    ----------\n'
                     '    x : float\n        A length [m].\n\n    Returns\n    -------\n'
                     '    float\n        x [m].\n    """\n    return x\n').body[0]
    assert problems_of(good) == []
