"""From a lit image of the floor grid to a :class:`calib.Calibration`: detect, choose the floor
frame, fit, and gather the statistics ``calib.json`` reports."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from calib.calibration import Calibration
from calib.camera import Intrinsics
from calib.grid.detect import GridDetection, GridDetectionConfig, detect_grid
from calib.grid.fit import CameraFit, FitConfig, fit_camera
from calib.grid.floor_frame import DEFAULT_ORIGIN, origin_index
from vass_base.errors import InputError

DETECTION_METHOD = "tape-line profiles, local line fits intersected"


@dataclass(frozen=True)
class GridCalibration:
    """The result of :func:`calibrate_image`.

    Attributes
    ----------
    calibration
        The camera and its fit statistics, ready to save as ``calib.json``.
    detection
        The detected grid.
    fit
        The camera fit (residuals, covariance).
    origin
        Lattice index (in ``detection.indices``) of the floor frame's origin.
    """

    calibration: Calibration
    detection: GridDetection
    fit: CameraFit
    origin: tuple[int, int]


def calibrate_image(image: np.ndarray, intrinsics: Intrinsics, spacing: float,
                    detection: GridDetectionConfig | None = None, fit: FitConfig | None = None,
                    origin: str = DEFAULT_ORIGIN, what: str = "the image") -> GridCalibration:
    """Calibrate a camera from one lit image of the taped floor grid.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) array
        The lit grid (RGB if colour).
    intrinsics
        Starting camera (profile); also fixes the expected image size.
    spacing
        Grid spacing (m).
    detection, fit
        Options of the two stages.
    origin
        Floor-frame origin (see :mod:`calib.grid.floor_frame`).
    what
        Name of the image in error messages.
    """
    if not (np.isfinite(spacing) and spacing > 0):
        raise InputError(f"grid spacing must be a positive length in metres, got {spacing}")
    found = detect_grid(image, intrinsics, detection, what=what)
    o = origin_index(origin, found.indices, found.uv, found.image_size)
    result = fit_camera(found.indices, found.uv, spacing, intrinsics, fit, origin=o)
    stats = dict(result.stats)
    stats.update({
        "floor_frame": {"origin": origin, "origin_lattice_index": list(o),
                        "axes": "x along the grid lines closest to image +u, y towards the "
                                "image top, z up"},
        "detection": {"method": DETECTION_METHOD,
                      "centre_method": (detection or GridDetectionConfig()).centre_method,
                      "tape_polarity": "bright" if found.polarity > 0 else "dark",
                      "tape_width_px": found.tape_width_px, "cell_px": found.cell_px,
                      "n_candidates": int(len(found.candidates)),
                      "n_intersections": int(len(found.indices))},
    })
    points = [[int(i), int(j), round(float(u), 4), round(float(v), 4), bool(ok)]
              for (i, j), (u, v), ok in zip(found.indices - np.asarray(o), found.uv,
                                            result.inliers, strict=True)]
    calibration = Calibration(camera=result.camera, grid_spacing=float(spacing), fit=stats,
                              extra={"grid_points": {"columns": ["i", "j", "u", "v", "used"],
                                                     "rows": points}})
    return GridCalibration(calibration=calibration, detection=found, fit=result, origin=o)
