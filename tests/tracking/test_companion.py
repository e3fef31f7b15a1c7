"""Companion lights (a robot's own status LED beside its marker light): learned by the tracker,
never taken for the LED, no reason to flag rows ambiguous, and left out of the LED's centre."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.tracker_spots import PERIOD, PX_PER_M, SIZE, led_spot

from vass.detection import DetectionConfig, find_spots, frame_levels
from vass.detection.companion import split_centre
from vass.tracking.flags import AMBIGUOUS, OK
from vass.tracking.tracker import LedTracker, TrackerConfig


def _led(k, speed_px=3.7, radius=80.0, centre=(320.0, 180.0)):
    """The LED on a circle: 3.7 px per frame is 0.25 m/s at 222 px/m and 29.97 fps."""
    a = k * speed_px / radius
    return centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)


def _on_led(spot, k, tolerance=0.01):
    u, v = _led(k)
    return spot is not None and np.hypot(spot.u - u, spot.v - v) < tolerance


def _companion(k, distance=8.0, lit=True):
    """A status light ``distance`` px behind the LED along its heading (the circle's
    tangent), so that its image offset turns with the robot."""
    u, v = _led(k)
    u1, v1 = _led(k + 1)
    heading = np.arctan2(v1 - v, u1 - u)
    return led_spot(u - distance * np.cos(heading), v - distance * np.sin(heading), flux=1500.0,
                 radius=1.5) if lit else None


def _track(frames, blink, config=None, distance=8.0):
    tracker = LedTracker(config or TrackerConfig(), PX_PER_M, SIZE)
    chosen, flags = [None] * frames, [None] * frames
    for k in range(frames):
        companion = _companion(k, distance, lit=(k // blink) % 2 == 0)
        spots = [led_spot(*_led(k))] + ([companion] if companion else [])
        result = tracker.step(k, k * PERIOD, spots, full_frame=k % 30 == 0)
        chosen[k], flags[k] = result.spot, result.flag
        for index, spot, flag in result.backfill:
            chosen[index], flags[index] = spot, flag
    return tracker, chosen, flags


@pytest.mark.parametrize("distance", [2.0, 8.0])
def test_a_blinking_companion_is_learned_and_rows_stay_ok(distance):
    # 2 px: inside the LED's gate (a second light there is a doubt); 8 px: beside it, moving
    # with it during the acquisition (a second moving light is a doubt).
    tracker, chosen, flags = _track(300, blink=15, distance=distance)
    assert tracker.acquisition == "moving"
    assert tracker.companions.learned
    assert abs(tracker.companions.learned[0] - distance) < 0.5
    # From the second frame on: in the first, a companion closer behind the LED than one
    # frame's motion (3.7 px) can start the LED's tracklet (a known limit, docs/tracking.md).
    assert all(_on_led(chosen[k], k) for k in range(1 if distance < 3.7 else 0, 300))
    assert np.mean([f == OK for f in flags]) >= 0.95


def test_without_learning_the_same_rows_would_be_ambiguous():
    # The checks above can fail: unlearned, the companion in the gate makes its lit rows
    # ambiguous, and beside the LED at the start it leaves the acquisition in doubt.
    never = TrackerConfig(companion_frames=10_000, companion_reach=0.001)
    _, _, flags = _track(300, blink=15, config=never, distance=2.0)
    assert np.mean([f == AMBIGUOUS for f in flags]) > 0.3
    tracker, _, _ = _track(300, blink=15, config=never, distance=8.0)
    assert tracker.acquisition == "moving, among several"


def _frame(lights, size=(120, 80), background=16.0):
    """A luma frame of round lights ``(u, v, sigma px, peak DN)``, clipped at 255."""
    vv, uu = np.mgrid[0:size[1], 0:size[0]].astype(float)
    img = np.full(uu.shape, background)
    for u, v, sigma, peak in lights:
        img += peak * np.exp(-((uu - u) ** 2 + (vv - v) ** 2) / (2 * sigma ** 2))
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def test_a_companion_4px_away_does_not_pull_the_centre():
    led, companion = (60.3, 40.6), (63.1, 37.8)  # 4.0 px apart, one blob at the threshold
    luma = _frame([(*led, 1.1, 600.0), (*companion, 0.9, 250.0)])
    config = DetectionConfig()
    levels = frame_levels(luma, config)
    spots, _ = find_spots(luma, levels, config)
    assert len(spots) == 1  # merged: the tracker sees one spot, measured apart from the other
    error = np.hypot(spots[0].u - led[0], spots[0].v - led[1])
    # The blob's light-weighted centre is pulled towards the companion by its share of the
    # light times 4 px; with the companion's core left out, what is left is its wings inside
    # the 2 px disc: a tenth of that pull at most.
    light = luma.astype(float) - 16.0
    light[light < 0.1 * light.max()] = 0.0
    vv, uu = np.mgrid[0:luma.shape[0], 0:luma.shape[1]]
    pulled = np.hypot((uu * light).sum() / light.sum() - led[0],
                      (vv * light).sum() / light.sum() - led[1])
    assert pulled > 0.3
    assert error < 0.1 * pulled + 0.03, (error, pulled)
    alone = _frame([(*led, 1.1, 600.0)])
    alone_spots, _ = find_spots(alone, frame_levels(alone, config), config)
    assert split_centre(alone, alone_spots[0], reach=7, saturation=254) is None


def _circle_truth(folder, seconds=3.0, speed=0.25):
    """A truth.csv of a 1 m circle at ``speed`` m/s, the LED 0.1 m ahead, 0.3 m high, 1 kHz."""
    import pandas as pd

    folder.mkdir(parents=True, exist_ok=True)
    t = np.arange(0.0, seconds + 1e-9, 0.001)
    x, y, theta = np.cos(speed * t), np.sin(speed * t), speed * t + np.pi / 2
    pd.DataFrame({"t": t, "x": x, "y": y, "theta": theta,
                  "led_x": x + 0.1 * np.cos(theta), "led_y": y + 0.1 * np.sin(theta),
                  "led_z": np.full_like(t, 0.3)}).to_csv(folder / "truth.csv", index=False)
    return folder


@pytest.fixture(scope="module")
def companion_clip(tmp_path_factory):
    """2.5 s at quarter size: a blue status light 3 cm beside the LED (~4 px, one blob with
    it at the threshold), blinking 0.4 s at 50 %."""
    from sim.render.dark_room import DarkRoom
    from sim.render.footage import RenderOptions, render_run
    from sim.render.placement import render_camera
    from sim.render.realism import CompanionLight, Realism
    from sim.render.timing import VideoClock

    run = _circle_truth(tmp_path_factory.mktemp("companion_run"))
    camera = render_camera("gopro-hero5-linear-2.7k", scale=4)
    realism = Realism(companions=(CompanionLight(offset=(0.0, 0.03, 0.0), period=0.4,
                                                 duty=0.5),))
    out = tmp_path_factory.mktemp("companion_clip") / "video.mp4"
    render_run(run, out, camera, RenderOptions(clock=VideoClock(offset=-0.5),
                                               room=DarkRoom(), duration=2.5,
                                               realism=realism))
    return out.parent


def test_rendered_companion_rows_are_ok_and_the_centre_is_not_pulled(companion_clip):
    import pandas as pd

    from vass.tracking import track

    table = track(companion_clip / "video.mp4", companion_clip / "camera.json",
                  marker_height=0.3).table
    truth = pd.read_csv(companion_clip / "truth_px.csv")
    lights = pd.read_csv(companion_clip / "truth_lights.csv")
    on = lights[lights.kind == "companion"].set_index("frame")["on"]
    rows = table.merge(truth, on="frame", suffixes=("", "_true"))
    error = np.hypot(rows.u - rows.u_true, rows.v - rows.v_true)
    lit = rows.frame.map(on).to_numpy() > 0.5
    ok = (rows.flag == OK).to_numpy()
    assert lit.sum() > 20 and (~lit).sum() > 20  # the companion blinks in the clip
    assert ok.mean() >= 0.95
    # Measured: 0.62 px median where the companion is lit before it was left out of the
    # centre, 0.08 px after (0.03 px where it is dark); 0.2 px is a third of that pull.
    assert np.median(error[ok & lit]) < 0.2
    assert np.median(error[ok & ~lit]) < 0.1
