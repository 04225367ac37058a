"""Deprecated: calibration lives in :mod:`core.calibration` (one module for every caller).

``calibrate_to_illuminance``, ``calibrate_to_gray_card`` and ``Calibration`` stay importable from
``core.fisheye`` for one release; each call warns and runs the one calibration.
"""

import numpy as np

from ..calibration import CalibrationRecord as Calibration
from ..deprecation import warn_deprecated
from .. import calibration

__all__ = ["Calibration", "calibrate_to_gray_card", "calibrate_to_illuminance"]


def calibrate_to_illuminance(model, rgb, measured_lux, normal=None):
    """Deprecated: :func:`core.calibration.calibrate_to_illuminance` with the same arguments."""
    warn_deprecated("core.fisheye.calibrate_to_illuminance",
                    "core.calibration.calibrate_to_illuminance")
    return calibration.calibrate_to_illuminance(model, rgb, measured_lux, normal)


def calibrate_to_gray_card(model, rgb, region, measured_cd_m2):
    """Deprecated: :func:`core.calibration.calibrate_to_luminance`; ``region`` here is
    (row0, row1, col0, col1) [px, ends exclusive] or an (H, W) boolean mask."""
    warn_deprecated("core.fisheye.calibrate_to_gray_card with ROW0,ROW1,COL0,COL1",
                    f"core.calibration.calibrate_to_luminance with "
                    f"{calibration.REGION_SYNTAX}")
    if not (isinstance(region, np.ndarray) and region.dtype == bool):
        region = calibration.region_from_rows_columns(region)
    return calibration.calibrate_to_luminance(model, rgb, measured_cd_m2, region)
