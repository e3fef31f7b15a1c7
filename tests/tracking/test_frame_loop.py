"""The one frame loop (:mod:`vass.tracking.frame_loop`): its per-frame hook, ``max_frames``,
Ctrl-C, and the step's whole-frame fallbacks, on the tracking tests' default clip."""

from __future__ import annotations

import numpy as np

from vass.tracking.frame_loop import (
    FrameStep,
    combined_hooks,
    new_counts,
    run_frame_loop,
    unique_spots,
)
from vass.tracking.frame_timing import resolve_timing
from vass.tracking.metric import scale_px_per_m
from vass.tracking.track_led import LedRows, led_step
from vass.tracking.track_video import TrackOptions
from vass.tracking.tracker import LedTracker
from vass.video import VideoSource


class _Hook:
    def __init__(self) -> None:
        self.seen: list[tuple[int, tuple[int, int], object]] = []

    def add(self, index, luma, spot) -> None:
        self.seen.append((index, luma.shape, spot))


def _led(source, calib, hook=None):
    opts = TrackOptions()
    info = source.info
    tracker = LedTracker(opts.tracker, scale_px_per_m(calib, opts.marker_height),
                         (info.width, info.height))
    rows, counts = LedRows(), new_counts()
    step = led_step(info, resolve_timing(calib, source.path), opts, tracker, rows, counts,
                    hook)
    return step, rows, counts


def test_the_hook_sees_every_frame_with_the_leds_spot(default_clip):
    hook, other = _Hook(), _Hook()
    assert combined_hooks(None, hook) is hook and combined_hooks(None) is None
    with VideoSource(default_clip.path) as source:
        step, rows, _ = _led(source, default_clip.scene.calibration, combined_hooks(hook, other))
        assert run_frame_loop(source, step, max_frames=60) is None
    assert [index for index, _, _ in hook.seen] == list(range(60))
    assert other.seen == hook.seen
    assert len(rows.flag) == 60
    assert all(shape == (360, 640) for _, shape, _ in hook.seen)
    # the hook gets the frame's own decision (an acquisition's backfill comes later, to the
    # rows only): every spot it was given is the row's, for the frames decided as they came
    given = [(i, spot) for i, _, spot in hook.seen if spot is not None]
    assert len(given) > 30
    assert all(rows.spot[i] is spot for i, spot in given)


def test_ctrl_c_ends_the_loop_with_the_rows_done(default_clip):
    class Interrupting:
        def __init__(self, step, at):
            self.step, self.at = step, at

        def __call__(self, frame):
            if frame.index == self.at:
                raise KeyboardInterrupt
            return self.step(frame)

    with VideoSource(default_clip.path) as source:
        step, rows, _ = _led(source, default_clip.scene.calibration)
        stop = run_frame_loop(source, Interrupting(step, 25))
    assert isinstance(stop, KeyboardInterrupt)
    assert len(rows.flag) == 25


class _Association:
    """Asks for windows (or for none: ``boxes`` None) and records what it was given."""

    whole_frame_if_cut = True

    def __init__(self, boxes):
        self.boxes, self.given = boxes, []

    def needs_full_frame(self, index):
        return False

    def search_boxes(self, time):
        return self.boxes

    def decide(self, frame, threshold, time, spots, full_frame):
        self.given.append((len(spots), full_frame))
        return None

    def seen_row(self, result):
        return None

    def hook_spot(self, result):
        return None


def test_no_window_means_the_whole_frame_and_is_counted(default_clip):
    counts = new_counts()
    with VideoSource(default_clip.path) as source:
        calib = default_clip.scene.calibration
        association = _Association(None)
        step = FrameStep(source.info, resolve_timing(calib, source.path),
                         TrackOptions().detection, association, counts)
        run_frame_loop(source, step, max_frames=5)
    # the LED and two static lights, every frame searched whole
    assert association.given == [(3, True)] * 5
    assert counts == {"lit_frames": 0, "full_frame_searches": 5}


def test_a_window_finds_only_its_spots(default_clip):
    counts = new_counts()
    with VideoSource(default_clip.path) as source:
        calib = default_clip.scene.calibration
        association = _Association([(400, 130, 440, 170)])  # the bright static light
        step = FrameStep(source.info, resolve_timing(calib, source.path),
                         TrackOptions().detection, association, counts)
        run_frame_loop(source, step, max_frames=5)
    assert association.given == [(1, False)] * 5
    assert counts["full_frame_searches"] == 0


def test_a_spot_found_in_two_windows_is_counted_once():
    from vass.detection import Spot

    def spot(u, v):
        return Spot(u=u, v=v, flux=1.0, peak=1.0, area=4, saturated=0, radius=1.0,
                    background=0.0, sigma_u=0.1, sigma_v=0.1)

    spots = unique_spots([spot(10.0, 10.0), spot(10.2, 9.9), spot(30.0, 10.0)])
    assert np.allclose([(s.u, s.v) for s in spots], [(10.0, 10.0), (30.0, 10.0)])
