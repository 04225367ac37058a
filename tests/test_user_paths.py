"""Output settings relative to an unsaved .blend: checked against Blender's own path rules."""

import pytest

pytestmark = pytest.mark.blender
bpy = pytest.importorskip("bpy")


def test_unsaved_file_outputs_go_to_a_real_folder(blank_blender, tmp_path, monkeypatch):
    """With no .blend saved, '//out/' is not left to the working folder by accident: outside an
    extension install it is the working folder, said explicitly; after saving, it is Blender's
    own '//' (bpy.path.abspath), the file's folder."""
    from skylight_addon.blender.user_paths import absolute_path

    monkeypatch.chdir(tmp_path)
    assert absolute_path("//out/") == str(tmp_path / "out/")
    assert absolute_path("") == ""
    saved = tmp_path / "scene" / "room.blend"
    saved.parent.mkdir()
    bpy.ops.wm.save_as_mainfile(filepath=str(saved))
    assert absolute_path("//out/") == bpy.path.abspath("//out/")
    assert absolute_path("//out/").startswith(str(saved.parent))
