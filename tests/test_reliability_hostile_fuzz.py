"""Reliability: annual's cluster address and the numeric options fuzzed (hypothesis).

The scheduler address: text of every kind (and structured addresses with schemes, hosts and
ports in and out of range) through ``core.annual.cluster.parse_scheduler``: a refusal is one
SkylightError line; an accepted address has scheme tcp or tls, a host and a port in 1..65535 as
the standard library's ``urllib.parse.urlsplit`` reads them from the address Dask is given.
The numeric options: values of every kind (floats with NaN, infinities and huge exponents,
comma lists, text) for the lens geometry and the directions of ``illuminance`` and ``glare``,
and for annual's --samples, --seed, --workers and --connect-timeout, each through the command
line's ``main`` on a 64 x 64 fisheye sky: the outcome is exit 0 with finite JSON on stdout, or
exit 2 with one line on stderr; never a traceback, a RuntimeWarning or another status. The
search is derandomized (the same examples every run); the quick profile is bounded by
``TIME_BOUND_S``, the long one (``make test-long``) takes ten times the examples.
"""

import contextlib
import io
import json
import subprocess
import sys
import time
import urllib.parse
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from skylight_addon.cli import main
from skylight_addon.core.annual import cluster
from skylight_addon.core.errors import SkylightError

ROOT = Path(__file__).resolve().parent.parent
#: The longest one quick fuzz may take [s].
TIME_BOUND_S = 90.0

QUICK = settings(derandomize=True, max_examples=80, deadline=None, database=None,
                 suppress_health_check=[HealthCheck.too_slow,
                                        HealthCheck.function_scoped_fixture])
LONG = settings(QUICK, max_examples=800)

_HOSTS = st.one_of(st.sampled_from(["127.0.0.1", "localhost", "scheduler.example", "10.0.0.5",
                                    "[::1]", "[fe80::1]", "", "a..b", "-x", "300.1.1.1",
                                    "host name", "ünïcode", "[::1", "::", "1.2.3.4.5"]),
                   st.text(alphabet="abc.-:[]09_/@%", max_size=20))
_PORTS = st.one_of(st.integers(-5, 70000).map(str), st.sampled_from(["", "8786", "0", "65535",
                                                                     "65536", "1e3", " 1", "٣"]))
_SCHEMES = st.sampled_from(["tcp://", "tls://", "TCP://", "inproc://", "gopher://", "ucx://",
                            "", "tcp:/", "ws://"])
ADDRESSES = st.one_of(st.text(max_size=40),
                      st.builds(lambda s, h, p: f"{s}{h}:{p}", _SCHEMES, _HOSTS, _PORTS),
                      st.builds(lambda s, h: f"{s}{h}", _SCHEMES, _HOSTS))


def _check_address(text):
    try:
        scheme, host, port = cluster.parse_scheduler(text)
    except SkylightError as err:
        assert "\n" not in str(err) and str(err).startswith("--scheduler ")
        return
    address = cluster.address_text(scheme, host, port)
    split = urllib.parse.urlsplit(address)
    assert scheme in ("tcp", "tls") and split.scheme == scheme
    assert split.port == port and 1 <= port <= 65535
    assert split.hostname == host.lower() and host
    assert cluster.parse_scheduler(address) == (scheme, host, port)


@QUICK
@given(ADDRESSES)
@example("::::")
@example("gopher://127.0.0.1:8786")
@example("")
@example("inproc://nothing")
@example("tcp://[::1]:8786")
def test_fuzz_scheduler_addresses(text):
    """Any text as --scheduler: one line, or an address urllib reads the same."""
    _check_address(text)


@pytest.mark.long
@LONG
@given(ADDRESSES)
def test_fuzz_scheduler_addresses_long(text):
    """The long profile of :func:`test_fuzz_scheduler_addresses`."""
    _check_address(text)


@pytest.fixture(scope="module")
def sky_picture(tmp_path_factory):
    """A 64 x 64 fisheye CIE overcast sky with its VIEW= header (``skylight sky``)."""
    folder = tmp_path_factory.mktemp("fuzz")
    subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"), "sky", "--sky",
                    "cie:1", "--lz", "4000", "--format", "fisheye", "--width", "64", "--out",
                    "sky.hdr"], cwd=folder, check=True, capture_output=True)
    return folder / "sky.hdr"


_NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                     st.integers(-10**15, 10**15).map(str),
                     st.sampled_from(["inf", "-inf", "nan", "1e308", "-1e308", "1e-320", "0",
                                      "-0", "1e400", "0x10", "1_000", "", " ", "up", "west",
                                      "north", "down", "250", "-90"]))
VALUES = st.one_of(_NUMBERS, st.lists(_NUMBERS, min_size=1, max_size=4).map(",".join),
                   st.text(max_size=12))
OPTIONS = {"illuminance": ["--direction", "--centre", "--radius", "--poly", "--view",
                           "--fov", "--north"],
           "glare": ["--view-direction", "--view-up", "--task", "--centre", "--poly",
                     "--merge-angle", "--threshold"]}


def _run_main(argv):
    """``main(argv)`` in this process: (status, stdout, stderr, RuntimeWarnings)."""
    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        warnings.simplefilter("always")
        try:
            status = main(argv)
        except SystemExit as stop:  # argparse's own refusals
            status = stop.code
    leaked = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    return status, out.getvalue(), err.getvalue(), leaked


def _no_constant(name):
    raise AssertionError(f"{name} in the JSON output")


def _check_outcome(argv):
    status, out, err, leaked = _run_main(argv)
    assert not leaked, [str(w.message) for w in leaked]
    assert "Traceback" not in err
    if status == 0:
        for line in out.strip().splitlines():
            json.loads(line, parse_constant=_no_constant)
        return status
    errors = [line for line in err.strip().splitlines() if "error:" in line]
    assert status == 2 and len(errors) == 1 and len(err.strip().splitlines()) == 1, err
    assert out == ""
    return status


def _fuzz_options(sky_picture, data, started):
    command = data.draw(st.sampled_from(sorted(OPTIONS)))
    option = data.draw(st.sampled_from(OPTIONS[command]))
    value = data.draw(VALUES)
    argv = [command, str(sky_picture), f"{option}={value}"]
    _check_outcome(argv)


_STARTED = {}


@QUICK
@given(data=st.data())
def test_fuzz_numeric_options(sky_picture, data):
    """Any value for the geometry and direction options of illuminance and glare (written
    ``--option=VALUE``, so that argparse reads every value as one): exit 0 with finite JSON
    or exit 2 with one line, no RuntimeWarning; the whole profile within TIME_BOUND_S."""
    started = _STARTED.setdefault("numeric", time.monotonic())
    _fuzz_options(sky_picture, data, started)
    assert time.monotonic() - started < TIME_BOUND_S


@pytest.mark.long
@LONG
@given(data=st.data())
def test_fuzz_numeric_options_long(sky_picture, data):
    """The long profile of :func:`test_fuzz_numeric_options`."""
    _fuzz_options(sky_picture, data, _STARTED.setdefault("numeric_long", time.monotonic()))


@QUICK
@given(option=st.sampled_from(["--samples", "--seed", "--workers", "--connect-timeout"]),
       value=VALUES)
@example(option="--samples", value="1099511627776")
@example(option="--seed", value="1099511627776")
@example(option="--workers", value="1000")
def test_fuzz_annual_numbers(tmp_path, option, value):
    """Any value for annual's numbers, checked before Blender loads: each outcome is one line
    (the scene given does not exist, so a valid set of numbers ends at that line), exit 2."""
    argv = ["annual", "--blend", str(tmp_path / "none.blend"), "--epw", "none.epw", "--out",
            str(tmp_path / "out"), f"{option}={value}"]
    assert _check_outcome(argv) == 2
    assert not (tmp_path / "out").exists()


def test_the_fuzz_values_reach_both_outcomes(sky_picture):
    """The fuzzed options are not all refused: a plain value of each works (exit 0), and a
    non-finite one is one line (exit 2)."""
    plain = {"--direction": "up", "--centre": "32,32", "--radius": "32", "--view": "up",
             "--fov": "180", "--north": "10", "--poly": "0.6366", "--view-direction": "0,0,1",
             "--view-up": "0,1,0", "--task": "32,32,30", "--merge-angle": "5",
             "--threshold": "2000"}
    for command, options in OPTIONS.items():
        for option in options:
            assert _check_outcome([command, str(sky_picture), f"{option}={plain[option]}"]) \
                == 0, (command, option)
            assert _check_outcome([command, str(sky_picture), f"{option}=nan"]) == 2
