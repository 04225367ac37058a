"""Build the skylight extension zips with Blender's own extension builder (``make extension``).

Steps: fetch the wheels that ``blender_manifest.toml`` lists (at the versions pinned in
requirements.txt) from PyPI into ``build/wheels/`` unless they are there already; stage
``skylight_addon/*``, the manifest and the wheels in ``build/extension/``; run the ``build
--split-platforms`` and ``validate`` commands of Blender's extension CLI (``bl_pkg`` inside the
bpy module) so that ``dist/`` holds one validated zip per platform.

Usage::

    python scripts/build_extension.py [--platform linux-x64] [--offline]

``--platform`` builds the zip of one platform only (fetching only its wheels); ``--offline``
never calls pip and fails when a wheel is missing from the cache.
"""

import argparse
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
MANIFEST = REPO_ROOT / "blender_manifest.toml"
REQUIREMENTS = REPO_ROOT / "requirements.txt"
ADDON_DIR = REPO_ROOT / "skylight_addon"
WHEEL_CACHE = REPO_ROOT / "build" / "wheels"
STAGE_DIR = REPO_ROOT / "build" / "extension"
DIST_DIR = REPO_ROOT / "dist"

#: Blender's Pythons whose binary wheels are bundled, by wheel Python tag: 3.11 for Blender 4.2 LTS
#: to 5.0, 3.13 for Blender 5.1 to 5.3. Pure wheels (``py3``) serve both.
PYTHON_TAGS = {"cp311": "3.11", "cp313": "3.13"}

#: pip platform tags accepted for each Blender platform (Blender 4.2 needs glibc 2.28, macOS 11.2).
PIP_PLATFORMS = {
    "linux-x64": ("manylinux_2_28_x86_64", "manylinux_2_17_x86_64", "manylinux2014_x86_64"),
    "macos-arm64": ("macosx_11_0_arm64", "macosx_12_0_arm64", "macosx_14_0_arm64"),
    "windows-x64": ("win_amd64",),
}


class BuildError(Exception):
    """A problem that stops the build; its message says what to do."""


def _canonical(name):
    """Package name normalised as PEP 503 does (``colour_science`` == ``colour-science``)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def read_pins(path=REQUIREMENTS):
    """The ``name==version`` pins of a requirements file, by canonical name."""
    pins = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        match = re.fullmatch(r"([A-Za-z0-9][A-Za-z0-9._-]*)\s*==\s*([^\s;]+)", line)
        if match:
            pins[_canonical(match.group(1))] = match.group(2)
    return pins


def read_manifest(path=MANIFEST):
    """The manifest as a dict (parsed with tomllib)."""
    try:
        with open(path, "rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError as err:
        raise BuildError(f"{path} not found: run this from a skylight checkout") from err
    except tomllib.TOMLDecodeError as err:
        raise BuildError(f"{path} is not valid TOML: {err}") from err


def wheel_fields(filename):
    """(canonical name, version, Python tag, platform tag) of a wheel file name (PEP 427)."""
    parts = filename[: -len(".whl")].split("-")
    if not filename.endswith(".whl") or len(parts) not in (5, 6):
        raise BuildError(
            f"blender_manifest.toml lists {filename!r}, which is not a wheel file name"
        )
    return _canonical(parts[0]), parts[1], parts[-3], parts[-1]


def python_version_of(python_tag, filename):
    """The Python (``"3.13"``) a binary wheel's tag is for; None for a pure wheel (``py3``) and
    for a stable-ABI wheel (``cp36-abi3``), which serves every Python from its tag's on."""
    if python_tag.startswith("py") or filename[: -len(".whl")].split("-")[-2] == "abi3":
        return None
    if python_tag not in PYTHON_TAGS:
        raise BuildError(
            f"blender_manifest.toml bundles {filename}, built for {python_tag}; Blender's Pythons "
            f"are {', '.join(PYTHON_TAGS)}: list that package's wheels for them instead"
        )
    return PYTHON_TAGS[python_tag]


def blender_platforms_of(platform_tag):
    """The Blender platforms a wheel's platform tag serves (all of them for ``any``)."""
    if platform_tag == "any":
        return set(PIP_PLATFORMS)
    found = set()
    for tag in platform_tag.split("."):
        if tag.startswith(("manylinux", "linux")) and tag.endswith("x86_64"):
            found.add("linux-x64")
        elif tag.startswith("macosx") and tag.endswith(("arm64", "universal2")):
            found.add("macos-arm64")
        elif tag == "win_amd64":
            found.add("windows-x64")
    return found


def manifest_wheels(manifest, pins, platforms):
    """File names of the manifest's wheels needed for ``platforms``, checked against the pins."""
    wheels = []
    for entry in manifest.get("wheels", []):
        filename = entry.rsplit("/", 1)[-1]
        name, version, python_tag, platform_tag = wheel_fields(filename)
        python_version_of(python_tag, filename)
        if name not in pins:
            raise BuildError(
                f"blender_manifest.toml bundles {filename} but requirements.txt has no pin for "
                f"{name}: pin it there ({name}=={version})"
            )
        if pins[name] != version:
            raise BuildError(
                f"blender_manifest.toml bundles {name} {version} but requirements.txt pins "
                f"{name}=={pins[name]}: make the manifest's wheels and the pin agree"
            )
        if blender_platforms_of(platform_tag) & set(platforms):
            wheels.append(filename)
    return wheels


def _pip_download(name, version, platform, python_version, dest):
    """Download the wheel of ``name==version`` for a Blender platform and Python into ``dest``."""
    command = [
        sys.executable,
        "-m",
        "pip",
        "download",
        "--quiet",
        "--disable-pip-version-check",
        "--no-deps",
        "--only-binary=:all:",
        "--python-version",
        python_version or min(PYTHON_TAGS.values()),
        "--implementation",
        "cp",
        "--dest",
        str(dest),
        f"{name}=={version}",
    ]
    for tag in PIP_PLATFORMS[platform]:
        command += ["--platform", tag]
    result = subprocess.run(command, check=False, capture_output=True, text=True)
    if result.returncode != 0:
        errors = [line for line in result.stderr.splitlines() if line.startswith("ERROR")]
        raise BuildError(
            f"could not download the {platform} wheel of {name}=={version} from PyPI "
            f"({'; '.join(errors) or result.stderr.strip()[-300:]}): check the network, or put the "
            f"wheel in {WHEEL_CACHE}"
        )


def fetch_wheels(wheels, offline=False):
    """Make sure each wheel file name in ``wheels`` is in the cache; download what is missing."""
    WHEEL_CACHE.mkdir(parents=True, exist_ok=True)
    missing = [w for w in wheels if not (WHEEL_CACHE / w).is_file()]
    if missing and offline:
        raise BuildError(
            f"--offline, but these wheels are not in {WHEEL_CACHE}: {', '.join(missing)}"
        )
    for filename in missing:
        name, version, python_tag, platform_tag = wheel_fields(filename)
        platform = min(blender_platforms_of(platform_tag))
        python_version = python_version_of(python_tag, filename)
        print(f"downloading {name} {version} for {platform}, {python_tag}", flush=True)
        before = {p.name for p in WHEEL_CACHE.iterdir()}
        _pip_download(name, version, platform, python_version, WHEEL_CACHE)
        if not (WHEEL_CACHE / filename).is_file():
            got = sorted({p.name for p in WHEEL_CACHE.iterdir()} - before)
            raise BuildError(
                f"PyPI's {platform} wheel of {name}=={version} is "
                f"{', '.join(got) or 'something else'}, "
                f"not {filename} as blender_manifest.toml lists: update the manifest's wheels"
            )


def find_blender_ext():
    """Path of Blender's extension CLI (``bl_pkg/cli/blender_ext.py``) inside the bpy module."""
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        raise BuildError(
            "the bpy module is not installed in this Python: "
            "run `make extension` (it sets up .venv)"
        )
    for location in spec.submodule_search_locations:
        found = sorted(Path(location).glob("*/scripts/addons_core/bl_pkg/cli/blender_ext.py"))
        if found:
            return found[-1]
    raise BuildError(
        "Blender's extension builder (addons_core/bl_pkg) was not found in the bpy module"
    )


def _valid_tags_file(blender_ext):
    """Blender's own list of valid tags (the one ``blender --command extension`` checks against)."""
    path = blender_ext.parents[3] / "modules" / "_bpy_internal" / "extensions" / "tags.py"
    return path if path.is_file() else None


def _replace_toml_array(text, key, values):
    pattern = re.compile(rf"^{key}\s*=\s*\[.*?\]", re.MULTILINE | re.DOTALL)
    if not pattern.search(text):
        raise BuildError(f"blender_manifest.toml has no `{key} = [...]` array")
    body = "".join(f'\n  "{v}",' for v in values)
    return pattern.sub(lambda _: f"{key} = [{body}\n]", text, count=1)


def stage(platforms, wheels, stage_dir=STAGE_DIR):
    """Copy the add-on, the manifest (cut to ``platforms``) and the wheels into ``stage_dir``."""
    if stage_dir.exists():
        shutil.rmtree(stage_dir)
    shutil.copytree(ADDON_DIR, stage_dir, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    text = MANIFEST.read_text(encoding="utf-8")
    text = _replace_toml_array(text, "platforms", platforms)
    text = _replace_toml_array(text, "wheels", [f"./wheels/{w}" for w in wheels])
    (stage_dir / "blender_manifest.toml").write_text(text, encoding="utf-8")
    (stage_dir / "wheels").mkdir()
    for filename in wheels:
        target = stage_dir / "wheels" / filename
        try:
            os.link(WHEEL_CACHE / filename, target)
        except OSError:
            shutil.copy2(WHEEL_CACHE / filename, target)


def run_blender_ext(blender_ext, *args):
    """Run one command of Blender's extension CLI; raise BuildError with its output on failure."""
    command = [sys.executable, str(blender_ext), *args]
    result = subprocess.run(command, check=False, capture_output=True, text=True)
    if result.returncode != 0:
        output = (result.stdout + result.stderr).strip()
        raise BuildError(f"Blender's extension `{args[0]}` failed:\n{output}")
    return result.stdout


def build(platforms=None, offline=False, stage_dir=STAGE_DIR, dist_dir=DIST_DIR):
    """Build and validate the zips of ``platforms`` (all of the manifest's by default).

    Parameters
    ----------
    platforms : sequence of str, optional
        Blender platforms (``"linux-x64"``, ...) to build; all of the manifest's by default.
    offline : bool
        Use the wheels in ``build/wheels/`` only; a missing one is a BuildError.
    stage_dir, dist_dir : pathlib.Path
        Where the package is staged (emptied first) and where the zips are written.

    Returns
    -------
    list of pathlib.Path
        The validated zips in ``dist_dir``, one per platform.
    """
    manifest = read_manifest()
    known = manifest.get("platforms", [])
    platforms = list(platforms or known)
    unknown = [p for p in platforms if p not in known]
    if unknown:
        raise BuildError(
            f"platform {', '.join(unknown)} is not one of the manifest's: {', '.join(known)}"
        )
    wheels = manifest_wheels(manifest, read_pins(), platforms)
    fetch_wheels(wheels, offline=offline)
    blender_ext = find_blender_ext()
    tags = _valid_tags_file(blender_ext)
    tag_args = [f"--valid-tags={tags}"] if tags else []
    stage(platforms, wheels, stage_dir)
    dist_dir.mkdir(parents=True, exist_ok=True)
    zips = [
        dist_dir / f"{manifest['id']}-{manifest['version']}-{p.replace('-', '_')}.zip"
        for p in platforms
    ]
    for path in zips:
        path.unlink(missing_ok=True)
    run_blender_ext(
        blender_ext,
        "build",
        "--split-platforms",
        "--source-dir",
        str(stage_dir),
        "--output-dir",
        str(dist_dir),
        *tag_args,
    )
    for path in zips:
        if not path.is_file():
            made = sorted(p.name for p in dist_dir.glob("*.zip"))
            raise BuildError(f"Blender's builder did not write {path.name} (dist/ has {made})")
        run_blender_ext(blender_ext, "validate", *tag_args, str(path))
    return zips


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--platform",
        action="append",
        choices=sorted(PIP_PLATFORMS),
        help="build only this platform's zip (repeatable; default: all)",
    )
    parser.add_argument(
        "--offline",
        action="store_true",
        help="use the cached wheels in build/wheels only, never download",
    )
    parser.add_argument("--json", action="store_true", help="print the zips as one JSON line")
    args = parser.parse_args(argv)
    try:
        zips = build(args.platform, offline=args.offline)
    except BuildError as err:
        print(f"build_extension: {err}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps({"zips": [str(p) for p in zips]}))
    else:
        for path in zips:
            print(f"{path.relative_to(REPO_ROOT)}  {path.stat().st_size / 1e6:.1f} MB (validated)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
