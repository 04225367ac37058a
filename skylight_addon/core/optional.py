"""Lazy import of optional dependencies, with a clear message where one is missing.

The extension bundles its third-party modules as wheels per platform (blender_manifest.toml);
gphoto2 has no Windows wheels, so on Windows the camera features are unavailable while all the
rest works. Modules that use an optional dependency import it at the point of use::

    gp = require("gphoto2", "Tethered capture")

never at module top, so that importing skylight never fails for want of one of them.
"""

import importlib
import sys
import warnings

from .errors import SkylightError

#: PyPI distribution of each optional module (the import name differs for some).
PYPI_NAMES = {
    "gphoto2": "gphoto2",
    "serial": "pyserial",
    "colour": "colour-science",
    "rawpy": "rawpy",
    "scipy": "scipy",
    "PIL": "pillow",
}

#: Platforms (sys.platform prefixes) where a module has no binary build at all.
UNSUPPORTED_PLATFORMS = {"gphoto2": ("win32",)}


def require(module_name, feature):
    """Import an optional module, or raise SkylightError saying which feature needs it.

    Parameters
    ----------
    module_name : str
        Import name, e.g. ``"gphoto2"``, ``"serial"``, ``"colour"``, ``"rawpy"``.
    feature : str
        What the caller was about to do, for the message, e.g. ``"Tethered capture"``.

    Returns
    -------
    module
        The imported module.

    Raises
    ------
    SkylightError
        When the module cannot be imported; the message names the feature, the module and its
        PyPI package, and what to do.
    """
    try:
        with warnings.catch_warnings():
            # colour-science warns at import that its plotting needs matplotlib: not used here.
            warnings.filterwarnings("ignore", message=".*Matplotlib.*", category=Warning)
            return importlib.import_module(module_name)
    except ImportError as err:
        top = module_name.split(".")[0]
        package = PYPI_NAMES.get(top, top)
        if sys.platform.startswith(UNSUPPORTED_PLATFORMS.get(top, ())):
            advice = (
                f"{package} has no build for {sys.platform}: use this feature on Linux or macOS"
            )
        else:
            advice = (
                f"install the skylight extension built for this platform (make extension), or "
                f"`pip install {package}` into the Python that runs skylight"
            )
        raise SkylightError(
            f"{feature} needs the Python module '{module_name}', which is unavailable on this "
            f"platform/installation ({err}): {advice}"
        ) from err
