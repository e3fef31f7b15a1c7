"""Floor-grid calibration: tape-line detection, lattice indexing, camera fit and statistics.

Geometry and numerics only (no file I/O, no plotting).  :func:`calibrate_image` runs it all on
one lit image; :func:`detect_grid` and :func:`fit_camera` are the two stages.
"""

from calib.grid.detect import GridDetection, GridDetectionConfig, detect_grid
from calib.grid.fit import CameraFit, FitConfig, fit_camera
from calib.grid.floor_frame import DEFAULT_ORIGIN, origin_index
from calib.grid.image_calibration import GridCalibration, calibrate_image

__all__ = ["CameraFit", "DEFAULT_ORIGIN", "GridDetectionConfig", "FitConfig", "GridCalibration",
           "GridDetection", "calibrate_image", "detect_grid", "fit_camera", "origin_index"]
