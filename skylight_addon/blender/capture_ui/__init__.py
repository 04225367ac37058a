"""The Capture and Meter panels: tethered bracket capture, light meter readings, sky from session.

- :mod:`.properties`: the settings (``Scene.skylight_capture``, saved with the .blend) and what
  the panels show while Blender runs (``WindowManager.skylight_capture_state``, never saved);
- :mod:`.operators`: connect, capture, cancel, continue, find ports, read, sky from session;
- :mod:`.panels`: the two panels;
- :mod:`.runtime`: the running jobs, the ports found, python-gphoto2's status.

A capture is ``devices.capture.run_capture``, the sequence ``skylight capture`` runs, in a
``blender.jobs`` worker thread; the worker never touches Blender data. It posts events on a
queue that the modal Capture operator drains on each timer step, updating the panels' state on
the main thread. The Meter panel's Read is such a job too (a silent meter costs (retries + 1) x
timeout of waiting, not of a frozen UI); its readings join the panel's list on the main thread.
In background mode (``blender -b``, the bpy module) both run blocking. Where python-gphoto2 is
missing (Windows) the Capture panel says so and the Meter panel still works.
"""

import bpy
from bpy.props import PointerProperty

from ...devices.meters import list_ports
from . import operators, panels, properties
from .runtime import RUNTIME

classes = properties.classes + operators.classes + panels.classes


def register_extra():
    bpy.types.Scene.skylight_capture = PointerProperty(type=properties.SkylightCaptureSettings)
    bpy.types.WindowManager.skylight_capture_state = PointerProperty(
        type=properties.SkylightCaptureState)
    try:
        RUNTIME.ports = list_ports()
    except Exception:  # no pyserial, or no permission to list: "Find ports" reports it
        RUNTIME.ports = []


def unregister_extra():
    for running in (RUNTIME.capture, RUNTIME.meter):
        if running is not None:
            running.cancel.set()
            if running.thread is not None:
                running.thread.join(timeout=5.0)
    RUNTIME.capture = RUNTIME.meter = None
    del bpy.types.WindowManager.skylight_capture_state
    del bpy.types.Scene.skylight_capture
