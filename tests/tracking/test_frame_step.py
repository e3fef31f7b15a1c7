"""The single-LED per-frame step on synthetic frames: a long gap between two frames."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from vass.tracking.flags import OK
from vass.tracking.frame_timing import FrameTiming
from vass.tracking.track_led import LedRows, led_step
from vass.tracking.track_video import TrackOptions
from vass.tracking.tracker import LedTracker
from vass.video.source import LumaFrame

SIZE = (320, 240)
PERIOD = 1001 / 30000
PX_PER_M = 222.0


def _frame(index: int, time: float, u: float, v: float) -> LumaFrame:
    """A dark frame with one Gaussian light at (u, v), in 8-bit codes."""
    vv, uu = np.mgrid[0:SIZE[1], 0:SIZE[0]]
    light = 200.0 * np.exp(-((uu - u) ** 2 + (vv - v) ** 2) / (2 * 2.0 ** 2))
    rng = np.random.default_rng(index)
    luma = np.clip(16 + light + rng.normal(0, 1.0, light.shape), 0, 255).astype(np.uint8)
    return LumaFrame(index, time, luma, None)


def test_a_frame_after_a_long_gap_is_searched_whole():
    # vass live skips frames when it falls behind: the next frame it tracks can come seconds
    # after the last, and the prediction's gate has then outgrown the frame (no window)
    info = SimpleNamespace(width=SIZE[0], height=SIZE[1], luma_max=255, full_range=False)
    timing = FrameTiming(readout_time=0.0, readout_source="test", exposure_source="test",
                         exposure_of=lambda index, time: np.full(np.shape(index), PERIOD),
                         height=SIZE[1], constant_exposure=PERIOD)
    opts = TrackOptions()
    tracker = LedTracker(opts.tracker, PX_PER_M, SIZE)
    counts = {"lit_frames": 0, "full_frame_searches": 0}
    rows = LedRows()
    step = led_step(info, timing, opts, tracker, rows, counts)
    for k in range(40):  # 3.7 px per frame (0.25 m/s), acquired as it moves
        step(_frame(k, k * PERIOD, 60.0 + 3.7 * k, 120.0))
    assert tracker.acquired
    gap = 40 + int(30.0 / PERIOD)  # 30 s later
    for k in range(40, gap):  # the rows of the frames skipped (as vass live adds them)
        rows.add(k * PERIOD, float("nan"))
    assert tracker.search_box(gap * PERIOD) is None
    searches = counts["full_frame_searches"]
    result = step(_frame(gap, gap * PERIOD, 100.0, 60.0))
    assert counts["full_frame_searches"] == searches + 1
    assert result.spot is not None and np.hypot(result.spot.u - 100.0,
                                                result.spot.v - 60.0) < 0.1
    assert result.flag == OK
