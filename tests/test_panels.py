"""Every skylight panel drawn in each state a user meets, checked against Blender's own RNA.

Each panel's ``poll``/``draw`` runs with tests/layout_recorder.py's recording layout: every
``prop(data, name)`` must be a property of ``data``'s RNA, every ``operator(idname)`` a registered
operator (and the properties set on it that operator's), every layout function, keyword and icon
one the running Blender has. The reference is Blender's type registry, in bpy 5.3 and in bpy 4.2
(``make test-blender42``), so a renamed property, or a layout call that only newer Blenders have,
fails here instead of showing an error line in a panel. The states are those of the real-Blender
GUI run: the office with nothing selected, a sensor grid selected, an image sky imported, a
render job running, the camera unavailable, a meter reading taken. In each, no label, value,
button or message may be longer than Blender gives it at the default sidebar width (measured
against the labels Blender 4.3 cut, tests/layout_recorder.py).
"""

import sys
from pathlib import Path

import pytest

from tests.layout_recorder import Recording, RecordingLayout, draw_panel

pytestmark = pytest.mark.blender
bpy = pytest.importorskip("bpy")

REPO = Path(__file__).resolve().parent.parent
OFFICE = REPO / "sample_blends" / "office.blend"


@pytest.fixture(scope="module")
def addon():
    """skylight registered on the sample office; yields its blender package."""
    from skylight_addon import blender
    from skylight_addon.blender import register_modules, unregister_modules

    bpy.ops.wm.open_mainfile(filepath=str(OFFICE))
    modules = blender._modules()
    register_modules(modules)
    yield blender
    unregister_modules(modules)
    bpy.ops.wm.read_factory_settings(use_empty=True)


def _panels(blender):
    found = []
    for module in blender._modules():
        found += [c for c in getattr(module, "classes", ()) if issubclass(c, bpy.types.Panel)]
    return found


#: Blender's default sidebar width [px at UI scale 1], measured in Blender 4.3 (the Properties
#: editor is wider; the sidebar's width is the bound for every panel).
SIDEBAR_WIDTH_PX = 291


def _text_width(text):
    import blf

    blf.size(0, 11.0)
    return blf.dimensions(0, text)[0]


def _draw_all(blender):
    """Draw every panel: no RNA problem, and no text that Blender would cut at the default
    sidebar width (tests/layout_recorder.py's fit check)."""
    recordings = [draw_panel(bpy, cls, bpy.context) for cls in _panels(blender)]
    problems = [p for r in recordings for p in r.problems]
    problems += [f"{r.panel}: {text!r} needs {need:.0f} px, has {room:.0f}"
                 for r in recordings for text, need, room in r.cut_texts(SIDEBAR_WIDTH_PX,
                                                                         _text_width)]
    assert not problems, "\n".join(problems)
    return {r.panel: r for r in recordings}


def _select(name):
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj.name == name)
    bpy.context.view_layer.objects.active = bpy.data.objects.get(name) if name else None


def test_recorder_catches_a_missing_property_operator_and_function():
    """The checks themselves: a property, an operator, a keyword, an icon and a layout function
    that do not exist are each reported; existing ones are not."""
    recording = Recording("probe")
    layout = RecordingLayout(bpy, recording)
    scene = bpy.context.scene
    layout.prop(scene, "frame_start")
    layout.prop(scene, "frame_begin")
    layout.operator("wm.save_mainfile").filepath = "x.blend"
    layout.operator("wm.save_mainfile").file_path = "x.blend"
    layout.operator("skylight.no_such_operator")
    layout.label(text="ok", icon="INFO")
    layout.label(text="ok", icon="NO_SUCH_ICON")
    layout.row(align=True).prop(scene, "frame_end", txt="End")
    layout.no_such_function()
    layout.use_property_split = True
    layout.use_property_splits = True
    assert len(recording.problems) == 7, recording.problems
    for text in ("frame_begin", "file_path", "no_such_operator", "NO_SUCH_ICON", "'txt'",
                 "no_such_function", "use_property_splits"):
        assert any(text in p for p in recording.problems), text


def test_panels_with_nothing_selected(addon):
    """The office as opened: every panel draws, the Sensors list shows the office's two grids
    and nothing else (its filter against the objects the file holds)."""
    from types import SimpleNamespace

    _select(None)
    drawn = _draw_all(addon)
    assert drawn["SKYLIGHT_PT_sensors"].drawn
    lister = bpy.types.SKYLIGHT_UL_sensor_grids
    flags, _ = lister.filter_items(SimpleNamespace(bitflag_filter_item=1), bpy.context,
                                   bpy.context.scene, "objects")
    shown = sorted(o.name for o, f in zip(bpy.context.scene.objects, flags) if f)
    assert shown == ["vertical sensor", "workplane"]


def test_panels_with_a_sensor_grid_selected(addon):
    """The workplane grid selected and active."""
    _select("workplane")
    _draw_all(addon)


def test_panels_with_an_image_sky_imported(addon, tmp_path):
    """After Import fisheye HDR of a generated CIE 12 fisheye, the panel reports the picture."""
    import subprocess

    fisheye = tmp_path / "sky.hdr"
    made = subprocess.run([sys.executable, str(REPO / "scripts" / "skylight.py"), "sky",
                           "--sky", "cie:12", "--site", "47.6,-122.3", "--time",
                           "2026-03-21T15:00-08:00", "--format", "fisheye", "--width", "128",
                           "--out", str(fisheye)], capture_output=True, text=True)
    assert made.returncode == 0, made.stderr
    assert bpy.ops.skylight.import_fisheye_hdr(filepath=str(fisheye)) == {"FINISHED"}
    drawn = _draw_all(addon)
    assert "sky.hdr" in drawn["SKYLIGHT_PT_ibl"].labels
    # The Sky panel and World > Skylight Sky say what the world is.
    for panel in ("SKYLIGHT_PT_view3d_sky", "SKYLIGHT_PT_world_sky"):
        text = " ".join(drawn[panel].labels)
        assert "Image sky sky.hdr" in text and "1 source" in text, (panel, text)


def test_panels_with_a_capture_running(addon):
    """A capture job running, as the panel sees it (progress and Cancel)."""
    state = bpy.context.window_manager.skylight_capture_state
    state.running, state.progress, state.status_text = True, 0.4, "frame 7 of 18"
    try:
        drawn = _draw_all(addon)
    finally:
        state.running, state.progress, state.status_text = False, 0.0, ""
    assert "skylight.capture_cancel" in drawn["SKYLIGHT_PT_capture"].operators
    assert "frame 7 of 18" in drawn["SKYLIGHT_PT_capture"].labels


def test_panels_with_a_render_running(addon, monkeypatch):
    """A render job running (as the modal job records it): the Render panel shows its progress
    and its message, wrapped, in place of the Render button."""
    jobs = sys.modules["skylight_addon.blender.jobs"]
    monkeypatch.setitem(jobs.RUNNING, "skylight.render",
                        (0.4, "measuring 65 sensors (vertical sensor, workplane) in the scene"))
    drawn = _draw_all(addon)
    assert "skylight.render" not in drawn["SKYLIGHT_PT_render"].operators
    assert "40 %, Esc cancels" in drawn["SKYLIGHT_PT_render"].labels


def test_panels_with_glare_results(addon):
    """After Evaluate Glare: the Glare panel shows DGP with its class (0.37 is perceptible,
    Wienold 2009), DGI, UGR, VCP, CGI and E_v."""
    results = sys.modules["skylight_addon.blender.results"]
    scene = bpy.context.scene
    results.set_glare(scene, "Camera", {"dgp": 0.37, "dgi": 21.3, "ugr": 24.0, "vcp": 31.0,
                                        "cgi": 25.5, "ev_lux": 3120.0, "source_count": 3}, "")
    try:
        drawn = _draw_all(addon)
    finally:
        del scene[results.GLARE_KEY]
    assert "DGP 0.37, perceptible" in drawn["SKYLIGHT_PT_glare"].labels


def test_panels_with_results_on_the_grids(addon):
    """A render's readings on the workplane: the Sensors list's line and the Results panel show
    the grid's mean, range, uniformity and largest relative error, as core's statistics
    (``illuminance_statistics``) give them for the same values."""
    from skylight_addon.core.pictures.statistics import illuminance_statistics

    results = sys.modules["skylight_addon.blender.results"]
    grid = bpy.context.scene.objects["workplane"]
    lux = [100.0 + 20.0 * i for i in range(len(grid.data.polygons))]
    errors = [0.01 * v for v in lux]
    errors[5] = 0.031 * lux[5]
    results.set_grid_result(grid, "Illuminance", "lx", lux, errors)
    _select("workplane")
    grid.data.polygons.active = 5
    try:
        drawn = _draw_all(addon)
    finally:
        del grid[results.RESULT_KEY]
    figures = illuminance_statistics(lux)
    line = (f"workplane: mean {figures['mean_lux']:.0f} lx, {figures['min_lux']:.0f}\u2013"
            f"{figures['max_lux']:.0f} lx, U0 {figures['uniformity_min_mean']:.2f}, "
            "error \u2264 3.1 %")
    assert " ".join(drawn["SKYLIGHT_PT_sensors"].labels).count(line) == 1, \
        drawn["SKYLIGHT_PT_sensors"].labels
    assert any("Sensor 6: 200 lx \u00b1 6.20 (3.1 %)" in text
               for text in drawn["SKYLIGHT_PT_results"].labels), drawn["SKYLIGHT_PT_results"].labels


def test_panels_with_the_camera_unavailable(addon, monkeypatch):
    """python-gphoto2 missing (as on Windows): the Capture panel says so."""
    runtime = sys.modules["skylight_addon.blender.capture_ui.runtime"].RUNTIME
    monkeypatch.setattr(runtime, "gphoto2_status",
                        lambda: (False, "no module named 'gphoto2'; install python-gphoto2"))
    drawn = _draw_all(addon)
    assert "No camera control here" in drawn["SKYLIGHT_PT_capture"].labels


@pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are POSIX")
def test_panels_with_a_meter_reading(addon):
    """A T-10A reading taken with the Meter panel's Read from the simulator (23456 lx, read as
    the meter's four significant digits)."""
    from tests.simulators.t10 import T10Simulator

    settings = bpy.context.scene.skylight_capture
    with T10Simulator(lux=23456.0) as sim:
        settings.meter_model, settings.meter_port = "t10a", sim.port
        settings.meter_timeout, settings.meter_pc_wait = 0.5, 0.0
        assert bpy.ops.skylight.meter_read() == {"FINISHED"}
    drawn = _draw_all(addon)
    assert any("23460 lx" in text for text in drawn["SKYLIGHT_PT_meter"].labels)


def test_panels_with_a_weather_sky(addon, shared_data):
    """The Sky panel with a weather file chosen and its hour on the slider."""
    settings = bpy.context.scene.skylight_site
    settings.sky_kind = "WEATHER"
    settings.weather_file = str(shared_data / "weather" / "USA_IL_Chicago-OHare.725300_TMY3.epw")
    settings.weather_hour = 24 * 79 + 10
    try:
        drawn = _draw_all(addon)
    finally:
        settings.sky_kind = "CIE12"
    assert any("Mar 21 09:00-10:00" in text for text in drawn["SKYLIGHT_PT_view3d_sky"].labels)


@pytest.fixture
def user_presets(tmp_path, monkeypatch):
    """Blender's user scripts folder moved into the test's own folder (presets are saved
    there)."""
    real = bpy.utils.user_resource

    def user_resource(kind, path="", create=False):
        if kind != "SCRIPTS":
            return real(kind, path=path, create=create)
        folder = tmp_path / "scripts" / path
        if create:
            folder.mkdir(parents=True, exist_ok=True)
        return str(folder)

    monkeypatch.setattr(bpy.utils, "user_resource", user_resource)
    return tmp_path / "scripts" / "presets"


@pytest.mark.parametrize("subdir, menu, add, data, values", [
    ("skylight/site", "SKYLIGHT_PT_site_presets", "site_preset_add", "skylight_site",
     {"latitude": 0.5, "longitude": -1.2, "elevation": 300.0, "utc_offset_hours": -5.0}),
    ("skylight/bracket_plan", "SKYLIGHT_PT_plan_presets", "plan_preset_add", "skylight_capture",
     {"plan": "SINGLE", "step_stops": 2.0, "aperture": 11.0, "longest": "2",
      "shortest": "1/2000"}),
])
def test_presets_save_and_load(addon, user_presets, subdir, menu, add, data, values):
    """A preset saved with the Add operator (Blender's AddPresetBase) is a file in the user's
    presets folder that Blender's own execute_preset loads back into the settings; the preset
    popover lists it beside skylight's bundled ones."""
    settings = getattr(bpy.context.scene, data)
    for name, value in values.items():
        setattr(settings, name, value)
    assert getattr(bpy.ops.skylight, add)(name="Test Preset") == {"FINISHED"}
    saved = user_presets / subdir / "Test_Preset.py"
    assert saved.is_file()
    for name in values:
        settings.property_unset(name)
    assert bpy.ops.script.execute_preset(filepath=str(saved), menu_idname=menu) == {"FINISHED"}
    for name, value in values.items():
        assert getattr(settings, name) == pytest.approx(value) if isinstance(value, float) \
            else getattr(settings, name) == value
    listed = draw_panel(bpy, getattr(bpy.types, menu), bpy.context)
    assert not listed.problems


def test_bundled_site_preset_loads(addon):
    """skylight's Chicago preset sets the TMY3 weather file's station: 41.98 N, 87.92 W, 201 m,
    UTC-6 (the EPW's LOCATION line)."""
    import math

    from skylight_addon.blender.presets import BUNDLED

    path = BUNDLED / "site" / "Chicago.py"
    assert bpy.ops.script.execute_preset(filepath=str(path),
                                         menu_idname="SKYLIGHT_PT_site_presets") == {"FINISHED"}
    site = bpy.context.scene.skylight_site
    assert math.degrees(site.latitude) == pytest.approx(41.98, abs=1e-4)
    assert math.degrees(site.longitude) == pytest.approx(-87.92, abs=1e-4)
    assert (site.elevation, site.time_zone_mode, site.utc_offset_hours) == (201.0, "OFFSET", -6.0)


def test_file_import_menu_and_drop_handler(addon):
    """File > Import lists the fisheye sky import, and the FileHandler offers it for .hdr and
    .exr pictures dropped on the 3D View only."""
    from types import SimpleNamespace

    menu = draw_panel(bpy, bpy.types.TOPBAR_MT_file_import, bpy.context)
    assert "skylight.import_fisheye_hdr" in menu.operators
    handler = bpy.types.SKYLIGHT_FH_fisheye_hdr
    assert handler.bl_import_operator == "skylight.import_fisheye_hdr"
    assert {".hdr", ".exr"} <= set(handler.bl_file_extensions.split(";"))
    assert handler.poll_drop(SimpleNamespace(area=SimpleNamespace(type="VIEW_3D")))
    assert not handler.poll_drop(SimpleNamespace(area=SimpleNamespace(type="IMAGE_EDITOR")))


@pytest.mark.parametrize("text", [
    "done: 6 files in /src/sample_blends/../out/real-blender/gui-render",
    "no camera found (-105): connect it by USB, switch it on and set it to PTP/tethering",
    "C:\\Users\\someone\\Documents\\a very long folder name\\sky.hdr",
])
def test_wrapped_messages_fit_and_keep_every_character(text):
    """Long messages are wrapped to lines that the fit check passes at the default sidebar width,
    and no character is lost or reordered (spaces at the breaks aside)."""
    from skylight_addon.blender.text import INSET_PX, wrap

    lines = wrap(text, SIDEBAR_WIDTH_PX)
    assert "".join(lines).replace(" ", "") == text.replace(" ", "")
    for line in lines:
        assert 1.1 * _text_width(line) <= SIDEBAR_WIDTH_PX - INSET_PX, line
