"""Shared fixtures: the real test data in ../shared/data and a clean Blender scene."""

from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
SHARED_DIR = REPO_ROOT.parent / "shared"
SHARED_DATA = SHARED_DIR / "data"


@pytest.fixture
def shared_data():
    """../shared/data (real brackets by other people); skips the test where it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real test data not found at {SHARED_DATA} (it lives beside the checkout)")
    return SHARED_DATA


@pytest.fixture
def blank_blender():
    """The bpy module with factory settings and an empty scene (Cycles engine chosen)."""
    bpy = pytest.importorskip("bpy")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.context.scene.render.engine = "CYCLES"
    yield bpy
    bpy.ops.wm.read_factory_settings(use_empty=True)
