"""Heading metrics, for tracks that measure the robot's heading (a two-light marker): the
odometry's heading error against the camera's, its statistics, and the constant angle between
the two (a marker mounted turned on the robot, or the log's heading convention)."""

from __future__ import annotations

import numpy as np


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles (rad) wrapped into [-pi, pi).

    Parameters
    ----------
    angle
        Angles (rad), any shape.
    """
    return (np.asarray(angle, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def heading_offset(reference: np.ndarray, measured: np.ndarray) -> float:
    """The constant angle (rad) from ``reference`` to ``measured``: the circular mean of their
    difference (robust to wrapping).

    Parameters
    ----------
    reference, measured
        (N,) headings (rad); NaN rows are ignored.
    """
    d = wrap_angle(np.asarray(measured, dtype=float) - np.asarray(reference, dtype=float))
    d = d[np.isfinite(d)]
    if len(d) == 0:
        return float("nan")
    return float(np.arctan2(np.mean(np.sin(d)), np.mean(np.cos(d))))


def heading_error_statistics(error: np.ndarray) -> dict[str, float]:
    """RMS, mean, and largest absolute heading error (rad; NaN when there is none).

    Parameters
    ----------
    error
        (N,) heading errors (rad), already wrapped; NaN rows are ignored.
    """
    e = np.asarray(error, dtype=float)
    e = e[np.isfinite(e)]
    if len(e) == 0:
        nan = float("nan")
        return {"rmse_rad": nan, "mean_rad": nan, "max_abs_rad": nan}
    return {"rmse_rad": float(np.sqrt(np.mean(e ** 2))), "mean_rad": float(np.mean(e)),
            "max_abs_rad": float(np.max(np.abs(e)))}
