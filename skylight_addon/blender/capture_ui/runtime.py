"""What the Capture and Meter panels know while Blender runs, never saved in a .blend.

The jobs running (at most one capture and one meter read: they share the meter's port), the
serial ports found and whether python-gphoto2 is there live in :data:`RUNTIME`; the panels'
progress, status, frames and readings in ``WindowManager.skylight_capture_state``
(``properties.SkylightCaptureState``), which Blender does not write into the file.
"""

import bpy
from ...devices.camera import gphoto2_status


class Runtime:
    """The running capture and meter read, the serial ports found, gphoto2's status."""

    def __init__(self):
        self.capture = None  # the running operators.CaptureJob
        self.meter = None  # the running meter read's jobs.Worker
        self.ports = []
        self._gphoto2 = None

    @property
    def busy(self):
        """True while a capture or a meter read uses the meter's port."""
        return self.capture is not None or self.meter is not None

    def gphoto2_status(self):
        """(available, message) of python-gphoto2, looked up once (the panels redraw often)."""
        if self._gphoto2 is None:
            self._gphoto2 = gphoto2_status()
        return self._gphoto2

    def forget_gphoto2(self):
        """Look python-gphoto2 up again at the next :meth:`gphoto2_status`."""
        self._gphoto2 = None


#: The one Runtime of the add-on.
RUNTIME = Runtime()


def capture_state():
    """The panels' run-time state: ``WindowManager.skylight_capture_state``."""
    return bpy.context.window_manager.skylight_capture_state
