"""Constant-velocity motion model of the LED in the image, as a Kalman filter.

State ``[u, v, du/dt, dv/dt]`` (px, px/s).  Between frames the velocity changes by a piecewise
constant random acceleration of standard deviation ``accel_sigma`` (px/s^2), the discrete
white-acceleration model: per axis ``Q = accel_sigma^2 [[dt^4/4, dt^3/2], [dt^3/2, dt^2]]``.
The filter only predicts where to look and gates which spot is the LED: the positions written to
``track.csv`` are the measured centres, never the filter's smoothed ones.

All functions are pure: they take a :class:`MotionState` and return a new one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MotionState:
    """Estimate of the LED's image position and velocity at ``time``.

    Attributes
    ----------
    mean
        ``[u, v, du/dt, dv/dt]`` (px, px/s).
    covariance
        4x4 covariance of ``mean``.
    time
        Time of the estimate (s).
    """

    mean: np.ndarray
    covariance: np.ndarray
    time: float

    @property
    def position(self) -> np.ndarray:
        """Predicted ``[u, v]`` (px)."""
        return self.mean[:2]

    @property
    def velocity(self) -> np.ndarray:
        """``[du/dt, dv/dt]`` (px/s)."""
        return self.mean[2:]


def start_state(uv: np.ndarray, time: float, position_sigma: float,
                speed_sigma: float) -> MotionState:
    """A state at a first detection: known position, unknown velocity.

    Parameters
    ----------
    uv
        Measured position (px).
    time
        Its time (s).
    position_sigma
        Standard deviation of the position (px).
    speed_sigma
        Standard deviation of each velocity component (px/s), e.g. the largest plausible speed.
    """
    mean = np.array([uv[0], uv[1], 0.0, 0.0], dtype=float)
    covariance = np.diag([position_sigma ** 2, position_sigma ** 2,
                          speed_sigma ** 2, speed_sigma ** 2])
    return MotionState(mean, covariance, float(time))


def predict(state: MotionState, time: float, accel_sigma: float) -> MotionState:
    """The state propagated to ``time`` under the constant-velocity model.

    Parameters
    ----------
    state
        Current estimate.
    time
        Target time (s), usually the next frame's.
    accel_sigma
        Standard deviation of the random acceleration (px/s^2).
    """
    dt = float(time) - state.time
    f = np.eye(4)
    f[0, 2] = f[1, 3] = dt
    a2 = accel_sigma ** 2
    q11, q12, q22 = a2 * dt ** 4 / 4, a2 * dt ** 3 / 2, a2 * dt ** 2
    q = np.array([[q11, 0, q12, 0], [0, q11, 0, q12], [q12, 0, q22, 0], [0, q12, 0, q22]])
    return MotionState(f @ state.mean, f @ state.covariance @ f.T + q, float(time))


def innovation(state: MotionState, uv: np.ndarray, measurement_sigma: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """Residuals of candidate positions against a predicted state, and their covariance.

    Parameters
    ----------
    state
        Predicted state.
    uv
        (N, 2) candidate positions (px).
    measurement_sigma
        Standard deviation of a measured position (px).

    Returns
    -------
    residuals : (N, 2) array
        ``uv - predicted position``.
    s : (2, 2) array
        Innovation covariance ``H P H^T + R``.
    """
    s = state.covariance[:2, :2] + np.eye(2) * measurement_sigma ** 2
    return np.asarray(uv, dtype=float).reshape(-1, 2) - state.position, s


def mahalanobis2(residuals: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Squared Mahalanobis distances ``r^T S^-1 r`` of (N, 2) residuals."""
    # the closed-form inverse of the 2 x 2 covariance: np.linalg.inv costs ~20x more per call
    a, b, c, d = s[0, 0], s[0, 1], s[1, 0], s[1, 1]
    det = a * d - b * c
    x, y = residuals[:, 0], residuals[:, 1]
    return (d * x * x - (b + c) * x * y + a * y * y) / det


def update(state: MotionState, uv: np.ndarray, measurement_sigma: float) -> MotionState:
    """The state corrected by a measured position (Joseph form, numerically symmetric).

    Parameters
    ----------
    state
        Predicted state at the measurement's time.
    uv
        Measured position (px).
    measurement_sigma
        Its standard deviation (px).
    """
    h = np.zeros((2, 4))
    h[0, 0] = h[1, 1] = 1.0
    r = np.eye(2) * measurement_sigma ** 2
    residual, s = innovation(state, uv, measurement_sigma)
    gain = state.covariance @ h.T @ np.linalg.inv(s)
    mean = state.mean + gain @ residual[0]
    ikh = np.eye(4) - gain @ h
    covariance = ikh @ state.covariance @ ikh.T + gain @ r @ gain.T
    return MotionState(mean, covariance, state.time)
