"""The extension: manifest, zip built and validated by Blender's own tools, install in bpy, rules.

The build and the validation are Blender's extension CLI (``bl_pkg`` inside the bpy module), the
install is Blender's own ``extensions.package_install_files`` operator; the references are
requirements.txt, core/constants.py and the bpy type registry before the add-on was enabled.
"""

import ast
import importlib.util
import json
import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

from skylight_addon.core.constants import SKYLIGHT_VERSION
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.optional import require

REPO_ROOT = Path(__file__).resolve().parent.parent
PACKAGE = REPO_ROOT / "skylight_addon"
PROBE = Path(__file__).with_name("extension_install_probe.py")

#: Modules the zip must supply from its wheels (hidden from the venv during the install check).
BUNDLED_MODULES = ("colour", "scipy", "serial", "gphoto2", "rawpy", "PIL", "typing_extensions",
                   "tzdata", "dask", "distributed", "psutil", "msgpack", "yaml", "tornado")
#: Test-only or otherwise unbundled modules that the add-on must not need inside Blender.
UNBUNDLED_MODULES = (
    "imageio",
    "pvlib",
    "pandas",
    "cv2",
    "pyradiance",
    "hypothesis",
    "pytest",
    "h5py",
)
#: Optional dependencies that must be imported lazily (inside functions).
OPTIONAL_MODULES = {"gphoto2", "serial", "colour", "rawpy"}


def _load_builder():
    spec = importlib.util.spec_from_file_location(
        "build_extension", REPO_ROOT / "scripts" / "build_extension.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


builder = _load_builder()


def _manifest():
    with open(REPO_ROOT / "blender_manifest.toml", "rb") as handle:
        return tomllib.load(handle)


def _sources():
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def _tree(path):
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


# --- the manifest ---------------------------------------------------------------------------------


def test_manifest_fields_and_version_match_the_package():
    """Manifest id, version (== core/constants.SKYLIGHT_VERSION and pyproject), licence, range."""
    manifest = _manifest()
    with open(REPO_ROOT / "pyproject.toml", "rb") as handle:
        pyproject = tomllib.load(handle)
    assert manifest["id"] == "skylight"
    assert manifest["version"] == SKYLIGHT_VERSION == pyproject["project"]["version"]
    assert manifest["blender_version_min"] == "4.2.0"
    assert manifest["blender_version_max"] == "5.4.0"  # exclusive: up to every 5.3.x
    assert manifest["license"] == ["SPDX:GPL-3.0-or-later"]
    assert set(manifest["permissions"]) == {"files", "camera"}
    assert sorted(manifest["platforms"]) == ["linux-x64", "macos-arm64", "windows-x64"]


def test_manifest_wheels_follow_the_pins_for_every_platform_and_python():
    """Each platform bundles requirements.txt's pinned versions, a binary wheel of each package for
    each of Blender's Pythons (cp311 for 4.2-5.0, cp313 for 5.1-5.3); gphoto2 everywhere but
    Windows; tzdata (the IANA time zones Windows lacks) everywhere; Dask and what it needs
    everywhere (the annual job), psutil and tornado as stable-ABI (abi3) wheels for both."""
    manifest, pins = _manifest(), builder.read_pins()
    needed = {"colour-science", "typing-extensions", "pyserial", "tzdata", "scipy", "pillow", "rawpy",
              "dask", "distributed", "click", "cloudpickle", "fsspec", "jinja2", "locket",
              "markupsafe", "msgpack", "packaging", "partd", "psutil", "pyyaml", "sortedcontainers",
              "tblib", "toolz", "tornado", "zict", "importlib-metadata", "zipp"}
    for platform in manifest["platforms"]:
        wheels = builder.manifest_wheels(manifest, pins, [platform])  # raises on a version mismatch
        expected = needed | ({"gphoto2"} if platform != "windows-x64" else set())
        for python_tag in ("cp311", "cp313"):
            usable = [w for w in wheels if builder.wheel_fields(w)[2] in (python_tag, "py3", "py2.py3")
                      or "-abi3-" in w]
            names = [builder.wheel_fields(w)[0] for w in usable]
            assert len(names) == len(set(names)), f"{platform} {python_tag}: two wheels of one package"
            assert set(names) == expected, (platform, python_tag)
        for wheel in wheels:
            name, version, _, _ = builder.wheel_fields(wheel)
            assert pins[name] == version


def test_manifest_wheel_for_another_python_is_a_clear_error():
    """A wheel built for a Python no supported Blender runs (cp312) stops the build, naming it."""
    manifest = dict(_manifest(), wheels=["./wheels/scipy-1.17.1-cp312-cp312-win_amd64.whl"])
    with pytest.raises(builder.BuildError, match=r"scipy-1\.17\.1-cp312.*cp311, cp313"):
        builder.manifest_wheels(manifest, builder.read_pins(), ["windows-x64"])


def test_manifest_mismatch_with_pins_is_a_clear_error():
    """A manifest wheel whose version differs from requirements.txt stops the build, naming both."""
    manifest = dict(_manifest(), wheels=["./wheels/scipy-1.0.0-cp313-cp313-win_amd64.whl"])
    with pytest.raises(builder.BuildError, match=r"scipy 1\.0\.0.*scipy==1\.17\.1"):
        builder.manifest_wheels(manifest, builder.read_pins(), ["windows-x64"])


# --- build, validation and install in bpy ---------------------------------------------------------


@pytest.fixture(scope="module")
def linux_zip(tmp_path_factory):
    """The linux-x64 zip built by scripts/build_extension.py (wheels cached in build/wheels)."""
    out = tmp_path_factory.mktemp("extension")
    try:
        (path,) = builder.build(["linux-x64"], stage_dir=out / "stage", dist_dir=out / "dist")
    except builder.BuildError as err:
        pytest.fail(f"the extension could not be built: {err}")
    return path


@pytest.mark.blender
def test_zip_passes_blenders_strict_validator(linux_zip):
    """Blender's own `validate` (strict manifest checks) accepts the zip of add-on and wheels."""
    blender_ext = builder.find_blender_ext()
    result = subprocess.run(
        [sys.executable, str(blender_ext), "validate", str(linux_zip)],
        check=False,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    names = zipfile.ZipFile(linux_zip).namelist()
    assert {
        "blender_manifest.toml",
        "__init__.py",
        "blender/__init__.py",
        "core/constants.py",
    } <= set(names)
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]
    wheels = sorted(n.split("/")[-1] for n in names if n.startswith("wheels/"))
    assert wheels == sorted(
        builder.manifest_wheels(_manifest(), builder.read_pins(), ["linux-x64"])
    )


@pytest.mark.blender
def test_zip_installs_enables_and_disables_cleanly(linux_zip, tmp_path):
    """Install with extensions.package_install_files in a fresh bpy, enable, find classes, disable.

    Compared with the bpy type registry, Scene/ID properties and app handlers before install: every
    class the blender/ modules declare is registered while enabled (operators callable through
    bpy.ops, panels in bpy.types) and nothing is left after disabling. The bundled wheels, not
    the venv, supply the third-party modules.
    """
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    command = [
        sys.executable,
        str(PROBE),
        str(linux_zip),
        "--hide",
        ",".join(BUNDLED_MODULES + UNBUNDLED_MODULES),
        "--import",
        ",".join(m for m in BUNDLED_MODULES if m != "typing_extensions"),
        "--sky",
        str(tmp_path / "sky.exr"),
    ]
    result = subprocess.run(
        command, check=False, capture_output=True, text=True, env=env, timeout=120
    )
    lines = [line for line in result.stdout.splitlines() if line.startswith("{")]
    assert result.returncode == 0 and lines, result.stdout[-3000:] + result.stderr[-3000:]
    report = json.loads(lines[-1])
    log = (result.stdout + result.stderr)[-3000:]

    assert not report["errors"], f"installing or enabling the add-on failed: {report['errors']}"
    assert report["installed_files"], log
    assert report["installed_dir"].startswith(str(tmp_path)), report["installed_dir"]
    assert report["enabled"], f"the add-on did not enable:\n{log}"

    not_registered = [c["name"] for c in report["declared"] if not c["registered"]]
    assert not not_registered, f"declared but not registered: {not_registered}"
    for op in report["operators"]:
        assert op["idname"].startswith("skylight."), op
        assert op["rna"] in report["added"]["types"], op
    for panel in report["panels"]:
        assert panel["in_types"] and panel["idname"] in report["added"]["types"], panel
        if panel["space"] == "VIEW_3D":
            assert panel["category"] == "Daylight", panel

    site_packages = str(tmp_path / "user" / "extensions" / ".local")
    for name, where in report["imports"].items():
        assert where.startswith(site_packages), (
            f"{name} did not come from the bundled wheels: {where}"
        )

    check_installed_sky_job(report, tmp_path / "sky.exr")

    assert not report["enabled_after_disable"]
    assert not report["still_registered"], report["still_registered"]
    assert report["left_behind"] == {"types": [], "handlers": {}, "id_props": {}}, report[
        "left_behind"
    ]


def check_installed_sky_job(report, exr):
    """The installed extension's own ``sky`` command ran from the installed files and printed
    the CIE 12 sky that the checkout's core computes for the same inputs, and wrote its EXR."""
    from skylight_addon.core.lighting import world_from_spec
    from skylight_addon.core.site import parse_site, parse_time

    sky = report["sky"]
    assert sky["status"] == 0 and sky["json"] is not None, sky
    assert "/extensions/user_default/skylight/cli/" in sky["module"], sky["module"]
    expected = world_from_spec("cie:12", parse_site("47.6,-122.3"),
                               parse_time("2026-03-21T15:00-08:00"), width=128).metadata
    for key in ("sun_zenith_deg", "diffuse_horizontal_lux", "direct_normal_lux"):
        assert sky["json"][key] == pytest.approx(expected[key], rel=1e-9), key
    assert exr.is_file()


# --- extension rules (source checks) --------------------------------------------------------


#: Modules that never run inside Blender and may set their own process's path: the Dask worker
#: preload of annual daylight runs in worker processes of the bpy module only.
OUTSIDE_BLENDER = {"core/annual/worker_path.py"}


def _is_sys_path(node):
    return (isinstance(node, ast.Attribute) and node.attr == "path"
            and getattr(node.value, "id", "") == "sys")


def _sys_path_edits(tree):
    """Line numbers where ``tree`` changes sys.path: assigned (whole or a slice), augmented, or
    changed in place by one of a list's methods. Reading it is no edit."""
    methods = {"insert", "append", "extend", "remove", "pop", "clear", "sort", "reverse"}
    lines = []
    for node in ast.walk(tree):
        targets = (node.targets if isinstance(node, ast.Assign) else [node.target]
                   if isinstance(node, (ast.AugAssign, ast.AnnAssign)) else [])
        for target in targets:
            if _is_sys_path(target) or (isinstance(target, ast.Subscript)
                                        and _is_sys_path(target.value)):
                lines.append(node.lineno)
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and node.func.attr in methods and _is_sys_path(node.func.value)):
            lines.append(node.lineno)
    return sorted(lines)


def test_addon_never_edits_sys_path():
    """Extension rule: no sys.path edits, no site.addsitedir in the add-on (wheels do that), but
    in the modules that never run inside Blender (``OUTSIDE_BLENDER``); reading it (to give a
    worker Blender the same path) is allowed. The checker itself is checked on a sample."""
    sample = ast.parse("import sys\nsys.path.insert(0, 'x')\nsys.path[:] = []\n"
                       "sys.path += ['y']\nprint(sys.path)\n")
    assert _sys_path_edits(sample) == [2, 3, 4]
    offenders = []
    for path in _sources():
        if path.relative_to(PACKAGE).as_posix() in OUTSIDE_BLENDER:
            continue
        tree = _tree(path)
        offenders += [f"{path.relative_to(PACKAGE)}:{line} sys.path" for line in
                      _sys_path_edits(tree)]
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and node.attr == "addsitedir":
                offenders.append(f"{path.relative_to(PACKAGE)}:{node.lineno} site.addsitedir")
    assert not offenders, offenders


def _docstring_nodes(tree):
    nodes = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                nodes.add(id(body[0].value))
    return nodes


def _hard_coded_path(text):
    if text.startswith("/dev/"):  # serial ports are device names, not files the add-on writes
        return False
    if text.startswith(("~/", "~\\")) or (len(text) > 2 and text[1] == ":" and text[2] in "\\/"):
        return True
    return text.startswith("/") and len(text) > 1 and text[1].isalnum() and " " not in text


def test_addon_has_no_hard_coded_user_paths():
    """User files go under bpy.utils.extension_path_user or a path the user chose: no literal
    absolute/home paths, no expanduser() or Path.home() in the add-on."""
    offenders = []
    for path in _sources():
        tree = _tree(path)
        docstrings = _docstring_nodes(tree)
        for node in ast.walk(tree):
            where = f"{path.relative_to(PACKAGE)}:{getattr(node, 'lineno', '?')}"
            if (
                isinstance(node, ast.Constant)
                and isinstance(node.value, str)
                and id(node) not in docstrings
                and _hard_coded_path(node.value)
            ):
                offenders.append(f"{where} {node.value!r}")
            if isinstance(node, ast.Attribute) and node.attr in {"expanduser", "home"}:
                offenders.append(f"{where} .{node.attr}")
    assert not offenders, offenders


def test_hard_coded_path_check_recognises_paths():
    """The path check of the rule above flags the literal paths it must and passes ordinary text."""
    assert all(
        map(_hard_coded_path, ["/tmp/sky.exr", "/home/me/x", "~/skies", "C:\\skies", "D:/x"])
    )
    assert not any(map(_hard_coded_path, ["/dev/ttyUSB0", "/", "a/b", "1/2", "lx / m2", "cd/m2"]))


def test_optional_dependencies_are_imported_lazily():
    """gphoto2, serial, colour and rawpy are imported inside functions, never at module level."""
    offenders = []
    for path in _sources():
        tree = _tree(path)
        for node in tree.body:
            stack = [node]
            while stack:  # module-level statements, including those under if/try at top level
                item = stack.pop()
                if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                    continue
                if isinstance(item, ast.Import):
                    names = {a.name.split(".")[0] for a in item.names}
                elif isinstance(item, ast.ImportFrom) and item.level == 0 and item.module:
                    names = {item.module.split(".")[0]}
                else:
                    names = set()
                    stack.extend(ast.iter_child_nodes(item))
                if names & OPTIONAL_MODULES:
                    offenders.append(f"{path.relative_to(PACKAGE)}:{item.lineno} {sorted(names)}")
    assert not offenders, offenders


def test_require_returns_the_module():
    """require() hands back the very module Python's import system gives."""
    assert require("json", "Reading settings") is sys.modules["json"]


def test_require_missing_module_says_what_and_how(monkeypatch):
    """A missing optional module is a SkylightError naming the feature, module and package."""
    monkeypatch.setitem(sys.modules, "serial", None)  # makes `import serial` raise ImportError
    with pytest.raises(
        SkylightError,
        match=r"Light meter readings needs the Python module 'serial'.*"
        r"unavailable on this platform/installation.*pip install pyserial",
    ):
        require("serial", "Light meter readings")


def test_require_gphoto2_on_windows_says_it_is_unavailable_there(monkeypatch):
    """On Windows (no gphoto2 wheels) the camera features say they are unavailable there."""
    monkeypatch.setitem(sys.modules, "gphoto2", None)
    monkeypatch.setattr(sys, "platform", "win32")
    with pytest.raises(
        SkylightError, match=r"Tethered capture.*'gphoto2'.*no build for win32.*Linux or macOS"
    ):
        require("gphoto2", "Tethered capture")
