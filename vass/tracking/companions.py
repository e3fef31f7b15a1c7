"""Companion lights: a robot's own status LEDs, learned as part of the robot.

A status light on the robot's top sits a fixed distance from the marker light and moves rigidly
with it, steady or blinking.  Seen beside the LED it would make every row ``ambiguous`` (two
lights in the gate) or, merged with the LED's blob, pull its centre.  The tracker learns it:
a light seen in ``frames`` frames at the same distance from the LED (within ``max(1 px, 15 %)``)
while the LED moved by ``travel_px`` is a companion; a light of a lab's equipment that the robot
passes keeps no fixed distance while the robot moves.  The distance, not the image offset, is
what is learned for the single LED: its heading is not measured, so the offset turns with the
robot.  Declared companions (``marker.json``) are known from the start.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Distance tolerance of a companion (px, and share of its distance): the measured centres of
#: two lights a few pixels apart wander by a few tenths of a pixel each, and the single LED's
#: companion, above or below the LED's plane, changes its image distance by a few per cent
#: across the view.
TOLERANCE_PX = 1.0
TOLERANCE_SHARE = 0.15
#: Observations kept (frames): a few seconds of video.
MEMORY = 300


def tolerance(distance: float) -> float:
    """How far from a companion's distance a light is still that companion (px)."""
    return max(TOLERANCE_PX, TOLERANCE_SHARE * distance)


@dataclass
class CompanionModel:
    """The companions learned beside one tracked light.

    Parameters
    ----------
    reach_px
        Farthest a companion may be (px).
    frames
        Frames a light must be seen at one distance before it is a companion.
    travel_px
        Distance the tracked light must cover meanwhile (px).
    learned
        Companion distances known (px; declared ones from the start).
    """

    reach_px: float
    frames: int
    travel_px: float
    learned: list[float] = field(default_factory=list)
    _seen: list[tuple[int, float, float, float]] = field(default_factory=list)

    def is_companion(self, distance: float) -> bool:
        """True if a light ``distance`` px from the tracked light is a learned companion."""
        return any(abs(distance - d) <= tolerance(d) for d in self.learned)

    def observe(self, index: int, where: np.ndarray, distances: list[float]) -> bool:
        """Record lights seen ``distances`` px from the tracked light at ``where`` (px) in frame
        ``index``; True if a companion was learned now."""
        new = False
        for distance in distances:
            if not 0 < distance <= self.reach_px or self.is_companion(distance):
                continue
            self._seen.append((index, float(distance), float(where[0]), float(where[1])))
            del self._seen[:-MEMORY]
            if self._learn(distance):
                new = True
        return new

    def _learn(self, distance: float) -> bool:
        seen = np.array(self._seen)
        close = seen[np.abs(seen[:, 1] - distance) <= tolerance(distance)]
        if len(np.unique(close[:, 0])) < self.frames:
            return False
        span = np.hypot(*(close[:, 2:].max(axis=0) - close[:, 2:].min(axis=0)))
        if span < self.travel_px:
            return False
        self.learned.append(float(np.median(close[:, 1])))
        return True
