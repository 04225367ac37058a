"""Reading Radiance scene files into surfaces with their materials.

A primitive is ``modifier type identifier``, then ``N`` string arguments, ``N`` integer arguments
and ``N`` real arguments (``modifier alias identifier reference`` has none). Modifiers (materials,
patterns, textures) are looked up by name at the point of use, the latest definition before it
winning, as ``oconv`` does; ``void`` is no modifier.

``!xform`` lines are evaluated here, on the files they name (``core.radiance.xform``), with the
names, modifiers and transforms xform would give. No other command is ever run: such a line is
skipped with a note that names it, since running a program named in a file would let the file
run anything. Relative paths are taken from the folder of the first scene file, as ``oconv``
run in the model's folder takes them, and no file outside that folder is read unless it was
named by the caller.

Hostile files are bounded by ``ReadLimits``: file size, number of primitives, arguments per
primitive, ``!xform`` nesting depth and copies; every problem is one ``SkylightError`` naming the
file and line.
"""

import shlex
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SkylightError
from .tokens import decode, tokenize
from .xform import parse_xform

#: Surface types skylight turns into geometry (``core.radiance.geometry``).
SURFACE_TYPES = {"polygon", "ring", "cone", "cup", "cylinder", "tube", "sphere", "bubble"}
#: Surface types that are read and refused with a reason (``_refused_surface``).
REFUSED_SURFACES = {"instance", "mesh"}
#: Distant light sources: a sky description, which skylight replaces with its own sky.
SOURCE_TYPES = {"source"}
#: Real arguments each surface type takes.
_REAL_COUNT = {"ring": 8, "cone": 8, "cup": 8, "cylinder": 7, "tube": 7, "sphere": 4,
               "bubble": 4, "source": 4}


@dataclass(frozen=True)
class ReadLimits:
    """Bounds on what a scene may ask for (memory and time stay bounded on any input)."""

    max_file_bytes: int = 256 * 2 ** 20
    max_total_bytes: int = 1024 * 2 ** 20
    max_primitives: int = 2_000_000
    max_arguments: int = 300_000
    max_depth: int = 8
    max_copies: int = 10_000


@dataclass
class Modifier:
    """A material, pattern or texture primitive as read (not transformed)."""

    type: str
    name: str
    modifier: str
    strings: tuple
    reals: tuple
    where: str


@dataclass
class Surface:
    """A surface in scene coordinates: ``type``, ``name``, its material (a ``Modifier``), the
    patterns and textures between the two (names, outermost first), its geometric arguments
    after the transform (``reals``, as Radiance orders them) and where it was read."""

    type: str
    name: str
    material: Modifier
    patterns: tuple
    reals: np.ndarray
    where: str


@dataclass
class Scene:
    """What ``read_scene`` read: surfaces, notes (one line each: what was skipped and why, sky
    sources and commands among them), the files read and the number of primitives."""

    surfaces: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    files: list = field(default_factory=list)
    primitives: int = 0


class _Reader:
    """One reading of a scene: the modifiers defined so far, the bytes read, the Scene."""

    def __init__(self, named, limits):
        self.limits = limits
        self.root = named[0].parent
        self.named = set(named)
        self.scene = Scene()
        self.modifiers = {}
        self.total_bytes = 0
        self._line = 0  # the line the primitive being read begins on

    # --- files ---------------------------------------------------------------------------

    def _check_allowed(self, path, where):
        if path in self.named:
            return
        try:
            path.relative_to(self.root)
        except ValueError:
            raise SkylightError(f"{where}: {path} is outside the scene's folder {self.root}; "
                                "copy it there or name it on the command line") from None

    def read_file(self, path, where, stack=(), transform=None):
        path = Path(path)
        if not path.is_file():
            raise SkylightError(f"{where}: scene file {path} not found; check the name")
        path = path.resolve()
        self._check_allowed(path, where)
        if path in stack:
            raise SkylightError(f"{where}: {path.name} includes itself through !xform; remove "
                                "the loop")
        if len(stack) > self.limits.max_depth:
            raise SkylightError(f"{where}: !xform nests deeper than {self.limits.max_depth} "
                                "files; flatten the scene")
        size = path.stat().st_size
        if size > self.limits.max_file_bytes:
            raise SkylightError(f"{path}: {size / 2 ** 20:.0f} MiB is larger than the "
                                f"{self.limits.max_file_bytes // 2 ** 20} MiB a scene file may "
                                "be; split it")
        self.total_bytes += size
        if self.total_bytes > self.limits.max_total_bytes:
            raise SkylightError(f"{where}: with {path.name} the scene's files pass "
                                f"{self.limits.max_total_bytes // 2 ** 20} MiB in all; import "
                                "it in parts")
        if path not in self.scene.files:
            self.scene.files.append(path)
        text = decode(path.read_bytes(), path)
        self._read_text(text, path, (*stack, path), transform or _Transform())

    # --- primitives ----------------------------------------------------------------------

    def _read_text(self, text, path, stack, transform):
        name = path.name
        words, lines, commands = tokenize(text, name)
        commands.append((len(words), None))
        i = 0
        for position, command in commands:
            while i < position:  # the primitives before the command may not run into it
                i = self._primitive(words, lines, i, position, name, transform)
            if command is not None:
                self._command(command, name, stack, transform)

    def _take(self, words, lines, i, count, end, name, what):
        """Words i .. i + count - 1, which must come before index ``end``."""
        if i + count > end:
            at = lines[end - 1] if end > 0 else self._line  # where the words run out
            raise SkylightError(f"{name}:{at}: the primitive begun on line {self._line} ends "
                                f"before its {what}; complete it")
        return words[i:i + count]

    def _count(self, words, lines, i, end, name, what):
        text = self._take(words, lines, i, 1, end, name, f"number of {what}")[0]
        count = int(text) if text.isdigit() else -1
        if not 0 <= count <= self.limits.max_arguments:
            raise SkylightError(f"{name}:{lines[i]}: {text[:40]!r} is no count of {what} "
                                f"(a whole number from 0 to {self.limits.max_arguments:,}); "
                                "fix the primitive")
        return count

    def _reals(self, texts, lines, i, name, ident):
        try:
            values = np.array(texts, dtype=np.float64)
        except ValueError:
            values = np.array([_number(t) for t in texts])
        bad = np.flatnonzero(~np.isfinite(values))
        if len(bad):
            k = int(bad[0])
            raise SkylightError(f"{name}:{lines[i + k]}: {texts[k][:40]!r} is no finite number "
                                f"(a real argument of {ident}); fix it")
        return values

    def _primitive(self, words, lines, i, end, name, transform):
        """Read the primitive at word ``i`` (ending before ``end``); the index after it."""
        self._line = line = lines[i]
        self.scene.primitives += 1
        if self.scene.primitives > self.limits.max_primitives:
            raise SkylightError(f"{name}:{line}: the scene has more than "
                                f"{self.limits.max_primitives:,} primitives; import it in parts")
        where = f"{name}:{line}"
        modifier, kind, ident = self._take(words, lines, i, 3, end, name, "type and identifier")
        i += 3
        if kind == "alias":
            reference = self._take(words, lines, i, 1, end, name, "reference")[0]
            self._alias(modifier, ident, reference, where)
            return i + 1
        count = self._count(words, lines, i, end, name, "string arguments")
        strings = tuple(self._take(words, lines, i + 1, count, end, name, "string arguments"))
        i += 1 + count
        count = self._count(words, lines, i, end, name, "integer arguments")
        self._take(words, lines, i + 1, count, end, name, "integer arguments")
        i += 1 + count
        count = self._count(words, lines, i, end, name, "real arguments")
        texts = self._take(words, lines, i + 1, count, end, name, "real arguments")
        reals = self._reals(texts, lines, i + 1, name, ident)
        i += 1 + count
        if kind in SURFACE_TYPES or kind in REFUSED_SURFACES or kind in SOURCE_TYPES:
            self._surface(kind, transform.name(ident), transform.modifier or modifier,
                          strings, reals, where, transform)
        else:
            self.modifiers[ident] = Modifier(kind, ident, modifier, strings,
                                             tuple(reals.tolist()), where)
        return i

    def _alias(self, modifier, ident, reference, where):
        original = self.modifiers.get(reference)
        if original is None:
            raise SkylightError(f"{where}: alias {ident} refers to {reference}, which is not "
                                "defined before it; define it first")
        copy = Modifier(original.type, ident,
                        original.modifier if modifier == "void" else modifier,
                        original.strings, original.reals, where)
        self.modifiers[ident] = copy

    def _resolve(self, modifier, ident, where):
        """The material of a surface and the pattern names between them."""
        material = self.modifiers.get(modifier)
        if material is None:
            raise SkylightError(f"{where}: {ident} uses the modifier {modifier}, which is not "
                                "defined before it; define it first (or read its file first)")
        patterns, seen = [], {material.name}
        below = material.modifier
        while below != "void":
            pattern = self.modifiers.get(below)
            if pattern is None:
                raise SkylightError(f"{material.where}: {material.name} is modified by {below}, "
                                    "which is not defined before it; define it first")
            if pattern.name in seen:
                raise SkylightError(f"{pattern.where}: the modifiers of {material.name} form a "
                                    "loop; break it")
            seen.add(pattern.name)
            patterns.append(pattern.type + " " + pattern.name)
            below = pattern.modifier
        return material, tuple(patterns)

    def _surface(self, kind, ident, modifier, strings, reals, where, transform):
        if kind in REFUSED_SURFACES:
            what = "an octree" if kind == "instance" else "a compiled Radiance mesh (.rtm)"
            raise SkylightError(f"{where}: {kind} {ident} refers to {what}, a binary file "
                                "skylight does not read; import the .rad or .obj it was made "
                                "from instead")
        if modifier == "void":
            self.scene.notes.append(f"{where}: {kind} {ident} has no material (void) and is "
                                    "left out")
            return
        material, patterns = self._resolve(modifier, ident, where)
        expected = _REAL_COUNT.get(kind)
        if kind == "polygon":
            if len(reals) < 9 or len(reals) % 3:
                raise SkylightError(f"{where}: polygon {ident} has {len(reals)} real arguments; "
                                    "a polygon needs 3 per vertex and at least 3 vertices")
        elif len(reals) != expected:
            raise SkylightError(f"{where}: {kind} {ident} has {len(reals)} real arguments; "
                                f"a {kind} takes {expected}")
        if kind in SOURCE_TYPES:
            self.scene.notes.append(f"{where}: source {ident} ({material.type} {material.name})"
                                    " is a sky or sun description and is left out: skylight "
                                    "lights the scene with its own sky")
            return
        self.scene.surfaces.append(Surface(kind, ident, material, patterns,
                                           transform.apply(kind, np.asarray(reals)), where))

    # --- commands ------------------------------------------------------------------------

    def _command(self, command, name, stack, transform):
        where = f"{name}:{command.line}"
        try:
            words = shlex.split(command.text)
        except ValueError:
            words = command.text.split()
        program = Path(words[0]).name if words else ""
        if program != "xform":
            shown = command.text if len(command.text) <= 60 else command.text[:57] + "..."
            self.scene.notes.append(f"{where}: the command '!{shown}' is not run: skylight runs "
                                    "no program named in a scene file (only !xform is read); "
                                    "run it yourself and import its output")
            return
        call = parse_xform(words[1:], where, self.limits.max_copies)
        for prefix, matrix in call.copies:
            inner = transform.then(matrix, prefix, call.modifier)
            for file in call.files:
                path = Path(file)
                if not path.is_absolute():
                    path = self.root / path
                self.read_file(path, where, stack, inner)


def _number(text):
    """``text`` as a float, NaN when it is none."""
    try:
        return float(text)
    except ValueError:
        return float("nan")


class _Transform:
    """A nesting of xform calls: the matrix to scene coordinates, name prefix and -m modifier."""

    def __init__(self, matrix=None, prefix=None, modifier=None):
        self.matrix = np.identity(4) if matrix is None else matrix
        self.prefix = prefix
        self.modifier = modifier
        self.identity = bool(np.array_equal(self.matrix, np.identity(4)))
        determinant = float(np.linalg.det(self.matrix[:3, :3]))
        self.mirrors = determinant < 0
        self.scale = abs(determinant) ** (1.0 / 3.0)

    def then(self, inner_matrix, prefix, modifier):
        """The transform of a file read through an xform with ``inner_matrix`` from this one."""
        joined = prefix if self.prefix is None else (
            self.prefix if prefix is None else f"{self.prefix}.{prefix}")
        return _Transform(self.matrix @ inner_matrix, joined, self.modifier or modifier)

    def name(self, ident):
        return ident if self.prefix is None else f"{self.prefix}.{ident}"

    def apply(self, kind, reals):
        """A surface's real arguments in scene coordinates (points moved, directions turned,
        radii scaled, a mirrored polygon's vertices reversed so its front stays in front)."""
        if self.identity:
            return reals
        m = self.matrix
        linear, shift, scale = m[:3, :3], m[:3, 3], self.scale
        out = reals.astype(np.float64).copy()
        if kind == "polygon":
            points = out.reshape(-1, 3) @ linear.T + shift
            if self.mirrors:
                points = points[::-1]
            return points.reshape(-1)
        if kind in ("sphere", "bubble", "source"):
            if kind == "source":
                direction = linear @ out[:3]
                out[:3] = direction / np.linalg.norm(direction)
                return out
            out[:3] = linear @ out[:3] + shift
            out[3] *= scale
            return out
        if kind == "ring":
            out[:3] = linear @ out[:3] + shift
            out[3:6] = linear @ out[3:6]  # as xform turns it (scaled, not normalised)
            out[6:8] *= scale
            return out
        out[:3] = linear @ out[:3] + shift          # cone, cup, cylinder, tube
        out[3:6] = linear @ out[3:6] + shift
        out[6:] *= scale
        return out


def read_scene(paths, limits=ReadLimits()):
    """Read Radiance scene files, in order, into a ``Scene``.

    Parameters
    ----------
    paths : sequence of str or Path
        The scene files (``.rad``), as ``oconv`` would be given them. The first one's folder is
        the scene's folder: relative ``!xform`` paths are taken from it and nothing outside it
        is read unless named here.
    limits : ReadLimits

    Returns
    -------
    Scene

    Raises
    ------
    SkylightError
        A missing file, a syntax error, an undefined modifier, a refused primitive, a limit
        passed: one line naming the file and line.
    """
    named = [Path(p).resolve() for p in paths]
    if not named:
        raise SkylightError("no scene file given; name a .rad file")
    for path in named:
        if not path.is_file():
            raise SkylightError(f"scene file {path} not found; check the path")
    reader = _Reader(named, limits)
    for path in named:
        reader.read_file(path, str(path))
    return reader.scene
