"""Odometry drift: the log's position minus the true one, in the frame the odometry started in."""

from __future__ import annotations

import numpy as np


def end_value(t: np.ndarray, values: np.ndarray, window_s: float = 1.0) -> np.ndarray:
    """Value of a slowly varying, noisy series at its last time, by a straight-line fit over the
    last ``window_s`` seconds (unbiased for a linearly growing drift, and averages the camera's
    per-frame noise down by about the square root of the rows in the window).

    Parameters
    ----------
    t
        (N,) times (s).
    values
        (N,) or (N, D) series.
    window_s
        Length of the fitted window (s); with fewer than 3 rows in it, the last row is returned.
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(values, dtype=float)
    sel = t >= t[-1] - window_s
    if sel.sum() < 3:
        return v[-1]
    tt = t[sel] - t[-1]
    design = np.stack([np.ones_like(tt), tt], axis=1)
    coef, *_ = np.linalg.lstsq(design, v[sel], rcond=None)
    return coef[0]


def drift_series(log_xy_in_camera: np.ndarray, camera_reference_xy: np.ndarray) -> np.ndarray:
    """Drift vectors (N, 2): odometry position (mapped into the camera frame through the frame
    the odometry started in) minus the camera's measure of the same body point (m).

    Parameters
    ----------
    log_xy_in_camera
        (N, 2) the log's positions in the camera frame, through the odometry's start frame (m).
    camera_reference_xy
        (N, 2) the camera's measure of the same body point (m).
    """
    return np.asarray(log_xy_in_camera, dtype=float) - np.asarray(camera_reference_xy, dtype=float)
