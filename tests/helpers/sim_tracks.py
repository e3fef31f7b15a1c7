"""Camera tracks made from the simulator's truth, for the alignment tests: the true LED at each
frame's capture time at 29.97 fps plus the tracker's noise (the tracker's job is tested
elsewhere)."""

from __future__ import annotations

import numpy as np
import pandas as pd

FPS = 30000 / 1001
#: Camera noise per axis (m): what the tracker reports on synthetic footage (DESIGN section 7).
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


def with_measured_heading(track: pd.DataFrame, truth: pd.DataFrame, clock_offset_s: float, *,
                          noise_rad: float, seed: int) -> pd.DataFrame:
    """``track`` with the columns a two-light marker adds: the true heading at each row's time
    plus ``noise_rad`` of noise (``theta``, NaN where the row is not ``ok``) and
    ``sigma_theta``."""
    rng = np.random.default_rng(seed)
    robot_t = track["t"].to_numpy() - clock_offset_s
    out = track.copy()
    out["theta"] = (np.interp(robot_t, truth["t"], np.unwrap(truth["theta"]))
                    + rng.normal(0, noise_rad, len(track)))
    out["sigma_theta"] = noise_rad
    out.loc[out["flag"] != "ok", "theta"] = np.nan
    return out
