"""What the scene's world is, in one line: the sky a render renders when it keeps the world.

The world's own record (``world.world_metadata``, written by ``apply_world``) tells an imported
picture (its file, its horizontal illuminance [lx] and its sources), a weather file's hour (the
file and its record) and a model sky (its spec and its sun) apart; a world skylight did not make
is named as such. The Sky panel, World > Skylight Sky and the Render panel show this line.
"""

from pathlib import PurePath

from .world import TAG, world_metadata

#: What a world can be (``world_kind``).
IMAGE, WEATHER, MODEL, OTHER, NONE = "IMAGE", "WEATHER", "MODEL", "OTHER", "NONE"


def world_kind(world):
    """IMAGE (an imported picture), WEATHER (an hour of a weather file), MODEL (a CIE, gensky or
    Perez sky), OTHER (a world skylight did not make) or NONE (no world)."""
    if world is None:
        return NONE
    metadata = world_metadata(world)
    if not world.get(TAG) or not metadata:
        return OTHER
    sky = str(metadata.get("sky", ""))
    if "import" in metadata or sky.startswith("hdr:"):
        return IMAGE
    if "weather" in metadata or sky.startswith(("epw:", "wea:")):
        return WEATHER
    return MODEL


def _sun(metadata):
    zenith, azimuth = metadata.get("sun_zenith_deg"), metadata.get("sun_azimuth_deg")
    if zenith is None or azimuth is None:
        return "no sun"
    return f"sun {90.0 - float(zenith):.1f}\u00b0 up, {float(azimuth):.0f}\u00b0"


def world_line(world):
    """One line that says what ``world`` is (module docstring)."""
    kind = world_kind(world)
    if kind == NONE:
        return "No world yet"
    if kind == OTHER:
        return f"World {world.name!r}, not a skylight sky"
    metadata = world_metadata(world)
    if kind == IMAGE:
        imported = metadata.get("import", {})
        name = imported.get("image") or PurePath(str(metadata.get("sky", "")).split(",")[0]
                                                 .removeprefix("hdr:")).name
        lux = imported.get("illuminance_lux", metadata.get("image_illuminance_lux"))
        count = int(imported.get("sources", 0))
        level = f", {float(lux):.0f} lx" if lux is not None else ""
        return f"Image sky {name}{level}, {count} source{'' if count == 1 else 's'}"
    if kind == WEATHER:
        weather = metadata.get("weather", {})
        name = PurePath(str(weather.get("file", metadata.get("sky", "")))).name
        start = str(weather.get("interval_start", ""))[5:16].replace("T", " ")
        return (f"Weather {name}, record {weather.get('record', '?')} ({start}), "
                f"{_sun(metadata)}")
    level = metadata.get("diffuse_horizontal_lux")
    dv = f", Dv {float(level):.0f} lx" if level is not None else ""
    return f"{model_name(str(metadata.get('sky', 'sky')))}{dv}, {_sun(metadata)}"


def model_name(sky):
    """A model sky's short name from its spec: ``cie:12,...`` is "CIE 12", ``gensky:+s -t 2``
    "gensky +s", ``perez:...`` "Perez sky"."""
    kind, _, rest = sky.partition(":")
    head = rest.split(",")[0].split()
    if kind == "cie":
        return f"CIE {head[0] if head else ''}".strip()
    if kind == "gensky":
        return f"gensky {head[0] if head else ''}".strip()
    return "Perez sky" if kind == "perez" else sky[:24]


def is_image_sky(world):
    """True where ``world`` is an imported picture (which nothing replaces unasked)."""
    return world_kind(world) == IMAGE
