"""The import graph of skylight, drawn from the source with ``ast`` (module-level and
function-level imports, relative ones resolved), checked against the layout of DESIGN.md and
docs/architecture.md: the floors scripts -> cli -> blender -> devices -> core, core's own layers,
no circle among modules anywhere, and imports at the top of a module (inside a function only for
an optional dependency named here with its reason, with a comment saying so).

The reference is the rule as written, independent of the code: each test also runs its check on
a made-up tree that breaks the rule, so a check that cannot fail would fail there.
"""

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: The floors from the bottom up; an import goes to its own floor or one below.
FLOORS = ("core", "devices", "blender", "cli", "scripts")

#: core's layers from the bottom up: each topic (a folder or a module of core/) imports only
#: topics of its own layer or of those below (never a circle among them).
CORE_LAYERS = (
    ("foundations", {"errors", "constants", "finite", "limits", "optional", "deprecation",
                     "image_limits", "provenance", "atomic", "calc", "equirect", "site",
                     "solar_tables"}),
    ("quantities and files", {"photometry", "solar", "sun_path", "world", "imageio", "radiance",
                              "materials_check", "sensor_batches", "sensor_points",
                              "sensor_placement", "window_portals", "office_model",
                              "sky_sampling", "pictures"}),
    ("models", {"sky", "weather", "fisheye", "calibration", "camera_view", "sky_specs"}),
    ("pictures to light", {"hdr", "ibl", "glare"}),
    ("combinations", {"compare", "outputs", "annual", "skyfit"}),
    ("dispatch", {"lighting"}),
)

#: Optional dependencies a function may import where it needs them, and why they wait there.
OPTIONAL = {
    "scipy": "a bundled wheel that skylight imports without (core.optional)",
    "PIL": "a bundled wheel that skylight imports without (core.optional)",
    "colour": "a bundled wheel that skylight imports without (core.optional)",
    "rawpy": "a bundled wheel that skylight imports without (core.optional)",
    "OpenImageIO": "Blender ships it; a plain Python may lack it",
    "gphoto2": "no Windows wheels: tethered capture alone needs it",
    "serial": "pyserial: the light meters alone need it",
    "psutil": "only to read a machine's memory where it is installed",
    "dask": "the annual job's cluster alone needs it",
    "toolz": "the annual job's cluster alone needs it (Dask's)",
    "fcntl": "one platform's module (POSIX)",
    "msvcrt": "one platform's module (Windows)",
    "_cycles": "Cycles' module exists inside Blender only",
    "pyradiance": "Radiance's tools: the validations' peer, not a dependency of skylight",
}
#: Modules of the tree that import an optional dependency at their top, so that a function imports
#: them where it needs them (with a comment), and why.
OPTIONAL_MODULES = {
    "skylight_addon.blender.annual_cluster": "Dask's distributed at its top (a SpecCluster of "
                                             "Blender workers): the annual cluster alone needs it",
}
#: Blender's own modules: optional outside blender/ (the CLI's --help, meters and pure commands
#: run in a plain Python); blender/ imports them at its top.
BLENDER_MODULES = {"bpy", "mathutils", "gpu", "gpu_extras", "blf", "bpy_extras", "addon_utils",
                   "bmesh"}
#: The bpy glue, optional for the floors above it and for the package's own __init__ (which core,
#: devices and cli are imported through) for the same reason.
BLENDER_GLUE = "skylight_addon.blender"

# -- the graph --------------------------------------------------------------------------------
def module_files(root):
    """{dotted module name: path} of the add-on, the scripts and the tests under ``root``."""
    files = {}
    for folder in ("skylight_addon", "scripts", "tests"):
        for path in sorted((root / folder).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            if all(p.isidentifier() for p in parts):  # the presets' file names have spaces
                files[".".join(parts)] = path
    return files


class Import:
    """One import statement's target: ``importer`` imports ``target`` (a module of the tree, or
    an outside module's top name) at ``line``, inside a function or not."""

    def __init__(self, importer, target, line, in_function, internal):
        self.importer, self.target, self.line = importer, target, line
        self.in_function, self.internal = in_function, internal

    def __repr__(self):
        where = "in a function" if self.in_function else "at module level"
        return f"{self.importer}:{self.line} -> {self.target} ({where})"


def _known(name, files):
    """The longest prefix of ``name`` that is a module of the tree, or None."""
    while name and name not in files:
        name = name.rpartition(".")[0]
    return name or None


def _targets(node, module, files):
    """(target, internal) for one import statement of ``module``."""
    if isinstance(node, ast.Import):
        for alias in node.names:
            known = _known(alias.name, files)
            yield (known, True) if known else (alias.name.split(".")[0], False)
        return
    if node.level:
        package = module.split(".")
        if files[module].name != "__init__.py":
            package = package[:-1]
        base = ".".join(package[:len(package) - node.level + 1] + ([node.module] if node.module
                                                                    else []))
    else:
        base = node.module
    for alias in node.names:
        known = _known(f"{base}.{alias.name}", files)
        if known and known != _known(base, files):
            yield known, True  # a submodule: from .pkg import module
            continue
        known = _known(base, files)
        yield (known, True) if known else (base.split(".")[0], False)


def imports_of(module, files):
    """Every import of ``module``: module-level and inside functions (at any depth)."""
    path = files[module]
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                      ast.Lambda))
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                for target, internal in _targets(child, module, files):
                    if target != module:
                        found.append(Import(module, target, child.lineno, in_function,
                                            internal))
            visit(child, inner)
    visit(tree, False)
    return found


def import_graph(root):
    """(files, every Import of the tree)."""
    files = module_files(root)
    return files, [imp for module in files for imp in imports_of(module, files)]


def floor_of(module):
    """The floor of a module: scripts, cli, blender (with the package's __init__ and presets),
    devices or core; None for the tests."""
    parts = module.split(".")
    if parts[0] == "scripts":
        return "scripts"
    if parts[0] != "skylight_addon":
        return None
    return parts[1] if len(parts) > 1 and parts[1] in FLOORS else "blender"


def topic_of(module):
    """core's topic of a module (``sky`` for core.sky.cie, ``lighting`` for core.lighting)."""
    parts = module.split(".")
    return parts[2] if len(parts) > 2 and parts[:2] == ["skylight_addon", "core"] else None


def circles(edges):
    """The strongly connected components of more than one node of a directed graph given as
    (a, b) edges (Tarjan's algorithm, iterative)."""
    graph = {}
    for a, b in edges:
        graph.setdefault(a, set()).add(b)
        graph.setdefault(b, set())
    index, low, stack, on_stack, found = {}, {}, [], set(), []
    for start in graph:
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = set()
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.add(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        found.append(sorted(component))
            elif child not in index:
                index[child] = low[child] = len(index)
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(sorted(graph[child]))))
            elif child in on_stack:
                low[node] = min(low[node], index[child])
    return sorted(found)


# -- the checks, each a function of a tree so that a made-up tree can be checked too ----------
def _edges(imports):
    return {(i.importer, i.target) for i in imports if i.internal}


def floor_offences(imports):
    """'importer:line -> target' for each import of a higher floor."""
    bad = []
    for i in imports:
        own, other = floor_of(i.importer), floor_of(i.target) if i.internal else None
        if own and other and FLOORS.index(other) > FLOORS.index(own):
            bad.append(f"{i.importer}:{i.line} -> {i.target}")
    return bad


def core_layer_offences(imports, layers=CORE_LAYERS):
    """Imports of core that go up a layer, and topics no layer names."""
    level = {topic: n for n, (_, topics) in enumerate(layers) for topic in topics}
    bad = []
    for i in imports:
        a, b = topic_of(i.importer), topic_of(i.target) if i.internal else None
        if a is None or b is None or a == b:
            continue
        if a not in level or b not in level:
            bad.append(f"{a if a not in level else b}: in no layer of CORE_LAYERS")
        elif level[b] > level[a]:
            bad.append(f"{i.importer}:{i.line} -> {i.target} ({layers[level[a]][0]} imports "
                       f"{layers[level[b]][0]})")
    return sorted(set(bad))


def topic_circles(imports):
    """Circles among core's topics (folders and modules of core/)."""
    return circles({(topic_of(a), topic_of(b)) for a, b in _edges(imports)
                    if topic_of(a) and topic_of(b) and topic_of(a) != topic_of(b)})


def _comment_near(lines, line):
    """True when the import at ``line`` (1-based) or the line above it carries a comment."""
    return "#" in lines[line - 1] or lines[line - 2].lstrip().startswith("#")


def function_import_offences(files, imports):
    """Function-level imports of anything but an optional dependency (with a comment saying
    why), outside the tests."""
    bad = []
    texts = {}
    for i in imports:
        if not i.in_function or floor_of(i.importer) is None:
            continue
        floor = floor_of(i.importer)
        optional = (
            not i.internal and i.target in OPTIONAL
            or not i.internal and i.target in BLENDER_MODULES and floor != "blender"
            or i.internal and i.target in OPTIONAL_MODULES
            or i.internal and i.target.startswith(BLENDER_GLUE)
            and (floor in ("cli", "scripts") or i.importer == "skylight_addon"))
        if not optional:
            bad.append(f"{i.importer}:{i.line} imports {i.target} inside a function: move it "
                       "to the module's top")
            continue
        lines = texts.setdefault(i.importer,
                                 files[i.importer].read_text(encoding="utf-8").splitlines())
        if not _comment_near(lines, i.line):
            bad.append(f"{i.importer}:{i.line} imports the optional {i.target} inside a "
                       "function without a comment giving the reason")
    return bad


def script_offences(files, imports):
    """Scripts that import the tests or another script (but the shared validation package), or
    load a file through importlib."""
    scripts = {m.split(".")[-1] for m in files if floor_of(m) == "scripts"}
    bad = []
    for i in imports:
        if floor_of(i.importer) != "scripts":
            continue
        inside = i.internal and i.target.split(".")[0] in ("tests", "scripts")
        if inside and not i.target.startswith(SHARED_SCRIPTS):
            bad.append(f"{i.importer}:{i.line} -> {i.target}")
        elif not i.internal and i.target in scripts:  # a sibling script put on sys.path
            bad.append(f"{i.importer}:{i.line} -> {i.target}")
    for module, path in files.items():
        text = path.read_text(encoding="utf-8")
        if floor_of(module) == "scripts" and ("spec_from_file_location" in text
                                              or "import_module(" in text):
            bad.append(f"{module} loads a module through importlib")
    return sorted(set(bad))


#: The package the scripts share (the validations' Radiance tools, the office's Radiance scene,
#: Radiance's annual methods and rooms); the tests use it too.
SHARED_SCRIPTS = "scripts.validation"


# -- the tests --------------------------------------------------------------------------------
FILES, IMPORTS = import_graph(ROOT)


def test_every_arrow_points_down_the_floors():
    """scripts -> cli -> blender -> devices -> core (DESIGN.md), function-level imports too."""
    assert floor_offences(IMPORTS) == []


def test_core_layers():
    """Each of core's topics imports only its own layer and those below (CORE_LAYERS), every
    topic has a layer, and no circle joins topics of one layer."""
    assert core_layer_offences(IMPORTS) == []
    assert topic_circles(IMPORTS) == []


def test_no_circle_among_modules():
    """No strongly connected component of more than one module, anywhere in the tree (the
    add-on, the scripts and the tests)."""
    assert circles(_edges(IMPORTS)) == []


def test_imports_at_the_top():
    """Inside a function only an optional dependency (OPTIONAL; Blender's modules and the bpy
    glue above blender/), each with a comment giving its reason."""
    assert function_import_offences(FILES, IMPORTS) == []


def test_scripts_share_one_module_and_never_import_the_tests():
    assert script_offences(FILES, IMPORTS) == []


def test_the_checks_see_a_broken_tree(tmp_path):
    """On a made-up tree: a core.sky module importing core.lighting (up a layer), two modules
    importing each other, a function importing core at function level, a script importing the
    tests and core importing the CLI are each found; an optional import with its comment is not."""
    def write(relative, text):
        path = tmp_path / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    for package in ("skylight_addon", "skylight_addon/core", "skylight_addon/core/sky",
                    "skylight_addon/cli", "tests"):
        write(f"{package}/__init__.py", "")
    write("skylight_addon/core/lighting.py", "from .sky import cie\n")
    write("skylight_addon/core/sky/cie.py", "from .. import lighting\n")
    write("skylight_addon/core/errors.py", "def f():\n    from .limits import x\n"
          "    import scipy  # optional: scipy\n    import PIL\n")
    write("skylight_addon/core/limits.py", "from ..cli import main\n")
    write("skylight_addon/cli/main.py", "")
    write("scripts/run.py", "from tests import helpers\nimport importlib\n"
          "importlib.import_module('other')\nimport other\n")
    write("scripts/other.py", "from scripts.validation import office\n")
    write("scripts/validation/__init__.py", "")
    write("scripts/validation/office.py", "")
    write("tests/helpers.py", "")
    files, imports = import_graph(tmp_path)
    assert core_layer_offences(imports) == [
        "skylight_addon.core.sky.cie:1 -> skylight_addon.core.lighting (models imports dispatch)"]
    assert topic_circles(imports) == [["lighting", "sky"]]
    assert circles(_edges(imports)) == [["skylight_addon.core.lighting",
                                         "skylight_addon.core.sky.cie"]]
    assert floor_offences(imports) == ["skylight_addon.core.limits:1 -> skylight_addon.cli.main"]
    offences = function_import_offences(files, imports)
    assert len(offences) == 2 and "core.limits inside a function" in offences[0]
    assert "optional PIL" in offences[1] and "without a comment" in offences[1]
    assert script_offences(files, imports) == ["scripts.run loads a module through importlib",
                                               "scripts.run:1 -> tests.helpers",
                                               "scripts.run:4 -> other"]


def test_a_module_with_an_optional_dependency_waits_in_a_function(tmp_path):
    """On a made-up tree: blender/ importing one of OPTIONAL_MODULES inside a function is an
    optional import (a comment needed), any other module of the tree there is not."""
    def write(relative, text):
        path = tmp_path / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    for package in ("skylight_addon", "skylight_addon/blender"):
        write(f"{package}/__init__.py", "")
    write("skylight_addon/blender/annual_cluster.py", "")
    write("skylight_addon/blender/jobs.py", "")
    write("skylight_addon/blender/annual_job.py",
          "def f():\n    from .annual_cluster import x  # needs Dask's distributed\n"
          "def g():\n    from .annual_cluster import x\n"
          "def h():\n    from .jobs import y  # a comment does not make it optional\n")
    files, imports = import_graph(tmp_path)
    offences = function_import_offences(files, imports)
    assert len(offences) == 2
    assert ":4 imports the optional skylight_addon.blender.annual_cluster" in offences[0]
    assert ":6 imports skylight_addon.blender.jobs inside a function" in offences[1]


def test_every_module_imports(tmp_path):
    """Each module of core, devices and cli imports in a fresh interpreter of its own, as its
    first import (an import-time circle would fail for the module entered first)."""
    names = [m for m in FILES if floor_of(m) in ("core", "devices", "cli")]
    code = ("import importlib, sys\nbad = []\nfor name in sys.argv[1:]:\n"
            "    for key in [k for k in sys.modules if k.startswith('skylight_addon')]:\n"
            "        del sys.modules[key]\n"
            "    try:\n        importlib.import_module(name)\n"
            "    except Exception as err:\n        bad.append(f'{name}: {err}')\n"
            "print('\\n'.join(bad))\nsys.exit(1 if bad else 0)\n")
    result = subprocess.run([sys.executable, "-c", code, *names], cwd=ROOT,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
