"""The one association of tracking: which spot, frame by frame, is which light of which robot.

``vass track`` with a marker file (:mod:`~vass.tracking.marker_tracker`: several robots, each
with lights told apart by colour or size) and without one (:mod:`~vass.tracking.tracker`: the
single LED, a robot with one light) run this association, :class:`LightTracker`; they differ
only in how a robot is first found (:class:`AcquisitionPolicy`).  Per frame:

- **Prediction and gating** (:class:`TrackFilter`, one per-light track :class:`LightTrack`).
  Every light has its own constant-velocity Kalman filter in the image (:mod:`motion`); a spot
  can be a light when it is inside the light's gate (``gate_sigma`` standard deviations, at
  least ``min_gate``), the policy does not rule it out (the single LED's static lights) and its
  colour is not another colour.  The association of all lights with all spots at once is the
  assignment of least total squared Mahalanobis distance (one light: the nearest;
  :func:`~vass.tracking.assignment.least_cost_assignment`), so two robots whose lights pass
  close to each other (identical markers included) keep their lights as long as the filters
  tell them apart.  A second spot inside a light's gate (not a learned companion,
  :mod:`companions`), a spot cut by the image border, or another light close enough to mix
  into the spot make the light ``ambiguous``; a doubtful centre does not steer the filter.
  No spot: ``missing``, the filter coasts and its gate grows.
- **Spacing gate.**  A robot's lights are a rigid body: each light's floor position on its own
  plane (lights may sit at different heights: parallax) must be the marker's spacing apart,
  within ``spacing_tolerance``.  A pair that is not is broken: the light further from its
  prediction is dropped for this frame.
- **One light hidden.**  A light lost for more than ``coast_frames`` frames while another light
  of its robot is tracked is predicted from that light and the last seen offset between them,
  with a gate wide enough for the robot's turn since.
- **Lost.**  A robot whose lights all stayed unseen for more than ``coast_frames`` frames is
  either sought again by its policy (:attr:`AcquisitionPolicy.coast_when_lost` False: the
  marker's pattern search) or kept coasting with whole-frame searches, a candidate then having
  to be reachable at ``max_speed`` from where the light was last seen (True: the single LED).
- **Acquisition** (the policy): a robot not yet found.  The marker's: a pattern of free spots
  whose colours and spacing fit, seen in ``confirm_frames`` frames
  (:class:`~vass.tracking.marker_tracker.PatternAcquisition`); the single LED's: the first light
  that moves, static lights learned and never taken, the brightest steady light as a last
  resort, companions (:class:`~vass.tracking.tracker.LedAcquisition`).

Lengths in the configuration are metres on the lights' plane, converted to pixels with the
calibration's scale at the image centre (``px_per_m``); the ~10 % variation of scale across the
image does not matter for gates.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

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
from vass_base.errors import InputError
from vass_base.marker_file import MarkerSet

#: Fastest a tracked robot may be set to move (m/s): ten times a fast lab robot (2 m/s).
MAX_PLAUSIBLE_SPEED = 20.0
#: Cost (squared standard deviations) of giving a light a spot whose colour could not be told.
UNKNOWN_COLOUR_COST = 4.0
_FORBIDDEN = 1e12

#: A search window ``(u0, v0, u1, v1)`` (px).
Box = tuple[int, int, int, int]


@dataclass(frozen=True)
class TrackerConfig:
    """How spots are associated with lights over time (the LED's and a marker file's).

    Parameters
    ----------
    max_speed
        Fastest the LED can move over the floor (m/s).  A P3-AT is limited to 0.7 m/s and
        360 deg/s (docs/simulator.md); an LED 0.3 m from the turning centre at 360 deg/s moves at
        1.9 m/s, hence 2.5 m/s.
    accel_sigma
        Standard deviation of the LED's acceleration between frames (m/s^2) in the motion model.
        The paper's limits (0.2 m/s^2, 360 deg/s^2) and the scenario's circle (0.06 m/s^2
        centripetal) keep real accelerations well under 1 m/s^2.
    gate_sigma
        Gate radius in standard deviations of the predicted position.
    min_gate
        Smallest gate radius (m): a spot this close to the prediction always qualifies.
    measurement_sigma_px
        Standard deviation of a measured centre used by the filter (px).
    coast_frames
        Frames without the LED after which the whole frame is searched.
    window_margin_px
        Margin searched beyond the gate (px; room for the spot's own extent).
    survey_interval
        Frames between whole-frame searches while tracking (to learn the static lights).
    static_radius_px
        A light that stays within this distance of where it was first seen is still (px).
    static_time
        Time a still light must be seen before it is taken as static (s).
    min_travel
        Distance a light must move to be taken as the LED during acquisition (m).
    confirm_frames
        Consecutive frames a moving light must be seen in before it is taken as the LED (noise
        that happens to line up does not last).
    companion_reach
        Farthest a companion (the robot's own status light, moving rigidly with the LED) may be
        from the LED to be learned as one (m): "several centimetres" of a robot's top.
    companion_frames
        Frames a light must be seen at the same distance from the LED, while the LED moves by
        ``min_travel``, before it is learned as a companion (a third of a second at 30 fps: a
        light that happens to pass at a fixed distance does not keep it while the LED moves).
    """

    max_speed: float = 2.5
    accel_sigma: float = 1.0
    gate_sigma: float = 5.0
    min_gate: float = 0.01
    measurement_sigma_px: float = 0.2
    coast_frames: int = 5
    window_margin_px: int = 12
    survey_interval: int = 30
    static_radius_px: float = 2.0
    static_time: float = 2.0
    min_travel: float = 0.03
    confirm_frames: int = 5
    companion_reach: float = 0.08
    companion_frames: int = 10

    def __post_init__(self) -> None:
        for name in ("max_speed", "accel_sigma", "gate_sigma", "min_gate", "measurement_sigma_px",
                     "static_radius_px", "min_travel", "companion_reach"):
            value = getattr(self, name)
            if not (value > 0 and math.isfinite(value)):
                raise InputError(f"tracker setting {name} must be a finite number > 0, not "
                                 f"{value}")
        if self.max_speed > MAX_PLAUSIBLE_SPEED:
            raise InputError(f"max_speed {self.max_speed:g} m/s is beyond any planar robot "
                             f"(at most {MAX_PLAUSIBLE_SPEED:g} m/s): the gate would take any "
                             "light for the LED; speeds are in m/s")
        if self.survey_interval < 1 or self.coast_frames < 0 or self.confirm_frames < 1 \
                or self.companion_frames < 1:
            raise InputError("survey_interval, confirm_frames and companion_frames must be >= 1, "
                             "coast_frames >= 0")


@dataclass(frozen=True)
class MarkerTrackerConfig:
    """Settings of a marker file's tracking beyond :class:`TrackerConfig`.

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
        colour | None)``); None: no colour (the single LED, a size-class marker, a grey video).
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


@dataclass(frozen=True)
class TrackFilter:
    """The per-light filter's numbers in pixels, and its prediction, gate and correction
    (every light's, and the single LED's other lights' in its surveys).

    Attributes
    ----------
    accel_px
        Standard deviation of the random acceleration (px/s^2).
    measurement_sigma_px
        Standard deviation of a measured centre (px).
    gate_sigma
        Gate radius in standard deviations.
    min_gate_px
        Smallest gate radius (px).
    max_speed_px
        Fastest a light moves (px/s): the unknown velocity's spread at a start, the reach of a
        lost light.
    window_margin_px
        Margin searched beyond the gate (px).
    """

    accel_px: float
    measurement_sigma_px: float
    gate_sigma: float
    min_gate_px: float
    max_speed_px: float
    window_margin_px: int

    @classmethod
    def of(cls, config: TrackerConfig, px_per_m: float) -> TrackFilter:
        """The filter of ``config`` at ``px_per_m`` (px/m)."""
        if not px_per_m > 0:
            raise ValueError("px_per_m must be > 0")
        return cls(config.accel_sigma * px_per_m, config.measurement_sigma_px,
                   config.gate_sigma, config.min_gate * px_per_m, config.max_speed * px_per_m,
                   config.window_margin_px)

    def predict(self, state: MotionState, time: float) -> MotionState:
        """``state`` predicted to ``time`` (s)."""
        return predict(state, time, self.accel_px)

    def gate_radius(self, state: MotionState) -> float:
        """The gate's radius around ``state``'s position (px): ``gate_sigma`` along the
        innovation's widest axis, at least ``min_gate_px``."""
        _, s = innovation(state, state.position[None, :], self.measurement_sigma_px)
        return max(self.gate_sigma * float(np.sqrt(np.linalg.eigvalsh(s).max())),
                   self.min_gate_px)

    def gate(self, state: MotionState, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Squared Mahalanobis distances of (N, 2) positions ``uv`` (px) from ``state``'s
        prediction, and which are inside its gate."""
        residuals, s = innovation(state, uv, self.measurement_sigma_px)
        d2 = mahalanobis2(residuals, s)
        distance = np.hypot(residuals[:, 0], residuals[:, 1])
        return d2, (d2 <= self.gate_sigma ** 2) | (distance <= self.min_gate_px)

    def window(self, state: MotionState, frame_size: tuple[int, int]) -> list[int] | None:
        """The search window around ``state``'s gate (``[u0, v0, u1, v1]``, px), None when it
        is wider than the frame."""
        radius = self.gate_radius(state) + self.window_margin_px
        if radius > max(frame_size):
            return None
        u, v = state.position
        return [int(np.floor(u - radius)), int(np.floor(v - radius)),
                int(np.ceil(u + radius)) + 1, int(np.ceil(v + radius)) + 1]

    def corrected(self, state: MotionState, spot: Spot, flag: str) -> MotionState:
        """``state`` corrected by ``spot``'s centre; a doubtful (not ``ok``) centre may be off
        by up to the spot's size and must not steer the filter: its sigma is that size."""
        sigma = self.measurement_sigma_px if flag == OK else max(self.measurement_sigma_px,
                                                                 spot.radius)
        return update(state, np.array([spot.u, spot.v]), sigma)

    def started(self, uv: np.ndarray, time: float, position_sigma: float) -> MotionState:
        """A filter started at ``uv`` (px) at ``time`` (s), its velocity unknown."""
        return start_state(uv, time, position_sigma, self.max_speed_px)


@dataclass
class LightTrack:
    """One light's track: its filter, its misses, where it was last seen, its companions.

    Attributes
    ----------
    kind
        Its colour or size class (:attr:`vass_base.marker_file.Light.kind`).
    body
        (2,) its place in the robot's body frame (m).
    height
        Its height above the floor (m).
    companions
        The robot's own lights beside this one (:mod:`companions`).
    state
        Its filter, None while it is not tracked.
    misses
        Frames in a row it was not seen.
    last_seen
        ``(time, uv)`` where it was last seen (s, px).
    """

    kind: str
    body: np.ndarray
    height: float
    companions: CompanionModel
    state: MotionState | None = None
    misses: int = 0
    last_seen: tuple[float, np.ndarray] | None = None

    def seen(self, state: MotionState, spot: Spot, time: float) -> None:
        """Seen at ``spot`` at ``time`` (s), its filter now ``state`` (corrected by the spot,
        or started at an acquisition)."""
        self.state, self.misses = state, 0
        self.last_seen = (time, np.array([spot.u, spot.v]))

    def missed(self, predicted: MotionState) -> None:
        """Not seen: the filter coasts."""
        self.state = predicted
        self.misses += 1

    def forget(self) -> None:
        """Not tracked any more (its robot is sought again)."""
        self.state, self.misses = None, 0


@dataclass
class RobotTrack:
    """A robot: its lights and whether it has been found.

    Attributes
    ----------
    name
        The robot's name.
    lights
        Indices of its lights in the tracker's list.
    acquired
        Whether it is being tracked.
    pending
        The pattern search's candidate detections while it is confirmed: ``(frame index,
        time, positions, spots)``.
    last_seen
        ``(time, mean light position)`` (s, px).
    offsets
        Last seen image offsets between its lights ``{(a, b): uv_b - uv_a}`` (px).
    """

    name: str
    lights: list[int]
    acquired: bool = False
    pending: list[tuple[int, float, list[np.ndarray], list[LightSpot]]] = field(
        default_factory=list)
    last_seen: tuple[float, np.ndarray] | None = None
    offsets: dict[tuple[int, int], np.ndarray] = field(default_factory=dict)


class AcquisitionPolicy(Protocol):
    """How :class:`LightTracker` finds a robot, and the rules that go with it.

    Attributes
    ----------
    coast_when_lost
        True: a light lost for more than ``coast_frames`` frames keeps coasting, sought in the
        whole frame within ``max_speed`` of where it was last seen; False: its robot, all its
        lights lost, is sought again by :meth:`acquire`.
    """

    coast_when_lost: bool

    def acquire(self, tracker: LightTracker, index: int, time: float, spots: list[LightSpot],
                results: list[LightResult], full_frame: bool) -> None:
        """Seek the robots not acquired among the free ``spots`` of frame ``index``; start the
        lights of one found (:meth:`LightTrack.seen`, ``robot.acquired``), set its results
        and queue its earlier frames in ``tracker.backfill``."""

    def survey(self, tracker: LightTracker, index: int, time: float, spots: list[LightSpot],
               predicted: dict[int, MotionState]) -> None:
        """A whole frame's spots while lights are tracked (``predicted``: their predictions)."""

    def eligible(self, spots: list[LightSpot]) -> np.ndarray | None:
        """Which spots may be a light at all (bool per spot); None: every one."""

    def near_known_light(self, tracker: LightTracker, k: int, spot: Spot) -> bool:
        """True if a light the policy knows of (not one of the tracker's) mixes into ``spot``,
        taken by light ``k``."""

    def judged(self, tracker: LightTracker, k: int, index: int, spot: Spot, flag: str,
               beside: list[float], rivals: list[float]) -> None:
        """Light ``k`` was seen at ``spot`` with ``flag`` (``beside``: distances of untaken
        spots within a companion's reach; ``rivals``: of the other spots in its gate, px)."""

    def unseen(self, tracker: LightTracker, k: int, predicted: MotionState,
               spots: list[LightSpot]) -> LightResult | None:
        """Light ``k`` has no spot in its gate: a result to report anyway (None: missing)."""

    def finish(self, tracker: LightTracker) -> list[tuple[int, int, LightResult]]:
        """At the end of the video: last decisions ``(frame index, light, result)``."""


class LightTracker:
    """Frame-by-frame association of spots with every light of a marker set (module docs).

    Parameters
    ----------
    markers
        The robots and their lights (the single LED: one robot, one light).
    calibration
        The camera (floor positions of spots for the spacing gate); None with one light per
        robot.
    config
        Gates and motion model.
    marker_config
        Spacing gate and hidden-light prediction.
    px_per_m
        Image scale on the lights' plane (px/m).
    frame_size
        (width, height) (px).
    policy
        How robots are found (:class:`AcquisitionPolicy`).
    """

    def __init__(self, markers: MarkerSet, calibration: Calibration | None,
                 config: TrackerConfig, marker_config: MarkerTrackerConfig, px_per_m: float,
                 frame_size: tuple[int, int], policy: AcquisitionPolicy) -> None:
        self.markers = markers
        self.calibration = calibration
        self.config = config
        self.marker_config = marker_config
        self.px_per_m = px_per_m
        self.frame_size = frame_size
        self.filter = TrackFilter.of(config, px_per_m)
        self.policy = policy
        self.lights: list[LightTrack] = []
        self.robots: list[RobotTrack] = []
        for robot in markers.robots:
            indices = []
            for light in robot.lights:
                indices.append(len(self.lights))
                declared = [float(np.hypot(cx - light.x, cy - light.y)) * px_per_m
                            for cx, cy, _ in robot.companions]
                self.lights.append(LightTrack(
                    light.kind, np.array([light.x, light.y]), light.z,
                    CompanionModel(config.companion_reach * px_per_m, config.companion_frames,
                                   config.min_travel * px_per_m, learned=declared)))
            self.robots.append(RobotTrack(robot.name, indices))
        if calibration is None and any(len(r.lights) > 1 for r in self.robots):
            raise ValueError("a robot with several lights needs the calibration")
        self.colours = tuple(sorted({light.colour for robot in markers.robots
                                     for light in robot.lights if light.colour}))
        self.by_size = any(light.size for robot in markers.robots for light in robot.lights)
        #: Earlier frames' lights resolved since (an acquisition's, a companion learned):
        #: ``(frame index, light, result)``; the caller takes them with :meth:`take_backfill`.
        self.backfill: list[tuple[int, int, LightResult]] = []
        self._predicted: tuple[float, list[MotionState | None]] | None = None
        #: The last step's predictions of the tracked lights ``{light: state}``.
        self.predicted: dict[int, MotionState] = {}

    @property
    def min_gate_px(self) -> float:
        return self.filter.min_gate_px

    @property
    def max_speed_px(self) -> float:
        return self.filter.max_speed_px

    def take_backfill(self) -> list[tuple[int, int, LightResult]]:
        """The earlier frames resolved since the last call (and forget them)."""
        out, self.backfill = self.backfill, []
        return out

    def finish(self) -> list[tuple[int, int, LightResult]]:
        """At the end of the video: the policy's last decisions (the single LED's steady
        light), ``(frame index, light, result)``."""
        return self.policy.finish(self)

    # -- where to look ---------------------------------------------------------------------
    def _lost(self, light: LightTrack) -> bool:
        """A light coasting beyond ``coast_frames`` that its policy keeps coasting."""
        return (self.policy.coast_when_lost and light.state is not None
                and light.misses > self.config.coast_frames)

    def needs_full_frame(self, index: int) -> bool:
        """True while a robot is not acquired (or lost), and for a survey every
        ``survey_interval`` frames."""
        return (any(not r.acquired for r in self.robots)
                or any(self._lost(light) for light in self.lights)
                or index % self.config.survey_interval == 0)

    def search_boxes(self, time: float) -> list[Box] | None:
        """Windows ``(u0, v0, u1, v1)`` around every tracked light's prediction, overlapping
        ones merged; None when the whole frame must be searched."""
        boxes = []
        for light, state in zip(self.lights, self._predictions(time), strict=True):
            if state is None:
                continue
            box = None if self._lost(light) else self.filter.window(state, self.frame_size)
            if box is None:
                return None
            boxes.append(box)
        return _merge_boxes(boxes)

    def _predictions(self, time: float) -> list[MotionState | None]:
        """Every light's filter predicted to ``time`` (None for a light not tracked); the
        search windows and the decision of one frame share them."""
        if self._predicted is None or self._predicted[0] != time:
            self._predicted = (time, [None if light.state is None else
                                      self.filter.predict(light.state, time)
                                      for light in self.lights])
        return self._predicted[1]

    # -- deciding --------------------------------------------------------------------------
    def step(self, index: int, time: float, spots: list[LightSpot],
             full_frame: bool) -> list[LightResult]:
        """Decide which spot is which light in frame ``index`` (capture time ``time``, s).

        Parameters
        ----------
        index
            Frame index.
        time
            Capture time used for the motion model (s).
        spots
            Spots found in the search windows, or in the whole frame if ``full_frame``.
        full_frame
            True if ``spots`` are all the spots of the frame.

        Returns
        -------
        list of LightResult
            One per light, in marker order (robot by robot).
        """
        results = [LightResult(None, MISSING) for _ in self.lights]
        predicted = {k: state for k, state in enumerate(self._predictions(time))
                     if state is not None}
        self._predicted = None  # the states change below
        self.predicted = predicted
        if full_frame and predicted:
            self.policy.survey(self, index, time, spots, predicted)
        self._predict_hidden(predicted, time)
        tracked = sorted(predicted)
        used: set[int] = set()
        if tracked and spots:
            used = self._associate(tracked, predicted, spots, results, time, index)
        for k in tracked:
            if results[k].spot is None:
                self.lights[k].missed(predicted[k])
                unseen = self.policy.unseen(self, k, predicted[k], spots)
                if unseen is not None:
                    results[k] = unseen
        self._after_frame(time, results)
        free = [s for i, s in enumerate(spots) if i not in used]
        self.policy.acquire(self, index, time, free, results, full_frame)
        return results

    def _associate(self, tracked: list[int], predicted: dict[int, MotionState],
                   spots: list[LightSpot], results: list[LightResult], time: float,
                   index: int = 0) -> set[int]:
        uv = np.array([[s.spot.u, s.spot.v] for s in spots])
        gates = np.zeros((len(tracked), len(spots)), bool)
        d2s = np.zeros((len(tracked), len(spots)))
        eligible = self.policy.eligible(spots)
        for row, k in enumerate(tracked):
            d2s[row], gates[row] = self.filter.gate(predicted[k], uv)
            light = self.lights[k]
            if self._lost(light) and light.last_seen is not None:
                # Lost for a while: the light cannot have gone further than max_speed allows.
                last_time, last_uv = light.last_seen
                reach = self.max_speed_px * max(time - last_time, 0.0) + self.min_gate_px
                gates[row] &= np.hypot(*(uv - last_uv).T) <= reach
        if eligible is not None:
            gates &= eligible[None, :]
        cost = self._costs(tracked, spots, gates, d2s)
        chosen: dict[int, int] = {}
        for row, col in _assignment(cost):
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
            rivals = [d for d in (float(np.hypot(*(uv[c] - (spot.u, spot.v))))
                                  for c in np.flatnonzero(gates[row]) if c != col)
                      if not light.companions.is_companion(d)]
            if rivals or spot.clipped or self._near_other_light(k, spot, predicted) \
                    or self.policy.near_known_light(self, k, spot):
                flag = AMBIGUOUS
            self.policy.judged(self, k, index, spot, flag, beside, rivals)
            light.seen(self.filter.corrected(predicted[k], spot, flag), spot, time)
            results[k] = LightResult(light_spot, flag)
            used.add(col)
        return used

    def _costs(self, tracked: list[int], spots: list[LightSpot], gates: np.ndarray,
               d2s: np.ndarray) -> np.ndarray:
        """The assignment's costs: squared Mahalanobis distances inside the gates, plus the
        colour's penalty (:data:`UNKNOWN_COLOUR_COST`; a wrong colour forbids the pair)."""
        if not self.colours or self.by_size:  # no colour to tell lights apart (the LED)
            return np.where(gates, d2s, _FORBIDDEN)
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
        return cost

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

    def _colour_cost(self, light: LightTrack, spot: LightSpot) -> float:
        if self.by_size or light.kind not in ("red", "green", "blue", "white"):
            return 0.0
        if spot.colour is None:
            return UNKNOWN_COLOUR_COST
        return 0.0 if spot.colour == light.kind else _FORBIDDEN

    def floor(self, light: LightTrack, spot: Spot) -> np.ndarray:
        """``spot``'s floor position on ``light``'s plane (m)."""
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
        if not any(sum(k in chosen for k in robot.lights) >= 2 for robot in self.robots):
            return  # no pair to check (one light per robot: the single LED)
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
                predicted[k] = self.filter.started(uv, time, sigma)

    def _after_frame(self, time: float, results: list[LightResult]) -> None:
        for robot in self.robots:
            if not robot.acquired:
                continue
            seen = [k for k in robot.lights if results[k].spot is not None]
            if seen:
                uv = {k: np.array([results[k].spot.spot.u, results[k].spot.spot.v])
                      for k in seen}
                robot.last_seen = (time, uv[seen[0]] if len(seen) == 1
                                   else np.mean(list(uv.values()), axis=0))
                for a in seen:
                    for b in seen:
                        if a != b:
                            robot.offsets[(a, b)] = uv[b] - uv[a]
            elif not self.policy.coast_when_lost and all(
                    self.lights[k].misses > self.config.coast_frames for k in robot.lights):
                robot.acquired = False  # lost: sought again in the whole frame
                robot.pending = []
                for k in robot.lights:
                    self.lights[k].forget()


def _assignment(cost: np.ndarray) -> list[tuple[int, int]]:
    """The rows' and columns' pairs of least total ``cost`` (one row: its cheapest column)."""
    if cost.shape[0] == 1:
        return [(0, int(np.argmin(cost[0])))]
    rows, cols = least_cost_assignment(cost, _FORBIDDEN)
    return list(zip(rows.tolist(), cols.tolist(), strict=True))


def _merge_boxes(boxes: list[list[int]]) -> list[Box]:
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
