"""A robot's position and heading from its marker's lights, frame by frame.

Each light's floor-frame position comes from its own ray met with its own plane (lights may sit
at different heights), so what is left is a planar rigid fit: the body-frame light positions
``b_i`` against the measured ``p_i``, weighted by ``1 / sigma_i^2``.  In closed form (weighted
Procrustes in 2-D) the heading is ``atan2(sum w b' x p', sum w b' . p')`` on the centred
points and the reference point ``t = p_mean - R(theta) b_mean``.  Linear propagation gives
``var(theta) = 1 / sum w |b'|^2`` -- for two lights ``L`` apart with equal ``sigma``,
``2 sigma^2 / L^2`` -- and ``cov(t) = I / sum w + var(theta) (J R b_mean)(J R b_mean)^T`` (the
two are uncorrelated because the centred points sum to zero).

Over a sequence (:func:`pose_track`): a frame where only one light is seen keeps the position
from that light with the heading predicted from the frames before (flag ``predicted``, never a
jump); a frame whose lights were exchanged (front taken for back: the heading off by about pi
from the prediction) is repaired (flag ``swap_repaired``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from vass.geometry import rotation_matrices, weighted_rigid_fit, wrap_angle

#: Heading flags of :func:`pose_track`.
HEADING_OK = "ok"
HEADING_PREDICTED = "predicted"
HEADING_SWAP_REPAIRED = "swap_repaired"
HEADING_MISSING = "missing"
#: Span of fitted frames the predicted heading is drawn through (s).
RATE_WINDOW_S = 1.0
#: Heading error from the prediction (rad) beyond which two exchanged lights are suspected:
#: half-way to pi, far beyond a robot's turn between two frames (360 deg/s is 0.2 rad per frame
#: at 29.97 fps).
SWAP_THRESHOLD_RAD = np.pi / 2


@dataclass(frozen=True)
class RobotPose:
    """A robot's planar pose on the floor and its one-sigma uncertainty (a camera's pose is
    :class:`calib.pose.Pose`).

    Parameters
    ----------
    x, y
        The reference point (the body frame's origin) in the floor frame (m).
    theta
        Heading (rad): the body x axis from the floor x axis.
    sigma_x, sigma_y, sigma_theta
        Standard deviations (m, m, rad).
    """

    x: float
    y: float
    theta: float
    sigma_x: float
    sigma_y: float
    sigma_theta: float


def rigid_pose(body_xy: np.ndarray, measured_xy: np.ndarray, sigma: np.ndarray) -> RobotPose:
    """Weighted least-squares planar pose of two or more lights.

    Parameters
    ----------
    body_xy
        (N, 2) lights in the body frame (m).
    measured_xy
        (N, 2) the same lights measured in the floor frame (m).
    sigma
        (N,) each measurement's standard deviation per axis (m).

    Returns
    -------
    RobotPose
        With the propagated uncertainty (see the module's docstring).
    """
    w = 1.0 / np.asarray(sigma, dtype=float) ** 2
    fit = weighted_rigid_fit(body_xy, measured_xy, w)
    theta, t = fit.angle, fit.translation
    var_theta = 1.0 / np.sum(w * np.sum(fit.source_centred ** 2, axis=1))
    lever = np.array([[0.0, -1.0], [1.0, 0.0]]) @ rotation_matrices(theta) @ fit.source_mean
    var_t = 1.0 / w.sum() + var_theta * lever ** 2
    return RobotPose(float(t[0]), float(t[1]), theta, float(np.sqrt(var_t[0])),
                     float(np.sqrt(var_t[1])), float(np.sqrt(var_theta)))


def pose_from_one_light(body_xy: np.ndarray, measured_xy: np.ndarray, sigma: float,
                        theta: float, sigma_theta: float) -> RobotPose:
    """The pose when one light is seen and the heading is known otherwise (predicted).

    Parameters
    ----------
    body_xy
        (2,) the visible light in the body frame (m).
    measured_xy
        (2,) its measured floor position (m).
    sigma
        Its standard deviation per axis (m).
    theta, sigma_theta
        The heading to use and its standard deviation (rad).
    """
    b = np.asarray(body_xy, dtype=float)
    rot = rotation_matrices(theta)
    t = np.asarray(measured_xy, dtype=float) - rot @ b
    lever = np.array([[0.0, -1.0], [1.0, 0.0]]) @ rot @ b
    var_t = sigma ** 2 + sigma_theta ** 2 * lever ** 2
    return RobotPose(float(t[0]), float(t[1]), float(theta), float(np.sqrt(var_t[0])),
                     float(np.sqrt(var_t[1])), float(sigma_theta))


def pose_track(times: np.ndarray, body_xy: np.ndarray, measured_xy: np.ndarray,
               sigma: np.ndarray, *, yaw_rate_sigma: float = 1.0) -> pd.DataFrame:
    """A robot's pose in every frame from its lights, with hidden lights and swaps handled.

    Parameters
    ----------
    times
        (T,) capture times (s).
    body_xy
        (N, 2) the lights in the body frame (m); N >= 2.
    measured_xy
        (T, N, 2) their floor positions per frame (m); NaN where a light was not seen.
    sigma
        (T, N) their standard deviations per axis (m).
    yaw_rate_sigma
        How fast the heading may drift from its prediction while a light is hidden (rad/s per
        sqrt(s) of the gap, a random walk of the yaw rate's error): the predicted heading's
        sigma grows with it.

    Returns
    -------
    DataFrame
        ``t, x, y, theta, sigma_x, sigma_y, sigma_theta, heading_flag``; ``theta`` unwrapped
        (continuous over the run).
    """
    t = np.asarray(times, dtype=float)
    body = np.asarray(body_xy, dtype=float)
    meas = np.asarray(measured_xy, dtype=float)
    sig = np.asarray(sigma, dtype=float)
    rows = []
    history: list[tuple[float, float, float]] = []  # (time, theta, sigma_theta) of fitted frames
    for k in range(len(t)):
        seen = np.all(np.isfinite(meas[k]), axis=1) & np.isfinite(sig[k])
        predicted = _predict(history, t[k], yaw_rate_sigma)
        if seen.sum() >= 2:
            pose = rigid_pose(body[seen], meas[k, seen], sig[k, seen])
            flag = HEADING_OK
            if predicted is not None and seen.sum() == 2:
                pose, flag = _repair_swap(pose, body[seen], meas[k, seen], sig[k, seen],
                                          predicted[0])
            theta = pose.theta if predicted is None else _nearest_turn(pose.theta, predicted[0])
            pose = RobotPose(pose.x, pose.y, theta, pose.sigma_x, pose.sigma_y, pose.sigma_theta)
            history.append((t[k], pose.theta, pose.sigma_theta))
        elif seen.sum() == 1 and predicted is not None:
            i = int(np.flatnonzero(seen)[0])
            pose = pose_from_one_light(body[i], meas[k, i], float(sig[k, i]), *predicted)
            flag = HEADING_PREDICTED
        else:
            rows.append((t[k], np.nan, np.nan, np.nan, np.nan, np.nan, np.nan, HEADING_MISSING))
            continue
        rows.append((t[k], pose.x, pose.y, pose.theta, pose.sigma_x, pose.sigma_y,
                     pose.sigma_theta, flag))
    return pd.DataFrame(rows, columns=["t", "x", "y", "theta", "sigma_x", "sigma_y",
                                       "sigma_theta", "heading_flag"])


def _predict(history: list[tuple[float, float, float]], time: float,
             yaw_rate_sigma: float) -> tuple[float, float] | None:
    """Heading at ``time`` (rad) and its sigma, from a straight line through the fitted
    headings of the last :data:`RATE_WINDOW_S` (a constant yaw rate; one frame: a constant
    heading); None before any.  Two frames alone would give a rate as noisy as their
    difference (~0.1 rad/s at 30 fps for 2 mrad of heading noise), a second of them ~1 mrad/s."""
    if not history:
        return None
    t_last, theta_last, sigma_last = history[-1]
    recent = [(t, th) for t, th, _ in history if t >= t_last - RATE_WINDOW_S]
    gap = max(time - t_last, 0.0)
    if len(recent) < 2:
        return theta_last, float(np.hypot(sigma_last, yaw_rate_sigma * gap ** 1.5))
    tt = np.array([r[0] for r in recent]) - t_last
    th = np.array([r[1] for r in recent])
    rate, intercept = np.polyfit(tt, th, 1)
    return float(intercept + rate * gap), float(np.hypot(sigma_last, yaw_rate_sigma * gap ** 1.5))


def _repair_swap(pose: RobotPose, body: np.ndarray, measured: np.ndarray, sigma: np.ndarray,
                 predicted: float) -> tuple[RobotPose, str]:
    """The pose with the two lights exchanged when that agrees with the prediction and the
    fit as given does not (front taken for back)."""
    error = abs(float(wrap_angle(pose.theta - predicted)))
    if error <= SWAP_THRESHOLD_RAD:
        return pose, HEADING_OK
    swapped = rigid_pose(body, measured[::-1], sigma[::-1])
    if abs(float(wrap_angle(swapped.theta - predicted))) < error:
        return swapped, HEADING_SWAP_REPAIRED
    return pose, HEADING_OK


def _nearest_turn(theta: float, reference: float) -> float:
    """``theta`` plus the multiple of 2 pi that brings it nearest ``reference`` (unwrapping)."""
    return float(reference + wrap_angle(theta - reference))

