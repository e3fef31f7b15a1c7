"""The tracker's decisions on spot sequences: distractors, occlusions, acquisition, flags."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.tracker_spots import PERIOD, PX_PER_M, SIZE, led_spot

from vass.tracking.flags import AMBIGUOUS, MISSING, OK
from vass.tracking.motion import predict, start_state, update
from vass.tracking.tracker import LedTracker, TrackerConfig


def _led(k, speed_px=3.7, radius=80.0, centre=(320.0, 180.0)):
    """The LED on a circle: 3.7 px per frame is 0.25 m/s at 222 px/m and 29.97 fps."""
    a = k * speed_px / radius
    return centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)


def _run(frames, spots_of, config=None):
    """Feed whole-frame spot lists (the tracker keeps only what falls in its gate), as the
    pipeline does on survey and acquisition frames."""
    tracker = LedTracker(config or TrackerConfig(), PX_PER_M, SIZE)
    chosen = [None] * frames
    flags = [MISSING] * frames
    for k in range(frames):
        result = tracker.step(k, k * PERIOD, spots_of(k), full_frame=True)
        chosen[k], flags[k] = result.spot, result.flag
        for index, spot, flag in result.backfill:
            chosen[index], flags[index] = spot, flag
    for index, spot, flag in tracker.finish():
        chosen[index], flags[index] = spot, flag
    return tracker, chosen, flags


def _on_led(spot, k, tolerance=0.01):
    u, v = _led(k)
    return spot is not None and np.hypot(spot.u - u, spot.v - v) < tolerance


def test_constant_velocity_filter_follows_a_straight_line_exactly():
    state = start_state(np.array([10.0, 20.0]), 0.0, 0.1, 500.0)
    for k in range(1, 30):
        state = predict(state, k * PERIOD, accel_sigma=200.0)
        state = update(state, np.array([10.0 + 3 * k, 20.0 - 2 * k]), 0.1)
    ahead = predict(state, 30 * PERIOD, 200.0)
    # Noise-free straight motion: the prediction one frame ahead is the line, to the filter's
    # settling (velocity known to < 0.1 px/frame after 30 frames).
    assert np.allclose(ahead.position, [100.0, -40.0], atol=0.05)
    assert np.allclose(ahead.velocity * PERIOD, [3.0, -2.0], atol=0.02)


def test_a_bright_static_lamp_does_not_capture_the_track():
    lamp = led_spot(450.0, 300.0, flux=40000.0)  # eight times the LED's light, in view from frame 0

    def spots(k):
        u, v = _led(k)
        return [lamp, led_spot(u, v)]

    tracker, chosen, flags = _run(150, spots)
    assert tracker.acquisition == "moving"
    # 3 cm of travel (6.7 px, 2 frames at 3.7 px) identifies the LED; the frames before it are
    # filled in from its tracklet.
    assert all(_on_led(chosen[k], k) for k in range(150))
    assert all(f == OK for f in flags)


def test_a_static_reflection_on_the_path_is_never_taken():
    path_point = _led(100)  # the LED passes right over it at frame 100
    reflection = led_spot(path_point[0] + 0.5, path_point[1] - 0.5, flux=3000.0)

    def spots(k):
        u, v = _led(k)
        if abs(k - 100) <= 1:  # the two merge into one spot between them
            return [led_spot((u + reflection.u) / 2, (v + reflection.v) / 2, flux=8000.0)]
        return [reflection, led_spot(u, v)]

    _, chosen, flags = _run(200, spots)
    for k in range(200):
        if abs(k - 100) <= 1:
            continue
        assert _on_led(chosen[k], k), k
    # Close to the known static light, the LED's centre is contaminated: not ok, but found.
    near = [k for k in range(200) if np.hypot(*np.subtract(_led(k), path_point)) < 8]
    assert all(flags[k] == AMBIGUOUS and chosen[k] is not None for k in near)
    assert all(flags[k] == OK for k in range(200) if k not in near)


def test_a_second_moving_light_crossing_the_path_is_flagged_not_followed():
    crossing = np.array(_led(60))

    def second(k):  # a brighter light crossing the LED's path at frame 60, another way
        return tuple(crossing + (k - 60) * np.array([-4.0, 0.5]))

    def spots(k):
        u, v = _led(k)
        return [led_spot(u, v)] + ([led_spot(*second(k), flux=6000.0)] if k >= 20 else [])

    _, chosen, flags = _run(160, spots)
    for k in range(160):
        s = chosen[k]
        assert s is not None
        if flags[k] == OK:
            assert _on_led(s, k)
        else:
            assert flags[k] == AMBIGUOUS
    close = [k for k in range(160) if np.hypot(*np.subtract(_led(k), second(k))) < 3]
    assert close and all(flags[k] == AMBIGUOUS for k in close)
    # Once they part, the track is on the LED again.
    assert all(_on_led(chosen[k], k) for k in range(130, 160))


def test_occlusions_are_missing_and_the_led_is_found_again():
    hidden = set(range(60, 64)) | set(range(100, 130))  # short and long (1 s) occlusions

    def spots(k):
        return [] if k in hidden else [led_spot(*_led(k))]

    _, chosen, flags = _run(180, spots)
    for k in range(180):
        if k in hidden:
            assert flags[k] == MISSING and chosen[k] is None
        else:
            assert flags[k] == OK and _on_led(chosen[k], k), k


def test_after_a_long_gap_a_static_light_inside_reach_is_not_taken():
    lamp = led_spot(*_led(150), flux=9000.0)  # sits where the LED will reappear... later

    def spots(k):
        if 90 <= k < 140:
            return [lamp]
        return [lamp, led_spot(*_led(k))]

    _, chosen, flags = _run(200, spots)
    assert all(chosen[k] is None for k in range(90, 140))
    assert all(_on_led(chosen[k], k) for k in range(140, 200) if abs(k - 150) > 3)


def test_two_lights_moving_from_the_start_leave_the_acquisition_in_doubt():
    def spots(k):
        return [led_spot(*_led(k)), led_spot(100.0 + 4 * k, 60.0, flux=9000.0)]

    tracker, chosen, flags = _run(40, spots)
    assert tracker.acquisition == "moving, among several"
    assert all(f == AMBIGUOUS for f in flags[:3])  # up to the frame it was decided


def test_without_any_moving_light_the_steady_one_is_ambiguous():
    def spots(k):
        return [led_spot(300.0, 200.0, flux=2000.0), led_spot(100.0, 50.0, flux=5000.0)]

    tracker, chosen, flags = _run(60, spots)
    assert tracker.acquisition == "steady"
    assert all(f == AMBIGUOUS for f in flags)
    assert all(s.u == 100.0 for s in chosen)  # the brighter, as long-lived


def test_no_light_at_all_is_all_missing():
    tracker, chosen, flags = _run(40, lambda k: [])
    assert tracker.acquisition == "none"
    assert all(f == MISSING for f in flags) and all(s is None for s in chosen)


def test_window_search_box_covers_the_gate_and_follows_the_led():
    tracker = LedTracker(TrackerConfig(), PX_PER_M, SIZE)
    for k in range(20):
        tracker.step(k, k * PERIOD, [led_spot(*_led(k))], full_frame=True)
    box = tracker.search_box(20 * PERIOD)
    u, v = _led(20)
    assert box[0] < u < box[2] and box[1] < v < box[3]
    # Gate: the 1 cm minimum (2.2 px) or 5 sigma, plus the 12 px margin: a small window.
    assert box[2] - box[0] < 60 and box[3] - box[1] < 60
    assert not tracker.needs_full_frame(31) and tracker.needs_full_frame(30)


@pytest.mark.parametrize("bad", [dict(max_speed=0), dict(gate_sigma=-1), dict(survey_interval=0)])
def test_configuration_is_checked(bad):
    with pytest.raises(ValueError):
        TrackerConfig(**bad)
