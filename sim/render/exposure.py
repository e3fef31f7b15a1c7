"""Exposure schedules: a fixed shutter, or steps as a GoPro's auto exposure makes in a dark room.

``--exposure 1/120`` fixes every frame's exposure; ``--exposure 0:1/120,10:1/30`` starts at
1/120 s and steps to 1/30 s from video time 10 s (a 4x step).  Each frame takes the value in
force at its timestamp.  All collected light scales with the exposure (charge is light x time,
relative to the camera's nominal exposure, at which the scene's brightness is specified): the
LED makes a brighter, longer streak, and the faint floor, a reflection and a static light rise
with the dark level, as on the sensor (there is no ISO: the gain stays the same).  The
renderer writes the schedule's per-frame values to ``exposure.csv`` beside the video (``frame,
t, exposure_s``), the synthetic counterpart of the GoPro telemetry's SHUT.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from vass_base.errors import InputError


@dataclass(frozen=True)
class ExposureSchedule:
    """Exposure (s) from each start time (video s) on; the first start is 0.

    Parameters
    ----------
    steps
        ((start_s, exposure_s), ...) in increasing start order.
    """

    steps: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        if not self.steps:
            raise InputError("an exposure schedule needs at least one value")
        starts = [s for s, _ in self.steps]
        if starts[0] != 0.0 or any(b <= a for a, b in zip(starts, starts[1:], strict=False)):
            raise InputError("exposure steps must start at 0 s and increase in time")
        if not all(e > 0 for _, e in self.steps):
            raise InputError("exposures must be positive (s)")

    def at(self, times: np.ndarray) -> np.ndarray:
        """Exposure (s) in force at video times (s)."""
        starts = np.array([s for s, _ in self.steps])
        values = np.array([e for _, e in self.steps])
        index = np.searchsorted(starts, np.asarray(times, dtype=float), side="right") - 1
        return values[np.clip(index, 0, len(values) - 1)]

    @property
    def longest(self) -> float:
        """The longest exposure of the schedule (s)."""
        return max(e for _, e in self.steps)

    def clipped(self, period: float) -> ExposureSchedule:
        """The schedule with every exposure at most one frame period (a shutter cannot stay
        open longer)."""
        return ExposureSchedule(tuple((s, min(e, period)) for s, e in self.steps))


def _seconds(text: str) -> float:
    try:
        return float(Fraction(text.strip()))
    except (ValueError, ZeroDivisionError):
        raise InputError(f"exposure {text!r} is not a number of seconds (e.g. 1/120 or "
                         "0.008)") from None


def parse_exposure(text: str) -> ExposureSchedule:
    """``"1/120"`` or ``"0:1/120,10:1/30"`` (start seconds : exposure seconds, comma-separated).

    Raises
    ------
    InputError
        On anything else.
    """
    parts = [p for p in text.split(",") if p.strip()]
    if len(parts) == 1 and ":" not in parts[0]:
        return ExposureSchedule(((0.0, _seconds(parts[0])),))
    steps = []
    for part in parts:
        start, sep, value = part.partition(":")
        if not sep:
            raise InputError(f"--exposure steps are START:EXPOSURE, got {part!r} in {text!r}")
        steps.append((_seconds(start), _seconds(value)))
    return ExposureSchedule(tuple(steps))
