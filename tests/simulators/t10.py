"""A Konica Minolta T-10A illuminance meter on a pseudo-terminal.

By hand::

    python -m tests.simulators.t10 --lux 23456 [--heads 0,1] [--lower-bcc]

prints the port to give ``skylight meter read --model t10a --port PORT`` and serves until Ctrl-C.

The frames follow ../shared/protocols.md (the published T-10 communication specification); the
simulator builds them independently of the driver's code.
"""

import argparse
import time

from .pty_device import PtyDevice

STX, ETX = 0x02, 0x03


def frame(text, lower_hex=False):
    """STX + text + ETX + BCC (XOR of text and ETX, 2 hex) + CR LF."""
    body = text.encode("ascii") + bytes([ETX])
    check = 0
    for byte in body:
        check ^= byte
    hexed = f"{check:02x}" if lower_hex else f"{check:02X}"
    return bytes([STX]) + body + hexed.encode("ascii") + b"\r\n"


def data_block(value):
    """Encode ``value`` as sign, 4 digits and exponent e (value = digits x 10^(e-4)), finest e."""
    if value is None:
        return "      "
    sign = "-" if value < 0 else "+"
    for e in range(10):
        digits = round(abs(value) * 10.0 ** (4 - e))
        if digits <= 9999:
            return f"{sign}{digits:04d}{e}"
    raise ValueError(f"{value} is beyond the T-10 data format")


def auto_range(lux):
    """The range code (1..5) a T-10 in auto range would pick for ``lux``."""
    for code, upper in ((1, 29.99), (2, 299.9), (3, 2999.0), (4, 29999.0)):
        if lux <= upper:
            return code
    return 5


class T10Simulator(PtyDevice):
    """T-10A on a pty.

    Attributes
    ----------
    lux : float or callable
        Illuminance [lx] of every head, or ``lux(head, t_s)``.
    heads : set of int
        Receptor heads present (others answer "head off").
    over_range : bool
        Report over range (status error ``5``, blank data).
    low_battery : bool
        Battery character ``1``.
    lower_bcc : bool
        Write the BCC in lower-case hex (as one public driver does).
    """

    terminator = b"\r\n"

    def __init__(self, lux=1000.0, heads=(0,), lower_bcc=False):
        super().__init__()
        self.lux = lux
        self.heads = set(heads)
        self.over_range = False
        self.low_battery = False
        self.lower_bcc = lower_bcc
        self.pc_mode = False
        self.held = False
        self._t0 = time.monotonic()

    def lux_of(self, head):
        lux = self.lux
        return float(lux(head, time.monotonic() - self._t0) if callable(lux) else lux)

    def corrupt_reply(self, data):
        bcc_pos = len(data) - 4  # the first BCC character
        wrong = b"0" if data[bcc_pos : bcc_pos + 1] != b"0" else b"1"
        return data[:bcc_pos] + wrong + data[bcc_pos + 1 :]

    def reply(self, request):
        text = request.strip(b"\r\n")
        if len(text) < 12 or text[0] != STX or text[-3] != ETX:
            return None  # a real meter ignores what it cannot frame
        body = text[1:-2]
        check = 0
        for byte in body:
            check ^= byte
        if text[-2:].upper() != f"{check:02X}".encode():
            return None
        body = body[:-1].decode("ascii")
        head, command, parameter = body[0:2], body[2:4], body[4:8]
        if command == "54":
            self.pc_mode = True
            return frame(f"{head}54    ", self.lower_bcc)
        if command == "55":
            self.held = parameter[0] == "1"
            return None
        if not self.pc_mode:
            return None
        if command == "10":
            return self._read_reply(int(head), parameter)
        if command == "28":
            return frame(f"{head}28    ", self.lower_bcc)
        return None

    def _read_reply(self, head, parameter):
        battery = "1" if self.low_battery else "0"
        hold = "1" if self.held else "0"
        if head not in self.heads:
            return frame(f"{head:02d}10{hold}1 {battery}" + " " * 18, self.lower_bcc)
        lux = self.lux_of(head)
        rng_reported = auto_range(lux) if parameter[2] == "0" else int(parameter[2])
        if self.over_range or lux > 299999.0:
            return frame(f"{head:02d}10{hold}5{rng_reported}{battery}" + " " * 18, self.lower_bcc)
        data = data_block(lux) + " " * 12
        return frame(f"{head:02d}10{hold} {rng_reported}{battery}{data}", self.lower_bcc)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m tests.simulators.t10",
                                     description="Simulated Konica Minolta T-10A on a pty.")
    parser.add_argument("--lux", type=float, default=1000.0, help="illuminance [lx]")
    parser.add_argument("--heads", default="0", help="receptor heads present, e.g. 0,1,2")
    parser.add_argument("--lower-bcc", action="store_true", help="lower-case hex BCC")
    parser.add_argument("--over-range", action="store_true")
    args = parser.parse_args(argv)
    sim = T10Simulator(args.lux, [int(h) for h in args.heads.split(",")], args.lower_bcc)
    sim.over_range = args.over_range
    return sim.serve_until_interrupted()


if __name__ == "__main__":
    raise SystemExit(main())
