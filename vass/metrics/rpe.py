"""Relative position error over distance and time windows.

The camera sees a point, not a pose, so the relative error is taken on displacements: for each
row ``i`` and the first row ``j`` at least ``window`` later (in travelled distance or in time),
``|(c_j - c_i) - (q_j - q_i)|`` with ``c`` the camera's and ``q`` the aligned log's positions.
This is the translational part of the usual RPE with the pose deltas replaced by displacements,
which does not need the camera to know the heading.  It is insensitive to a constant offset and
measures how the error grows over a window of the given size.
"""

from __future__ import annotations

import numpy as np

from vass.metrics.ate import error_statistics


def travelled_distance(xy: np.ndarray) -> np.ndarray:
    """Cumulative path length along (N, 2) positions, starting at 0 (m).

    Parameters
    ----------
    xy
        (N, 2) positions (m).
    """
    steps = np.hypot(*np.diff(np.asarray(xy, dtype=float), axis=0).T)
    return np.concatenate([[0.0], np.cumsum(steps)])


def window_pairs(axis: np.ndarray, window: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs ``(i, j)``: ``j`` is the first index with ``axis[j] >= axis[i] + window``.

    ``axis`` is non-decreasing (time in s, or travelled distance in m).

    Parameters
    ----------
    axis
        (N,) non-decreasing time (s) or travelled distance (m).
    window
        Window length along ``axis`` (s or m).
    """
    axis = np.asarray(axis, dtype=float)
    j = np.searchsorted(axis, axis + window, side="left")
    keep = j < len(axis)
    i = np.flatnonzero(keep)
    return i, j[keep]


def relative_errors(camera_xy: np.ndarray, aligned_xy: np.ndarray, axis: np.ndarray,
                    window: float) -> np.ndarray:
    """Displacement errors (P, 2) over windows of ``window`` along ``axis``.

    Parameters
    ----------
    camera_xy
        (N, 2) camera positions (m).
    aligned_xy
        (N, 2) the aligned log's positions at the same rows (m).
    axis
        (N,) non-decreasing time (s) or travelled distance (m).
    window
        Window length along ``axis`` (s or m).
    """
    i, j = window_pairs(axis, window)
    c = np.asarray(camera_xy, dtype=float)
    q = np.asarray(aligned_xy, dtype=float)
    return (c[j] - c[i]) - (q[j] - q[i])


def rpe_statistics(camera_xy: np.ndarray, aligned_xy: np.ndarray, axis: np.ndarray,
                   windows: tuple[float, ...]) -> list[dict[str, float]]:
    """Statistics of :func:`relative_errors` for each window (``window`` plus those of
    :func:`vass.metrics.ate.error_statistics`).

    Parameters
    ----------
    camera_xy, aligned_xy, axis
        As for :func:`relative_errors`.
    windows
        Window lengths along ``axis`` (s or m).
    """
    out = []
    for window in windows:
        stats = error_statistics(relative_errors(camera_xy, aligned_xy, axis, window))
        out.append({"window": float(window), **stats})
    return out
