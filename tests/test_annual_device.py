"""``--device auto|cpu|gpu`` for the render and annual jobs: Cycles' own device list decides,
and the device used is recorded.

The reference is Cycles' preferences (``bpy.context.preferences.addons["cycles"]``): the GPU
devices it lists for each backend. Where it lists none (this machine has no GPU), ``auto`` is
the CPU and ``gpu`` is a one-line error; the GPU test skips with that reason.
"""

import pytest

bpy = pytest.importorskip("bpy")

from skylight_addon.blender.annual_bake import task_device  # noqa: E402
from skylight_addon.blender.render_setup import (GPU_BACKENDS, configure_measurement_render,  # noqa: E402
                                                 device_record, resolve_device)
from skylight_addon.core.annual.plan import Batch, CoefficientJob  # noqa: E402
from skylight_addon.core.errors import SkylightError  # noqa: E402

pytestmark = [pytest.mark.blender]


def _cycles_gpus():
    """Cycles' own list: (backend, names) of the first backend with a GPU, or (None, [])."""
    cprefs = bpy.context.preferences.addons["cycles"].preferences
    for backend in GPU_BACKENDS:
        try:
            cprefs.compute_device_type = backend
        except TypeError:
            continue
        cprefs.get_devices()
        names = [d.name for d in cprefs.devices if d.type == backend]
        if names:
            return backend, names
    return None, []


def test_cpu_and_auto_follow_cycles_device_list():
    """cpu is the CPU; auto is the GPU Cycles lists, else the CPU; a bad name is an error."""
    assert resolve_device("cpu") == ("CPU", None, [])
    backend, names = _cycles_gpus()
    expected = ("CPU", None, []) if backend is None else ("GPU", backend, names)
    assert resolve_device("AUTO") == expected
    with pytest.raises(SkylightError, match="use auto, cpu or gpu"):
        resolve_device("tpu")


def test_gpu_where_there_is_none_says_so():
    """gpu without a GPU in Cycles' list: one line saying what to use instead."""
    if _cycles_gpus()[0] is not None:
        pytest.skip("this machine has a GPU")
    with pytest.raises(SkylightError, match="use --device cpu or auto") as error:
        resolve_device("gpu")
    assert "\n" not in str(error.value)


def test_render_settings_record_the_device():
    """The render's settings (written into every output's metadata) name the device."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    settings = configure_measurement_render(scene, 4, device="auto")
    assert settings["device"] == device_record(resolve_device("auto"))
    assert scene.cycles.device == resolve_device("auto")[0]


def test_gpu_renders_on_the_gpu():
    """With a GPU: gpu sets Cycles' device to it and names the backend, and the custom
    cameras' tasks stay on the CPU unless the backend is OptiX."""
    backend, names = _cycles_gpus()
    if backend is None:
        pytest.skip("no GPU in Cycles' device list (CUDA, OptiX, HIP, Metal, oneAPI) here")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    settings = configure_measurement_render(bpy.context.scene, 4, device="gpu")
    assert settings["device"] == f"GPU ({backend}: {', '.join(names)})"
    job = CoefficientJob(b"", "x.blend", None, None, 1, 4, device="gpu")
    camera_batch = Batch("k", "hemisphere", (), (0, 1), 0)
    assert task_device(job, camera_batch) == ("GPU" if backend == "OPTIX" else "CPU")
    assert task_device(job, Batch("k", "sky", (1,), (0, 1), 0)) == "GPU"
