"""How far the camera moved between two frames of the lit grid (before and after the runs).

``vass calibrate BEFORE --after AFTER`` calibrates BEFORE as usual, then fits the camera's pose
alone to each of the two grids with BEFORE's intrinsics (the lens does not change when the
tripod is knocked), the floor frame's origin pinned to the same lattice point.  Between the two
poses:

- the relative rotation ``R_after R_before^T`` (mrad, as a rotation vector in the camera's
  frame: x, y tilt the view, z turns it about the optical axis) and the optical centre's shift
  (mm);
- the image motion (px) of a point on the LED's plane seen at the image's centre and corners;
- what that motion means on the LED's plane (mm): where a track made with BEFORE's calibration
  puts an LED after the motion, against where it is.

The noise of that difference is the two pose-only fits' predicted position error on the LED's
plane added in quadrature; motion above :data:`SIGNIFICANT_SIGMAS` times it is reported as a
warning.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from calib.calibration import Calibration

#: Motion on the LED's plane above this many times its noise (the two pose fits' predicted
#: errors in quadrature) is reported: for Gaussian noise a 3-sigma excess happens once in 370.
SIGNIFICANT_SIGMAS = 3.0


@dataclass(frozen=True)
class PoseFit:
    """One grid's pose fitted with fixed intrinsics.

    Attributes
    ----------
    calibration
        The camera at that pose.
    noise_mm
        Predicted RMS position error on the LED's plane from the pose's uncertainty (mm).
    source
        Where the grid came from (calib.json's ``source`` description).
    """

    calibration: Calibration
    noise_mm: float
    source: dict


def _probe_pixels(size: tuple[int, int]) -> dict[str, np.ndarray]:
    """The image's centre and corners (px)."""
    width, height = size
    return {"centre": np.array([(width - 1) / 2, (height - 1) / 2]),
            "top_left": np.array([0.0, 0.0]), "top_right": np.array([width - 1.0, 0.0]),
            "bottom_left": np.array([0.0, height - 1.0]),
            "bottom_right": np.array([width - 1.0, height - 1.0])}


def relative_rotation(before: Calibration, after: Calibration) -> np.ndarray:
    """The rotation vector (rad, in the camera's frame) taking the camera from ``before`` to
    ``after`` (``R_after R_before^T``)."""
    relative = after.camera.pose.rotation @ before.camera.pose.rotation.T
    vector, _ = cv2.Rodrigues(relative)
    return vector.ravel()


def plane_motion(before: Calibration, after: Calibration, height: float
                 ) -> dict[str, tuple[float, float]]:
    """Per probe pixel (centre, corners): (image motion in px, error on the plane in mm) of a
    point on the plane ``height`` (m) above the floor seen there before the motion."""
    out = {}
    for name, uv in _probe_pixels(before.image_size).items():
        point = before.camera.to_plane(uv[None], height)
        moved = after.to_pixel(point)
        misplaced = before.camera.to_plane(moved, height)
        out[name] = (float(np.linalg.norm(moved - uv)),
                     float(1000 * np.linalg.norm((misplaced - point)[0, :2])))
    return out


def camera_motion(before: PoseFit, after: PoseFit, height: float) -> dict:
    """``calib.json``'s ``camera_motion``: how far the camera moved between the two grids.

    Parameters
    ----------
    before, after
        The two grids' poses, fitted with the same intrinsics and floor frame.
    height
        Height of the LED's plane (m).

    Returns
    -------
    dict
        ``rotation_mrad`` (angle), ``rotation_vector_mrad`` (camera frame), ``shift_mm`` (the
        optical centre's, floor frame), ``image_px`` and ``led_plane_mm`` (centre, corners,
        max), ``noise_mm``, ``significant`` and the ``after`` source.
    """
    vector = relative_rotation(before.calibration, after.calibration)
    motion = plane_motion(before.calibration, after.calibration, height)
    noise = float(np.hypot(before.noise_mm, after.noise_mm))
    worst_mm = max(mm for _, mm in motion.values())
    return {
        "after": after.source,
        "rotation_mrad": float(1000 * np.linalg.norm(vector)),
        "rotation_vector_mrad": [float(1000 * v) for v in vector],
        "shift_mm": [float(1000 * d) for d in after.calibration.camera.pose.position
                     - before.calibration.camera.pose.position],
        "image_px": {**{k: px for k, (px, _) in motion.items()},
                     "max": max(px for px, _ in motion.values())},
        "led_plane_mm": {**{k: mm for k, (_, mm) in motion.items()}, "max": worst_mm},
        "plane_height_m": float(height),
        "noise_mm": noise,
        "significant": bool(worst_mm > SIGNIFICANT_SIGMAS * noise),
    }


def motion_warning(motion: dict) -> str | None:
    """The warning for a significant motion, None otherwise."""
    if not motion["significant"]:
        return None
    return (f"the camera moved between the two grid frames: {motion['rotation_mrad']:.2f} mrad, "
            f"{motion['image_px']['centre']:.2f} px at the image centre "
            f"(up to {motion['image_px']['max']:.2f} px at the corners), so positions on the "
            f"LED's plane ({motion['plane_height_m']:g} m) are off by up to "
            f"{motion['led_plane_mm']['max']:.1f} mm (noise {motion['noise_mm']:.2f} mm); "
            "fix the mount, and track each run with the grid filmed nearest to it")


def fit_pose(image: np.ndarray, calibration: Calibration, source: dict, *, spacing: float,
             height: float, what: str,
             calibrate_image: Callable | None = None) -> PoseFit:
    """The pose alone fitted to the grid in ``image`` with ``calibration``'s intrinsics, the
    floor origin at the lattice point nearest where ``calibration`` sees its origin.

    Parameters
    ----------
    image
        The lit grid (as :func:`vass.grid_calibration.frames.load_lit_image` gives it).
    calibration
        The camera whose intrinsics are kept and whose floor frame is matched.
    source
        The image's description for calib.json.
    spacing
        Grid spacing (m).
    height
        Height of the plane of the predicted error (m).
    what
        The image's name for messages.
    calibrate_image
        The grid fit (default :func:`calib.grid.calibrate_image`).
    """
    from calib.grid import FitConfig
    from calib.grid import calibrate_image as default_fit

    fit = calibrate_image or default_fit
    origin_uv = calibration.to_pixel(np.zeros((1, 3)))[0]
    result = fit(image, calibration.intrinsics, spacing,
                 fit=FitConfig(refine=(), check_height=height),
                 origin=f"px:{origin_uv[0]:.2f},{origin_uv[1]:.2f}", what=what)
    stats = result.calibration.fit or {}
    noise = float(stats.get("predicted_error_mm", {}).get("plane_rms", 0.0))
    return PoseFit(result.calibration, noise, source)
