"""Which spot, frame by frame, is the LED: acquisition, gating, static lights, flags.

The tracker sees the spots of each frame (from a window around its prediction, or from the whole
frame) and decides which one is the LED and how far that can be trusted (:mod:`flags`).

- **Acquisition.**  Before the LED is known every frame is searched whole and each light gets a
  tentative tracklet.  The LED is the first light that *moves* (by ``min_travel``, 3 cm, seen
  in ``confirm_frames`` consecutive frames): a reflection or a lamp does not, however bright.
  Its tracklet's earlier detections are then handed back so that those frames are filled in
  (:attr:`StepResult.backfill`).  If there is a single light and it moves, that is the same
  rule.  A video in which no light ever moves leaves
  the brightest steady light as the LED, flagged ``ambiguous`` (:meth:`LedTracker.finish`).
- **Tracking.**  A constant-velocity Kalman filter (:mod:`motion`) predicts the LED's position;
  only spots inside its gate (``gate_sigma`` standard deviations, at least ``min_gate``) can be
  the LED, and the nearest (Mahalanobis) is taken.  Two moving lights inside the gate, or the LED
  merged with a known static light, or cut by the image border: ``ambiguous`` (and, after the
  pass, a spot dimmed by an occlusion's edge, see :mod:`~vass.tracking.exposure`).  No spot in the
  gate: ``missing`` (the filter coasts; the gate grows with the uncertainty).
- **Re-acquisition.**  After ``coast_frames`` frames without the LED, the whole frame is searched
  again; a candidate must be reachable at ``max_speed`` from where the LED was last seen and
  inside the coasting filter's gate.
- **Static lights.**  Every ``survey_interval`` frames the whole frame is searched even while
  tracking; lights that stay within ``static_radius_px`` px for ``static_time`` seconds are static
  (reflections, lamps, standby LEDs) and can never become the LED.

Lengths in the configuration are metres on the marker's plane, converted to pixels with the
calibration's scale at the image centre (``px_per_m``); the ~10 % variation of scale across the
image does not matter for gates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vass.detection.centroid import Spot
from vass.tracking.companions import CompanionModel
from vass.tracking.companions import tolerance as companion_tolerance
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

#: Rows kept that may be cleared once a companion is learned (a few seconds).
MEMORY_DOUBTFUL = 300
#: Fastest a tracked robot may be set to move (m/s): ten times a fast lab robot (2 m/s).
MAX_PLAUSIBLE_SPEED = 20.0

@dataclass(frozen=True)
class TrackerConfig:
    """How spots are associated with the LED over time.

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


class LedTracker:
    """Frame-by-frame association of spots with the LED (see module docs).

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
        if not px_per_m > 0:
            raise ValueError("px_per_m must be > 0")
        self.config = config
        self.frame_size = frame_size
        self.max_speed_px = config.max_speed * px_per_m
        self.accel_px = config.accel_sigma * px_per_m
        self.min_gate_px = config.min_gate * px_per_m
        self.min_travel_px = config.min_travel * px_per_m
        self.state: MotionState | None = None  # the LED's motion, None until acquired
        self.last_seen: tuple[float, np.ndarray] | None = None
        self.misses = 0
        self.candidates: list[_Light] = []  # tentative LEDs during acquisition
        self.lights: list[_Light] = []  # other lights from the whole-frame searches
        # How the LED was identified: "moving", "moving, among several", "steady" or "none".
        self.acquisition = "none"
        self.companions = CompanionModel(config.companion_reach * px_per_m,
                                         config.companion_frames, self.min_travel_px)
        # Rows flagged ambiguous only for lights beside the LED: (index, spot, their distances).
        self._doubtful: list[tuple[int, Spot, list[float]]] = []
        self._pending: list[tuple[int, Spot, str]] = []

    # -- where to look ---------------------------------------------------------------------
    @property
    def acquired(self) -> bool:
        return self.state is not None

    def needs_full_frame(self, index: int) -> bool:
        """True if frame ``index`` must be searched whole (acquisition, lost, or a survey)."""
        return (self.state is None or self.misses > self.config.coast_frames
                or index % self.config.survey_interval == 0)

    def search_box(self, time: float) -> tuple[int, int, int, int] | None:
        """Window ``(u0, v0, u1, v1)`` to search at ``time``, None for the whole frame."""
        if self.state is None or self.misses > self.config.coast_frames:
            return None
        state = predict(self.state, time, self.accel_px)
        radius = self._gate_radius(state) + self.config.window_margin_px
        u, v = state.position
        width, height = self.frame_size
        if radius > max(width, height):
            return None
        return (int(np.floor(u - radius)), int(np.floor(v - radius)),
                int(np.ceil(u + radius)) + 1, int(np.ceil(v + radius)) + 1)

    def _gate_radius(self, state: MotionState) -> float:
        _, s = innovation(state, state.position[None, :], self.config.measurement_sigma_px)
        return max(self.config.gate_sigma * float(np.sqrt(np.linalg.eigvalsh(s).max())),
                   self.min_gate_px)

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
        if self.state is None:
            return self._acquire(index, time, spots)
        state = predict(self.state, time, self.accel_px)
        if full_frame:
            self._update_lights(index, time, spots, exclude=state)
        chosen, others = self._gate(state, time, [s for s in spots if not self._is_static(s)])
        if chosen is None:
            self.state = state
            self.misses += 1
            # The LED merged with another known light where it is expected: there is a spot,
            # but whose centre is it?  Report it, flagged, and let the filter coast.
            merged = self._merged_spot(state, spots)
            if merged is not None and self.misses <= self.config.coast_frames:
                return StepResult(merged, AMBIGUOUS, state.position.copy())
            return StepResult(None, MISSING, state.position.copy())
        flag = OK
        beside = self._beside(chosen, spots)
        self.companions.observe(index, np.array([chosen.u, chosen.v]), beside)
        others = [o for o in others if not self._is_companion_of(chosen, o.u, o.v)]
        if others or chosen.clipped or self._near_light(chosen):
            flag = AMBIGUOUS
            if not chosen.clipped and beside and not any(
                    np.hypot(o.u - chosen.u, o.v - chosen.v) > self.companions.reach_px
                    for o in others):
                self._doubtful.append((index, chosen, beside))
                del self._doubtful[:-MEMORY_DOUBTFUL]
        # A doubtful centre may be off by up to the spot's size: it must not steer the filter.
        sigma = self.config.measurement_sigma_px if flag == OK else max(
            self.config.measurement_sigma_px, chosen.radius)
        self.state = update(state, np.array([chosen.u, chosen.v]), sigma)
        self.last_seen = (time, np.array([chosen.u, chosen.v]))
        self.misses = 0
        return StepResult(chosen, flag, state.position.copy(), self._take_pending())

    # -- companions ------------------------------------------------------------------------
    def _beside(self, chosen: Spot, spots: list[Spot]) -> list[float]:
        """Distances (px) of the other spots within a companion's reach of the LED."""
        distances = [float(np.hypot(s.u - chosen.u, s.v - chosen.v)) for s in spots
                     if s is not chosen]
        return [d for d in distances if 0 < d <= self.companions.reach_px]

    def _rigid_with(self, light: _Light, led: _Light) -> bool:
        """True if ``light`` kept one distance from ``led`` in every frame both were seen in
        during acquisition (a companion; its distances are learnt)."""
        mine = dict(led.history)
        pairs = [(i, float(np.hypot(s.u - mine[i].u, s.v - mine[i].v)), mine[i])
                 for i, s in light.history if i in mine]
        if len(pairs) < self.config.confirm_frames:
            return False
        distances = np.array([d for _, d, _ in pairs])
        middle = float(np.median(distances))
        if not middle <= self.companions.reach_px \
                or np.ptp(distances) > 2 * companion_tolerance(middle):
            return False
        for i, d, spot in pairs:
            self.companions.observe(i, np.array([spot.u, spot.v]), [d])
        return True

    def _is_companion_of(self, chosen: Spot, u: float, v: float) -> bool:
        return self.companions.is_companion(float(np.hypot(u - chosen.u, v - chosen.v)))

    def _take_pending(self) -> tuple[tuple[int, Spot, str], ...]:
        """Earlier rows now known to be ``ok``: ambiguous only for a light since learned as a
        companion."""
        if self._doubtful and self.companions.learned:
            keep = []
            for index, spot, distances in self._doubtful:
                if all(self.companions.is_companion(d) for d in distances):
                    self._pending.append((index, spot, OK))
                else:
                    keep.append((index, spot, distances))
            self._doubtful = keep
        pending, self._pending = tuple(self._pending), []
        return pending

    def _gate(self, state: MotionState, time: float, spots: list[Spot]
              ) -> tuple[Spot | None, list[Spot]]:
        """The spot nearest the prediction inside the gate, and the others inside it."""
        if not spots:
            return None, []
        uv = np.array([[s.u, s.v] for s in spots])
        residuals, s = innovation(state, uv, self.config.measurement_sigma_px)
        d2 = mahalanobis2(residuals, s)
        distance = np.hypot(residuals[:, 0], residuals[:, 1])
        inside = (d2 <= self.config.gate_sigma ** 2) | (distance <= self.min_gate_px)
        if self.misses > self.config.coast_frames and self.last_seen is not None:
            # Lost for a while: the LED cannot have gone further than max_speed allows.
            last_time, last_uv = self.last_seen
            reach = self.max_speed_px * max(time - last_time, 0.0) + self.min_gate_px
            inside &= np.hypot(*(uv - last_uv).T) <= reach
        if not inside.any():
            return None, []
        order = [int(i) for i in np.argsort(d2) if inside[i]]
        return spots[order[0]], [spots[i] for i in order[1:]]

    # -- acquisition -----------------------------------------------------------------------
    def _acquire(self, index: int, time: float, spots: list[Spot]) -> StepResult:
        self._update_lights(index, time, spots, exclude=None, into=self.candidates)
        moving = [c for c in self.candidates if c.travel >= self.min_travel_px and c.misses == 0
                  and c.streak >= self.config.confirm_frames]
        if not moving:
            return StepResult(None, MISSING)
        led = max(moving, key=lambda c: np.mean([s.flux for _, s in c.history[-10:]]))
        doubt = any(c is not led and not self._rigid_with(c, led) for c in moving)
        self.candidates.remove(led)
        for light in self.candidates:  # the rest are other lights; keep what was learnt
            self.lights.append(light)
        self.candidates = []
        *earlier, (_, spot) = led.history
        self.state = led.state
        self.last_seen = (time, np.array([spot.u, spot.v]))
        self.misses = 0
        # Two lights moved: the brighter is taken, but which is the LED is a guess until now
        # (``doubt`` above: unless the other kept its distance from it, the robot's own light).
        self.acquisition = "moving, among several" if doubt else "moving"
        flag = AMBIGUOUS if (doubt or spot.clipped) else OK
        backfill = tuple((i, s, AMBIGUOUS if (doubt or s.clipped) else OK) for i, s in earlier)
        return StepResult(spot, flag, None, backfill)

    def finish(self) -> tuple[tuple[int, Spot, str], ...]:
        """At the end of the video: if no light ever moved, the brightest steady light's
        detections, flagged ``ambiguous`` (the LED could not be told from a lamp)."""
        if self.state is not None or not self.candidates:
            return ()
        steady = max(self.candidates, key=lambda c: (len(c.history),
                                                     np.mean([s.flux for _, s in c.history])))
        self.acquisition = "steady"
        return tuple((i, s, AMBIGUOUS) for i, s in steady.history)

    # -- the other lights ------------------------------------------------------------------
    def _update_lights(self, index: int, time: float, spots: list[Spot],
                       exclude: MotionState | None, into: list[_Light] | None = None) -> None:
        """Associate a whole frame's spots with the known lights (nearest neighbour)."""
        lights = self.lights if into is None else into
        free = list(spots)
        gate = 0.0
        if exclude is not None:  # the LED's own spot is not another light
            gate = self._gate_radius(exclude)
            free = [s for s in free if np.hypot(s.u - exclude.position[0],
                                                 s.v - exclude.position[1]) > gate]
        for light in lights:
            light.state = predict(light.state, time, self.accel_px)
        pairs = []
        for li, light in enumerate(lights):
            residuals, s = innovation(light.state, np.array([[x.u, x.v] for x in free])
                                      if free else np.zeros((0, 2)),
                                      self.config.measurement_sigma_px)
            d2 = mahalanobis2(residuals, s) if free else np.zeros(0)
            radius = max(self._gate_radius(light.state), 2 * self.config.static_radius_px)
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
            light.state = update(light.state, uv, self.config.measurement_sigma_px)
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
                light = _Light(origin=uv, state=start_state(uv, time, 1.0, self.max_speed_px),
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

    def _near_light(self, spot: Spot) -> bool:
        """True if another known light (not a companion) is close enough to mix its light into
        ``spot``'s."""
        reach = 2.5 * spot.radius + self.config.static_radius_px
        return any(np.hypot(spot.u - light.position[0], spot.v - light.position[1]) <= reach
                   and not self._is_companion_of(spot, *light.position)
                   for light in self.lights)

    def _merged_spot(self, state: MotionState, spots: list[Spot]) -> Spot | None:
        """A spot just outside the gate that sits on another known light: the LED merged with
        it (their joint centroid lies between the two, up to a spot's size off the LED)."""
        gate = self._gate_radius(state)
        best, best_distance = None, np.inf
        for spot in spots:
            distance = float(np.hypot(spot.u - state.position[0], spot.v - state.position[1]))
            if distance <= gate + 2.5 * spot.radius and distance < best_distance \
                    and self._near_light(spot):
                best, best_distance = spot, distance
        return best
