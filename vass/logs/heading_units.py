"""Is a log's heading in radians, as the contract says, or in degrees?

A log whose ``theta`` is in degrees aligns without complaint and gives a wrong lever arm, a
wrong offset and a worse ATE.  The log itself tells: a wheeled robot moves along its heading
(forwards or backwards; a skid-steered base slips sideways by a few degrees at most, and the
log's point ahead of the axle adds ``atan(d omega / v)``, about 0.15 rad on the paper's circle).
:func:`heading_consistency` measures that agreement, and :func:`detect_angle_unit` compares it
for the heading read as radians and as degrees.
"""

from __future__ import annotations

import numpy as np

#: Speed below which a row says nothing about the direction of motion (m/s): a robot at rest
#: has no direction, and noise dominates a few mm/s.
MIN_SPEED_M_S = 0.02
#: Least distance moved at that speed for the test to mean anything (m).
MIN_TRAVEL_M = 0.5
#: Agreement at or above which a heading is consistent with the motion: cos(2 x 0.3 rad), a
#: side-slip plus lever angle twice the paper's.
CONSISTENT = 0.8
#: Agreement below which it is not: a heading unrelated to the motion averages 0.
INCONSISTENT = 0.5


def heading_consistency(t: np.ndarray, xy: np.ndarray, theta: np.ndarray) -> float:
    """Speed-weighted mean of cos(2 (direction of motion - heading)), in [-1, 1].

    1: the robot moves along its heading (forwards or backwards); about 0: the heading has
    nothing to do with the motion.  NaN when the robot moves too little to tell.

    Parameters
    ----------
    t
        (N,) times (s).
    xy
        (N, 2) positions (m).
    theta
        (N,) headings (rad).
    """
    t = np.asarray(t, dtype=float)
    xy = np.asarray(xy, dtype=float)
    if len(t) < 3:
        return float("nan")
    dt = np.diff(t)
    step = np.diff(xy, axis=0)
    dist = np.hypot(step[:, 0], step[:, 1])
    speed = dist / np.where(dt > 0, dt, np.inf)
    moving = speed > MIN_SPEED_M_S
    if dist[moving].sum() < MIN_TRAVEL_M:
        return float("nan")
    direction = np.arctan2(step[moving, 1], step[moving, 0])
    heading = 0.5 * (np.asarray(theta, dtype=float)[:-1] + np.asarray(theta, dtype=float)[1:])
    agreement = np.cos(2.0 * (direction - heading[moving]))
    return float(np.average(agreement, weights=dist[moving]))


def detect_angle_unit(t: np.ndarray, xy: np.ndarray, theta: np.ndarray) -> str | None:
    """``"deg"`` when the heading agrees with the motion only once read as degrees, ``"rad"``
    when it agrees as it is, None when neither reading does or the robot hardly moves."""
    as_rad = heading_consistency(t, xy, theta)
    if not np.isfinite(as_rad):
        return None
    if as_rad >= CONSISTENT:
        return "rad"
    as_deg = heading_consistency(t, xy, np.radians(theta))
    if as_rad < INCONSISTENT and as_deg >= CONSISTENT:
        return "deg"
    return None


def rate_in_degrees(t: np.ndarray, theta_rad: np.ndarray, rate: np.ndarray) -> bool:
    """Whether a yaw-rate column (``omega``, ``omega_r``) is in deg/s: its least-squares ratio
    to the heading's own rate of change is near 180/pi rather than near 1.  False when the
    robot hardly turns (nothing to tell)."""
    t = np.asarray(t, dtype=float)
    heading_rate = np.gradient(np.unwrap(np.asarray(theta_rad, dtype=float)), t)
    rate = np.asarray(rate, dtype=float)
    turning = np.isfinite(rate) & np.isfinite(heading_rate) & (np.abs(heading_rate) > 0.05)
    if turning.sum() < 10:
        return False
    ratio = float(np.sum(rate[turning] * heading_rate[turning])
                  / np.sum(heading_rate[turning] ** 2))
    degrees = 180.0 / np.pi
    return 0.5 * degrees < ratio < 2.0 * degrees
