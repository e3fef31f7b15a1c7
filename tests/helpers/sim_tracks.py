"""Camera tracks made from the simulator's truth, for the alignment tests: the true LED at each
frame's capture time at 29.97 fps plus the tracker's noise (the tracker's job is tested
elsewhere)."""

from __future__ import annotations

import numpy as np
import pandas as pd

FPS = 30000 / 1001
#: Camera noise per axis (m): what the tracker reports on synthetic footage (docs/design.md).
NOISE_M = 0.5e-3
#: The LED's offset from the controlled point in the simulated runs (m, robot frame).
LED_OFFSET = (0.05, 0.02)
#: Clock offset of the simulated camera (s): video time = robot time + this.
CLOCK_OFFSET_S = 2.345


def track_from_truth(truth: pd.DataFrame, clock_offset_s: float, *, noise_m: float = NOISE_M,
                     seed: int = 3, capture_delay_s: float = 0.004) -> pd.DataFrame:
    """A track.csv-like table: the true LED at each frame's capture time, plus noise."""
    rng = np.random.default_rng(seed)
    frames = np.arange(int((truth["t"].iloc[-1] + clock_offset_s) * FPS))
    video_t = frames / FPS + capture_delay_s
    robot_t = video_t - clock_offset_s
    inside = (robot_t >= truth["t"].iloc[0]) & (robot_t <= truth["t"].iloc[-1])
    x = np.interp(robot_t, truth["t"], truth["led_x"]) + rng.normal(0, noise_m, len(frames))
    y = np.interp(robot_t, truth["t"], truth["led_y"]) + rng.normal(0, noise_m, len(frames))
    x[~inside] = np.nan
    y[~inside] = np.nan
    return pd.DataFrame({"frame": frames, "t": video_t, "u": np.nan, "v": np.nan, "x": x,
                         "y": y, "flag": np.where(inside, "ok", "missing"),
                         "sigma_x": noise_m, "sigma_y": noise_m})


#: Distance between a two-light marker's lights in the tests (m): the issue's marker.
MARKER_BASELINE_M = 0.25


def heading_noise(light_noise_m: float, baseline_m: float = MARKER_BASELINE_M) -> float:
    """A two-light marker's heading noise (rad) from each light's noise per axis (m):
    ``sqrt(2) sigma / L`` (the two lights' perpendicular errors, independent, over the
    baseline; see :mod:`vass.markers.pose`)."""
    return float(np.sqrt(2.0) * light_noise_m / baseline_m)


def marker_track_from_truth(truth: pd.DataFrame, clock_offset_s: float, *, light_noise_m: float,
                            seed: int = 3, heading_noise_rad: float | None = None,
                            robot: str = "alpha", capture_delay_s: float = 0.004
                            ) -> pd.DataFrame:
    """A marker track.csv-like table (docs/design.md, "Files"): the robot's true reference point
    (``truth.csv``'s ``x, y``: the point its log refers to) and heading at each frame's capture
    time, plus the noise of two lights ``MARKER_BASELINE_M`` apart centred on that point, each
    measured to ``light_noise_m`` per axis: ``light_noise_m / sqrt(2)`` on the midpoint and
    :func:`heading_noise` on the heading (or ``heading_noise_rad`` when given).  Columns
    ``robot, theta, sigma_theta, heading_flag`` as the tracker writes them."""
    rng = np.random.default_rng(seed)
    frames = np.arange(int((truth["t"].iloc[-1] + clock_offset_s) * FPS))
    video_t = frames / FPS + capture_delay_s
    robot_t = video_t - clock_offset_s
    inside = (robot_t >= truth["t"].iloc[0]) & (robot_t <= truth["t"].iloc[-1])
    sigma_xy = light_noise_m / np.sqrt(2.0)
    sigma_theta = heading_noise(light_noise_m) if heading_noise_rad is None else heading_noise_rad
    x = np.interp(robot_t, truth["t"], truth["x"]) + rng.normal(0, sigma_xy, len(frames))
    y = np.interp(robot_t, truth["t"], truth["y"]) + rng.normal(0, sigma_xy, len(frames))
    theta = (np.interp(robot_t, truth["t"], np.unwrap(truth["theta"]))
             + rng.normal(0, sigma_theta, len(frames)))
    for column in (x, y, theta):
        column[~inside] = np.nan
    return pd.DataFrame({"frame": frames, "t": video_t, "u": np.nan, "v": np.nan, "x": x,
                         "y": y, "flag": np.where(inside, "ok", "missing"),
                         "sigma_x": sigma_xy, "sigma_y": sigma_xy, "robot": robot,
                         "theta": theta, "sigma_theta": sigma_theta,
                         "heading_flag": np.where(inside, "ok", "missing")})
