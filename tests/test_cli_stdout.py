"""Every command's stdout is its one JSON line (cli.output): what Blender's C code writes to
file descriptor 1 and what the bpy module prints to ``sys.stdout`` (its operators' reports, as
"Info: Baking map saved ...") are silenced, checked in a fresh process against the bytes it
wrote on each descriptor. ``skylight render`` end to end (Blender's "Read blend" and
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
    print("Info: Baking map saved to internal image")   # as the bpy module reports
    print("a note", file=sys.stderr)
    emit({"result": 1})
print("after the command")
"""


def test_blenders_notes_are_silenced_and_the_result_goes_to_stdout():
    """A write to fd 1 or a print inside a command reaches neither stream, a note to stderr
    reaches stderr; the emitted result is the one line on stdout, and stdout is stdout again
    after the command."""
    run = subprocess.run([sys.executable, "-c", _PROGRAM], cwd=ROOT, capture_output=True,
                         text=True, check=True)
    assert run.stdout.splitlines() == ['{"result": 1}', "after the command"]
    assert "Read blend" not in run.stdout + run.stderr and "Info:" not in run.stdout + run.stderr
    assert run.stderr.splitlines() == ["a note"]

