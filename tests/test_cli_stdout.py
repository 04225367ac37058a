"""Every command's stdout is its one JSON line (cli.output): what Blender's C code writes to
file descriptor 1 is silenced and a stray print goes to stderr, checked in a fresh process
against the bytes it wrote on each descriptor. ``skylight render`` end to end (Blender's "Read blend" and
bake notes on fd 1) is checked in tests/test_render_cli.py."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_PROGRAM = """
import os, sys
from skylight_addon.cli.output import command_output, emit
with command_output():
    os.write(1, b"Read blend: /somewhere/file.blend\\n")   # as Blender's C code prints
    print("a stray note")
    emit({"result": 1})
print("after the command")
"""


def test_c_level_output_and_prints_go_to_stderr_and_the_result_to_stdout():
    """A write to fd 1 inside a command reaches neither stream, a print reaches stderr; the
    emitted result is the one line on stdout, and stdout is stdout again after the command."""
    run = subprocess.run([sys.executable, "-c", _PROGRAM], cwd=ROOT, capture_output=True,
                         text=True, check=True)
    assert run.stdout.splitlines() == ['{"result": 1}', "after the command"]
    assert "Read blend" not in run.stdout + run.stderr and "a stray note" in run.stderr

