"""Clocks: the robot's, the video's, and when each image row sees the scene.

Video time is robot time seen by the camera's clock: ``T = (1 + drift) t + offset`` with ``drift``
in parts per million (0 by default, as the contract's "video time = robot time + S").  Frame n's
timestamp is ``n / fps`` (its first row starts exposing then, see ``calib.camera``); row v exposes
over ``[T_n + readout v / H, T_n + readout v / H + exposure]``.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from vass_base.errors import InputError

NTSC_RATES = {"29.97": Fraction(30000, 1001), "59.94": Fraction(60000, 1001),
              "23.976": Fraction(24000, 1001), "119.88": Fraction(120000, 1001),
              "239.76": Fraction(240000, 1001)}


def parse_frame_rate(text: str | float | Fraction) -> Fraction:
    """A frame rate as an exact fraction: ``"29.97"`` is 30000/1001, ``"30000/1001"`` too.

    Parameters
    ----------
    text
        ``"29.97"``, ``"30000/1001"``, a number or a Fraction (frames per second).

    Raises
    ------
    InputError
        If the rate is not a positive number.
    """
    if isinstance(text, Fraction):
        rate = text
    else:
        key = str(text).strip()
        if key in NTSC_RATES:
            return NTSC_RATES[key]
        try:
            rate = Fraction(key).limit_denominator(1001)
        except (ValueError, ZeroDivisionError):
            raise InputError(f"frame rate {text!r} is not a number; give e.g. 29.97 or "
                             "30000/1001") from None
    if rate <= 0:
        raise InputError(f"frame rate must be positive, got {text!r}")
    return rate


@dataclass(frozen=True)
class VideoClock:
    """The camera's clock against the robot's.

    Parameters
    ----------
    fps
        Frame rate (frames per second), exact.
    offset
        Video time at robot time 0 (s).
    drift_ppm
        Rate error of the robot's clock against the camera's (parts per million).
    """

    fps: Fraction = Fraction(30000, 1001)
    offset: float = 0.0
    drift_ppm: float = 0.0

    def __post_init__(self) -> None:
        if not self.fps > 0:
            raise InputError(f"the frame rate must be positive, got {self.fps}")
        for name in ("offset", "drift_ppm"):
            if not np.isfinite(getattr(self, name)):
                raise InputError(f"the clock's {name} must be a finite number, got "
                                 f"{getattr(self, name)}")

    @property
    def period(self) -> float:
        """Frame period (s)."""
        return float(1 / self.fps)

    def frame_time(self, frame: np.ndarray | int) -> np.ndarray:
        """Video time (s) of frames' timestamps (first row starts exposing)."""
        return np.asarray(frame, dtype=float) * self.period

    def to_video(self, robot_time: np.ndarray | float) -> np.ndarray:
        """Video time (s) of robot times (s)."""
        return (1.0 + 1e-6 * self.drift_ppm) * np.asarray(robot_time, dtype=float) + self.offset

    def to_robot(self, video_time: np.ndarray | float) -> np.ndarray:
        """Robot time (s) of video times (s)."""
        return (np.asarray(video_time, dtype=float) - self.offset) / (1.0 + 1e-6 * self.drift_ppm)
