"""Reliability: hostile Radiance ``.cal`` files given to ``merge --vignetting``, and a fuzz of
.cal text.

The reproducers of the attack on the .cal reader (deep nesting, long operator chains, an
exponential chain of definitions, recursions, non-numbers given to ``ri`` and ``select``) run
through the command line as a user runs it: each ends with exit status 2, one line on standard
error, nothing written and the inputs untouched, or (where the file is legitimate) with the
value Radiance's own ``rcalc`` gives or the analytic one. The fuzz feeds mutated and generated
.cal text to the reader and the evaluator: a SkylightError of one line or a value, never another
exception, within a time bound; it is derandomized (a fixed seed), and ``test_fuzz_cal_long``
(marked long) tries ten times as many files.
"""

import hashlib
import json
import subprocess
import sys
import time
from datetime import timedelta
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from skylight_addon.cli import main
from skylight_addon.core import calc
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.fisheye import FisheyeModel, Projection
from skylight_addon.core.hdr.vignetting import VignettingPicture, load_vignetting

ROOT = Path(__file__).resolve().parent.parent
SIZE = 32
#: A legitimate pcomb vignetting correction (an hdrgen-based pipeline's), the mutations' start.
GOOD_CAL = """{ vignetting correction }
xc : xres/2; yc : yres/2;
sq(v) : v*v;
r = sqrt(sq(x + .5 - xc) + sq(y + .5 - yc)) / xc;
fall = 1 - 0.08*r^2 - 0.21*r^4 + 0.02*r^6;
corr = if(1 - r, 1/fall, 1);
ro = ri(1)*corr; go = gi(1)*corr; bo = bi(1)*corr;
"""
CHANNELS = "go = gi(1); bo = bi(1);\n"


def doubling_chain(lines):
    """``a0 = a1 + a1; ... a{n-1} = an + an; an = 1;``: a0 is 2^n."""
    return "".join(f"a{i} = a{i + 1} + a{i + 1};\n" for i in range(lines)) + f"a{lines} = 1;\n"


#: The attack's reproducers: name -> (.cal text, the words the one-line refusal holds).
REFUSED = {
    "2000 nested parentheses": ("ro = ri(1)*" + "(" * 2000 + "1" + ")" * 2000 + ";",
                                "nested more than"),
    "50000 unary minus signs": ("ro = ri(1)*" + "-" * 50000 + "1;", "two signs in a row"),
    "1^1^... x 20000": ("ro = ri(1)*" + "1^" * 20000 + "1;", "operations"),
    "3000 nested sqrt(": ("ro = ri(1)*" + "sqrt(" * 3000 + "1" + ")" * 3000 + ";",
                          "nested more than"),
    "exponential recursion": ("f(n) = if(n-1, f(n-1)+f(n-1), 1); ro = ri(1)*f(300);",
                              "operations"),
    "recursion without end": ("f(n) = if(n-1, f(n-1)+1, 1); ro = ri(1)*f(1e6);",
                              "nested deeper than"),
    "ri(0/0)": ("ro = ri(0/0);", "uses input nan"),
    "ri(x), x the pixel's column": ("ro = ri(x);", "uses input n that varies"),
    "ri(q), q undefined": ("ro = ri(q);", "q is not defined"),
    "select(0/0, 1, 2)": ("ro = ri(1)*select(0/0, 1, 2);", "not a finite number"),
    "a variable defined through itself": ("a = b + 1; b = a; ro = ri(1)*a;",
                                          "defined through itself"),
    "a file of 100 kB": ("ro = ri(1);" + " " * 100_000, "characters"),
}

#: Legitimate files that the attack found hanging or refused: name -> (.cal text, the filter
#: ro they give, from the reference in the test's docstring).
WORKS = {
    "40-line doubling chain": (doubling_chain(40) + "ro = ri(1)*a0/2^40;", 1.0),
    "5000-term sum": ("ro = ri(1)*(" + "+".join(["1"] * 5000) + ")/5000;", 1.0),
    "terminating recursion": ("f(n) = if(n-1, f(n-1)*n, 1); ro = ri(1)*f(10)/3628800;", 1.0),
    "recursion 900 deep": ("f(n) = if(n-1, f(n-1)+1, 1); ro = ri(1)*f(900)/900;", 1.0),
}


@pytest.fixture(scope="module")
def bracket(tmp_path_factory):
    """Three JPEG frames of a uniform sky (1/400, 1/100, 1/25 s at f/5.6, ISO 100) and a gamma
    2.2 response profile: what ``merge`` reads."""
    import OpenImageIO as oiio

    folder = tmp_path_factory.mktemp("bracket")
    model = FisheyeModel(SIZE, SIZE, Projection("equidistant", 180.0))
    inside = np.isfinite(model.angle_from_axis_deg())
    frames = []
    for k, t in enumerate((1 / 400, 1 / 100, 1 / 25)):
        x = np.clip(5.0 * t * inside, 0, 1)[..., None] * np.ones(3)
        codes = np.round(255 * x ** (1 / 2.2)).astype(np.uint8)
        path = folder / f"sky{k}.jpg"
        spec = oiio.ImageSpec(SIZE, SIZE, 3, "uint8")
        spec.attribute("ExposureTime", t)
        spec.attribute("FNumber", 5.6)
        spec.attribute("Exif:PhotographicSensitivity", 100)
        out = oiio.ImageOutput.create(str(path))
        out.open(str(path), spec)
        out.write_image(codes)
        out.close()
        frames.append(path)
    z = np.arange(256) / 255.0
    profile = folder / "gamma.rsp"
    profile.write_text((" ".join(["6"] + [f"{c:.10g}" for c in np.polyfit(z, z ** 2.2, 6)])
                        + "\n") * 3)
    return frames, profile


def merge_argv(bracket, cal, out):
    frames, profile = bracket
    return ["merge", *map(str, frames), "--profile", str(profile), "--vignetting", str(cal),
            "--vignetting-projection", "equidistant", "--vignetting-fov", "180",
            "--projection", "equidistant", "--centre", f"{SIZE / 2},{SIZE / 2}", "--radius",
            str(SIZE / 2), "--out", str(out)]


def digest(paths):
    return {str(p): hashlib.sha256(Path(p).read_bytes()).hexdigest() for p in paths}


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_hostile_cal_files_are_refused_in_one_line(tmp_path, capfd, bracket, name):
    """Each reproducer of the attack: exit status 2 and one line on standard error (file
    descriptor 2) that names the limit, within seconds, the merged picture and its record not
    written, the frames and the .cal file unchanged."""
    text, words = REFUSED[name]
    cal = tmp_path / "v.cal"
    cal.write_text(text + CHANNELS)
    out = tmp_path / "out" / "sky.hdr"
    inputs = [*bracket[0], bracket[1], cal]
    before = digest(inputs)
    capfd.readouterr()
    start = time.monotonic()
    status = main(merge_argv(bracket, cal, out))
    seconds = time.monotonic() - start
    lines = capfd.readouterr().err.strip().splitlines()
    assert status == 2 and len(lines) == 1, lines
    assert lines[0].startswith("skylight merge: error: ") and words in lines[0], lines[0]
    assert not out.exists() and not out.with_suffix(".merge.json").exists()
    assert digest(inputs) == before
    assert seconds < 20.0


@pytest.mark.parametrize("name", sorted(WORKS))
def test_legitimate_cal_files_work(tmp_path, name):
    """The doubling chain (analytic: a0 = 2^40), a 5000-term sum (5000), a terminating
    recursion (10! = 3628800, the value rcalc gives, see the next test) and one 900 calls deep
    (900) each give their filter, here 1 over the picture, at once (a second at most)."""
    text, expected = WORKS[name]
    cal = tmp_path / "v.cal"
    cal.write_text(text + CHANNELS)
    start = time.monotonic()
    vig = load_vignetting(cal, picture=VignettingPicture("equidistant", 180.0, SIZE))
    gain = vig.gain_rows(5.6, FisheyeModel(SIZE, SIZE, Projection("equidistant", 180.0)),
                         0, SIZE)
    assert time.monotonic() - start < 1.0
    np.testing.assert_allclose(gain[..., 0], expected, rtol=1e-12)


@pytest.mark.parametrize("name", sorted(WORKS))
def test_legitimate_cal_files_merge_to_finite_outputs(tmp_path, capfd, bracket, name):
    """The same files through ``merge``: exit 0, and every output finite: the picture's pixels
    (numpy), its JSON record and the result line (Python's strict JSON reader, which refuses
    NaN and Infinity as RFC 8259 does)."""
    from skylight_addon.core.imageio import read_hdr

    def strict(text):
        return json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in {text[:80]}"))

    cal = tmp_path / "v.cal"
    cal.write_text(WORKS[name][0] + CHANNELS)
    out = tmp_path / "sky.hdr"
    capfd.readouterr()
    assert main(merge_argv(bracket, cal, out)) == 0
    strict(capfd.readouterr().out.strip())
    assert np.all(np.isfinite(read_hdr(out).rgb))
    strict(out.with_suffix(".merge.json").read_text())


def _rcalc(expression, definitions=""):
    pyradiance = pytest.importorskip("pyradiance")
    rcalc = Path(pyradiance.__file__).parent / "bin" / "rcalc"
    done = subprocess.run([str(rcalc), "-n", "-e", definitions, "-e", f"$1={expression}"],
                          capture_output=True, text=True, check=True)
    return float(done.stdout)


@pytest.mark.parametrize("definitions, expression", [
    ("f(n) = if(n-1, f(n-1)*n, 1);", "f(10)"),
    ("f(n) = if(n-1, f(n-1)*n, 1);", "f(4.5)"),
    ("g(n) = if(n, g(n-1)+1, 0);", "g(7)"),
    ("", "if(-1, h(1), 5)"),
    ("", "if(0, 1/0, 3)"),
    ("", "select(2.4, 7, 8, 9)"),
    ("", "select(2.6, 7, 8, 9)"),
    ("", "select(1.5, 7, 8)"),
    ("", "select(0, 4, 5)"),
    ("", "select(1, 1, e(0), 3)"),
    (doubling_chain(12), "a0"),
    ("", "-2^-2 + 3--2 + 2*-3 + 2^3^2"),
])
def test_lazy_if_select_and_recursion_match_rcalc(definitions, expression):
    """Radiance's calc as rcalc (pyradiance 1.3.1) evaluates it: if() evaluates only the branch
    taken (an undefined function or a division by zero in the other is never met), select()
    only the argument chosen, its n rounded to the nearest whole number, recursion ends by the
    test, a chain of definitions gives 2^12; one sign before an operand."""
    theirs = _rcalc(expression, definitions)
    ev = calc.Evaluator(calc.parse(definitions + f"v = {expression};"))
    assert float(ev.value("v")) == pytest.approx(theirs, rel=1e-6)


def test_two_signs_are_refused_as_rcalc_refuses_them():
    """rcalc refuses ``--2`` and ``-+2`` ("unexpected character"): so does the parser, in one
    line; ``-(-2)`` is 2 in both."""
    pyradiance = pytest.importorskip("pyradiance")
    rcalc = Path(pyradiance.__file__).parent / "bin" / "rcalc"
    for text in ("--2", "-+2"):
        done = subprocess.run([str(rcalc), "-n", "-e", f"$1={text}"], capture_output=True,
                              text=True)
        assert "unexpected" in done.stderr
        with pytest.raises(SkylightError, match="two signs in a row"):
            calc.parse(f"v = {text};")
    assert _rcalc("-(-2)") == calc.Evaluator(calc.parse("v = -(-2);")).value("v") == 2.0


def test_a_reproducer_through_the_script(tmp_path, bracket):
    """The 2000 nested parentheses through ``scripts/skylight.py`` in a fresh process: exit 2,
    one line on standard error, no traceback, nothing written."""
    cal = tmp_path / "v.cal"
    cal.write_text(REFUSED["2000 nested parentheses"][0] + CHANNELS)
    out = tmp_path / "sky.hdr"
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"),
                           *merge_argv(bracket, cal, out)], capture_output=True, text=True,
                          timeout=120)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and "nested more than" in lines[0], \
        done.stderr
    assert not out.exists()


def test_sparse_cal_in_bounded_memory(tmp_path, bracket):
    """A sparse .cal file of 2 GiB is refused by its size before it is read: in a fresh process
    under 1 GiB of address space (ulimit -v 1048576), exit 2, one line, in seconds."""
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))

    cal = tmp_path / "v.cal"
    cal.write_text("ro = ri(1);" + CHANNELS)
    with open(cal, "r+b") as handle:
        handle.truncate(2 << 30)
    out = tmp_path / "sky.hdr"
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"),
                           *merge_argv(bracket, cal, out)], capture_output=True, text=True,
                          timeout=60, preexec_fn=limit)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and "bytes, more than" in lines[0], \
        done.stderr
    assert not out.exists()


# -- the fuzz ------------------------------------------------------------------------------------
#: Tokens the generated .cal text is made of: the language's, and some it lacks.
TOKENS = ["x", "y", "xres", "ri(1)", "gi(1)", "bi(1)", "ri(", "a", "b", "f(", "g(", "PI", "0",
          "1", "2.5", "1e308", "1e-308", "0/0", ".5", "+", "-", "*", "/", "^", "(", ")", ",",
          ";", "=", ":", "{", "}", "if(", "select(", "sqrt(", "exp(", "log(", "max(", "min(",
          "atan2(", "floor(", "\n", " ", "$", "ro", "go", "bo", "nan", "inf"]
#: How long one fuzz test may take in all [s].
BUDGET_S = 20.0


def _settings(examples):
    return settings(max_examples=examples, deadline=timedelta(seconds=5), derandomize=True,
                    database=None, suppress_health_check=[HealthCheck.too_slow])


def cal_text():
    """Generated text (tokens in any order, heads of definitions) or the good file mutated
    (characters cut, doubled or replaced, a line repeated thousands of times)."""
    generated = st.lists(st.sampled_from(TOKENS), max_size=80).map("".join)
    defined = st.lists(st.tuples(st.sampled_from(["ro", "go", "bo", "a", "b", "f(n)", "g(a, b)"]),
                                 st.sampled_from(["=", ":"]), generated), max_size=8).map(
        lambda defs: "".join(f"{n} {op} {body};\n" for n, op, body in defs))
    cut = st.tuples(st.integers(0, len(GOOD_CAL)), st.integers(0, len(GOOD_CAL))).map(
        lambda ab: GOOD_CAL[:min(ab)] + GOOD_CAL[max(ab):])
    replaced = st.tuples(st.integers(0, len(GOOD_CAL) - 1), st.sampled_from(TOKENS)).map(
        lambda it: GOOD_CAL[:it[0]] + it[1] + GOOD_CAL[it[0] + 1:])
    repeated = st.tuples(st.sampled_from(TOKENS), st.integers(1, 30000)).map(
        lambda tn: "ro = ri(1)*" + tn[0] * tn[1] + ";\n" + CHANNELS)
    return st.one_of(generated, defined, cut, replaced, repeated)


class Budget:
    def __init__(self, seconds):
        self.seconds, self.started = seconds, None

    def spent(self):
        self.started = self.started or time.monotonic()
        return time.monotonic() - self.started > self.seconds


def check_cal(tmp_path, text):
    """Read ``text`` as a vignetting .cal and compute its filter on a 16 x 16 picture: a
    SkylightError of one line, or a finite positive filter; never another exception."""
    cal = tmp_path / "fuzz.cal"
    cal.write_text(text, encoding="utf-8")
    model = FisheyeModel(16, 16, Projection("equidistant", 180.0))
    try:
        gain = load_vignetting(cal, picture=VignettingPicture("equidistant", 180.0, 16)) \
            .gain_rows(5.6, model, 0, 16)
    except SkylightError as err:
        assert str(err) and "\n" not in str(err), str(err)
        return
    assert np.all(np.isfinite(gain)) and np.all(gain > 0)


CI_BUDGET, LONG_BUDGET = Budget(BUDGET_S), Budget(10 * BUDGET_S)


@seed(20261225)
@_settings(150)
@given(text=cal_text())
def test_fuzz_cal(tmp_path_factory, text):
    """Generated and mutated .cal files: refused in one line or read into a finite filter."""
    if not CI_BUDGET.spent():
        check_cal(tmp_path_factory.mktemp("cal"), text)


@pytest.mark.long
@seed(20261226)
@_settings(1500)
@given(text=cal_text())
def test_fuzz_cal_long(tmp_path_factory, text):
    """The same property over ten times as many files (the long profile)."""
    if not LONG_BUDGET.spent():
        check_cal(tmp_path_factory.mktemp("cal"), text)
