"""Reliability: hostile weather files (EPW, WEA) and Perez specs given to ``skylight sky``, and
no NaN or infinity in any output.

The reproducers of the attack (EPW years of 1e300, 0, 99999 and -5; WEA time zones of 1e6 and
360 and a diffuse irradiance of 1e300; ``perez:`` values of NaN, 1e300 and 1e30; a 2 GiB sparse
EPW and a 60 MB one out of order) run as a user runs them: exit status 2, one line on standard
error, nothing written, the input untouched; the large files in a fresh process under a 1 GiB
address-space limit (``ulimit -v 1048576``) and in seconds. A derandomized fuzz mutates the
Chicago TMY3 file (fields, lines, the header), a WEA that Radiance's own ``epw2wea`` wrote from
it, and Perez specs; every run is refused in one line or writes a sky, and every output of every
run (the EXR's pixels and header, the JSON result line) is scanned for non-finite values with
Python's strict JSON reader (RFC 8259 has no NaN) and numpy. ``test_fuzz_weather_long``
(marked long) tries ten times as many.
"""

import hashlib
import json
import resource
import shutil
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
from skylight_addon.core.errors import SkylightError
from skylight_addon.core.finite import check_csv_text, json_text
from skylight_addon.core.imageio import read_exr, write_exr
from skylight_addon.core.provenance import result_line

ROOT = Path(__file__).resolve().parent.parent
TMY3 = ROOT.parent / "shared" / "data" / "weather" / "USA_IL_Chicago-OHare.725300_TMY3.epw"
#: The hour of the year the skies are asked for: June 16, 15:00-16:00 (a daylight hour).
HOUR = 4000
PEREZ_TIME = ["--site", "41.98,-87.92", "--time", "2026-06-16T15:30-06:00"]

pytestmark = pytest.mark.skipif(not TMY3.is_file(), reason=f"{TMY3} not found (shared data)")


def _epw2wea():
    pyradiance = pytest.importorskip("pyradiance")
    return Path(pyradiance.__file__).parent / "bin" / "epw2wea"


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The Chicago TMY3 EPW cut to June 15-17 (72 records, the fuzz's start), the whole one,
    and the WEA Radiance's epw2wea writes from the cut file."""
    folder = tmp_path_factory.mktemp("weather")
    lines = TMY3.read_text().splitlines(keepends=True)
    kept = [ln for ln in lines[8:] if ln.split(",")[1] == "6" and ln.split(",")[2] in
            ("15", "16", "17")]
    short = folder / "june.epw"
    short.write_text("".join(lines[:8] + kept))
    wea = folder / "june.wea"
    subprocess.run([str(_epw2wea()), str(short), str(wea)], check=True, capture_output=True)
    return {"epw": short, "wea": wea, "full": TMY3}


def digest(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def strict_json(text):
    """``json.loads`` that refuses NaN and Infinity (not JSON, RFC 8259)."""
    def refuse(name):
        raise AssertionError(f"{name} in {text[:200]}")
    return json.loads(text, parse_constant=refuse)


def check_finite_outputs(stdout, out):
    """Every output of a run holds finite numbers only: the result line (strict JSON), the
    EXR's pixels and every JSON value of its header."""
    lines = [ln for ln in stdout.strip().splitlines() if ln]
    assert len(lines) == 1, stdout
    record = strict_json(lines[0])
    assert isinstance(record, dict)
    channels, meta = read_exr(out)
    for name, plane in channels.items():
        assert np.all(np.isfinite(plane)), f"{out} channel {name} is not finite"
    for key, value in meta.items():
        if isinstance(value, str) and value[:1] in "[{":
            strict_json(value)
        assert "nan" not in str(value).lower().split(), (key, value)


def run_sky(capfd, argv, source, out):
    """Run ``sky`` in-process: (exit status, stdout, stderr lines); ``source`` must be
    untouched and, on an error, ``out`` not written."""
    before = digest(source) if source else None
    capfd.readouterr()
    status = main([str(a) for a in argv])
    captured = capfd.readouterr()
    if source:
        assert digest(source) == before, f"{source} was changed"
    err = captured.err.strip().splitlines()
    if status == 0:
        check_finite_outputs(captured.out, out)
    else:
        assert status == 2, err
        assert len(err) == 1 and err[0].startswith("skylight sky: error: "), err
        assert "Traceback" not in captured.err
        assert not Path(out).exists(), f"{out} written by a refused run"
    return status, captured.out, err


def sky_argv(spec, out, hour=HOUR):
    return ["sky", "--sky", spec, "--width", "16", "--out", out] + (
        ["--hour", str(hour)] if spec.startswith(("epw:", "wea:")) else PEREZ_TIME)


def with_years(path, target, year):
    """``path``'s records with their year field set to ``year`` (the attack's sed)."""
    lines = Path(path).read_text().splitlines(keepends=True)
    target.write_text("".join(lines[:8] + [f"{year}," + ln.split(",", 1)[1]
                                           for ln in lines[8:]]))
    return target


def with_wea_line(path, target, number, text):
    lines = Path(path).read_text().splitlines(keepends=True)
    lines[number - 1] = text + "\n"
    target.write_text("".join(lines))
    return target


# -- the attack's reproducers --------------------------------------------------------------------
@pytest.mark.parametrize("year, words", [("1e300", "year 1e300"), ("0", "year 0"),
                                         ("99999", "year 99999"), ("-5", "year -5")])
def test_epw_years_out_of_range(tmp_path, capfd, files, year, words):
    """EPW year fields of 1e300, 0, 99999 and -5 (OverflowError and ValueError before): one
    line naming the file, the line and the range 1..9999 (Python's datetime's years)."""
    epw = with_years(files["epw"], tmp_path / "y.epw", year)
    status, _, err = run_sky(capfd, sky_argv(f"epw:{epw}", tmp_path / "a.exr"), epw,
                             tmp_path / "a.exr")
    assert status == 2 and words in err[0] and "line 9" in err[0] and "9,999" in err[0]


@pytest.mark.parametrize("field, value, words", [
    (7, "80", "dew point temperature 80.0: give a number from -70 to 70 deg C"),
    (15, "5000", "diffuse horizontal radiation 5000.0: give a number from 0 to 2000 W/m2"),
    (14, "nan", "direct normal radiation 'nan' is not a number"),
    (13, "-inf", "global horizontal radiation '-inf' is not a number"),
])
def test_epw_fields_out_of_range(tmp_path, capfd, files, field, value, words):
    """An EPW record's dew point of 80 deg C (the data dictionary's range ends at 70) or
    diffuse radiation of 5000 Wh/m2 (below the missing code 9999, above every measured value),
    and non-finite radiation: one line naming the file, the line and the range."""
    lines = files["epw"].read_text().splitlines(keepends=True)
    fields = lines[8 + 39].split(",")  # June 16, hour 16 (15:00-16:00)
    fields[field] = value
    lines[8 + 39] = ",".join(fields)
    epw = tmp_path / "f.epw"
    epw.write_text("".join(lines))
    status, _, err = run_sky(capfd, sky_argv(f"epw:{epw}", tmp_path / "a.exr"), epw,
                             tmp_path / "a.exr")
    assert status == 2 and f"line 48: {words}" in err[0], err


@pytest.mark.parametrize("line, text, words", [
    (4, "time_zone 1e6", "time_zone"), (4, "time_zone 360", "time_zone"),
    (4, "time_zone nan", "time_zone"), (6, "weather_data_file_units inf", "units"),
])
def test_wea_headers_out_of_range(tmp_path, capfd, files, line, text, words):
    """WEA time zones of 1e6 and 360 degrees (ValueError from the time zone before), NaN, and
    units of inf: one line naming the field."""
    wea = with_wea_line(files["wea"], tmp_path / "h.wea", line, text)
    status, _, err = run_sky(capfd, sky_argv(f"wea:{wea}", tmp_path / "a.exr"), wea,
                             tmp_path / "a.exr")
    assert status == 2 and words in err[0]


def test_wea_irradiance_of_1e300(tmp_path, capfd, files):
    """A WEA record whose diffuse irradiance is 1e300 W/m2 (an all-infinite texture, exit 0,
    before): one line naming the line and the range up to 2000 W/m2."""
    lines = files["wea"].read_text().splitlines()
    fields = lines[6 + 40].split()  # June 16, 16:30 (the 41st record)
    wea = with_wea_line(files["wea"], tmp_path / "d.wea", 7 + 40,
                        " ".join(fields[:4] + ["1e300"]))
    status, _, err = run_sky(capfd, sky_argv(f"wea:{wea}", tmp_path / "a.exr", HOUR + 1), wea,
                             tmp_path / "a.exr")
    assert status == 2 and "line 47" in err[0] and "2000 W/m2" in err[0], err


@pytest.mark.parametrize("options, words", [
    ("dni=600,dhi=120,dew=nan", "dew nan"), ("dni=600,dhi=120,dew=1e300", "dew 1e300"),
    ("en=0,dv=1e300", "dv 1e300"), ("dni=600,dhi=1e30", "dhi 1e30"),
    ("dni=inf,dhi=120", "dni inf"), ("dni=600,dhi=-1", "dhi -1"),
    ("dni=600,dhi=120,ground=nan", "ground nan"), ("en=1e7,dv=20000", "en 1e7"),
])
def test_perez_specs_out_of_range(tmp_path, capfd, options, words):
    """NaN and infinite Perez values (NaN and Infinity written with exit 0 before) and values
    beyond the daylight limits (``dv`` as ``--dv``, 1e6 lx; irradiances 2000 W/m2): one line
    naming the option and its range."""
    status, _, err = run_sky(capfd, sky_argv(f"perez:{options}", tmp_path / "a.exr"), None,
                             tmp_path / "a.exr")
    assert status == 2 and words in err[0], err


@pytest.mark.parametrize("kind", ["epw", "wea"])
@pytest.mark.parametrize("option", ["ground=nan", "ground=2", "ground=-inf", "ground=1e300"])
def test_weather_spec_options_out_of_range(tmp_path, capfd, files, kind, option):
    """A weather sky's ground reflectance outside 0..1 or not finite: one line naming it."""
    spec = f"{kind}:{files[kind]},{option}"
    status, _, err = run_sky(capfd, sky_argv(spec, tmp_path / "a.exr"), files[kind],
                             tmp_path / "a.exr")
    assert status == 2 and f"{kind}: ground= " in err[0] and "from 0 to 1" in err[0], err


def test_legitimate_weather_and_perez_skies(tmp_path, capfd, files):
    """The unmutated EPW, WEA and a Perez spec give a sky whose outputs are finite; the EPW's and
    the WEA's hour have the same record interval, month to minute (epw2wea, the peer, writes
    the middle of each EPW hour; the cut EPW's records are all of 1979, the WEA has no year)."""
    records = []
    for spec in (f"epw:{files['epw']}", f"wea:{files['wea']}",
                 "perez:dni=600,dhi=120,dew=10"):
        out = tmp_path / f"{spec[:3]}.exr"
        status, stdout, err = run_sky(capfd, sky_argv(spec, out), None, out)
        assert status == 0, err
        records.append(strict_json(stdout))
    epw, wea = (r["weather"]["interval_start"] for r in records[:2])
    assert epw[4:] == wea[4:] == "-06-16T15:00:00-06:00"


def _limited(seconds):
    """A preexec_fn: 1 GiB of address space (ulimit -v 1048576) and ``seconds`` of CPU."""
    def apply():
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))
        resource.setrlimit(resource.RLIMIT_CPU, (seconds, seconds))
    return apply


def run_script(argv, seconds=60):
    start = time.monotonic()
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), *map(str, argv)],
                          capture_output=True, text=True, timeout=seconds,
                          preexec_fn=_limited(seconds))
    return done, time.monotonic() - start


@pytest.mark.parametrize("size, words", [(2 << 30, "bytes, more than"),
                                         (120 << 20, "longer than")])
def test_sparse_epw_in_bounded_memory(tmp_path, files, size, words):
    """A sparse EPW of 2 GiB (4.2 GB resident before its error) is refused by its size, and one
    of 120 MiB (under the size limit, its tail a single line of NUL bytes) by its first long
    line: in a fresh process under 1 GiB of address space, exit 2, one line, in seconds."""
    epw = tmp_path / "sparse.epw"
    shutil.copyfile(files["full"], epw)
    with open(epw, "r+b") as handle:
        handle.truncate(size)
    out = tmp_path / "s.exr"
    done, seconds = run_script(sky_argv(f"epw:{epw}", out))
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and words in lines[0], done.stderr
    assert not out.exists() and seconds < 30


def test_large_epw_out_of_order_fails_fast(tmp_path):
    """A 65 MB EPW (the year's records forty times over) is refused at its first record out of
    order, line 8769, in seconds (past 120 s before), under 1 GiB of address space."""
    lines = TMY3.read_text().splitlines(keepends=True)
    epw = tmp_path / "big.epw"
    with open(epw, "w") as handle:
        handle.writelines(lines[:8])
        for _ in range(40):
            handle.writelines(lines[8:])
    assert epw.stat().st_size > 60e6
    out = tmp_path / "b.exr"
    done, seconds = run_script(sky_argv(f"epw:{epw}", out))
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and "line 8769" in lines[0], done.stderr
    assert not out.exists() and seconds < 20


# -- the writers' guard --------------------------------------------------------------------------
def test_writers_refuse_non_finite_values(tmp_path):
    """JSON (Python's strict reader refuses NaN and Infinity, RFC 8259), EXR and CSV writers
    refuse a NaN or an infinity in one line and write nothing; a figure unknown by design is
    null in a result line and an empty cell in a table."""
    from skylight_addon.core.atomic import write_json, write_text
    from skylight_addon.core.outputs.sensor_table import write_illuminance_csv

    with pytest.raises(SkylightError, match=r"the output: the document.a\[1\] would be nan"):
        json_text({"a": [1.0, float("nan")]})
    assert strict_json(result_line({"a": float("inf"), "b": [np.float32(2)]})) == \
        {"a": None, "b": [2.0]}
    with pytest.raises(SkylightError, match="not a number JSON can hold"):
        write_json(tmp_path / "x.json", {"v": float("-inf")})
    with pytest.raises(SkylightError, match="channel G: 1 value"):
        write_exr(tmp_path / "x.exr", {"R": np.ones((2, 2)), "G": np.array([[1, np.inf],
                                                                            [0, 0]])})
    with pytest.raises(SkylightError, match="line 3: a cell would be nan"):
        write_text(tmp_path / "x.csv", "# nan in a comment is text\na,b\n1,nan\n")
    assert not any(tmp_path.iterdir())
    check_csv_text("a,b\n1,2\n", "ok.csv")
    path = write_illuminance_csv(tmp_path / "i.csv", [[0, 0, 0]], [[0, 0, 1]], [5.0])
    assert path.read_text().splitlines()[1].endswith(",5,")


# -- the fuzz ------------------------------------------------------------------------------------
#: Values a mutated field may hold: numbers in and out of every range, non-numbers and text.
VALUES = st.one_of(
    st.sampled_from(["nan", "NaN", "inf", "-inf", "Infinity", "1e300", "-1e300", "1e30", "0",
                     "-5", "99999", "9999", "999900", "99.9", "-70.1", "24", "25", "60", "13",
                     "32", "29", "0.5", "", " ", "abc", "1,2", "\t", "2028", "1e6", "360",
                     "-210", "0x10", "١٢"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10 ** 30, 10 ** 30).map(str))
#: Budget of each fuzz test [s] (the CI bound).
BUDGET_S = 25.0


class Budget:
    def __init__(self, seconds):
        self.seconds, self.started = seconds, None

    def spent(self):
        self.started = self.started or time.monotonic()
        return time.monotonic() - self.started > self.seconds


def _settings(examples):
    return settings(max_examples=examples, deadline=timedelta(seconds=30), derandomize=True,
                    database=None, suppress_health_check=[HealthCheck.too_slow,
                                                          HealthCheck.function_scoped_fixture])


def epw_mutation():
    """(kind, parameters) of one change to an EPW's lines (header lines 1-8 included)."""
    return st.one_of(
        st.tuples(st.just("field"), st.integers(0, 79), st.integers(0, 36), VALUES),
        st.tuples(st.just("swap"), st.integers(8, 79), st.integers(8, 79)),
        st.tuples(st.just("repeat"), st.integers(8, 79), st.integers(1, 3)),
        st.tuples(st.just("drop"), st.integers(0, 79)),
        st.tuples(st.just("cut"), st.floats(0.0, 1.0)))


def wea_mutation():
    return st.one_of(
        st.tuples(st.just("field"), st.integers(0, 77), st.integers(0, 6), VALUES),
        st.tuples(st.just("swap"), st.integers(6, 77), st.integers(6, 77)),
        st.tuples(st.just("repeat"), st.integers(6, 77), st.integers(1, 3)),
        st.tuples(st.just("drop"), st.integers(0, 77)),
        st.tuples(st.just("cut"), st.floats(0.0, 1.0)))


def mutated(text, change, separator):
    """``text`` with ``change`` applied (None where it changes nothing)."""
    lines = text.splitlines(keepends=True)
    kind, *args = change
    if kind == "cut":
        return text[:int(args[0] * len(text))]
    if args[0] >= len(lines):
        return None
    if kind == "field":
        number, index, value = args
        fields = lines[number].rstrip("\n").split(separator)
        if index >= len(fields):
            fields.append(value)
        else:
            fields[index] = value
        lines[number] = separator.join(fields) + "\n"
    elif kind == "swap":
        if args[1] >= len(lines) or args[0] == args[1]:
            return None
        lines[args[0]], lines[args[1]] = lines[args[1]], lines[args[0]]
    elif kind == "repeat":
        lines[args[0]:args[0] + 1] = [lines[args[0]]] * (args[1] + 1)
    else:
        del lines[args[0]]
    return "".join(lines)


def fuzz_file(capfd, files, budget, kind, change, hour):
    if budget.spent():
        return
    text = mutated(files[kind].read_text(), change, "," if kind == "epw" else " ")
    if text is None:
        return
    folder = Path(files[kind]).parent / f"fuzz-{time.monotonic_ns()}"
    folder.mkdir()
    try:
        path = folder / f"m.{kind}"
        path.write_text(text)
        run_sky(capfd, sky_argv(f"{kind}:{path}", folder / "o.exr", hour), path,
                folder / "o.exr")
    finally:
        shutil.rmtree(folder)


def perez_spec():
    keys = st.sampled_from(["dni", "dhi", "en", "dv", "dew", "ground", "DNI", "x", ""])
    pair = st.tuples(keys, VALUES).map(lambda kv: f"{kv[0]}={kv[1]}")
    base = st.sampled_from(["dni=600,dhi=120", "en=60000,dv=15000", "", "dni=0,dhi=50"])
    return st.tuples(base, st.lists(pair, max_size=3)).map(
        lambda bp: ",".join(filter(None, [bp[0], *bp[1]])))


def fuzz_perez(capfd, tmp_path_factory, budget, spec):
    if budget.spent():
        return
    folder = tmp_path_factory.mktemp("perez")
    run_sky(capfd, sky_argv(f"perez:{spec}", folder / "o.exr"), None, folder / "o.exr")


HOURS = st.one_of(st.integers(3961, 4032), st.sampled_from([1, 3984, 4010, 8760, 9000]))
EPW_BUDGET, WEA_BUDGET, PEREZ_BUDGET = (Budget(BUDGET_S) for _ in range(3))


@seed(20261225)
@_settings(100)
@given(change=epw_mutation(), hour=HOURS)
def test_fuzz_epw(capfd, files, change, hour):
    """Mutated EPW files: refused in one line or a sky with finite outputs; the file untouched."""
    fuzz_file(capfd, files, EPW_BUDGET, "epw", change, hour)


@seed(20261225)
@_settings(100)
@given(change=wea_mutation(), hour=HOURS)
def test_fuzz_wea(capfd, files, change, hour):
    """Mutated WEA files (epw2wea's): refused in one line or a sky with finite outputs."""
    fuzz_file(capfd, files, WEA_BUDGET, "wea", change, hour)


@seed(20261225)
@_settings(150)
@given(spec=perez_spec())
def test_fuzz_perez(capfd, tmp_path_factory, spec):
    """Perez specs of any keys and values: refused in one line or a sky with finite outputs."""
    fuzz_perez(capfd, tmp_path_factory, PEREZ_BUDGET, spec)


LONG_BUDGET = Budget(10 * BUDGET_S)


@pytest.mark.long
@seed(20261226)
@_settings(1400)
@given(data=st.data())
def test_fuzz_weather_long(capfd, files, tmp_path_factory, data):
    """The three fuzzes over ten times as many inputs (the long profile)."""
    which = data.draw(st.sampled_from(["epw", "wea", "perez"]), label="which")
    if which == "perez":
        fuzz_perez(capfd, tmp_path_factory, LONG_BUDGET, data.draw(perez_spec()))
    else:
        fuzz_file(capfd, files, LONG_BUDGET, which,
                  data.draw(epw_mutation() if which == "epw" else wea_mutation()),
                  data.draw(HOURS))
