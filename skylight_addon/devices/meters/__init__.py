"""Serial light meters: a small driver interface (base.py) and one module per model.

``open_meter("t10a", "/dev/ttyUSB0")`` returns an opened driver; ``MODELS`` maps the model names
the CLI and the panels offer to driver classes. A new meter is one module with a ``Meter``
subclass plus one entry here.
"""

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


def open_meter(model, port, **options):
    """Open ``model`` on ``port`` (driver options passed on) and put it into remote mode."""
    return meter_class(model)(port, **options).open()


def list_ports():
    """Serial ports found on this computer: a list of dicts (device, description, hwid)."""
    from serial.tools import list_ports as _lp

    return [{"device": p.device, "description": p.description, "hwid": p.hwid}
            for p in sorted(_lp.comports(), key=lambda p: p.device)]


__all__ = ["Meter", "MeterError", "MeterProtocolError", "MeterTimeout", "Reading", "T10Meter",
           "LS100Meter", "MODELS", "meter_class", "open_meter", "list_ports"]
