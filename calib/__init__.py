"""Camera geometry for overhead trajectory ground truth.

The camera model (intrinsics, lens distortion, rolling shutter, pose over the floor), the mapping
between pixels and metres on any horizontal plane, floor-grid detection and fitting, and the
calibration file.  Imports nothing from ``sim`` or ``vass``.
"""

from calib.calibration import Calibration
from calib.camera import Camera, Intrinsics
from calib.lens import LensDistortion
from calib.pose import Pose
from calib.profiles import DEFAULT_CAMERA, builtin_camera, load_intrinsics

__all__ = ["Calibration", "Camera", "Intrinsics", "LensDistortion", "Pose",
           "DEFAULT_CAMERA", "builtin_camera", "load_intrinsics"]
