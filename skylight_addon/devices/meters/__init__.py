"""Serial light meters: a small driver interface (base.py) and one module per model.

``open_meter("t10a", "/dev/ttyUSB0")`` returns an opened driver; ``MODELS`` maps the model names
the CLI and the panels offer to driver classes; :class:`MeterSettings` is what ``skylight
meter``, ``skylight capture`` and the Meter and Capture panels set (model, port and how the
driver waits). A new meter is one module with a ``Meter`` subclass plus one entry here.
"""

import re
from dataclasses import dataclass, field, replace

from ...core.errors import SkylightError
from ...core.limits import require_number, require_whole
from .base import Meter, MeterError, MeterProtocolError, MeterTimeout, Reading
from .ls100 import LS100Meter
from .t10 import T10Meter

#: Model name -> driver class.
MODELS = {"t10a": T10Meter, "t10": T10Meter, "ls100": LS100Meter, "ls110": LS100Meter}


def meter_class(model):
    """The driver class for ``model`` (case-insensitive), or SkylightError listing the models."""
    try:
        return MODELS[model.lower()]
    except KeyError:
        raise MeterError(f"unknown meter model {model!r}; choose one of "
                         f"{', '.join(MODELS)}") from None


#: The ranges of the driver settings, as ``skylight meter``, ``skylight capture`` and the
#: panels take them: the wait for a reply [s], the retries of an exchange, the T-10's wait after
#: entering PC mode [s].
TIMEOUT_RANGE_S = (0.01, 60.0)
RETRIES_RANGE = (0, 10)
PC_MODE_WAIT_RANGE_S = (0.0, 5.0)

#: Serial devices a capture session's manifest may name as its meter's port: a terminal device
#: (``/dev/ttyUSB0``, ``/dev/ttyS0``, macOS ``/dev/tty.usbserial-*`` and ``/dev/cu.*``, Linux
#: ``/dev/serial/by-id/...``, a pseudo-terminal ``/dev/pts/N`` of a simulator) or a Windows COM
#: port; not the controlling terminal ``/dev/tty`` nor a Linux console ``/dev/ttyN``. pyserial
#: URLs (``socket://``, ``spy://``, ``loop://``, ``rfc2217://``, ``hwgrep://``) open network
#: connections or files: only a port the user types for one invocation may be one.
_DEVICE_PORT = re.compile(r"/dev/(tty(?![0-9]*$)[A-Za-z0-9._-]+|cu\.[A-Za-z0-9._-]+|pts/[0-9]+"
                          r"|serial/(by-id|by-path)/[A-Za-z0-9:._+-]+)"
                          r"|(\\\\\.\\)?(?i:COM)[0-9]{1,3}")


def require_device_port(port, where):
    """``port`` when it names a serial device (``_DEVICE_PORT``); else MeterError saying that
    ``where`` (a manifest) names something else and how to give the meter instead."""
    if isinstance(port, str) and _DEVICE_PORT.fullmatch(port) and ".." not in port.split("/"):
        return port
    shown = repr(port)
    shown = shown if len(shown) <= 80 else f"{shown[:77]}..."
    raise MeterError(f"{where} names the meter port {shown}, which is not a serial device "
                     "(/dev/ttyUSB0-like, /dev/cu.*, /dev/serial/..., /dev/pts/N or COMn); to "
                     "use that port, give it for this capture (`--meter MODEL:PORT`, or the Meter "
                     "panel's port)")


@dataclass(frozen=True)
class MeterSettings:
    """A meter and how its driver waits for it.

    Attributes
    ----------
    model, port : str or None
        The model (``MODELS``) and serial port; None until chosen (a resumed capture takes its
        session's). A port given here is the user's choice and may be any port pyserial
        opens, URLs included; a port read from a manifest goes through
        :func:`require_device_port` first.
    timeout_s : float
        Wait for each reply [s], inside ``TIMEOUT_RANGE_S``.
    retries : int
        Retries of an exchange that timed out or was garbled, inside ``RETRIES_RANGE``.
    heads : tuple of int
        T-10 receptor heads to read.
    pc_mode_wait_s : float
        T-10: wait after entering PC mode [s] (the manual's 0.5 s), inside
        ``PC_MODE_WAIT_RANGE_S``.
    names : dict
        The names the user knows the settings by (``{"timeout_s": "--timeout"}``), for the
        error messages.
    """

    model: str = None
    port: str = None
    timeout_s: float = 2.0
    retries: int = 2
    heads: tuple = (0,)
    pc_mode_wait_s: float = 0.5
    names: dict = field(default_factory=dict, compare=False)

    def __post_init__(self):
        def name(setting):
            return self.names.get(setting, f"the meter's {setting.replace('_', ' ')}")

        try:
            require_number(self.timeout_s, name("timeout_s"), *TIMEOUT_RANGE_S, "s")
            require_whole(self.retries, name("retries"), *RETRIES_RANGE)
            require_number(self.pc_mode_wait_s, name("pc_mode_wait_s"), *PC_MODE_WAIT_RANGE_S,
                           "s")
        except SkylightError as err:
            raise MeterError(str(err)) from None
        if self.model is not None:
            meter_class(self.model)  # an unknown model lists the known ones

    @classmethod
    def parse(cls, text, **options):
        """``"t10a:/dev/ttyUSB0"`` (MODEL:PORT) and the other settings."""
        model, sep, port = str(text).partition(":")
        if not sep or not model or not port:
            raise MeterError(f"--meter {text!r} must be MODEL:PORT, e.g. t10a:/dev/ttyUSB0")
        return cls(model.lower(), port, **options)

    @property
    def chosen(self):
        """True when the model and the port are given."""
        return bool(self.model and self.port)

    def on(self, model, port):
        """These settings for ``model`` on ``port``."""
        return replace(self, model=model, port=port)

    def driver_options(self):
        """The driver's keyword arguments (the T-10's heads and PC-mode wait for a T-10 only)."""
        options = {"timeout_s": self.timeout_s, "retries": self.retries}
        if meter_class(self.model) is T10Meter:
            options.update(heads=tuple(self.heads), pc_mode_wait_s=self.pc_mode_wait_s)
        return options

    def open(self):
        """The opened driver (:func:`open_meter`)."""
        return open_meter(self.model, self.port, **self.driver_options())


def open_meter(model, port, **options):
    """Open ``model`` on ``port`` (driver options passed on) and put it into remote mode."""
    return meter_class(model)(port, **options).open()


def list_ports():
    """Serial ports found on this computer: a list of dicts (device, description, hwid)."""
    from serial.tools import list_ports as _lp  # optional: the meters alone need pyserial

    return [{"device": p.device, "description": p.description, "hwid": p.hwid}
            for p in sorted(_lp.comports(), key=lambda p: p.device)]


__all__ = ["Meter", "MeterError", "MeterProtocolError", "MeterTimeout", "Reading", "T10Meter",
           "LS100Meter", "MODELS", "MeterSettings", "meter_class", "open_meter", "list_ports",
           "require_device_port"]
