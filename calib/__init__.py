"""Camera geometry for overhead trajectory ground truth.

The camera model (intrinsics, lens distortion, rolling shutter, pose over the floor), the mapping
between pixels and metres on any horizontal plane, floor-grid detection and fitting, and the
calibration file.  Imports nothing from ``sim`` or ``vass``.

The names below are imported when first used (PEP 562), so that a light module of this package
(:mod:`calib.marker`, say) can be imported without loading OpenCV.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__all__ = ["Calibration", "Camera", "Intrinsics", "LensDistortion", "Pose",
           "DEFAULT_CAMERA", "LED_HEIGHT_M", "builtin_camera", "load_intrinsics"]

_EXPORTS = {
    "Calibration": "calib.calibration", "Camera": "calib.camera", "Intrinsics": "calib.camera",
    "LensDistortion": "calib.lens", "Pose": "calib.pose", "DEFAULT_CAMERA": "calib.profiles",
    "LED_HEIGHT_M": "calib.marker", "builtin_camera": "calib.profiles",
    "load_intrinsics": "calib.profiles",
}


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'calib' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
