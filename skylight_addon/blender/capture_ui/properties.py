"""The Capture and Meter panels' properties: the user's settings on the Scene (saved with the
.blend), what happens while Blender runs on the WindowManager (never saved)."""


import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from ...devices.meters import MeterSettings
from ..lens import SkylightLensGeometry
from .runtime import RUNTIME

#: Readings and frames kept in the panel lists (the session manifest keeps them all).
MAX_LISTED = 50

_METER_DEFAULTS = MeterSettings()


def _port_search(self, context, edit_text):
    return [(p["device"], p["description"]) for p in RUNTIME.ports
            if edit_text.lower() in p["device"].lower()]


class SkylightMeterReading(bpy.types.PropertyGroup):
    time: StringProperty(name="Time", description="When the reading arrived (ISO 8601 UTC)")
    value: FloatProperty(name="Value", description="Reading [lx or cd/m2]")
    has_value: BoolProperty(name="Has value", default=True)
    unit: StringProperty(name="Unit")
    status: StringProperty(name="Status")


class SkylightCaptureFrame(bpy.types.PropertyGroup):
    index: IntProperty(name="Index")
    settings: StringProperty(name="Settings", description="Shutter, aperture and filter")
    files: StringProperty(name="Files", description="Files written into the session folder")
    status: StringProperty(name="Status")


class SkylightCaptureSettings(bpy.types.PropertyGroup):
    """The capture's and the meter's settings (``Scene.skylight_capture``)."""

    # plan
    plan: EnumProperty(name="Plan", items=(
        ("DUAL", "Dual Aperture", "f/4 for the long exposures, f/16 behind an ND filter for the "
                                  "short ones (seed paper, for skies with the sun)"),
        ("SINGLE", "Single Aperture", "One aperture, shutter speeds only (cloudy skies)")),
        default="DUAL")
    step_stops: FloatProperty(name="Step (EV)", description="Stops between frames [stops]",
                              default=3.0, min=0.3, max=6.0)
    aperture: FloatProperty(name="Aperture", description="Single plan: f-number", default=5.6,
                            min=1.0, max=64.0)
    longest: StringProperty(name="Longest (s)", description="Single plan: longest exposure [s]",
                            default="15")
    shortest: StringProperty(name="Shortest (s)", description="Single plan: shortest exposure [s]",
                             default="1/8000")
    long_aperture: FloatProperty(name="Long Aperture", description="Long frames: f-number",
                                 default=4.0, min=1.0, max=64.0)
    long_longest: StringProperty(name="Long From (s)", description="Longest long exposure [s]",
                                 default="15")
    long_shortest: StringProperty(name="Long To (s)", description="Shortest long exposure [s]",
                                  default="1/30")
    short_aperture: FloatProperty(name="Short Aperture", description="Short frames (behind the ND "
                                  "filter): f-number", default=16.0, min=1.0, max=64.0)
    short_longest: StringProperty(name="Short From (s)", description="Longest short exposure [s]",
                                  default="1/15")
    short_shortest: StringProperty(name="Short To (s)", description="Shortest short exposure [s]",
                                   default="1/8000")
    nd_density: FloatProperty(name="ND Density", description="Optical density of the filter on "
                              "the short frames (3.0 = 1/1000)", default=3.0, min=0.0, max=6.0)
    auto_range: BoolProperty(name="Auto Range", description="Test shots first; shorten or extend "
                             "the range by Ward's rule", default=False)
    # camera
    iso: StringProperty(name="ISO", default="100")
    white_balance: StringProperty(name="White Balance", default="Daylight",
                                  description="The camera's white balance, one of its own "
                                  "choices")
    target: EnumProperty(name="Target", items=(("ram", "RAM", "Nothing left on the card"),
                                               ("card", "Card", "Also written to the card")),
                         default="ram")
    delete_from_card: BoolProperty(name="Delete from Card", default=False,
                                   description="With Card: delete each file from the card "
                                               "after it is downloaded")
    busy_retries: IntProperty(name="Busy Retries", default=5, min=0, max=20,
                              description="Retries when the camera answers busy")
    image_format: EnumProperty(name="Format", items=(("jpeg", "JPEG", ""), ("raw", "RAW", ""),
                                                     ("raw+jpeg", "RAW + JPEG", "")),
                               default="jpeg")
    lens: StringProperty(name="Lens", description="Lens, for the record",
                         default="Sigma 8mm F3.5 EX DG fisheye")
    lens_geometry: PointerProperty(type=SkylightLensGeometry, name="Lens Geometry",
                                   description="The fisheye's projection and field of view, "
                                   "for the sky")
    camera_profile: StringProperty(name="Profile",
                                   description="Camera/lens profile, for the record")
    session_dir: StringProperty(name="Session", subtype="DIR_PATH",
                                description="New folder for a capture, or an interrupted "
                                "session to resume")
    sky_width: IntProperty(name="Texture Width", description="World texture width [px]",
                           default=1024, min=64, max=16384, subtype="PIXEL")
    # meter
    use_meter: BoolProperty(name="Use Meter", description="Read the meter before and after the "
                            "bracket", default=True)
    meter_model: EnumProperty(name="Model", items=(
        ("t10a", "T-10A", "Konica Minolta T-10 / T-10A illuminance meter [lx]"),
        ("ls100", "LS-100", "Konica Minolta LS-100 / LS-110 luminance meter [cd/m2]")))
    meter_port: StringProperty(name="Port", description="Serial port of the meter",
                               search=_port_search, search_options={"SUGGESTION"})
    meter_timeout: FloatProperty(name="Timeout (s)", description="Wait for a meter reply [s]",
                                 default=_METER_DEFAULTS.timeout_s, min=0.05, max=30.0)
    meter_retries: IntProperty(name="Retries", description="Retries of a meter exchange that "
                               "timed out or was garbled", default=_METER_DEFAULTS.retries,
                               min=0, max=10)
    meter_pc_wait: FloatProperty(name="PC Wait (s)", description="T-10: wait after entering "
                                 "PC mode [s]", default=_METER_DEFAULTS.pc_mode_wait_s,
                                 min=0.0, max=5.0)


class SkylightCaptureState(bpy.types.PropertyGroup):
    """What the panels show while Blender runs (``WindowManager.skylight_capture_state``)."""

    camera_status: StringProperty(name="Camera", default="not connected")
    camera_connected: BoolProperty(name="Camera Connected", default=False,
                                   description="Connect Camera found a camera")
    shutter_choices: StringProperty(name="Shutter choices", description="JSON list of the "
                                    "connected camera's shutter labels")
    running: BoolProperty(name="Running", default=False)
    progress: FloatProperty(name="Progress", subtype="FACTOR", min=0.0, max=1.0, default=0.0)
    status_text: StringProperty(name="Status")
    prompt_text: StringProperty(name="Prompt", description="What the operator must do now")
    frames: CollectionProperty(type=SkylightCaptureFrame)
    readings: CollectionProperty(type=SkylightMeterReading)
    sky_steps: StringProperty(name="Sky steps", description="JSON list of the last Sky from "
                              "session steps")


def add_reading(state, reading):
    """Show one meter reading (a ``Reading.to_dict()``) in the Meter panel's list."""
    item = state.readings.add()
    item.time = reading["time"]
    item.has_value = reading["value"] is not None
    item.value = reading["value"] if reading["value"] is not None else 0.0
    item.unit = reading["unit"]
    item.status = reading["status"]
    while len(state.readings) > MAX_LISTED:
        state.readings.remove(0)


def apply_event(state, event):
    """Show one capture event (``devices.capture``'s progress) in the panels (main thread)."""
    kind = event.get("kind")
    message = event.get("message", "")
    if kind == "frame":
        record = event["frame"]
        req = record["requested"]
        item = state.frames.add()
        item.index = record["index"]
        nd = f" ND{req['nd_density']:g}" if req["nd_density"] else ""
        item.settings = f"{req['shutter']} at f/{req['aperture']:g}{nd}"
        item.files = ", ".join(x["name"] for x in record["files"])
        item.status = "mismatch: " + record["mismatch"] if record.get("mismatch") else "ok"
        while len(state.frames) > MAX_LISTED:
            state.frames.remove(0)
        state.progress = event["done"] / max(1, event["total"])
    elif kind == "meter":
        add_reading(state, event["reading"])
    elif kind == "prompt":
        state.prompt_text = message
    elif kind == "prompt_done":
        state.prompt_text = ""
    elif kind == "done":
        state.progress = 1.0
    if message and kind != "prompt_done":
        state.status_text = message


classes = (SkylightLensGeometry, SkylightMeterReading, SkylightCaptureFrame, SkylightCaptureSettings,
           SkylightCaptureState)
