"""Which spot, frame by frame, is which light of which robot (a marker file's lights).

The single-LED tracker (:mod:`vass.tracking.tracker`) looks for one moving light; with a marker
file there are several robots, each with two or more lights told apart by colour (the chroma of
their halos, :mod:`vass.detection.chroma`) or by size (their flux).  Per frame:

- **Prediction and gating.**  Every light has its own constant-velocity Kalman filter in the
  image (:mod:`motion`); a spot can be a light when it is inside the light's gate
  (``gate_sigma`` standard deviations, at least ``min_gate``) and its colour is not another
  colour.  The association of all lights with all spots at once is the assignment of least total
  squared Mahalanobis distance (``scipy.optimize.linear_sum_assignment``), so two robots whose
  lights pass close to each other (identical markers included) keep their lights as long as the
  filters tell them apart; a second spot inside a light's gate makes the light ``ambiguous``.
- **Spacing gate.**  A robot's lights are a rigid body: each light's floor position on its own
  plane (lights may sit at different heights: parallax) must be the marker's spacing apart,
  within ``spacing_tolerance``.  A pair that is not is broken: the light further from its
  prediction is dropped for this frame.
- **Acquisition.**  A robot not yet seen (or lost: all its lights missing for more than
  ``coast_frames`` frames) is sought in the whole frame: every pair of free spots whose colours
  fit and whose floor distance matches the marker's spacing is a candidate; a candidate seen in
  ``confirm_frames`` consecutive frames, moving no faster than ``max_speed``, starts the robot's
  filters.  A robot lost before is only re-acquired within reach of where it was last seen.
- **One light hidden.**  A light lost for more than ``coast_frames`` frames while another light
  of its robot is tracked is predicted from that light and the last seen offset between them,
  with a gate wide enough for the robot's turn since.

Lengths in the configuration are metres on the lights' plane (see :class:`TrackerConfig`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from calib.calibration import Calibration
from vass.detection.centroid import Spot
from vass.detection.chroma import HaloChroma
from vass.tracking.assignment import least_cost_assignment
from vass.tracking.companions import CompanionModel
from vass.tracking.flags import AMBIGUOUS, MISSING, OK
from vass.tracking.motion import (
    MotionState,
    innovation,
    mahalanobis2,
    predict,
    start_state,
    update,
)
from vass.tracking.tracker import TrackerConfig
from vass_base.marker_file import MarkerSet

#: Cost (squared standard deviations) of giving a light a spot whose colour could not be told.
UNKNOWN_COLOUR_COST = 4.0
_FORBIDDEN = 1e12


@dataclass(frozen=True)
class MarkerTrackerConfig:
    """Settings of the marker tracker beyond the single-LED tracker's.

    Parameters
    ----------
    spacing_tolerance
        Largest difference (m) between two lights' measured distance and the marker's:
        the centres are good to ~0.1 mm, the calibration's scale to ~0.1 %, a marker's lights
        may be placed to a few mm; 2 cm rejects another robot's light (a P3-AT's lights are at
        least ~0.3 m from another's) and a reflection.
    lost_light_gate
        Gate radius (m) around a hidden light's position predicted from its robot's other
        light: a robot turning at 1 rad/s for 0.3 s moves a light 0.25 m from the other by
        0.07 m.
    """

    spacing_tolerance: float = 0.02
    lost_light_gate: float = 0.10


class LightSpot:
    """A spot and its halo's colour, measured when first asked for.

    Parameters
    ----------
    spot
        The spot.
    measure
        Computes the halo's chroma and the colour it shows (``() -> (HaloChroma | None,
        colour | None)``); None: no colour (a size-class marker, a grey video).
    """

    __slots__ = ("spot", "_measure", "_measured")

    def __init__(self, spot: Spot,
                 measure: Callable[[], tuple[HaloChroma | None, str | None]] | None = None
                 ) -> None:
        self.spot = spot
        self._measure = measure
        self._measured: tuple[HaloChroma | None, str | None] | None = None

    def _get(self) -> tuple[HaloChroma | None, str | None]:
        if self._measured is None:
            if self._measure is None:
                return None, None
            self._measured = self._measure()
            self._measure = None  # the frame's planes are not kept beyond the measurement
        return self._measured

    def settle(self) -> None:
        """No measurement after this (the frame's planes are about to be reused): an
        unmeasured colour stays unknown."""
        self._measure = None

    @property
    def measured(self) -> bool:
        """Whether the colour has been measured (it is only where it decides something)."""
        return self._measured is not None

    @property
    def chroma(self) -> HaloChroma | None:
        return self._get()[0]

    @property
    def colour(self) -> str | None:
        return self._get()[1]


@dataclass(frozen=True)
class LightResult:
    """One light's spot and flag in one frame.

    Attributes
    ----------
    spot
        The spot taken for the light (None: not seen).
    flag
        ``ok``, ``missing``, ``ambiguous`` (or ``interpolated``).
    """

    spot: LightSpot | None
    flag: str


@dataclass
class _LightState:
    kind: str
    body: np.ndarray  # (2,) body-frame x, y (m)
    height: float
    state: MotionState | None = None
    misses: int = 0
    companions: CompanionModel | None = None  # the robot's own lights beside this one


@dataclass
class _RobotState:
    name: str
    lights: list[int]  # indices into the tracker's light list
    acquired: bool = False
    # candidate detections while being acquired: (frame index, time, positions, spots)
    pending: list[tuple[int, float, list[np.ndarray], list[LightSpot]]] = field(
        default_factory=list)
    last_seen: tuple[float, np.ndarray] | None = None  # time, mean light position (px)
    offsets: dict[tuple[int, int], np.ndarray] = field(default_factory=dict)


class MarkerTracker:
    """Frame-by-frame association of spots with every light of a marker set.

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
        self.markers = markers
        self.calibration = calibration
        self.config = config
        self.marker_config = marker_config
        self.px_per_m = px_per_m
        self.frame_size = frame_size
        self.accel_px = config.accel_sigma * px_per_m
        self.min_gate_px = config.min_gate * px_per_m
        self.max_speed_px = config.max_speed * px_per_m
        self.lights: list[_LightState] = []
        self.robots: list[_RobotState] = []
        for robot in markers.robots:
            indices = []
            for light in robot.lights:
                indices.append(len(self.lights))
                declared = [float(np.hypot(cx - light.x, cy - light.y)) * px_per_m
                            for cx, cy, _ in robot.companions]
                self.lights.append(_LightState(
                    light.kind, np.array([light.x, light.y]), light.z,
                    companions=CompanionModel(config.companion_reach * px_per_m,
                                              config.companion_frames,
                                              config.min_travel * px_per_m,
                                              learned=declared)))
            self.robots.append(_RobotState(robot.name, indices))
        self.colours = tuple(sorted({light.colour for robot in markers.robots
                                     for light in robot.lights if light.colour}))
        self.by_size = any(light.size for robot in markers.robots for light in robot.lights)
        #: Earlier frames' lights resolved at an acquisition: ``(frame index, light, result)``;
        #: the caller takes them with :meth:`take_backfill`.
        self.backfill: list[tuple[int, int, LightResult]] = []
        self._predicted: tuple[float, list[MotionState | None]] | None = None

    def take_backfill(self) -> list[tuple[int, int, LightResult]]:
        """The earlier frames resolved since the last call (and forget them)."""
        out, self.backfill = self.backfill, []
        return out

    # -- where to look ---------------------------------------------------------------------
    def needs_full_frame(self, index: int) -> bool:
        """True while a robot is not acquired (or lost), and for a survey every
        ``survey_interval`` frames."""
        return (any(not r.acquired for r in self.robots)
                or index % self.config.survey_interval == 0)

    def search_boxes(self, time: float) -> list[tuple[int, int, int, int]] | None:
        """Windows ``(u0, v0, u1, v1)`` around every tracked light's prediction, overlapping
        ones merged; None when the whole frame must be searched."""
        boxes = []
        for light, state in zip(self.lights, self._predictions(time), strict=True):
            if state is None:
                continue
            radius = self._gate_radius(light, state) + self.config.window_margin_px
            if radius > max(self.frame_size):
                return None
            u, v = state.position
            boxes.append([int(np.floor(u - radius)), int(np.floor(v - radius)),
                          int(np.ceil(u + radius)) + 1, int(np.ceil(v + radius)) + 1])
        return _merge_boxes(boxes)

    def _predictions(self, time: float) -> list[MotionState | None]:
        """Every light's filter predicted to ``time`` (None for a light not tracked); the
        search windows and the decision of one frame share them."""
        if self._predicted is None or self._predicted[0] != time:
            self._predicted = (time, [None if light.state is None else
                                      predict(light.state, time, self.accel_px)
                                      for light in self.lights])
        return self._predicted[1]

    def _gate_radius(self, light: _LightState, state: MotionState) -> float:
        _, s = innovation(state, state.position[None, :], self.config.measurement_sigma_px)
        gate = self.config.gate_sigma * float(np.sqrt(np.linalg.eigvalsh(s).max()))
        return max(gate, self.min_gate_px)

    # -- deciding --------------------------------------------------------------------------
    def step(self, index: int, time: float, spots: list[LightSpot],
             full_frame: bool) -> list[LightResult]:
        """Decide which spot is which light in frame ``index`` (capture time ``time``, s).

        Returns one :class:`LightResult` per light, in marker order (robot by robot).
        """
        results = [LightResult(None, MISSING) for _ in self.lights]
        predicted = {k: state for k, state in enumerate(self._predictions(time))
                     if state is not None}
        self._predicted = None  # the states change below
        self._predict_hidden(predicted, time)
        tracked = sorted(predicted)
        used: set[int] = set()
        if tracked and spots:
            used = self._associate(tracked, predicted, spots, results, time, index)
        for k in tracked:
            light = self.lights[k]
            if results[k].spot is None:
                light.state = predicted[k]
                light.misses += 1
        self._after_frame(time, results)
        if full_frame:
            free = [s for i, s in enumerate(spots) if i not in used]
            self._acquire(index, time, free, results)
        return results

    def _associate(self, tracked: list[int], predicted: dict[int, MotionState],
                   spots: list[LightSpot], results: list[LightResult], time: float,
                   index: int = 0) -> set[int]:
        uv = np.array([[s.spot.u, s.spot.v] for s in spots])
        gates = np.zeros((len(tracked), len(spots)), bool)
        d2s = np.zeros((len(tracked), len(spots)))
        for row, k in enumerate(tracked):
            residuals, s = innovation(predicted[k], uv, self.config.measurement_sigma_px)
            d2s[row] = mahalanobis2(residuals, s)
            distance = np.hypot(residuals[:, 0], residuals[:, 1])
            gates[row] = (d2s[row] <= self.config.gate_sigma ** 2) | (distance <= self.min_gate_px)
        # A spot's colour is measured where it decides something: a spot in the gates of two
        # lights, a light with two spots in its gate or coming back after a miss (its gate
        # grew), and every spot of an acquisition; a lone spot in the lone, tight gate of a
        # light tracked the frame before is the light's (its colour was checked when acquired).
        coasting = np.array([self.lights[k].misses > 0 for k in tracked])
        contested = ((gates.sum(axis=0) > 1)[None, :] | (gates.sum(axis=1) > 1)[:, None]
                     | coasting[:, None])
        cost = np.full((len(tracked), len(spots)), _FORBIDDEN)
        for row, k in enumerate(tracked):
            light = self.lights[k]
            for col in np.flatnonzero(gates[row]):
                penalty = self._colour_cost(light, spots[col]) if contested[row, col] else 0.0
                if penalty < _FORBIDDEN:
                    cost[row, col] = d2s[row, col] + penalty
        rows, cols = least_cost_assignment(cost, _FORBIDDEN)
        chosen: dict[int, int] = {}
        for row, col in zip(rows, cols, strict=True):
            if cost[row, col] < _FORBIDDEN:
                chosen[tracked[row]] = int(col)
        self._spacing_gate(chosen, spots, predicted)
        self._size_order(chosen, spots)
        used = set()
        for row, k in enumerate(tracked):
            if k not in chosen:
                continue
            col = chosen[k]
            light_spot = spots[col]
            spot = light_spot.spot
            flag = OK
            light = self.lights[k]
            beside = self._beside(spot, col, uv, set(chosen.values()))
            light.companions.observe(index, np.array([spot.u, spot.v]), beside)
            rivals = [c for c in np.flatnonzero(gates[row]) if c != col
                      and not light.companions.is_companion(
                          float(np.hypot(*(uv[c] - (spot.u, spot.v)))))]
            if rivals or spot.clipped or self._near_other_light(k, spot, predicted):
                flag = AMBIGUOUS
            sigma = self.config.measurement_sigma_px if flag == OK else max(
                self.config.measurement_sigma_px, spot.radius)
            light.state = update(predicted[k], np.array([spot.u, spot.v]), sigma)
            light.misses = 0
            results[k] = LightResult(light_spot, flag)
            used.add(col)
        return used

    def _beside(self, spot: Spot, col: int, uv: np.ndarray, taken: set[int]) -> list[float]:
        """Distances (px) of the spots within a companion's reach of ``spot`` that no light
        of the marker file took (candidates for the robot's own status lights)."""
        distances = np.hypot(uv[:, 0] - spot.u, uv[:, 1] - spot.v)
        reach = self.config.companion_reach * self.px_per_m
        return [float(d) for c, d in enumerate(distances)
                if c != col and c not in taken and 0 < d <= reach]

    def _near_other_light(self, k: int, spot: Spot, predicted: dict[int, MotionState]) -> bool:
        """True if another tracked light is expected close enough to mix its light (core or
        glare halo) into ``spot``: their centroids are then pulled towards each other."""
        reach = 2.5 * spot.radius + self.config.window_margin_px
        return any(m != k and np.hypot(*(state.position - (spot.u, spot.v))) <= reach
                   for m, state in predicted.items())

    def _colour_cost(self, light: _LightState, spot: LightSpot) -> float:
        if self.by_size or light.kind not in ("red", "green", "blue", "white"):
            return 0.0
        if spot.colour is None:
            return UNKNOWN_COLOUR_COST
        return 0.0 if spot.colour == light.kind else _FORBIDDEN

    def _floor(self, light: _LightState, spot: Spot) -> np.ndarray:
        return self.calibration.to_floor(np.array([[spot.u, spot.v]]), light.height)[0]

    def _floors(self, pairs: dict[int, Spot]) -> dict[int, np.ndarray]:
        """Floor positions (m) of spots taken as lights ``{light: spot}``, each on its light's
        plane (one back-projection per distinct height)."""
        out: dict[int, np.ndarray] = {}
        heights: dict[float, list[int]] = {}
        for k in pairs:
            heights.setdefault(self.lights[k].height, []).append(k)
        for height, keys in heights.items():
            uv = np.array([[pairs[k].u, pairs[k].v] for k in keys])
            for k, xy in zip(keys, self.calibration.to_floor(uv, height), strict=True):
                out[k] = xy
        return out

    def _spacing_gate(self, chosen: dict[int, int], spots: list[LightSpot],
                      predicted: dict[int, MotionState]) -> None:
        """Drop, per robot, the light furthest from its prediction while its lights are not
        the marker's distance apart."""
        tolerance = self.marker_config.spacing_tolerance
        floors = self._floors({k: spots[i].spot for k, i in chosen.items()})
        for robot in self.robots:
            mine = [k for k in robot.lights if k in chosen]
            while len(mine) >= 2:
                broken = any(
                    abs(float(np.linalg.norm(floors[a] - floors[b]))
                        - float(np.linalg.norm(self.lights[a].body - self.lights[b].body)))
                    > tolerance for i, a in enumerate(mine) for b in mine[i + 1:])
                if not broken:
                    break
                worst = max(mine, key=lambda k: float(np.hypot(
                    *(np.array([spots[chosen[k]].spot.u, spots[chosen[k]].spot.v])
                      - predicted[k].position))))
                del chosen[worst]
                mine.remove(worst)

    def _size_order(self, chosen: dict[int, int], spots: list[LightSpot]) -> None:
        """Lights told apart by size: a robot's large light must have the larger flux; if the
        two were taken the other way round, exchange them."""
        if not self.by_size:
            return
        for robot in self.robots:
            large = [k for k in robot.lights if self.lights[k].kind.startswith("large")
                     and k in chosen]
            small = [k for k in robot.lights if self.lights[k].kind.startswith("small")
                     and k in chosen]
            if len(large) == 1 and len(small) == 1:
                a, b = large[0], small[0]
                if spots[chosen[a]].spot.flux < spots[chosen[b]].spot.flux:
                    chosen[a], chosen[b] = chosen[b], chosen[a]

    def _predict_hidden(self, predicted: dict[int, MotionState], time: float) -> None:
        """A light lost for a while, whose robot has another light tracked: predict it from
        that light and their last seen offset, with a wide gate."""
        for robot in self.robots:
            for k in robot.lights:
                light = self.lights[k]
                if light.state is None or light.misses <= self.config.coast_frames:
                    continue
                anchors = [m for m in robot.lights if m != k and m in predicted
                           and self.lights[m].misses == 0 and (m, k) in robot.offsets]
                if not anchors:
                    continue
                m = anchors[0]
                uv = predicted[m].position + robot.offsets[(m, k)]
                sigma = self.marker_config.lost_light_gate * self.px_per_m / \
                    self.config.gate_sigma
                predicted[k] = start_state(uv, time, sigma, self.max_speed_px)

    def _after_frame(self, time: float, results: list[LightResult]) -> None:
        for robot in self.robots:
            if not robot.acquired:
                continue
            seen = [k for k in robot.lights if results[k].spot is not None]
            if seen:
                uv = {k: np.array([results[k].spot.spot.u, results[k].spot.spot.v])
                      for k in seen}
                robot.last_seen = (time, np.mean(list(uv.values()), axis=0))
                for a in seen:
                    for b in seen:
                        if a != b:
                            robot.offsets[(a, b)] = uv[b] - uv[a]
            elif all(self.lights[k].misses > self.config.coast_frames for k in robot.lights):
                robot.acquired = False  # lost: sought again in the whole frame
                robot.pending = []
                for k in robot.lights:
                    self.lights[k].state = None
                    self.lights[k].misses = 0

    # -- acquisition -----------------------------------------------------------------------
    def _acquire(self, index: int, time: float, spots: list[LightSpot],
                 results: list[LightResult]) -> None:
        waiting = [r for r, robot in enumerate(self.robots) if not robot.acquired]
        if not waiting or len(spots) < 1:
            for r in waiting:
                self.robots[r].pending = []
            return
        taken_spots: set[int] = set()
        found: dict[int, list[int]] = {}
        # A robot being confirmed continues with the pair nearest its last one (robots with
        # identical markers would otherwise trade pairs from frame to frame) ...
        for r in waiting:
            robot = self.robots[r]
            if not robot.pending:
                continue
            _, last_time, last_uv, _ = robot.pending[-1]
            reach = self.max_speed_px * max(time - last_time, 0.0) + self.min_gate_px
            best, best_distance = None, reach
            for _error, picks in self._pairs(robot, spots):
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
                for error, picks in self._pairs(self.robots[r], spots):
                    candidates.append((error, r, picks))
        candidates.sort(key=lambda c: c[0])
        for _error, r, picks in candidates:
            if r in found or taken_spots.intersection(picks):
                continue
            robot = self.robots[r]
            uv = [np.array([spots[i].spot.u, spots[i].spot.v]) for i in picks]
            if robot.last_seen is not None:
                last_time, last_uv = robot.last_seen
                reach = self.max_speed_px * max(time - last_time, 0.0) + self.min_gate_px
                if np.hypot(*(np.mean(uv, axis=0) - last_uv)) > reach:
                    continue
            found[r] = picks
            taken_spots.update(picks)
        for r in waiting:
            robot = self.robots[r]
            if r not in found:
                robot.pending = []
                continue
            uv = [np.array([spots[i].spot.u, spots[i].spot.v]) for i in found[r]]
            if robot.pending:
                last_index, last_time, last_uv, _ = robot.pending[-1]
                reach = self.max_speed_px * max(time - last_time, 0.0) + self.min_gate_px
                if last_index != index - 1 or max(
                        np.hypot(*(a - b)) for a, b in zip(uv, last_uv, strict=True)) > reach:
                    robot.pending = []
            robot.pending.append((index, time, uv, [spots[i] for i in found[r]]))
            if len(robot.pending) < self.config.confirm_frames:
                continue
            robot.acquired = True
            for earlier, _, _, picked in robot.pending[:-1]:
                for k, spot in zip(robot.lights, picked, strict=True):
                    self.backfill.append((earlier, k, LightResult(
                        spot, AMBIGUOUS if spot.spot.clipped else OK)))
            robot.pending = []
            for k, i in zip(robot.lights, found[r], strict=True):
                light = self.lights[k]
                spot = spots[i]
                light.state = start_state(np.array([spot.spot.u, spot.spot.v]), time,
                                          self.config.measurement_sigma_px, self.max_speed_px)
                light.misses = 0
                results[k] = LightResult(spot, AMBIGUOUS if spot.spot.clipped else OK)

    def _pairs(self, robot: _RobotState, spots: list[LightSpot]
               ) -> list[tuple[float, list[int]]]:
        """Assignments of free spots to all of a robot's lights that fit its colours (or
        sizes) and its spacing, with their largest spacing error (m)."""
        lights = [self.lights[k] for k in robot.lights]
        options = []
        for light in lights:
            fits = [i for i, s in enumerate(spots) if self._colour_cost(light, s) < _FORBIDDEN]
            options.append(fits)
        out: list[tuple[float, list[int]]] = []
        floors: dict[tuple[int, int], np.ndarray] = {}

        def floor(light_index: int, spot_index: int) -> np.ndarray:
            key = (light_index, spot_index)
            if key not in floors:
                floors[key] = self._floor(lights[light_index], spots[spot_index].spot)
            return floors[key]

        def extend(j: int, picks: list[int], worst: float) -> None:
            if j == len(lights):
                if self.by_size and not self._sizes_fit(lights, [spots[i] for i in picks]):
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
                if error <= self.marker_config.spacing_tolerance:
                    extend(j + 1, picks + [i], error)

        if len(spots) <= 40:  # a dark room holds a handful of lights; a lit one is not tracked
            extend(0, [], 0.0)
        return out

    @staticmethod
    def _sizes_fit(lights: list[_LightState], spots: list[LightSpot]) -> bool:
        large = [s.spot.flux for lt, s in zip(lights, spots, strict=True)
                 if lt.kind.startswith("large")]
        small = [s.spot.flux for lt, s in zip(lights, spots, strict=True)
                 if lt.kind.startswith("small")]
        return not large or not small or min(large) > max(small)


def _merge_boxes(boxes: list[list[int]]) -> list[tuple[int, int, int, int]]:
    """Overlapping boxes merged into their bounding boxes (so no spot is found twice)."""
    merged = True
    while merged:
        merged = False
        for i in range(len(boxes)):
            for j in range(i + 1, len(boxes)):
                a, b = boxes[i], boxes[j]
                if a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]:
                    boxes[i] = [min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]),
                                max(a[3], b[3])]
                    del boxes[j]
                    merged = True
                    break
            if merged:
                break
    return [tuple(b) for b in boxes]

