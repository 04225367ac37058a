"""The meter driver interface: a serial line, timestamped readings and clear errors.

A driver is a subclass of :class:`Meter` that sets ``model``, ``unit`` and ``serial_settings``
and implements ``connect()`` (put the meter into its remote mode) and ``_measure(**options)``
(one exchange, returning a :class:`Reading`). The base class opens the port, bounds every wait
by a deadline (a meter that stops answering is an error, never a hang), retries failed
exchanges and keeps every reading in ``readings``.
"""

import dataclasses
import datetime as _dt
import math
import time

from ...core.errors import SkylightError


class MeterError(SkylightError):
    """The meter could not be reached or answered something unusable."""


class MeterTimeout(MeterError):
    """The meter did not answer within its timeout."""


class MeterProtocolError(MeterError):
    """The meter answered with a malformed frame (garbage, wrong checksum, wrong length)."""


def utc_now_iso():
    """The current time as an ISO 8601 string in UTC with an explicit offset [s resolution 1 ms]."""
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="milliseconds")


@dataclasses.dataclass(frozen=True)
class Reading:
    """One meter reading.

    Attributes
    ----------
    time : str
        When the reply arrived, ISO 8601 UTC.
    value : float or None
        The reading in ``unit`` [lx or cd/m2]; None where the meter gave no value (over range,
        receptor head off).
    unit : str
        ``"lx"`` (illuminance) or ``"cd/m2"`` (luminance), or ``"%"`` in a relative mode.
    status : str
        ``"ok"`` or what the meter reported (``"over range"``, ``"head off"``, ``"low battery"``...;
        several joined by ``"; "``).
    model : str
        The driver's model name (``"t10a"``, ``"ls100"``).
    head : int or None
        Receptor head number for multi-head meters.
    range : int or None
        The meter's measuring range code (T-10: 1..5) when it reports one.
    raw : str
        The reply as received (control characters escaped), for the record.
    """

    time: str
    value: float | None
    unit: str
    status: str
    model: str
    head: int | None = None
    range: int | None = None
    raw: str = ""

    def __post_init__(self):
        value = self.value
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))
                                  or not math.isfinite(value)):
            raise MeterProtocolError(f"the {self.model} meter reported {value!r}, not a finite "
                                     f"number of {self.unit}: {self.raw}")

    @property
    def ok(self):
        """True when the reading holds a usable value (a low battery warning still counts)."""
        return self.value is not None and self.status in ("ok", "low battery")

    def to_dict(self):
        """The reading as a JSON-ready dict (``time``, ``value``, ``unit``, ``status`` first)."""
        return dataclasses.asdict(self)


class Meter:
    """Base class of the serial meter drivers.

    Parameters
    ----------
    port : str
        Serial port name (``/dev/ttyUSB0``, ``COM3``) or a pyserial URL.
    timeout_s : float
        Longest wait for one complete reply [s].
    retries : int
        Further attempts after a failed exchange (timeout, garbage, checksum).
    serial_factory : callable, optional
        ``serial_factory(port, **settings)`` returning an open pyserial-like object (default
        ``serial.serial_for_url``).
    """

    model = ""
    unit = ""
    serial_settings = {}

    def __init__(self, port, timeout_s=2.0, retries=2, serial_factory=None):
        self.port = port
        self.timeout_s = float(timeout_s)
        self.retries = int(retries)
        self._serial_factory = serial_factory
        self._serial = None
        self.readings = []
        self.log = []

    # -- the serial line -------------------------------------------------------------------
    def open(self):
        """Open the serial port with the model's settings and put the meter in remote mode."""
        if self._serial is not None:
            return self
        factory = self._serial_factory
        if factory is None:
            import serial  # optional: the meters alone need pyserial

            factory = serial.serial_for_url
        try:
            self._serial = factory(self.port, timeout=0.05, write_timeout=self.timeout_s,
                                   **self.serial_settings)
        except Exception as err:  # SerialException, ValueError, termios.error
            raise MeterError(
                f"cannot open serial port {self.port!r} for the {self.model} meter ({err}); "
                "check the cable and the port name (`skylight meter ports` lists them)"
            ) from err
        try:
            self.connect()
        except BaseException:
            self.close()
            raise
        return self

    def close(self):
        """Close the port (safe to call twice; a port that went away closes quietly)."""
        if self._serial is not None:
            try:
                self._serial.close()
            except Exception as err:  # SerialException, OSError, termios.error of a lost port
                self._note(f"closing {self.port}: {err}")
            finally:
                self._serial = None

    def __enter__(self):
        return self.open()

    def __exit__(self, *exc):
        self.close()

    def _note(self, message):
        self.log.append(f"{utc_now_iso()} {message}")

    def _write(self, data):
        if self._serial is None:
            raise MeterError(f"the {self.model} meter on {self.port} is not open")
        try:
            self._serial.reset_input_buffer()
            self._serial.write(data)
            self._serial.flush()
        except Exception as err:  # SerialException, SerialTimeoutException; termios.error or
            # OSError from a port that went away (the adapter unplugged, a pty closed)
            raise MeterError(f"writing to the {self.model} meter on {self.port} failed: "
                             f"{err}; check the cable and the port (`skylight meter "
                             "ports`)") from err

    def _read_until(self, terminator=b"\n", start=None, max_bytes=256, timeout_s=None):
        """Bytes up to and including ``terminator``; bytes before the last ``start`` byte ahead
        of it are discarded.

        Raises MeterTimeout when no complete reply arrives within ``timeout_s`` [s].
        """
        timeout_s = self.timeout_s if timeout_s is None else timeout_s
        deadline = time.monotonic() + timeout_s
        buffer = bytearray()
        while time.monotonic() < deadline:
            try:
                chunk = self._serial.read(max(1, self._serial.in_waiting))
            except Exception as err:
                raise MeterError(f"reading from the {self.model} meter on {self.port} failed: "
                                 f"{err}; check the cable and the port (`skylight meter "
                                 "ports`)") from err
            if not chunk:
                continue
            buffer.extend(chunk)
            if start is not None and start in buffer:
                del buffer[: buffer.index(start)]
            elif start is not None:
                buffer.clear()  # garbage before the start byte
                continue
            if terminator in buffer:
                end = buffer.index(terminator) + len(terminator)
                begin = 0 if start is None else buffer.rfind(start, 0, end)
                return bytes(buffer[begin:end])  # from the last start byte: noise may hold one
            if len(buffer) > max_bytes:
                raise MeterProtocolError(
                    f"the {self.model} meter on {self.port} sent {len(buffer)} bytes without an "
                    "end of frame; check the model and the serial settings"
                )
        raise MeterTimeout(
            f"the {self.model} meter on {self.port} did not answer within {timeout_s:g} s; check "
            "that it is on, in PC/communication mode and connected"
            + (f" (partial reply {bytes(buffer)!r})" if buffer else "")
        )

    def _exchange(self, what, attempt):
        """Run ``attempt()`` with retries on timeouts and malformed replies."""
        last = None
        for trial in range(self.retries + 1):
            try:
                return attempt()
            except (MeterTimeout, MeterProtocolError) as err:
                last = err
                self._note(f"{what}: attempt {trial + 1} failed: {err}")
        advice = ("; check the cable, the serial settings and that the meter is a "
                  f"{self.model}") if isinstance(last, MeterProtocolError) else ""
        raise type(last)(f"{what} failed after {self.retries + 1} attempts: {last}{advice}") \
            from last

    # -- what drivers implement ------------------------------------------------------------
    def connect(self):
        """Put the meter into remote mode (called by ``open``)."""
        raise NotImplementedError

    def _measure(self, **options):
        """One measurement exchange returning a Reading."""
        raise NotImplementedError

    # -- the public reading call -----------------------------------------------------------
    def read(self, **options):
        """Measure once; the reading is timestamped, appended to ``readings`` and returned."""
        if self._serial is None:
            self.open()
        reading = self._exchange(f"{self.model} reading", lambda: self._measure(**options))
        self.readings.append(reading)
        return reading

    def read_all(self):
        """One reading per receptor head, in the configured order (a list; one head: one
        reading). Multi-head drivers override it."""
        return [self.read()]

    def describe(self):
        """A dict naming the meter for manifests: model, unit, port."""
        return {"model": self.model, "unit": self.unit, "port": self.port}


def escape_raw(data):
    """``data`` (bytes) as printable text with control bytes escaped (for ``Reading.raw``)."""
    return data.decode("ascii", errors="backslashreplace").encode("unicode_escape").decode("ascii")
