"""The layout rule of DESIGN.md: core/ and devices/ never import bpy (checked on the source text)."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "skylight_addon"


def _imported_top_modules(path):
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module.split(".")[0]


def test_core_and_devices_never_import_bpy():
    offenders = []
    for folder in ("core", "devices"):
        for path in sorted((PACKAGE / folder).rglob("*.py")):
            bad = {"bpy", "mathutils", "bmesh", "gpu"} & set(_imported_top_modules(path))
            if bad:
                offenders.append(f"{path.relative_to(PACKAGE)} imports {sorted(bad)}")
    assert not offenders, offenders


def test_addon_uses_relative_imports_only():
    """Extension rule: the add-on imports its own modules relatively (never 'skylight_addon.')."""
    offenders = [
        str(path.relative_to(PACKAGE))
        for path in PACKAGE.rglob("*.py")
        if "skylight_addon" in set(_imported_top_modules(path))
    ]
    assert not offenders, offenders
