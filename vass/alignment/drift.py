"""The odometry's drift at a camera row, and its derivatives with respect to the joint fit's
parameters (which carry the fit's covariance to the reported drift's uncertainty).

The drift is the log's position as recorded, in the frame the odometry started in, minus the
camera's reference point (the LED less its lever arm, turned by the corrected heading), expressed
in the log's frame (m)::

    drift = R(-phi) (T + s R(phi) p(tau) - c + R(theta'(tau) + phi) l)
          = R(-phi) (T - c) + s p(tau) + R(theta'(tau)) l

with ``tau`` the row's log time under the fitted time mapping, ``p`` the log as recorded,
``theta'`` the heading the log model corrects, and ``phi, T, s, l`` the odometry frame's rotation,
translation and scale and the lever arm (:class:`vass.alignment.fit.JointModel`).
"""

from __future__ import annotations

import numpy as np

from vass.alignment.fit import JointModel, log_times
from vass.alignment.geometry import rotate


def _perp(xy: np.ndarray) -> np.ndarray:
    return np.array([-xy[1], xy[0]])


def drift_at(model: JointModel, x: np.ndarray, video_t: float, camera_xy: np.ndarray
             ) -> np.ndarray:
    """(2,) drift in the log's frame (m) at one camera row.

    Parameters
    ----------
    model
        The joint fit's model.
    x
        Its parameter vector.
    video_t
        The row's time (s, video clock).
    camera_xy
        (2,) the camera's LED position at that row (m).
    """
    params = model.unpack(np.asarray(x, dtype=float))
    tau = log_times(np.array([video_t]), params.log_start_video_s, params.drift_ppm)
    p, _ = model.log_model.trajectory.at(tau)
    theta = model.log_model.evaluate(tau, params.odometry, derivatives=False).theta
    arm = params.lever_arm_m
    led_arm = rotate(theta, arm[None, :])[0] if theta is not None else np.zeros(2)
    offset = rotate(-params.rotation_rad, (params.translation_m - np.asarray(camera_xy))[None])[0]
    return offset + params.scale * p[0] + led_arm


def drift_jacobian(model: JointModel, x: np.ndarray, video_t: float, camera_xy: np.ndarray
                   ) -> np.ndarray:
    """(2, P) derivative of :func:`drift_at` with respect to the parameter vector ``x``
    (m per unit of each parameter, in the order of ``model.names``)."""
    x = np.asarray(x, dtype=float)
    params = model.unpack(x)
    tau = log_times(np.array([video_t]), params.log_start_video_s, params.drift_ppm)
    trajectory = model.log_model.trajectory
    p, _ = trajectory.at(tau)
    dp, _ = trajectory.velocity_at(tau)
    state = model.log_model.evaluate(tau, params.odometry)
    phi, scale = params.rotation_rad, params.scale
    has_heading = state.theta is not None
    arm_rot = rotate(state.theta, params.lever_arm_m[None, :])[0] if has_heading \
        else np.zeros(2)
    d_arm_dtheta = _perp(arm_rot)  # d R(theta') l / d theta'
    rate = scale * dp[0] + (state.dtheta[0] * d_arm_dtheta if has_heading else 0.0)
    one_k = 1.0 + 1e-6 * params.drift_ppm
    offset = rotate(-phi, (params.translation_m - np.asarray(camera_xy))[None])[0]
    grads = {
        "log_start_video_s": -rate / one_k,
        "clock_drift_ppm": rate * (-1e-6 * (video_t - params.log_start_video_s) / one_k ** 2),
        "rotation_rad": -_perp(offset),
        "tx_m": rotate(-phi, np.array([[1.0, 0.0]]))[0],
        "ty_m": rotate(-phi, np.array([[0.0, 1.0]]))[0],
        "log_scale": scale * p[0],
    }
    if has_heading:
        grads["lever_x_m"] = rotate(state.theta, np.array([[1.0, 0.0]]))[0]
        grads["lever_y_m"] = rotate(state.theta, np.array([[0.0, 1.0]]))[0]
        # the drift maps the log as recorded: the model's parameters reach it only through the
        # corrected heading that places the camera's reference point
        for j, name in enumerate(model.log_model.names):
            grads[name] = d_arm_dtheta * state.dtheta_dk[0, j]
    jac = np.zeros((2, len(model.names)))
    for i, name in enumerate(model.names):
        jac[:, i] = grads.get(name, 0.0)
    return jac
