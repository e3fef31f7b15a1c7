"""The run's true LED path, and where the camera sees it in each frame.

``truth.csv`` (docs/design.md): ``t`` (robot clock, 1 kHz), the pose ``x, y, theta``, the LED's
position ``led_x, led_y, led_z`` in the floor frame.  Between samples the path is interpolated
linearly (at 1 kHz and < 0.7 m/s that is within 0.1 um of the simulated curve); before the first
sample and after the last the robot stands still, as it does before a run starts and after it
stops, so footage may start before the log does.

A frame sees the LED at the row it lands on: its true image position in frame n solves the
fixed point ``v = v_LED(T_n + readout v / H + exposure / 2)`` (mid-exposure of that row), which
the iteration ``v <- v_LED(...)`` reaches in a few steps since the LED moves far less than a row
per row-time (readout / H = 10 us).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from calib.camera import Camera
from sim.render.timing import VideoClock
from vass_base.errors import InputError

TRUTH_COLUMNS = ("t", "x", "y", "theta", "led_x", "led_y", "led_z")


@dataclass(frozen=True)
class LedPath:
    """The LED's true path and the robot's pose, on the robot's clock.

    Attributes
    ----------
    t : (N,) array
        Robot time (s), strictly increasing.
    led : (N, 3) array
        LED position in the floor frame (m).
    pose : (N, 3) array
        Robot pose ``x, y, theta`` (m, m, rad) of the model's reference point.
    """

    t: np.ndarray
    led: np.ndarray
    pose: np.ndarray

    def __post_init__(self) -> None:
        if len(self.t) < 2:
            raise InputError("truth holds fewer than 2 samples; simulate a longer run")
        if not np.all(np.diff(self.t) > 0):
            raise InputError("truth times are not strictly increasing; the truth file is "
                             "corrupt, simulate the run again")
        if not (np.all(np.isfinite(self.led)) and np.all(np.isfinite(self.t))):
            raise InputError("truth holds non-finite LED positions or times; simulate the run "
                             "again")

    @property
    def start(self) -> float:
        return float(self.t[0])

    @property
    def end(self) -> float:
        return float(self.t[-1])

    def led_at(self, robot_time: np.ndarray) -> np.ndarray:
        """LED positions (..., 3) at robot times (...), held still outside the samples."""
        robot_time = np.asarray(robot_time, dtype=float)
        flat = robot_time.ravel()
        out = np.stack([np.interp(flat, self.t, self.led[:, k]) for k in range(3)], axis=1)
        return out.reshape(*robot_time.shape, 3)

    def pose_at(self, robot_time: float) -> tuple[float, float, float]:
        """Pose (x, y, theta) at a robot time (heading interpolated unwrapped)."""
        theta = np.unwrap(self.pose[:, 2])
        return (float(np.interp(robot_time, self.t, self.pose[:, 0])),
                float(np.interp(robot_time, self.t, self.pose[:, 1])),
                float(np.interp(robot_time, self.t, theta)))


def read_truth(path: str | Path) -> LedPath:
    """Read a run's ``truth.csv`` (or the run folder holding it).

    Parameters
    ----------
    path
        ``truth.csv`` or the run folder.

    Raises
    ------
    InputError
        If the file is missing, does not parse, or lacks the contract's columns.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "truth.csv"
    if not path.exists():
        raise InputError(f"{str(path)!r} does not exist; give a run folder made by "
                         "vass simulate (it holds truth.csv)")
    try:
        frame = pd.read_csv(path)
    except (OSError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise InputError(f"cannot read {str(path)!r} as CSV ({exc}); simulate the run again"
                         ) from None
    missing = [c for c in TRUTH_COLUMNS if c not in frame.columns]
    if missing:
        raise InputError(f"{str(path)!r} lacks the column(s) {', '.join(missing)}; it is not a "
                         "truth.csv of vass simulate")
    try:
        values = frame[list(TRUTH_COLUMNS)].to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{str(path)!r} holds non-numeric values; simulate the run again"
                         ) from None
    return LedPath(t=values[:, 0], led=values[:, 4:7], pose=values[:, 1:4])


def led_pixel_path(camera: Camera, path: LedPath, clock: VideoClock,
                   video_times: np.ndarray) -> np.ndarray:
    """Distorted pixel positions (..., 2) of the LED at video times (...) (s)."""
    return camera.project(path.led_at(clock.to_robot(video_times)).reshape(-1, 3)).reshape(
        *np.shape(video_times), 2)


def frame_truth(camera: Camera, path: LedPath, clock: VideoClock, frames: np.ndarray,
                iterations: int = 8, exposures: np.ndarray | None = None) -> pd.DataFrame:
    """Where the LED's centre truly is in each frame, at its own row's mid-exposure time.

    Parameters
    ----------
    camera
        The true camera (its read-out and exposure set the row timing).
    path
        The LED's path.
    clock
        Video clock.
    frames
        Frame numbers.
    iterations
        Fixed-point iterations (each shrinks the error by ~ readout * |dv/dt| / H < 1e-2).
    exposures
        Each frame's own exposure (s), for a changing exposure; default the camera's.

    Returns
    -------
    DataFrame
        ``frame, t, u, v, visible_in_image`` with ``t`` the video time (s) of the capture.
    """
    frames = np.asarray(frames, dtype=int)
    intr = camera.intrinsics
    start = clock.frame_time(frames)
    half = 0.5 * (np.full(len(frames), intr.exposure_time) if exposures is None
                  else np.asarray(exposures, dtype=float))
    v = np.full(len(frames), 0.5 * intr.height)
    for _ in range(iterations):
        uv = led_pixel_path(camera, path, clock, start + intr.rolling_shutter_delay(v) + half)
        v = np.where(np.isfinite(uv[:, 1]), uv[:, 1], v)
    t = start + intr.rolling_shutter_delay(v) + half
    uv = led_pixel_path(camera, path, clock, t)
    inside = (np.isfinite(uv).all(axis=1) & (uv[:, 0] >= -0.5) & (uv[:, 0] <= intr.width - 0.5)
              & (uv[:, 1] >= -0.5) & (uv[:, 1] <= intr.height - 0.5))
    return pd.DataFrame({"frame": frames, "t": t, "u": uv[:, 0], "v": uv[:, 1],
                         "visible_in_image": inside})
