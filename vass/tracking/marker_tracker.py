"""A marker file's tracking: the one association (:mod:`~vass.tracking.light_tracker`) with
the rigid marker's acquisition, a pattern search by geometry and colour.

The single-LED tracker (:mod:`vass.tracking.tracker`) looks for one moving light; with a marker
file there are several robots, each with two or more lights told apart by colour (the chroma of
their halos, :mod:`vass.detection.chroma`) or by size (their flux).  Frame by frame both are
:class:`~vass.tracking.light_tracker.LightTracker` (prediction, gating, the assignment of all
lights at once, the spacing gate, a hidden light predicted from its robot's other light); what
is the marker's is how a robot is found (:class:`PatternAcquisition`):

- **Acquisition.**  A robot not yet seen (or lost: all its lights missing for more than
  ``coast_frames`` frames) is sought in the whole frame: every pair of free spots whose colours
  fit and whose floor distance matches the marker's spacing is a candidate; a candidate seen in
  ``confirm_frames`` consecutive frames, moving no faster than ``max_speed``, starts the robot's
  filters.  A robot lost before is only re-acquired within reach of where it was last seen.

Lengths in the configuration are metres on the lights' plane (see
:class:`~vass.tracking.light_tracker.TrackerConfig`).
"""

from __future__ import annotations

import numpy as np

from calib.calibration import Calibration
from vass.detection.centroid import Spot
from vass.tracking.flags import AMBIGUOUS, OK
from vass.tracking.light_tracker import (
    _FORBIDDEN,
    LightResult,
    LightSpot,
    LightTrack,
    LightTracker,
    MarkerTrackerConfig,
    RobotTrack,
    TrackerConfig,
)
from vass.tracking.motion import MotionState
from vass_base.marker_file import MarkerSet

__all__ = ["LightResult", "LightSpot", "MarkerTracker", "MarkerTrackerConfig",
           "PatternAcquisition"]


class PatternAcquisition:
    """The rigid marker's acquisition: a robot's lights found as a pattern of free spots
    whose colours (or sizes) and spacing fit its marker (see module docs)."""

    #: A robot whose lights are all lost is sought again by its pattern.
    coast_when_lost = False

    def survey(self, tracker: LightTracker, index: int, time: float, spots: list[LightSpot],
               predicted: dict[int, MotionState]) -> None:
        return None

    def eligible(self, spots: list[LightSpot]) -> None:
        return None

    def near_known_light(self, tracker: LightTracker, k: int, spot: Spot) -> bool:
        return False

    def judged(self, tracker: LightTracker, k: int, index: int, spot: Spot, flag: str,
               beside: list[float], rivals: list[float]) -> None:
        return None

    def unseen(self, tracker: LightTracker, k: int, predicted: MotionState,
               spots: list[LightSpot]) -> None:
        return None

    def finish(self, tracker: LightTracker) -> list[tuple[int, int, LightResult]]:
        return []

    def acquire(self, tracker: LightTracker, index: int, time: float, spots: list[LightSpot],
                results: list[LightResult], full_frame: bool) -> None:
        """Seek the robots not acquired among a whole frame's free ``spots``."""
        if not full_frame:
            return
        waiting = [r for r, robot in enumerate(tracker.robots) if not robot.acquired]
        if not waiting or len(spots) < 1:
            for r in waiting:
                tracker.robots[r].pending = []
            return
        taken_spots: set[int] = set()
        found: dict[int, list[int]] = {}
        # A robot being confirmed continues with the pair nearest its last one (robots with
        # identical markers would otherwise trade pairs from frame to frame) ...
        for r in waiting:
            robot = tracker.robots[r]
            if not robot.pending:
                continue
            _, last_time, last_uv, _ = robot.pending[-1]
            reach = tracker.max_speed_px * max(time - last_time, 0.0) + tracker.min_gate_px
            best, best_distance = None, reach
            for _error, picks in self._pairs(tracker, robot, spots):
                if taken_spots.intersection(picks):
                    continue
                distance = max(float(np.hypot(spots[i].spot.u - p[0], spots[i].spot.v - p[1]))
                               for i, p in zip(picks, last_uv, strict=True))
                if distance <= best_distance:
                    best, best_distance = picks, distance
            if best is not None:
                found[r] = best
                taken_spots.update(best)
        # ... the others take the pairs that fit their marker best, within reach of where
        # they were last seen
        candidates = []  # (error, robot, [spot index per light])
        for r in waiting:
            if r not in found:
                for error, picks in self._pairs(tracker, tracker.robots[r], spots):
                    candidates.append((error, r, picks))
        candidates.sort(key=lambda c: c[0])
        for _error, r, picks in candidates:
            if r in found or taken_spots.intersection(picks):
                continue
            robot = tracker.robots[r]
            uv = [np.array([spots[i].spot.u, spots[i].spot.v]) for i in picks]
            if robot.last_seen is not None:
                last_time, last_uv = robot.last_seen
                reach = tracker.max_speed_px * max(time - last_time, 0.0) + tracker.min_gate_px
                if np.hypot(*(np.mean(uv, axis=0) - last_uv)) > reach:
                    continue
            found[r] = picks
            taken_spots.update(picks)
        for r in waiting:
            robot = tracker.robots[r]
            if r not in found:
                robot.pending = []
                continue
            uv = [np.array([spots[i].spot.u, spots[i].spot.v]) for i in found[r]]
            if robot.pending:
                last_index, last_time, last_uv, _ = robot.pending[-1]
                reach = tracker.max_speed_px * max(time - last_time, 0.0) + tracker.min_gate_px
                if last_index != index - 1 or max(
                        np.hypot(*(a - b)) for a, b in zip(uv, last_uv, strict=True)) > reach:
                    robot.pending = []
            robot.pending.append((index, time, uv, [spots[i] for i in found[r]]))
            if len(robot.pending) < tracker.config.confirm_frames:
                continue
            robot.acquired = True
            for earlier, _, _, picked in robot.pending[:-1]:
                for k, spot in zip(robot.lights, picked, strict=True):
                    tracker.backfill.append((earlier, k, LightResult(
                        spot, AMBIGUOUS if spot.spot.clipped else OK)))
            robot.pending = []
            for k, i in zip(robot.lights, found[r], strict=True):
                spot = spots[i]
                tracker.lights[k].seen(tracker.filter.started(
                    np.array([spot.spot.u, spot.spot.v]), time,
                    tracker.config.measurement_sigma_px), spot.spot, time)
                results[k] = LightResult(spot, AMBIGUOUS if spot.spot.clipped else OK)

    def _pairs(self, tracker: LightTracker, robot: RobotTrack, spots: list[LightSpot]
               ) -> list[tuple[float, list[int]]]:
        """Assignments of free spots to all of a robot's lights that fit its colours (or
        sizes) and its spacing, with their largest spacing error (m)."""
        lights = [tracker.lights[k] for k in robot.lights]
        options = []
        for light in lights:
            fits = [i for i, s in enumerate(spots) if tracker._colour_cost(light, s) < _FORBIDDEN]
            options.append(fits)
        out: list[tuple[float, list[int]]] = []
        floors: dict[tuple[int, int], np.ndarray] = {}

        def floor(light_index: int, spot_index: int) -> np.ndarray:
            key = (light_index, spot_index)
            if key not in floors:
                floors[key] = tracker.floor(lights[light_index], spots[spot_index].spot)
            return floors[key]

        def extend(j: int, picks: list[int], worst: float) -> None:
            if j == len(lights):
                if tracker.by_size and not self._sizes_fit(lights, [spots[i] for i in picks]):
                    return
                out.append((worst, list(picks)))
                return
            for i in options[j]:
                if i in picks:
                    continue
                error = worst
                for jj, ii in enumerate(picks):
                    measured = float(np.linalg.norm(floor(j, i) - floor(jj, ii)))
                    expected = float(np.linalg.norm(lights[j].body - lights[jj].body))
                    error = max(error, abs(measured - expected))
                if error <= tracker.marker_config.spacing_tolerance:
                    extend(j + 1, picks + [i], error)

        if len(spots) <= 40:  # a dark room holds a handful of lights; a lit one is not tracked
            extend(0, [], 0.0)
        return out

    @staticmethod
    def _sizes_fit(lights: list[LightTrack], spots: list[LightSpot]) -> bool:
        large = [s.spot.flux for lt, s in zip(lights, spots, strict=True)
                 if lt.kind.startswith("large")]
        small = [s.spot.flux for lt, s in zip(lights, spots, strict=True)
                 if lt.kind.startswith("small")]
        return not large or not small or min(large) > max(small)


class MarkerTracker(LightTracker):
    """Frame-by-frame association of spots with every light of a marker set: the one
    association (:class:`~vass.tracking.light_tracker.LightTracker`) with
    :class:`PatternAcquisition`.

    Parameters
    ----------
    markers
        The robots and their lights.
    calibration
        The camera (floor positions of spots for the spacing gate).
    config
        Gates and motion model (as the single-LED tracker's).
    marker_config
        Spacing gate and hidden-light prediction.
    px_per_m
        Image scale on the lights' plane (px/m).
    frame_size
        (width, height) (px).
    """

    def __init__(self, markers: MarkerSet, calibration: Calibration, config: TrackerConfig,
                 marker_config: MarkerTrackerConfig, px_per_m: float,
                 frame_size: tuple[int, int]) -> None:
        super().__init__(markers, calibration, config, marker_config, px_per_m, frame_size,
                         PatternAcquisition())
