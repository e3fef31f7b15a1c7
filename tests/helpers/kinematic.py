"""A small kinematic run for the alignment tests: a unicycle that starts from rest, converges to
a circle, changes speed and jumps its centre -- the features the paper's scenario has -- with an
LED on a lever arm, a 100 Hz log on its own clock and a 29.97 fps camera track on the video's.

Independent of the simulator on purpose: the alignment is tested against truth we wrote here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

FPS = 30000 / 1001


@dataclass(frozen=True)
class KinematicRun:
    truth: pd.DataFrame     # t (robot clock), x, y, theta (true, world frame), 1 kHz
    log: pd.DataFrame       # the robot's log (contract columns), 100 Hz
    track: pd.DataFrame     # the camera track (track.csv columns), video clock
    lever_arm: np.ndarray   # LED offset in the robot frame (m)
    clock_offset_s: float   # video time = robot time + offset


def rot(a, xy):
    c, s = np.cos(a), np.sin(a)
    return np.stack([c * xy[..., 0] - s * xy[..., 1], s * xy[..., 0] + c * xy[..., 1]], axis=-1)


def kinematic_run(duration=40.0, clock_offset_s=3.217, lever_arm=(0.06, -0.025),
                  noise_m=0.5e-3, seed=1, log_rate=100.0, video_start_s=0.0,
                  video_duration=None, odometry_drift=None, log_frame=(0.0, (0.0, 0.0)),
                  log_time_origin=0.0, clock_drift_ppm=0.0):
    """Make a run.

    odometry_drift: None for a log of the true pose, else (scale_error, yaw_rate_bias_rad_s):
    the log integrates v * (1 + scale_error) and omega + bias from the true start pose.
    log_frame: (rotation, translation) applied to the whole log (an arbitrary odometry frame).
    log_time_origin: added to the log's times (e.g. an epoch).
    clock_drift_ppm: the video clock runs this much faster than the robot's
    (video = offset + (1 + drift) robot time).
    """
    rng = np.random.default_rng(seed)
    dt = 1e-3
    t = np.arange(0.0, duration + dt / 2, dt)
    # speed: ramp at 0.2 m/s^2 to 0.3 m/s, a dip at 40 % of the run, a bump at 70 %
    v = np.minimum(0.2 * t, 0.3)
    v -= 0.08 * np.exp(-0.5 * ((t - 0.4 * duration) / 1.5) ** 2)
    v += 0.06 * np.exp(-0.5 * ((t - 0.7 * duration) / 1.0) ** 2)
    # turn rate: a circle of about 1.2 m radius with a change of curvature half way
    omega = np.where(t < 0.5 * duration, 0.25, -0.3) * np.minimum(t / 2.0, 1.0)
    omega = omega + 0.05 * np.sin(0.7 * t)
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * dt)])
    vx, vy = v * np.cos(theta), v * np.sin(theta)
    x = 0.2 + np.concatenate([[0.0], np.cumsum(0.5 * (vx[1:] + vx[:-1]) * dt)])
    y = np.concatenate([[0.0], np.cumsum(0.5 * (vy[1:] + vy[:-1]) * dt)])
    truth = pd.DataFrame({"t": t, "x": x, "y": y, "theta": theta, "v": v, "omega": omega})

    step = int(round(1.0 / (log_rate * dt)))
    lt = t[::step]
    if odometry_drift is None:
        lx, ly, lth = x[::step], y[::step], theta[::step]
    else:
        scale_error, bias = odometry_drift
        w = omega + bias
        th = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * dt)])
        vv = v * (1 + scale_error)
        ox = 0.2 + np.concatenate([[0.0], np.cumsum(0.5 * ((vv * np.cos(th))[1:]
                                                           + (vv * np.cos(th))[:-1]) * dt)])
        oy = np.concatenate([[0.0], np.cumsum(0.5 * ((vv * np.sin(th))[1:]
                                                     + (vv * np.sin(th))[:-1]) * dt)])
        lx, ly, lth = ox[::step], oy[::step], th[::step]
    ref = np.stack([np.cos(0.25 * lt), np.sin(0.25 * lt)], axis=1)
    phi, (tx, ty) = log_frame
    pos = rot(phi, np.stack([lx, ly], axis=1)) + [tx, ty]
    ref = rot(phi, ref) + [tx, ty]
    log = pd.DataFrame({"t": lt + log_time_origin, "x": pos[:, 0], "y": pos[:, 1],
                        "theta": lth + phi, "v": v[::step], "omega": omega[::step],
                        "v_r": v[::step], "omega_r": omega[::step],
                        "x_r": ref[:, 0], "y_r": ref[:, 1]})

    video_duration = duration if video_duration is None else video_duration
    frames = np.arange(int(video_duration * FPS))
    tv = video_start_s + frames / FPS + 0.004  # a rolling-shutter-like capture delay
    tr = (tv - clock_offset_s) / (1.0 + 1e-6 * clock_drift_ppm)
    inside = (tr >= 0) & (tr <= duration)
    lever = np.asarray(lever_arm, dtype=float)
    px, py = np.interp(tr, t, x), np.interp(tr, t, y)
    th = np.interp(tr, t, theta)
    led = np.stack([px, py], axis=1) + rot(th, np.broadcast_to(lever, (len(tr), 2)))
    led = led + rng.normal(0.0, noise_m, led.shape)
    led[~inside] = np.nan
    track = pd.DataFrame({"frame": frames, "t": tv, "u": np.nan, "v": np.nan,
                          "x": led[:, 0], "y": led[:, 1],
                          "flag": np.where(inside, "ok", "missing"),
                          "sigma_x": noise_m, "sigma_y": noise_m})
    return KinematicRun(truth, log, track, lever, clock_offset_s)
