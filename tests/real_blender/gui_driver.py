"""Drive Blender's GUI along the architect's path through the Daylight tab and screenshot it.

Run inside Blender, under a 1920x1080 virtual screen, with the extension installed and enabled::

    blender office.blend --python tests/real_blender/gui_driver.py -- OUT_DIR FISHEYE.hdr WEATHER.epw

The panels keep Blender's default open and closed states along the path. Each state is reached
the way a user gets there: a picture dropped on the 3D View (Blender's own drop operator, then
its menu and dialog through xdotool's keys), and the operators run from Blender's search (F3,
their labels typed and Return pressed through xdotool, over the 3D View), the mouse moved over
a sensor for Probe Sensors, Return in Generate Sky's confirmation and Ctrl-Z after it. The path:
import a fisheye sky, render it (the picture must stay the sky), the coloured grids and their
legend, a probed sensor, the render's images, Generate Sky's question and its undo, an annual
job run from the Annual panel (its workers background Blenders) and its metric on the grid,
glare of an eye camera; then the camera, the meter (their panels opened for it) and the
sun-path overlay. The window is captured with ImageMagick's ``import``: ``OUT_DIR/NAME.png`` is
the whole window, ``OUT_DIR/NAME-sidebar.png`` the 3D View's sidebar (the Daylight tab),
``OUT_DIR/NAME-properties.png`` the Properties editor (World tab), ``OUT_DIR/NAME-viewport.png``
the 3D View's own region. ``OUT_DIR/report.json`` lists the states, the screenshots, the
sidebar's width [px], what each step left (the world's kind after the render, the generate and
the undo; the probed sensor; the glare), the texts of each state's panels that would not fit
their place at that width (tests/layout_recorder.py, with Blender's own font), and every error
met; Blender quits at the end. ``bpy.app.timers`` fire in the GUI, so the states are steps of a
generator on a timer.
"""

import json
import math
import subprocess
import sys
import time
import traceback
from pathlib import Path

import bpy
from mathutils import Euler, Vector

sys.path.insert(0, "/src")  # the checkout, for tests.layout_recorder
from tests.layout_recorder import draw_panel  # noqa: E402

ARGS = sys.argv[sys.argv.index("--") + 1:]
OUT = Path(ARGS[0])
FISHEYE = ARGS[1]
#: The weather file of the annual job (inside the checkout, which the chroot sees).
WEATHER = ARGS[2]
ADDON_PREFIX = "bl_ext."
#: The longest any state may take to settle (a render, a meter read) [s], on a loaded machine.
STATE_TIMEOUT_S = 400.0
#: The longest the reduced annual job may take [s]: measured 200 s on a 2-core machine loaded by
#: four other jobs (Blender 4.3 bakes each of the 4025 direct suns: it has no custom cameras).
ANNUAL_TIMEOUT_S = 900.0

report = {"states": [], "errors": [], "addon_enabled": False}


def _window():
    return bpy.context.window_manager.windows[0]


def _area(kind):
    return next(a for a in _window().screen.areas if a.type == kind)


def _region(area, kind):
    return next(r for r in area.regions if r.type == kind)


def _override(kind="VIEW_3D"):
    area = _area(kind)
    return bpy.context.temp_override(window=_window(), area=area, region=_region(area, "WINDOW"))


def _addon_blender():
    """The installed add-on's ``blender`` package."""
    return next(module for name, module in sys.modules.items()
                if name.startswith(ADDON_PREFIX) and name.endswith(".skylight.blender"))


def _panel_classes():
    return [cls for module in _addon_blender()._modules()
            for cls in getattr(module, "classes", ()) if issubclass(cls, bpy.types.Panel)
            and getattr(cls, "bl_space_type", "") in ("VIEW_3D", "PROPERTIES")]


def _cut_texts():
    """The texts of the panels that would not fit at the sidebar's width, with Blender's font."""
    import blf

    width = _region(_area("VIEW_3D"), "UI").width / bpy.context.preferences.view.ui_scale
    blf.size(0, 11.0)
    cut = []
    for cls in _panel_classes():
        recording = draw_panel(bpy, cls, bpy.context)
        cut += [f"{cls.__name__}: {text!r} {need:.0f} > {room:.0f} px"
                for text, need, room in recording.cut_texts(width, lambda s: blf.dimensions(0, s)[0])]
        cut += recording.problems
    return cut


def _show_tabs():
    """The 3D View's sidebar open on the Daylight tab, the Properties editor on World (a
    generator: the sidebar has tabs to choose from only once it has been drawn)."""
    view3d = _area("VIEW_3D")
    view3d.spaces.active.show_region_ui = True
    _area("PROPERTIES").spaces.active.context = "WORLD"
    yield 1.0
    _region(view3d, "UI").active_panel_category = "Daylight"


def _crop_box(area, region):
    """ImageMagick geometry of a region in screen pixels (Blender counts y from the bottom)."""
    window_height = _window().height
    top = window_height - (region.y + region.height)
    return f"{region.width}x{region.height}+{region.x}+{top}"


def _shoot(name, note=""):
    """Redraw, then capture the screen (a generator: the redraw happens between two steps)."""
    jobs = dict(sys.modules[_addon_blender().__name__ + ".jobs"].RUNNING)  # as the shot begins
    for area in _window().screen.areas:
        area.tag_redraw()
    yield 0.5
    for area in _window().screen.areas:  # again: panels that changed size settle
        area.tag_redraw()
    yield 0.5
    whole = OUT / f"{name}.png"
    subprocess.run(["import", "-window", "root", str(whole)], check=True)
    view3d, props = _area("VIEW_3D"), _area("PROPERTIES")
    sidebar = _region(view3d, "UI")
    shots = {"window": whole.name}
    for key, area, region in (("sidebar", view3d, sidebar),
                              ("properties", props, _region(props, "WINDOW")),
                              ("viewport", view3d, _region(view3d, "WINDOW"))):
        path = OUT / f"{name}-{key}.png"
        subprocess.run(["convert", str(whole), "-crop", _crop_box(area, region), "+repage",
                        str(path)], check=True)
        shots[key] = path.name
    report["sidebar_width_px"] = sidebar.width
    report["states"].append({"name": name, "note": note, "shots": shots, "cut": _cut_texts(),
                             "jobs": jobs})


def _wait_until(condition, what, timeout_s=STATE_TIMEOUT_S):
    start = time.monotonic()
    while not condition():
        if time.monotonic() - start > timeout_s:
            raise RuntimeError(f"timed out waiting for {what}")
        yield 0.25


def _select(name=None):
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj.name == name)
    bpy.context.view_layer.objects.active = bpy.data.objects.get(name) if name else None


def _frame_dome(scene):
    """Look at the overlay's dome from above the south-west, all of it in view."""
    overlay = next(module for name, module in sys.modules.items()
                   if name.endswith("skylight.blender.overlay"))
    geometry = overlay.overlay_geometry(scene)
    view = _area("VIEW_3D").spaces.active.region_3d
    view.view_perspective = "PERSP"
    view.view_location = geometry.centre
    view.view_rotation = Euler((math.radians(40.0), 0.0, math.radians(30.0))).to_quaternion()
    region = _region(_area("VIEW_3D"), "WINDOW")
    # Blender's view angle spans the region's longer side: on this tall screen, the height.
    view.view_distance = 4.0 * geometry.radius * max(1.0, region.height / region.width)


def _start_t10_simulator(lux):
    """The T-10A simulator on a pseudo-terminal; returns (process, port)."""
    process = subprocess.Popen([sys.executable, "-m", "tests.simulators.t10", "--lux", str(lux)],
                               cwd="/src", stdout=subprocess.PIPE, text=True)
    port = process.stdout.readline().strip().split()[-1]
    return process, port


def _f3(label):
    """Run an operator as a user does from the keyboard: F3 (Blender's search, operators
    included with Developer Extras) over the 3D View, its label typed, Return."""
    view = _area("VIEW_3D")
    region = _region(view, "WINDOW")
    x = region.x + region.width // 2
    y = _window().height - (region.y + region.height // 2)
    subprocess.run(["xdotool", "mousemove", str(x), str(y)], check=True)
    yield 0.4
    subprocess.run(["xdotool", "key", "F3"], check=True)
    yield 1.0
    subprocess.run(["xdotool", "type", "--delay", "40", label], check=True)
    yield 1.5
    subprocess.run(["xdotool", "key", "Return"], check=True)
    yield 1.0


def _world_kind():
    status = sys.modules[_addon_blender().__name__ + ".world_status"]
    return status.world_kind(bpy.context.scene.world)


def _running(idname):
    jobs = sys.modules[_addon_blender().__name__ + ".jobs"]
    return idname in jobs.RUNNING


def _view_from_above(scene, names):
    """The view straight down on the objects ``names`` (the room's grids), all in view."""
    view = _area("VIEW_3D").spaces.active.region_3d
    corners = [scene.objects[n].matrix_world @ Vector(c) for n in names
               for c in scene.objects[n].bound_box]
    centre = sum(corners, Vector()) / len(corners)
    size = max((c - centre).length for c in corners)
    view.view_perspective = "PERSP"
    view.view_location = centre
    view.view_rotation = Euler((math.radians(35.0), 0.0, math.radians(20.0))).to_quaternion()
    view.view_distance = 3.2 * size


def _click_header_from_end(place):
    """Click the header of the ``place``-th panel from the end of the sidebar scrolled to its
    end (1: the last), closed panels' headers being 28 px apart at UI scale 1."""
    sidebar = _region(_area("VIEW_3D"), "UI")
    scale = bpy.context.preferences.view.ui_scale
    x = sidebar.x + int(60 * scale)
    y = _window().height - (sidebar.y + int((14 + 28 * (place - 1)) * scale))
    # A pause between the move and the click: Blender takes the click to the region the mouse
    # has entered only once it has seen the move.
    subprocess.run(["xdotool", "mousemove", str(x), str(y), "sleep", "0.6", "click", "1",
                    "sleep", "0.3"], check=True)


def _mouse_to_viewport():
    """The mouse over the 3D View, so that no tooltip covers the sidebar in a screenshot."""
    window = _region(_area("VIEW_3D"), "WINDOW")
    subprocess.run(["xdotool", "mousemove", str(window.x + window.width // 2),
                    str(_window().height - (window.y + window.height // 2))], check=True)


def _scroll_sidebar(clicks):
    """Scroll the sidebar with the mouse wheel (down for positive ``clicks``)."""
    sidebar = _region(_area("VIEW_3D"), "UI")
    x = sidebar.x + sidebar.width // 2
    y = _window().height - (sidebar.y + sidebar.height // 2)
    subprocess.run(["xdotool", "mousemove", str(x), str(y)], check=True)
    button = "5" if clicks > 0 else "4"
    subprocess.run(["xdotool", "click", "--repeat", str(abs(clicks)), "--delay", "20", button],
                   check=True)


def _states():
    """The states, in order; each yields the seconds to wait before its next step."""
    report["addon_enabled"] = any(a.module.startswith(ADDON_PREFIX) and a.module.endswith(
        ".skylight") for a in bpy.context.preferences.addons)
    bpy.context.preferences.view.show_developer_ui = True  # F3 finds operators too
    yield from _show_tabs()
    yield 1.0

    _select(None)
    yield 0.5
    yield from _shoot("01-default-tab", "the office as opened, nothing selected: the Daylight "
                      "tab with its default panel states")

    scene = bpy.context.scene
    view = _area("VIEW_3D")
    centre_x = view.x + view.width // 2
    centre_y = _window().height - (view.y + view.height // 2)
    subprocess.run(["xdotool", "mousemove", str(centre_x), str(centre_y)], check=True)
    yield 0.5
    folder, name = str(Path(FISHEYE).parent), Path(FISHEYE).name
    with _override():
        bpy.ops.wm.drop_import_file("INVOKE_DEFAULT", directory=folder, files=[{"name": name}])
    yield 1.5
    yield from _shoot("02-dropped-picture", f"{name} dropped on the 3D View: Blender offers the "
                      "importers that take it, Import Fisheye HDR among them")
    subprocess.run(["xdotool", "key", "i"], check=True)  # the menu item's accelerator
    yield 1.5
    yield from _shoot("03-drop-options", "Import Fisheye HDR chosen: its options")
    subprocess.run(["xdotool", "key", "Return"], check=True)
    world_record = _addon_blender().world.world_metadata
    yield from _wait_until(lambda: "import" in world_record(bpy.context.scene.world),
                           "the dropped import")
    scene = bpy.context.scene
    report["dropped_import"] = world_record(scene.world)["import"]
    yield 1.0
    yield from _shoot("04-image-sky-imported", f"the fisheye {name} imported as the sky: the "
                      "Sky and Render panels say so, the viewport is exposed for it")

    shading = _area("VIEW_3D").spaces.active.shading
    scene.cycles.preview_samples = 4
    shading.type = "RENDERED"
    yield 12.0
    report["viewport_view"] = [scene.view_settings.view_transform,
                               round(scene.view_settings.exposure, 2)]
    yield from _shoot("05-viewport-exposed", "the rendered viewport under the calibrated image "
                      "sky: AgX with the automatic exposure")
    shading.type = "SOLID"
    yield 1.0

    render = scene.skylight_render
    render.out_dir = "//../out/real-blender/gui-render"
    render.overwrite = True
    render.samples, render.sensor_precision, render.sensor_samples = 128, 0.0, 4096
    scene.render.resolution_x, scene.render.resolution_y = 320, 240
    state = bpy.context.window_manager.skylight_render_state
    state.out_dir = ""
    yield from _f3("Render Calibrated")
    yield from _wait_until(lambda: _running("skylight.render") or state.out_dir,
                           "the render job's start")
    yield from _shoot("06-render-running", "Render Calibrated (F3): its progress in the panel "
                      "and the status bar")
    yield from _wait_until(lambda: state.out_dir, "the render job")
    scene = bpy.context.scene
    report["world_after_render"] = _world_kind()
    _select("workplane")
    _view_from_above(scene, ["workplane"])
    yield 1.0
    yield from _shoot("07-render-results", "the render's results: the grids coloured on the "
                      "heat map's scale through the closed room, the legend, the Sensors "
                      "list's figures; the picture is still the sky")

    results = sys.modules[_addon_blender().__name__ + ".results"]
    yield from _f3("Probe Sensors")
    from bpy_extras.view3d_utils import location_3d_to_region_2d
    region = _region(_area("VIEW_3D"), "WINDOW")
    grid = scene.objects["workplane"]
    at = location_3d_to_region_2d(region, _area("VIEW_3D").spaces.active.region_3d,
                                  grid.matrix_world @ grid.data.polygons[27].center)
    subprocess.run(["xdotool", "mousemove", str(int(region.x + at.x)),
                    str(int(_window().height - (region.y + at.y)))], check=True)
    yield 1.0
    report["probed"] = dict(results.HOVER)
    yield from _shoot("08-probe-sensor", "Probe Sensors: the sensor under the mouse, its lux "
                      "and standard error in the legend")
    subprocess.run(["xdotool", "key", "Escape"], check=True)
    yield 0.5

    windows = len(bpy.context.window_manager.windows)
    yield from _f3("Open Images")
    yield 2.0
    report["image_windows"] = len(bpy.context.window_manager.windows) - windows
    yield from _shoot("09-result-images", "Open Images: the false colour picture and the "
                      "illuminance heat map in Image Editors")
    for extra in list(bpy.context.window_manager.windows)[windows:]:
        with bpy.context.temp_override(window=extra):
            bpy.ops.wm.window_close()
    yield 1.0

    yield from _f3("Generate Sky")
    yield 1.0
    yield from _shoot("10-generate-asks", "Generate Sky over the image sky asks first")
    subprocess.run(["xdotool", "key", "Return"], check=True)
    yield 2.0
    report["world_after_generate"] = _world_kind()
    yield from _shoot("11-generated-sky", "confirmed: the CIE 12 sky of the Sky panel, said "
                      "in one line")
    subprocess.run(["xdotool", "key", "ctrl+z"], check=True)
    yield 2.0
    scene = bpy.context.scene
    report["world_after_undo"] = _world_kind()
    yield from _shoot("12-undo-restores-picture", "Ctrl-Z: the imported picture is the sky "
                      "again")

    # Run Annual from the Annual panel, opened by a click on its header (the tab scrolled to
    # its end, where the closed panels below it are Glare, Materials Check, Meter, Capture and
    # HDR Assembly), on the weather file of the Sky panel.
    scene.skylight_site.weather_file = WEATHER
    annual = scene.skylight_annual
    annual.out_dir = "//../out/real-blender/gui-annual"
    annual.mf, annual.samples, annual.overwrite, annual.metric = "1", 16, True, "da"
    state.annual_summary = ""
    _scroll_sidebar(60)
    yield 1.5
    _click_header_from_end(6)  # Annual
    yield 1.5
    _scroll_sidebar(60)
    yield 1.0
    yield from _f3("Run Annual")
    yield from _wait_until(lambda: _running("skylight.run_annual") or state.annual_summary,
                           "the annual job's start")
    yield 3.0
    yield from _shoot("13-annual-running", "Run Annual (F3): the annual job's progress in the "
                      "Annual panel and the status bar, Esc to cancel")
    yield from _wait_until(lambda: state.annual_summary or not _running("skylight.run_annual"),
                           "the annual job", timeout_s=ANNUAL_TIMEOUT_S)
    yield 1.0
    if not state.annual_summary:
        raise RuntimeError("the annual job ended without its verdict (see Blender's log)")
    scene = bpy.context.scene
    result = results.grid_result(scene.objects["workplane"])
    report["annual_metric"] = None if result is None else [result.quantity, result.unit]
    report["annual_summary"] = state.annual_summary
    _select("workplane")
    _view_from_above(scene, ["workplane"])
    yield 1.0
    yield from _shoot("14-annual-metric", "the annual job's Daylight Autonomy on the grid, with "
                      "its legend, and the sDA/ASE/EN 17037 verdict in the Annual panel")

    grid = scene.objects["workplane"]  # a new object since Ctrl-Z
    scene.cursor.location = tuple(grid.matrix_world @ grid.data.polygons[27].center)[:2] + (0.0,)
    yield from _f3("Add Eye Camera")
    yield 1.0
    glare = scene.skylight_glare
    glare.out_dir = "//../out/real-blender/gui-glare"
    glare.samples, glare.resolution = 8, 160
    yield from _f3("Evaluate Glare")
    yield from _wait_until(lambda: results.GLARE_KEY in bpy.context.scene, "the glare job")
    scene = bpy.context.scene
    report["glare"] = results.glare_record(scene)
    _view_from_above(scene, ["workplane"])
    yield 1.0
    yield from _shoot("15-glare", "Evaluate Glare: the eye camera's DGP class at the camera "
                      "and in the Glare panel")

    # The capture chain, closed at the tab's end: the Meter and Capture headers clicked open.
    # Capture first: it opens downwards, so the Meter header above it stays where it was.
    _scroll_sidebar(60)
    yield 1.5
    _click_header_from_end(2)  # Capture (then HDR Assembly)
    yield 1.5
    _click_header_from_end(3)  # Meter, just above it
    yield 1.5
    _scroll_sidebar(60)
    yield 1.5
    _mouse_to_viewport()
    yield 1.0
    with _override():
        try:
            bpy.ops.skylight.camera_connect()
        except RuntimeError as err:  # no camera: the operator reports it, the panel says so
            report["camera_connect"] = str(err).strip()
    yield 0.5
    yield from _shoot("16-camera-unavailable", "Connect Camera pressed with no camera attached")

    simulator, port = _start_t10_simulator(23456.0)
    try:
        capture = scene.skylight_capture
        capture.meter_model, capture.meter_port = "t10a", port
        readings = bpy.context.window_manager.skylight_capture_state.readings
        count = len(readings)
        with _override():
            bpy.ops.skylight.meter_read("INVOKE_DEFAULT")
        yield from _wait_until(lambda: len(readings) > count, "the meter reading")
        report["meter_reading"] = {"value": readings[-1].value, "unit": readings[-1].unit}
        yield 0.5
        yield from _shoot("17-meter-reading", f"a T-10A reading from the simulator on {port}")
    finally:
        simulator.terminate()

    _scroll_sidebar(-60)
    scene.skylight_overlay.show = True
    _frame_dome(scene)
    yield 1.0
    yield from _shoot("18-overlay-image-sky", "the sun-path overlay over the imported image "
                      "sky, its sources marked by their share, labels apart")

    with _override():
        bpy.ops.skylight.generate_sky()
    yield 1.0
    yield from _shoot("19-overlay-generated-sky", "the overlay after Generate Sky: the sun on "
                      "its path, where the Sun lamp points; hour labels never overlap")


_steps = None


def _tick():
    global _steps
    try:
        if _steps is None:
            _steps = _states()
        return next(_steps)
    except StopIteration:
        pass
    except Exception:
        report["errors"].append(traceback.format_exc())
    (OUT / "report.json").write_text(json.dumps(report, indent=1))
    bpy.ops.wm.quit_blender()
    return None


OUT.mkdir(parents=True, exist_ok=True)
bpy.app.timers.register(_tick, first_interval=2.0)
