"""A Konica Minolta LS-100 / LS-110 luminance meter on a pseudo-terminal.

By hand::

    python -m tests.simulators.ls100 --luminance 125.35 [--space-after-comma] [--foot-lambert]

prints the port to give ``skylight meter read --model ls100 --port PORT`` and serves until Ctrl-C.
Replies follow the LS-100/LS-110 Communication Manual as summarised in ../shared/protocols.md.
"""

import argparse
import time

from .pty_device import PtyDevice


class LS100Simulator(PtyDevice):
    """LS-100 on a pty.

    Attributes
    ----------
    luminance : float or callable
        Luminance [cd/m2] or ``luminance(t_s)``.
    error : str or None
        An ``ERxx`` code returned to every MES (``ER10`` over range, ``ER30`` battery...).
    ignore_first_mds : int
        MDS commands answered ER00 before one is accepted (psychopy repeats MDS).
    space_after_comma : bool
        Reply ``OK00, CfPM...`` (the manual's example) instead of ``OK00,CfPM...``.
    foot_lambert : bool
        Report in fL (unit character ``f``).
    """

    terminator = b"\r\n"

    def __init__(self, luminance=100.0, space_after_comma=False, foot_lambert=False):
        super().__init__()
        self.luminance = luminance
        self.error = None
        self.ignore_first_mds = 0
        self.space_after_comma = space_after_comma
        self.foot_lambert = foot_lambert
        self.mode = None
        self._t0 = time.monotonic()

    def corrupt_reply(self, data):
        return b"O#0" + data[3:]

    def reply(self, request):
        text = request.decode("ascii", errors="replace").strip()
        if text.startswith("MDS,"):
            if self.ignore_first_mds > 0:
                self.ignore_first_mds -= 1
                return b"ER00\r\n"
            if not text[4:].isdigit() or int(text[4:]) > 9:
                return b"ER01\r\n"
            self.mode = int(text[4:])
            return b"OK00\r\n"
        if text == "MES":
            if self.mode is None:
                return b"ER00\r\n"
            if self.error:
                return f"{self.error}\r\n".encode()
            value = self.luminance
            value = float(value(time.monotonic() - self._t0) if callable(value) else value)
            unit = "c"
            if self.foot_lambert:
                value, unit = value / 3.4262590996, "f"
            digits = f"{value:6.2f}" if value < 1000 else f"{value:6.0f}"
            sep = ", " if self.space_after_comma else ","
            return f"OK00{sep}C{unit}PM{digits[-6:]:>6}\r\n".encode()
        return b"ER00\r\n"


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m tests.simulators.ls100",
                                     description="Simulated Konica Minolta LS-100 on a pty.")
    parser.add_argument("--luminance", type=float, default=100.0, help="luminance [cd/m2]")
    parser.add_argument("--space-after-comma", action="store_true")
    parser.add_argument("--foot-lambert", action="store_true")
    args = parser.parse_args(argv)
    return LS100Simulator(args.luminance, args.space_after_comma,
                          args.foot_lambert).serve_until_interrupted()


if __name__ == "__main__":
    raise SystemExit(main())
