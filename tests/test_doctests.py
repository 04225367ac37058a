"""The Examples in core's docstrings run and print what they say.

Each example compares the code with a value known independently of it (a CIE sky's published
zenith ratio, a solar position from NREL's SPA report, Reinhart's patch counts, ...), so a failing
example is a wrong number or a stale manual page, not a changed format: the examples print with
fixed formatting (``round``, ``f"{x:.3f}"``) so that numpy's printing does not enter.
"""

import doctest
import importlib
import pathlib

import pytest

CORE = pathlib.Path(__file__).resolve().parent.parent / "skylight_addon" / "core"


def _modules_with_examples():
    """Dotted names of core's modules whose source holds a doctest prompt."""
    names = []
    for path in sorted(CORE.rglob("*.py")):
        if ">>> " not in path.read_text(encoding="utf-8"):
            continue
        parts = path.relative_to(CORE.parent.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        names.append(".".join(parts))
    return names


MODULES = _modules_with_examples()


def test_core_has_examples():
    """The collection finds the examples at all (a moved folder would otherwise pass silently)."""
    assert len(MODULES) >= 5, MODULES


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    """Every example of the module prints what its docstring says (doctest, exact text)."""
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = [t for t in finder.find(module, name) if t.examples]
    assert tests, f"{name} mentions '>>> ' but doctest finds no example in its docstrings"
    for test in tests:
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
