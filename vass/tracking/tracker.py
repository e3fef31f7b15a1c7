"""Which spot, frame by frame, is the LED: the one association with one light, and the LED's
acquisition (static lights, the light that moves, the steady-light fallback, companions).

The single LED is a robot with one light: :class:`LedTracker` runs the one association of
tracking (:class:`~vass.tracking.light_tracker.LightTracker`: the light's constant-velocity
Kalman filter, its gate, ``ambiguous`` and ``missing``, the measurement update) on a one-light
marker, with :class:`LedAcquisition`, the LED's rules:

- **Acquisition.**  Before the LED is known every frame is searched whole and each light gets a
  tentative tracklet.  The LED is the first light that *moves* (by ``min_travel``, 3 cm, seen
  in ``confirm_frames`` consecutive frames): a reflection or a lamp does not, however bright.
  Its tracklet's earlier detections are then handed back so that those frames are filled in
  (:attr:`StepResult.backfill`).  If there is a single light and it moves, that is the same
  rule.  A video in which no light ever moves leaves
  the brightest steady light as the LED, flagged ``ambiguous`` (:meth:`LedTracker.finish`).
- **Tracking** (the one association).  Only spots inside the LED's gate (``gate_sigma``
  standard deviations, at least ``min_gate``) can be the LED, and the nearest (Mahalanobis) is
  taken.  Two moving lights inside the gate, or the LED merged with a known static light, or
  cut by the image border: ``ambiguous`` (and, after the pass, a spot dimmed by an occlusion's
  edge, see :mod:`~vass.tracking.exposure`).  No spot in the gate: ``missing`` (the filter
  coasts; the gate grows with the uncertainty), unless a spot just outside sits on a known
  light: the LED merged with it, reported ``ambiguous``.
- **Re-acquisition.**  After ``coast_frames`` frames without the LED, the whole frame is searched
  again; a candidate must be reachable at ``max_speed`` from where the LED was last seen and
  inside the coasting filter's gate.
- **Static lights.**  Every ``survey_interval`` frames the whole frame is searched even while
  tracking; lights that stay within ``static_radius_px`` px for ``static_time`` seconds are static
  (reflections, lamps, standby LEDs) and can never become the LED.
- **Companions.**  A light at a fixed distance from the LED while it moves is the robot's own
  (:mod:`~vass.tracking.companions`); rows made ``ambiguous`` only by it before it was learned
  are handed back ``ok``.

Lengths in the configuration are metres on the marker's plane, converted to pixels with the
calibration's scale at the image centre (``px_per_m``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vass.detection.centroid import Spot
from vass.tracking.companions import CompanionModel
from vass.tracking.companions import tolerance as companion_tolerance
from vass.tracking.flags import AMBIGUOUS, OK
from vass.tracking.light_tracker import (
    MAX_PLAUSIBLE_SPEED,
    LightResult,
    LightSpot,
    LightTrack,
    LightTracker,
    MarkerTrackerConfig,
    TrackerConfig,
    TrackFilter,
)
from vass.tracking.motion import MotionState, innovation, mahalanobis2
from vass_base.marker_file import Light, MarkerSet, RobotMarker

__all__ = ["MAX_PLAUSIBLE_SPEED", "LedAcquisition", "LedTracker", "StepResult",
           "TrackerConfig", "ONE_LIGHT"]

#: Rows kept that may be cleared once a companion is learned (a few seconds).
MEMORY_DOUBTFUL = 300
#: The single LED as a marker: one robot with one light (its place is the robot's point; no colour
#: or size: only its motion tells it from another light).
ONE_LIGHT = MarkerSet((RobotMarker("led", (Light(0.0, 0.0, 0.0),)),))


@dataclass(frozen=True)
class StepResult:
    """What the tracker decided for one frame.

    Attributes
    ----------
    spot
        The spot taken as the LED, or None.
    flag
        ``ok``, ``missing`` or ``ambiguous``.
    predicted
        The motion model's predicted position (px), or None before acquisition.
    backfill
        ``(frame index, spot, flag)`` of earlier frames resolved now (at acquisition).
    """

    spot: Spot | None
    flag: str
    predicted: np.ndarray | None = None
    backfill: tuple[tuple[int, Spot, str], ...] = ()


@dataclass(eq=False)  # lights are compared by identity
class _Light:
    """A light seen in whole-frame searches: a candidate LED or a static light."""

    origin: np.ndarray
    state: MotionState
    first_time: float
    last_time: float
    history: list[tuple[int, Spot]] = field(default_factory=list)
    travel: float = 0.0
    misses: int = 0
    streak: int = 1  # consecutive whole-frame searches it was seen in

    @property
    def position(self) -> np.ndarray:
        return self.state.position


class LedAcquisition:
    """The single LED's acquisition policy of the one association (see module docs): its
    other lights (candidates while it is sought, static lights), the light that moves, the
    steady-light fallback, and rows cleared once a companion is learned.

    Parameters
    ----------
    config
        Association settings.
    track_filter
        The per-light filter (px), also the other lights'.
    px_per_m
        Image scale on the marker's plane (px/m).
    """

    #: A lost LED keeps coasting, sought in whole frames within reach of where it was seen.
    coast_when_lost = True

    def __init__(self, config: TrackerConfig, track_filter: TrackFilter,
                 px_per_m: float) -> None:
        self.config = config
        self.filter = track_filter
        self.min_travel_px = config.min_travel * px_per_m
        self.candidates: list[_Light] = []  # tentative LEDs during acquisition
        self.lights: list[_Light] = []  # other lights from the whole-frame searches
        # How the LED was identified: "moving", "moving, among several", "steady" or "none".
        self.acquisition = "none"
        # Rows flagged ambiguous only for lights beside the LED: (index, spot, their distances).
        self._doubtful: list[tuple[int, Spot, list[float]]] = []

    # -- the policy ------------------------------------------------------------------------
    def survey(self, tracker: LightTracker, index: int, time: float, spots: list[LightSpot],
               predicted: dict[int, MotionState]) -> None:
        """A whole frame while tracking: its other lights learned (the LED's spot left out)."""
        self._update_lights(index, time, [s.spot for s in spots], exclude=predicted[0])

    def eligible(self, spots: list[LightSpot]) -> np.ndarray | None:
        """A static light is never the LED."""
        if not self.static_lights():
            return None
        return np.array([not self._is_static(s.spot) for s in spots], dtype=bool)

    def near_known_light(self, tracker: LightTracker, k: int, spot: Spot) -> bool:
        return self._near_light(spot, tracker.lights[k].companions)

    def judged(self, tracker: LightTracker, k: int, index: int, spot: Spot, flag: str,
               beside: list[float], rivals: list[float]) -> None:
        """A row ambiguous only for lights beside the LED is kept, to be handed back ``ok``
        once they are learned as companions (now, or later)."""
        companions = tracker.lights[k].companions
        if flag == AMBIGUOUS and not spot.clipped and beside \
                and not any(d > companions.reach_px for d in rivals):
            self._doubtful.append((index, spot, beside))
            del self._doubtful[:-MEMORY_DOUBTFUL]
        tracker.backfill.extend((i, k, LightResult(LightSpot(s), OK))
                                for i, s in self._cleared(companions))

    def unseen(self, tracker: LightTracker, k: int, predicted: MotionState,
               spots: list[LightSpot]) -> LightResult | None:
        """The LED merged with another known light where it is expected: there is a spot,
        but whose centre is it?  Reported, flagged, while the filter coasts."""
        if tracker.lights[k].misses > self.config.coast_frames:
            return None
        companions = tracker.lights[k].companions
        merged = self._merged_spot(predicted, spots, companions)
        return None if merged is None else LightResult(merged, AMBIGUOUS)

    def acquire(self, tracker: LightTracker, index: int, time: float, spots: list[LightSpot],
                results: list[LightResult], full_frame: bool) -> None:
        """While the LED is not known: every light's tracklet; the first to move is it."""
        robot = tracker.robots[0]
        if robot.acquired:
            return
        light = tracker.lights[0]
        self._update_lights(index, time, [s.spot for s in spots], exclude=None,
                            into=self.candidates)
        moving = [c for c in self.candidates if c.travel >= self.min_travel_px and c.misses == 0
                  and c.streak >= self.config.confirm_frames]
        if not moving:
            return
        led = max(moving, key=lambda c: np.mean([s.flux for _, s in c.history[-10:]]))
        doubt = any(c is not led and not self._rigid_with(c, led, light.companions)
                    for c in moving)
        self.candidates.remove(led)
        for other in self.candidates:  # the rest are other lights; keep what was learnt
            self.lights.append(other)
        self.candidates = []
        *earlier, (_, spot) = led.history
        light.seen(led.state, spot, time)
        robot.acquired = True
        # Two lights moved: the brighter is taken, but which is the LED is a guess until now
        # (``doubt`` above: unless the other kept its distance from it, the robot's own light).
        self.acquisition = "moving, among several" if doubt else "moving"
        results[0] = LightResult(LightSpot(spot), AMBIGUOUS if (doubt or spot.clipped) else OK)
        tracker.backfill.extend((i, 0, LightResult(LightSpot(s), AMBIGUOUS
                                                   if (doubt or s.clipped) else OK))
                                for i, s in earlier)

    def finish(self, tracker: LightTracker) -> list[tuple[int, int, LightResult]]:
        """If no light ever moved: the brightest steady light's detections, ``ambiguous``."""
        if tracker.robots[0].acquired or not self.candidates:
            return []
        steady = max(self.candidates, key=lambda c: (len(c.history),
                                                     np.mean([s.flux for _, s in c.history])))
        self.acquisition = "steady"
        return [(i, 0, LightResult(LightSpot(s), AMBIGUOUS)) for i, s in steady.history]

    # -- companions ------------------------------------------------------------------------
    def _rigid_with(self, light: _Light, led: _Light, companions: CompanionModel) -> bool:
        """True if ``light`` kept one distance from ``led`` in every frame both were seen in
        during acquisition (a companion; its distances are learnt)."""
        mine = dict(led.history)
        pairs = [(i, float(np.hypot(s.u - mine[i].u, s.v - mine[i].v)), mine[i])
                 for i, s in light.history if i in mine]
        if len(pairs) < self.config.confirm_frames:
            return False
        distances = np.array([d for _, d, _ in pairs])
        middle = float(np.median(distances))
        if not middle <= companions.reach_px \
                or np.ptp(distances) > 2 * companion_tolerance(middle):
            return False
        for i, d, spot in pairs:
            companions.observe(i, np.array([spot.u, spot.v]), [d])
        return True

    def _cleared(self, companions: CompanionModel) -> list[tuple[int, Spot]]:
        """Earlier rows now known to be ``ok``: ambiguous only for a light since learned as a
        companion."""
        if not (self._doubtful and companions.learned):
            return []
        cleared, keep = [], []
        for index, spot, distances in self._doubtful:
            if all(companions.is_companion(d) for d in distances):
                cleared.append((index, spot))
            else:
                keep.append((index, spot, distances))
        self._doubtful = keep
        return cleared

    # -- the other lights ------------------------------------------------------------------
    def _update_lights(self, index: int, time: float, spots: list[Spot],
                       exclude: MotionState | None, into: list[_Light] | None = None) -> None:
        """Associate a whole frame's spots with the known lights (nearest neighbour)."""
        lights = self.lights if into is None else into
        sigma = self.filter.measurement_sigma_px
        free = list(spots)
        gate = 0.0
        if exclude is not None:  # the LED's own spot is not another light
            gate = self.filter.gate_radius(exclude)
            free = [s for s in free if np.hypot(s.u - exclude.position[0],
                                                 s.v - exclude.position[1]) > gate]
        for light in lights:
            light.state = self.filter.predict(light.state, time)
        pairs = []
        for li, light in enumerate(lights):
            residuals, s = innovation(light.state, np.array([[x.u, x.v] for x in free])
                                      if free else np.zeros((0, 2)), sigma)
            d2 = mahalanobis2(residuals, s) if free else np.zeros(0)
            radius = max(self.filter.gate_radius(light.state), 2 * self.config.static_radius_px)
            for si in range(len(free)):
                if np.hypot(*residuals[si]) <= radius:
                    pairs.append((d2[si], li, si))
        used_lights: set[int] = set()
        used_spots: set[int] = set()
        for _, li, si in sorted(pairs):
            if li in used_lights or si in used_spots:
                continue
            used_lights.add(li)
            used_spots.add(si)
            light, spot = lights[li], free[si]
            uv = np.array([spot.u, spot.v])
            light.state = self.filter.corrected(light.state, spot, OK)
            light.travel = max(light.travel, float(np.hypot(*(uv - light.origin))))
            light.last_time = time
            light.streak = light.streak + 1 if light.misses == 0 else 1
            light.misses = 0
            if into is not None:
                light.history.append((index, spot))
        for li, light in enumerate(lights):
            # A light under the LED's spot is hidden, not gone.
            hidden = exclude is not None and np.hypot(*(light.position - exclude.position)) \
                <= gate + 2 * self.config.static_radius_px
            if li not in used_lights and not hidden:
                light.misses += 1
        for si, spot in enumerate(free):
            if si not in used_spots:
                uv = np.array([spot.u, spot.v])
                light = _Light(origin=uv, state=self.filter.started(uv, time, 1.0),
                               first_time=time, last_time=time)
                if into is not None:
                    light.history.append((index, spot))
                lights.append(light)
        # Forget lights gone for several whole-frame searches in a row (switched off, or noise);
        # a tentative LED that vanished for a few frames starts a new tracklet.
        patience = 3 if into is not None else 10
        lights[:] = [light for light in lights if light.misses < patience]

    def static_lights(self) -> list[_Light]:
        """The lights taken as static (still for ``static_time``): never the LED."""
        return [light for light in self.lights
                if light.travel <= self.config.static_radius_px
                and light.last_time - light.first_time >= self.config.static_time]

    def _is_static(self, spot: Spot) -> bool:
        return any(np.hypot(spot.u - light.origin[0], spot.v - light.origin[1])
                   <= self.config.static_radius_px for light in self.static_lights())

    def _near_light(self, spot: Spot, companions: CompanionModel) -> bool:
        """True if another known light (not a companion) is close enough to mix its light into
        ``spot``'s."""
        reach = 2.5 * spot.radius + self.config.static_radius_px
        return any(np.hypot(spot.u - light.position[0], spot.v - light.position[1]) <= reach
                   and not companions.is_companion(float(np.hypot(light.position[0] - spot.u,
                                                                  light.position[1] - spot.v)))
                   for light in self.lights)

    def _merged_spot(self, state: MotionState, spots: list[LightSpot],
                     companions: CompanionModel) -> LightSpot | None:
        """A spot just outside the gate that sits on another known light: the LED merged with
        it (their joint centroid lies between the two, up to a spot's size off the LED)."""
        gate = self.filter.gate_radius(state)
        best, best_distance = None, np.inf
        for light_spot in spots:
            spot = light_spot.spot
            distance = float(np.hypot(spot.u - state.position[0], spot.v - state.position[1]))
            if distance <= gate + 2.5 * spot.radius and distance < best_distance \
                    and self._near_light(spot, companions):
                best, best_distance = light_spot, distance
        return best


class LedTracker:
    """Frame-by-frame association of spots with the LED (see module docs): the one
    association with a one-light marker and :class:`LedAcquisition`.

    Parameters
    ----------
    config
        Association settings.
    px_per_m
        Image scale on the marker's plane (px/m).
    frame_size
        (width, height) of the frames (px).
    """

    def __init__(self, config: TrackerConfig, px_per_m: float,
                 frame_size: tuple[int, int]) -> None:
        self.config = config
        self.frame_size = frame_size
        track_filter = TrackFilter.of(config, px_per_m)  # px_per_m > 0, or ValueError
        self.policy = LedAcquisition(config, track_filter, px_per_m)
        self.association = LightTracker(ONE_LIGHT, None, config, MarkerTrackerConfig(),
                                        px_per_m, frame_size, self.policy)

    # -- the LED's track, the policy's lights ----------------------------------------------
    @property
    def led(self) -> LightTrack:
        """The LED's track (filter, misses, last seen, companions)."""
        return self.association.lights[0]

    @property
    def state(self) -> MotionState | None:
        """The LED's motion, None until acquired."""
        return self.led.state

    @property
    def misses(self) -> int:
        return self.led.misses

    @property
    def last_seen(self) -> tuple[float, np.ndarray] | None:
        return self.led.last_seen

    @property
    def companions(self) -> CompanionModel:
        return self.led.companions

    @property
    def acquired(self) -> bool:
        return self.association.robots[0].acquired

    @property
    def acquisition(self) -> str:
        """How the LED was identified: "moving", "moving, among several", "steady", "none"."""
        return self.policy.acquisition

    @property
    def lights(self) -> list[_Light]:
        """The other lights of the whole-frame searches."""
        return self.policy.lights

    def static_lights(self) -> list[_Light]:
        """The lights taken as static (still for ``static_time``): never the LED."""
        return self.policy.static_lights()

    # -- where to look ---------------------------------------------------------------------
    def needs_full_frame(self, index: int) -> bool:
        """True if frame ``index`` must be searched whole (acquisition, lost, or a survey)."""
        return self.association.needs_full_frame(index)

    def search_box(self, time: float) -> tuple[int, int, int, int] | None:
        """Window ``(u0, v0, u1, v1)`` to search at ``time``, None for the whole frame."""
        if not self.acquired:
            return None
        boxes = self.association.search_boxes(time)
        return None if boxes is None else boxes[0]

    # -- deciding --------------------------------------------------------------------------
    def step(self, index: int, time: float, spots: list[Spot], full_frame: bool) -> StepResult:
        """Decide which of ``spots`` (found in frame ``index`` at ``time``) is the LED.

        Parameters
        ----------
        index
            Frame index.
        time
            Capture time used for the motion model (s).
        spots
            Spots found in the search window, or in the whole frame if ``full_frame``.
        full_frame
            True if ``spots`` are all the spots of the frame.
        """
        was_acquired = self.acquired
        (result,) = self.association.step(index, time, [LightSpot(s) for s in spots],
                                          full_frame)
        predicted = self.association.predicted.get(0) if was_acquired else None
        return StepResult(None if result.spot is None else result.spot.spot, result.flag,
                          None if predicted is None else predicted.position.copy(),
                          _rows(self.association.take_backfill()))

    def finish(self) -> tuple[tuple[int, Spot, str], ...]:
        """At the end of the video: if no light ever moved, the brightest steady light's
        detections, flagged ``ambiguous`` (the LED could not be told from a lamp)."""
        return _rows(self.association.finish())


def _rows(decisions: list[tuple[int, int, LightResult]]) -> tuple[tuple[int, Spot, str], ...]:
    """The one light's ``(frame index, spot, flag)`` of the association's decisions."""
    return tuple((index, None if r.spot is None else r.spot.spot, r.flag)
                 for index, _, r in decisions)
