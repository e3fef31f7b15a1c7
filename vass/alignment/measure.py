"""The log measured against the camera once they are aligned: ATE, RPE, the odometry's drift
from the frame it started in (with its sigma), the true and the logged tracking error per
cycle, chattering, and the aligned table.  Numbers only (NaN where one cannot be computed);
:mod:`vass.alignment.report` turns them into ``alignment.json``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from vass.alignment.drift import drift_jacobian
from vass.alignment.fit import JointFit, JointFitOptions
from vass.alignment.geometry import rotate
from vass.alignment.odometry_model import RigidLog, SkidSteerOdometry
from vass.alignment.options import AlignOptions
from vass.formats.track_csv import has_heading
from vass.logs import RobotLog
from vass.metrics import (
    chattering,
    compare_tracking,
    end_value,
    error_statistics,
    heading_error_statistics,
    heading_offset,
    pose_error_statistics,
    rotation_rpe_statistics,
    rpe_statistics,
    travelled_distance,
    wrap_angle,
)

#: The camera's noise per axis when the track gives no sigma (m): the tracker's typical figure.
DEFAULT_NOISE_M = 5e-4
#: Huber weight below which a row counts as an outlier in the report: its residual is more than
#: twice the threshold, ~3.6 robust sigmas (the Huber fit down-weights any row beyond 1.3).
OUTLIER_WEIGHT = 0.5
#: Commands and measured speeds whose chattering is reported when the log has them.
CHATTER_COLUMNS = ("v_r", "omega_r", "v", "omega")


@dataclass(frozen=True)
class HeadingErrors:
    """The odometry's heading measured against the camera's (rad).

    Attributes
    ----------
    camera_theta
        (N,) the camera's heading of each row used (floor frame): the measured one, or the
        track's prediction where it measured none (NaN where it has none at all); what
        ``camera.tum`` and the ROS bag carry.
    camera_sigma_theta
        (N,) its standard deviation (rad; NaN where the track gives none).
    measured
        (N,) whether the row's heading was measured (``heading_flag`` ok or swap_repaired).
    error
        (N,) the log's heading in the odometry's own frame minus the camera's measured one
        (wrapped; NaN where none was measured): how far the odometry's heading has drifted.
    offset_rad, offset_sigma_rad
        The error at the first row, before the odometry has drifted (straight-line fit over
        the first drift window): the marker's own angle on the robot (or the log's heading
        convention), and its standard deviation.
    end_rad, end_sigma_rad
        The error at the end of the overlap (straight-line fit over the drift window) and its
        standard deviation (the camera's heading noise averaged over the window, with the
        odometry frame's rotation uncertainty).
    best_fit
        Statistics of the log's heading in the best-fit (ATE) frame minus the camera's measured
        one (rad): the heading part of the ATE.
    rpe_distance, rpe_time
        The RPE in rotation over each distance and time window (see
        :func:`vass.metrics.rotation_rpe_statistics`), on the measured headings.
    pose_ape
        evo's APE of ``log_aligned.tum`` against ``camera.tum`` (best-fit frame, every row
        with a heading; see :func:`vass.metrics.pose_error_statistics`).
    """

    camera_theta: np.ndarray
    camera_sigma_theta: np.ndarray
    measured: np.ndarray
    error: np.ndarray
    offset_rad: float
    offset_sigma_rad: float
    end_rad: float
    end_sigma_rad: float
    best_fit: dict[str, float]
    rpe_distance: list[dict[str, Any]]
    rpe_time: list[dict[str, Any]]
    pose_ape: dict[str, float]


@dataclass(frozen=True)
class AlignmentMetrics:
    """What :func:`measure` found (lengths m, times s; NaN where not computable).

    Attributes
    ----------
    ate
        Error statistics of the log's LED against the camera's, best-fit frame
        (``rmse_m, mean_m, median_m, std_m, max_m``).
    rpe_headline, rpe_distance, rpe_time
        Relative error over the headline window, and over each distance and time window.
    drift_end_xy_m, drift_end_cov
        Odometry drift at the end of the overlap in the log's frame (m) and its covariance
        (m^2).
    drift_end_time_s
        Log time of that end (s).
    cycles
        One entry per phase of the run.
    tracking_error
        True (camera) against logged tracking error over the whole overlap (None without a
        reference in the log).
    chattering
        Chattering of each command and measured speed the log has.
    rows, overlap
        Row counts and the overlap's span.
    aligned
        One row per camera row used: both paths, errors, drift, tracking errors.
    heading
        The odometry's heading against the camera's, when the track measures a heading
        (a two-light marker's ``theta``); None otherwise.
    """

    ate: dict[str, float]
    rpe_headline: dict[str, Any]
    rpe_distance: list[dict[str, Any]]
    rpe_time: list[dict[str, Any]]
    drift_end_xy_m: np.ndarray
    drift_end_cov: np.ndarray
    drift_end_time_s: float
    cycles: list[dict[str, Any]]
    tracking_error: dict[str, Any] | None
    chattering: dict[str, Any]
    rows: dict[str, int]
    overlap: dict[str, float]
    aligned: pd.DataFrame
    heading: HeadingErrors | None = None

    @property
    def drift_end_m(self) -> float:
        """|drift| at the end (m)."""
        return float(np.hypot(*self.drift_end_xy_m))

    @property
    def drift_end_sigma_m(self) -> float:
        """Standard deviation of the drift vector at the end (m): sqrt of the covariance's
        trace."""
        return float(np.sqrt(np.trace(self.drift_end_cov)))


def measure(table: pd.DataFrame, rows: np.ndarray, t: np.ndarray, c: np.ndarray,
            tau: np.ndarray, robot_log: RobotLog, log_model: RigidLog | SkidSteerOdometry,
            fit: JointFit, best: JointFit, fit_opts: JointFitOptions, opts: AlignOptions,
            warnings: list[str]) -> AlignmentMetrics:
    """Every metric of the log against the camera on the final rows (NaN where one cannot be
    computed, e.g. an RPE window longer than the run), and the aligned table.

    Parameters
    ----------
    table
        The camera track (``read_track``'s table).
    rows
        Indices into ``table`` of the rows used.
    t, c, tau
        Their video times (s), camera positions (m) and log times (s from the log's start).
    robot_log, log_model
        The log and the model of it the fit chose.
    fit, best
        The joint fit (odometry frame, lever arm, time mapping) and the best rigid fit of the
        log as recorded (the ATE's frame).
    fit_opts, opts
        The fit's and the alignment's options.
    warnings
        Appended to (phases that do not meet the log's clock).
    """
    data = robot_log.table
    trajectory = log_model.trajectory
    tr = best.transform
    arm = fit.lever_arm
    p, theta = trajectory.at(tau)
    led_log = tr.scale * p + (rotate(theta, np.broadcast_to(arm, p.shape))
                              if theta is not None else 0.0)
    q = tr.translation + rotate(tr.rotation, led_log)  # the log's LED, best-fit frame
    ate_err = c - q
    ate = error_statistics(ate_err)
    weights_used = _robust_weights_on(best, t, c, q)

    # the odometry's own frame, from the joint fit of the corrected log (for the rigid model,
    # the best-fit frame); the corrected heading is the best estimate of the true one
    odo = fit.transform
    state = log_model.evaluate(tau, np.array(list(fit.odometry_parameters.values())))
    heading_cam = None if state.theta is None else state.theta + odo.rotation
    cam_ref = c - (rotate(heading_cam, np.broadcast_to(arm, c.shape))
                   if heading_cam is not None else 0.0)  # the camera's reference point
    odo_ref = odo.apply(p)
    # the drift in the log's frame (m), in two parts: the log against the model's corrected
    # path (smooth, exact at any row) and the camera against that path (the fit's residual:
    # noise and what the model misses)
    drift_model = odo.scale * (p - state.p)
    drift_residual = rotate(-odo.rotation, odo.apply(state.p) - cam_ref)
    drift_log = drift_model + drift_residual
    log_clock = trajectory.t0 + tau
    drift_end = drift_end_value(log_clock, drift_model, drift_residual, opts.drift_end_window_s)
    drift_sigma = _drift_end_sigma(fit, t[-1], c[-1], log_clock, opts.drift_end_window_s,
                                   float(np.nanmedian(table["sigma_x"])) if
                                   np.isfinite(table["sigma_x"]).any() else DEFAULT_NOISE_M)

    cols = {name: np.interp(tau, trajectory.t, data[name].to_numpy(dtype=float))
            for name in ("x_r", "y_r") if name in data.columns}
    has_ref = len(cols) == 2
    if has_ref:
        ref_log = np.stack([cols["x_r"], cols["y_r"]], axis=1)
        ref_cam = odo.apply(ref_log)
        err_true = rotate(-odo.rotation, ref_cam - cam_ref)  # log frame, m
        err_logged = tr.scale * (ref_log - p)
    else:
        ref_cam = np.full_like(c, np.nan)
        err_true = err_logged = np.full_like(c, np.nan)

    heading = np.full(len(t), np.nan) if theta is None else tr.apply_heading(theta)
    heading_errors = _heading_errors(table, rows, theta, odo.rotation, fit, log_clock, opts,
                                     HeadingRows(c, q, heading, t))

    phases = _phase_windows(robot_log, log_clock, warnings)
    phase_of = np.full(len(t), "", dtype=object)
    for name, lo, hi in phases:
        phase_of[(log_clock >= lo) & (log_clock < hi)] = name

    rpe_dist = rpe_statistics(c, q, travelled_distance(c), opts.rpe_distances_m)
    rpe_time = rpe_statistics(c, q, t, opts.rpe_times_s)
    headline = rpe_statistics(c, q, travelled_distance(c), (opts.rpe_window_m,))[0]

    cycles = []
    log_t = data["t"].to_numpy(dtype=float)
    for name, lo, hi in phases:
        sel = (log_clock >= lo) & (log_clock < hi)
        entry: dict[str, Any] = {"name": name, "start_s": lo, "end_s": hi, "rows": int(sel.sum())}
        if sel.sum() >= 3:
            entry["ate"] = error_statistics(ate_err[sel])
            entry["ate_rmse_m"] = entry["ate"]["rmse_m"]
            end = drift_end_value(log_clock[sel], drift_model[sel], drift_residual[sel],
                                  opts.drift_end_window_s)
            entry["odometry_drift_end_m"] = float(np.hypot(*end))
            entry["odometry_drift_end_xy_m"] = [float(v) for v in end]
            if has_ref:
                entry["tracking_error"] = compare_tracking(err_true[sel], err_logged[sel])
            measured_in = sel & np.isfinite(heading_errors.error) \
                if heading_errors is not None else np.zeros(0, dtype=bool)
            if measured_in.sum() >= 3:
                entry["odometry_heading_error"] = {
                    **heading_error_statistics(heading_errors.error[measured_in]),
                    "end_rad": float(end_value(log_clock[measured_in],
                                               heading_errors.error[measured_in],
                                               opts.drift_end_window_s))}
        in_log = (log_t >= lo) & (log_t < hi)
        entry["chattering"] = {col: chattering(log_t[in_log], data[col].to_numpy()[in_log],
                                               opts.chattering_cutoff_hz)
                               for col in CHATTER_COLUMNS if col in data.columns}
        cycles.append(entry)

    aligned = pd.DataFrame({
        "frame": table["frame"].to_numpy()[rows], "t": t, "t_log": log_clock,
        "phase": phase_of, "camera_x": c[:, 0], "camera_y": c[:, 1],
        "log_led_x": q[:, 0], "log_led_y": q[:, 1], "log_heading": heading,
        "error_x": ate_err[:, 0], "error_y": ate_err[:, 1], "error": np.hypot(*ate_err.T),
        "robust_weight": weights_used,
        "sigma_x": table["sigma_x"].to_numpy(dtype=float)[rows],
        "sigma_y": table["sigma_y"].to_numpy(dtype=float)[rows],
        "camera_ref_x": cam_ref[:, 0], "camera_ref_y": cam_ref[:, 1],
        "odometry_x": odo_ref[:, 0], "odometry_y": odo_ref[:, 1],
        "drift_x": drift_log[:, 0], "drift_y": drift_log[:, 1],
        "drift": np.hypot(*drift_log.T),
        "reference_x": ref_cam[:, 0], "reference_y": ref_cam[:, 1],
        "tracking_error_camera_x": err_true[:, 0], "tracking_error_camera_y": err_true[:, 1],
        "tracking_error_camera": np.hypot(*err_true.T),
        "tracking_error_logged_x": err_logged[:, 0], "tracking_error_logged_y": err_logged[:, 1],
        "tracking_error_logged": np.hypot(*err_logged.T),
    })
    if heading_errors is not None:
        aligned["camera_theta"] = heading_errors.camera_theta
        aligned["camera_sigma_theta"] = heading_errors.camera_sigma_theta
        aligned["heading_measured"] = heading_errors.measured
        aligned["odometry_heading_error"] = heading_errors.error
    return AlignmentMetrics(
        ate=ate, rpe_headline=headline, rpe_distance=rpe_dist, rpe_time=rpe_time,
        drift_end_xy_m=np.asarray(drift_end, dtype=float), drift_end_cov=drift_sigma,
        drift_end_time_s=float(log_clock[-1]), cycles=cycles,
        tracking_error=compare_tracking(err_true, err_logged) if has_ref else None,
        chattering={col: chattering(log_t, data[col].to_numpy(), opts.chattering_cutoff_hz)
                    for col in CHATTER_COLUMNS if col in data.columns},
        rows={"track": int(len(table)), "track_usable": int(table["usable"].sum()),
              "used": int(len(t)), "outliers": int((weights_used < OUTLIER_WEIGHT).sum()),
              "log": int(len(data))},
        overlap={"video_start_s": float(t[0]), "video_end_s": float(t[-1]),
                 "log_start_s": float(log_clock[0]), "log_end_s": float(log_clock[-1]),
                 "duration_s": float(t[-1] - t[0])},
        aligned=aligned, heading=heading_errors)


def drift_end_value(log_clock: np.ndarray, drift_model: np.ndarray, drift_residual: np.ndarray,
                    window_s: float) -> np.ndarray:
    """The odometry's drift at the last row (m, log frame): the model part there, plus the
    residual part by a straight line over the last ``window_s`` (which averages the camera's
    noise down).

    A straight line through the whole drift would be biased: the drift vector turns with the
    robot (a heading error of 0.2 rad makes a drift of ~170 mm on a 1 m circle, which turns at
    the robot's 0.25 rad/s), and a line over the last second misses its curvature by
    ``|d| omega^2 / 12``, ~0.9 mm.  The model part is exact at any row; only the camera's
    residual needs the averaging, and it has no such curvature.

    Parameters
    ----------
    log_clock
        (N,) the rows' log times (s).
    drift_model, drift_residual
        (N, 2) the log against the model's corrected path, and the camera's residual against
        that path, both in the log's frame (m).
    window_s
        Window of the straight-line fit (s).
    """
    return np.asarray(drift_model[-1], dtype=float) + end_value(log_clock, drift_residual,
                                                                window_s)


def _drift_end_sigma(fit: JointFit, video_t_end: float, camera_end: np.ndarray,
                     log_clock: np.ndarray, window_s: float, noise_m: float) -> np.ndarray:
    """Covariance (2, 2) of the drift at the end, in the log's frame (m^2): the fit's
    covariance propagated to the last row (:func:`vass.alignment.drift.drift_jacobian`), plus
    the camera noise left by the straight-line fit over the last window.
    """
    g = drift_jacobian(fit.model, fit.x, video_t_end, camera_end)
    cov = g @ np.nan_to_num(fit.covariance) @ g.T
    rows = int(np.sum(log_clock >= log_clock[-1] - window_s))
    # intercept of a straight line at the window's end: variance 4 sigma^2 / n
    cov += np.eye(2) * (4.0 * noise_m ** 2 / max(rows, 1))
    return cov


def _robust_weights_on(fit: JointFit, t: np.ndarray, c: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Huber weight of each final row (1 for inliers), from its residual and the threshold."""
    if not np.isfinite(fit.huber_threshold_m):
        return np.ones(len(t))
    r = np.abs(c - q).max(axis=1)
    return np.minimum(1.0, fit.huber_threshold_m / np.maximum(r, 1e-300))


def _phase_windows(robot_log: RobotLog, log_clock: np.ndarray, warnings: list[str]
                   ) -> list[tuple[str, float, float]]:
    """Phases on the log's clock: the run's, or the whole overlap as one.

    Phases are on the log's clock; when none of them meets the log's span (a log re-stamped
    with an epoch clock, say) they are taken as relative to the log's first row.
    """
    if not robot_log.phases:
        return [("run", float(log_clock[0]), float(log_clock[-1]) + 1e-9)]
    t = robot_log.table["t"].to_numpy(dtype=float)
    shift = 0.0
    if all(ph.end_s <= t[0] or ph.start_s >= t[-1] for ph in robot_log.phases):
        shift = float(t[0])
        warnings.append("the phases in meta.json do not meet the log's clock; they are taken as "
                        "relative to the log's first row")
    out = []
    for i, ph in enumerate(robot_log.phases):
        last = i == len(robot_log.phases) - 1
        out.append((ph.name, ph.start_s + shift, ph.end_s + shift + (1e-9 if last else 0.0)))
    return out


@dataclass(frozen=True)
class HeadingRows:
    """The rows' positions and headings that the heading metrics compare (best-fit frame).

    Attributes
    ----------
    camera_xy, log_xy
        (N, 2) the camera's position and the log's (its LED), best-fit frame (m).
    log_heading
        (N,) the log's heading in the best-fit frame (rad).
    video_t
        (N,) the rows' video times (s).
    """

    camera_xy: np.ndarray
    log_xy: np.ndarray
    log_heading: np.ndarray
    video_t: np.ndarray


def _heading_errors(table: pd.DataFrame, rows: np.ndarray, log_theta: np.ndarray | None,
                    odometry_rotation: float, fit: JointFit, log_clock: np.ndarray,
                    opts: AlignOptions, best: HeadingRows) -> HeadingErrors | None:
    """The odometry's heading error, its RPE in rotation and the pose APE of the exports, when
    both the track (``theta``) and the log have headings; only measured headings count (see
    :func:`vass.formats.track_csv.measured_heading_rows`)."""
    from vass.formats.track_csv import measured_heading_rows

    if log_theta is None or not has_heading(table):
        return None
    measured_all, sigma_all = measured_heading_rows(table)
    camera = measured_all[rows]
    if not np.isfinite(camera).any():
        return None
    window_s = opts.drift_end_window_s
    track_theta = table["theta"].to_numpy(dtype=float)[rows]
    track_sigma = (table["sigma_theta"].to_numpy(dtype=float)[rows]
                   if "sigma_theta" in table.columns else np.full(len(rows), np.nan))
    measured = np.isfinite(camera)
    error = wrap_angle(log_theta + odometry_rotation - camera)
    finite = np.isfinite(error)
    end = float(end_value(log_clock[finite], error[finite], window_s))
    sigma_cam = sigma_all[rows]
    in_window = finite & (log_clock >= log_clock[finite][-1] - window_s)
    noise = float(np.nanmedian(sigma_cam[in_window])) if np.isfinite(
        sigma_cam[in_window]).any() else 0.0
    # intercept of a straight line at the window's end: variance 4 sigma^2 / n
    end_var = 4.0 * noise ** 2 / max(int(in_window.sum()), 1) \
        + fit.sigma.get("rotation_rad", 0.0) ** 2
    # at the first row the odometry has not drifted yet: what error there is then is the
    # marker's own angle on the robot (or the log's heading convention); a straight line over
    # the first window, taken at its start, as the end's (the heading error grows from the
    # first row: a mean over the window would count a second of its drift)
    start = finite & (log_clock <= log_clock[finite][0] + window_s)
    centre = heading_offset(camera[start], (log_theta + odometry_rotation)[start])
    offset = float(centre + end_value(-log_clock[start][::-1],
                                      wrap_angle(error[start] - centre)[::-1], window_s))
    offset_var = 4.0 * noise ** 2 / max(int(start.sum()), 1) \
        + fit.sigma.get("rotation_rad", 0.0) ** 2
    distance = travelled_distance(best.camera_xy)
    return HeadingErrors(
        camera_theta=track_theta, camera_sigma_theta=track_sigma, measured=measured,
        error=error, offset_rad=offset, offset_sigma_rad=float(np.sqrt(offset_var)),
        end_rad=end, end_sigma_rad=float(np.sqrt(end_var)),
        best_fit=heading_error_statistics(wrap_angle(best.log_heading - camera)),
        rpe_distance=rotation_rpe_statistics(camera, best.log_heading, distance,
                                             opts.rpe_distances_m),
        rpe_time=rotation_rpe_statistics(camera, best.log_heading, best.video_t,
                                         opts.rpe_times_s),
        pose_ape=pose_error_statistics(best.camera_xy, track_theta, best.log_xy,
                                       best.log_heading))
