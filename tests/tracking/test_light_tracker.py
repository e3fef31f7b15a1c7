"""The one association: its per-light filter, its assignment, and acquisition as a policy."""

from __future__ import annotations

import numpy as np
from helpers.tracker_spots import PERIOD, PX_PER_M, SIZE, led_spot
from scipy.optimize import linear_sum_assignment

from vass.tracking.flags import AMBIGUOUS, MISSING, OK
from vass.tracking.light_tracker import (
    LightSpot,
    LightTracker,
    MarkerTrackerConfig,
    TrackerConfig,
    TrackFilter,
    _assignment,
)
from vass.tracking.marker_tracker import PatternAcquisition
from vass.tracking.tracker import ONE_LIGHT, LedAcquisition, LedTracker


def test_one_row_assignment_is_the_cheapest_column_as_the_solver_s():
    rng = np.random.default_rng(4)
    for _ in range(200):
        cost = rng.uniform(0.0, 25.0, size=(1, int(rng.integers(1, 8))))
        rows, cols = linear_sum_assignment(cost)
        assert _assignment(cost) == [(int(rows[0]), int(cols[0]))]


def test_a_doubtful_centre_steers_the_filter_less_than_an_ok_one():
    track_filter = TrackFilter.of(TrackerConfig(), PX_PER_M)
    state = track_filter.started(np.array([100.0, 100.0]), 0.0, 0.2)
    for k in range(1, 31):  # a light tracked for a second, still: a tight prediction
        state = track_filter.corrected(track_filter.predict(state, k * PERIOD),
                                       led_spot(100.0, 100.0), OK)
    state = track_filter.predict(state, 31 * PERIOD)
    off = led_spot(103.0, 100.0, radius=3.0)  # 3 px from the prediction
    ok = track_filter.corrected(state, off, OK)
    doubtful = track_filter.corrected(state, off, AMBIGUOUS)
    pull_ok, pull_doubtful = ok.position[0] - 100.0, doubtful.position[0] - 100.0
    # The prediction's own sigma is a few tenths of a pixel: the ok centre (0.2 px) moves it
    # most of the way, the doubtful one (its 3 px radius as sigma) by a few per cent of that.
    assert pull_ok > 1.5 and 0.0 < pull_doubtful < 0.1 * pull_ok
    assert doubtful.covariance[0, 0] > ok.covariance[0, 0]


def _lamp_and_moving_light(k):
    """A bright still lamp listed first, and a dimmer light moving 3.7 px per frame."""
    return [led_spot(500.0, 60.0, flux=20000.0), led_spot(100.0 + 3.7 * k, 200.0)]


def _chosen(tracker, frames):
    chosen = [None] * frames
    for k in range(frames):
        found = [LightSpot(s) for s in _lamp_and_moving_light(k)]
        (result,) = tracker.step(k, k * PERIOD, found, full_frame=True)
        chosen[k] = None if result.spot is None else result.spot.spot
        for index, _, earlier in tracker.take_backfill():
            chosen[index] = earlier.spot.spot
    return chosen


def test_the_same_association_with_the_led_s_policy_takes_the_light_that_moves():
    config = TrackerConfig()
    track_filter = TrackFilter.of(config, PX_PER_M)
    led = LightTracker(ONE_LIGHT, None, config, MarkerTrackerConfig(), PX_PER_M, SIZE,
                       LedAcquisition(config, track_filter, PX_PER_M))
    pattern = LightTracker(ONE_LIGHT, None, config, MarkerTrackerConfig(), PX_PER_M, SIZE,
                           PatternAcquisition())
    frames = 40
    by_led, by_pattern = _chosen(led, frames), _chosen(pattern, frames)
    # the LED's rules: the lamp never moves, the moving light is the LED from frame 0 on
    assert all(s is not None and abs(s.v - 200.0) < 1e-9 for s in by_led)
    # the marker's pattern search: a one-light pattern fits any spot; the first is taken
    assert all(s is not None and abs(s.v - 60.0) < 1e-9 for s in by_pattern)


def test_the_led_tracker_is_the_one_association_on_one_light():
    tracker = LedTracker(TrackerConfig(), PX_PER_M, SIZE)
    assert isinstance(tracker.association, LightTracker)
    assert len(tracker.association.lights) == 1 and not tracker.acquired
    for k in range(10):
        result = tracker.step(k, k * PERIOD, _lamp_and_moving_light(k), full_frame=True)
    assert tracker.acquired and result.flag == OK and tracker.acquisition == "moving"
    assert tracker.state is tracker.association.lights[0].state
    # lost: after coast_frames misses the whole frame is searched, within reach of the last
    for k in range(10, 10 + TrackerConfig().coast_frames + 1):
        result = tracker.step(k, k * PERIOD, [], full_frame=False)
        assert result.flag == MISSING
    assert tracker.needs_full_frame(31) and tracker.search_box(17 * PERIOD) is None
