"""Tracking error of a controller: reference minus position, as the controller saw it (from its
log) and as it truly was (from the camera)."""

from __future__ import annotations

import numpy as np

from vass.metrics.ate import error_statistics


def tracking_errors(reference_xy: np.ndarray, position_xy: np.ndarray) -> np.ndarray:
    """``e = p_r - p`` (N, 2) (m), the paper's ``e1 = x_r - x, e2 = y_r - y``.

    Parameters
    ----------
    reference_xy
        (N, 2) reference positions ``p_r`` (m).
    position_xy
        (N, 2) positions ``p`` (m).
    """
    return np.asarray(reference_xy, dtype=float) - np.asarray(position_xy, dtype=float)


def compare_tracking(true_error: np.ndarray, logged_error: np.ndarray) -> dict[str, object]:
    """Statistics of the true (camera) and logged tracking errors and of their difference.

    Both errors must be expressed in the same frame (rows matched in time).

    Parameters
    ----------
    true_error
        (N, 2) tracking error measured by the camera (m).
    logged_error
        (N, 2) tracking error in the robot's log, same rows and frame (m).

    Returns
    -------
    dict
        ``camera`` and ``logged``: :func:`vass.metrics.ate.error_statistics` of each;
        ``difference``: the same for ``true - logged`` (how wrong the controller's own view was);
        ``rms_ratio``: camera RMS over logged RMS.
    """
    cam = error_statistics(true_error)
    logged = error_statistics(logged_error)
    diff = error_statistics(np.asarray(true_error) - np.asarray(logged_error))
    ratio = cam["rmse_m"] / logged["rmse_m"] if logged["rmse_m"] > 0 else float("nan")
    return {"camera": cam, "logged": logged, "difference": diff, "rms_ratio": float(ratio)}
