"""Heading metrics, for tracks that measure the robot's heading (a two-light marker): the
odometry's heading error against the camera's, its statistics, and the constant angle between
the two (a marker mounted turned on the robot, or the log's heading convention)."""

from __future__ import annotations

import numpy as np

from vass.geometry import wrap_angle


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


def relative_rotation_errors(camera_theta: np.ndarray, log_theta: np.ndarray, axis: np.ndarray,
                             window: float) -> np.ndarray:
    """Rotation errors (rad, wrapped) over windows of ``window`` along ``axis``: for each row
    ``i`` and the first row ``j`` at least ``window`` later, the log's heading change minus the
    camera's, ``(theta_log_j - theta_log_i) - (theta_cam_j - theta_cam_i)``.  The rotational
    part of the RPE (for planar poses, evo's ``angle_rad`` of the relative pose error); pairs
    with a heading missing (NaN) at either end are left out.

    Parameters
    ----------
    camera_theta, log_theta
        (N,) headings (rad) of the same rows; a constant offset between them cancels.
    axis
        (N,) non-decreasing time (s) or travelled distance (m).
    window
        Window length along ``axis`` (s or m).
    """
    from vass.metrics.rpe import window_pairs

    i, j = window_pairs(axis, window)
    c = np.asarray(camera_theta, dtype=float)
    q = np.asarray(log_theta, dtype=float)
    e = wrap_angle((q[j] - q[i]) - (c[j] - c[i]))
    return e[np.isfinite(e)]


def rotation_rpe_statistics(camera_theta: np.ndarray, log_theta: np.ndarray, axis: np.ndarray,
                            windows: tuple[float, ...]) -> list[dict[str, float]]:
    """Statistics of :func:`relative_rotation_errors` for each window: ``window``, ``pairs`` and
    those of :func:`heading_error_statistics` in rad, with the RMS also in degrees.

    Parameters
    ----------
    camera_theta, log_theta, axis
        As for :func:`relative_rotation_errors`.
    windows
        Window lengths along ``axis`` (s or m).
    """
    out = []
    for window in windows:
        e = relative_rotation_errors(camera_theta, log_theta, axis, window)
        stats = heading_error_statistics(e)
        out.append({"window": float(window), "pairs": int(len(e)), **stats,
                    "rmse_deg": float(np.degrees(stats["rmse_rad"]))})
    return out


def pose_errors(camera_xy: np.ndarray, camera_theta: np.ndarray, log_xy: np.ndarray,
                log_theta: np.ndarray) -> dict[str, np.ndarray]:
    """Per-row errors of planar poses, log against camera, as evo's APE takes them on SE(3)
    poses with ``E = inv(P_camera) P_log``: ``translation`` ``|t_E|`` (m), ``angle`` the
    rotation angle of ``R_E`` (rad, evo's ``angle_rad``), ``rotation`` ``||R_E - I||_F`` (evo's
    ``rotation_part``, unitless: ``2 sqrt(1 - cos angle)`` for a rotation about z) and
    ``full`` ``||E - I||_F`` (evo's ``full_transformation``: ``sqrt(translation^2 +
    rotation^2)``, m mixed with unitless, as evo has it).

    Parameters
    ----------
    camera_xy
        (N, 2) the camera's positions (m).
    camera_theta
        (N,) its headings (rad).
    log_xy
        (N, 2) the log's positions (m).
    log_theta
        (N,) its headings (rad).
    """
    d = np.asarray(log_xy, dtype=float) - np.asarray(camera_xy, dtype=float)
    translation = np.hypot(d[:, 0], d[:, 1])
    angle = np.abs(wrap_angle(np.asarray(log_theta, dtype=float)
                              - np.asarray(camera_theta, dtype=float)))
    rotation = 2.0 * np.sqrt(1.0 - np.cos(angle))
    return {"translation": translation, "angle": angle, "rotation": rotation,
            "full": np.sqrt(translation ** 2 + rotation ** 2)}


def pose_error_statistics(camera_xy: np.ndarray, camera_theta: np.ndarray, log_xy: np.ndarray,
                          log_theta: np.ndarray) -> dict[str, float]:
    """RMSE, mean and max of each of :func:`pose_errors` (``translation_rmse_m``,
    ``angle_rmse_rad``, ``angle_rmse_deg``, ``rotation_part_rmse``, ``full_rmse`` ...), over the
    rows where both headings are finite; ``rows`` says how many.

    Parameters
    ----------
    camera_xy, camera_theta, log_xy, log_theta
        As for :func:`pose_errors`.
    """
    ok = np.isfinite(np.asarray(camera_theta, dtype=float)) & np.isfinite(
        np.asarray(log_theta, dtype=float))
    errors = pose_errors(np.asarray(camera_xy)[ok], np.asarray(camera_theta)[ok],
                         np.asarray(log_xy)[ok], np.asarray(log_theta)[ok])
    names = {"translation": "translation_{}_m", "angle": "angle_{}_rad",
             "rotation": "rotation_part_{}", "full": "full_{}"}
    out: dict[str, float] = {"rows": int(ok.sum())}
    for key, pattern in names.items():
        e = errors[key]
        finite = len(e) > 0
        out[pattern.format("rmse")] = float(np.sqrt(np.mean(e ** 2))) if finite else float("nan")
        out[pattern.format("mean")] = float(np.mean(e)) if finite else float("nan")
        out[pattern.format("max")] = float(np.max(e)) if finite else float("nan")
    out["angle_rmse_deg"] = float(np.degrees(out["angle_rmse_rad"]))
    return out
