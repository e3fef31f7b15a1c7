"""``vass demo --live``: a short run rendered, streamed to this machine, tracked live, and its
accuracy."""

from __future__ import annotations

import io
import json

import pytest

pytestmark = pytest.mark.slow  # a render, 6 s of stream, an alignment: ~35 s


def test_live_demo_tracks_its_own_stream_to_the_millimetre(tmp_path):
    from vass.demo.live import run_live_demo, summary_lines

    status = io.StringIO()
    numbers = run_live_demo(tmp_path, seconds=6.0, say=lambda line: None, status=status)
    assert "fps" in status.getvalue() and "latency" in status.getvalue()  # the status lines
    assert numbers["end"] == "duration"
    # a loaded machine may hold a frame past the lag budget (then skipped: the policy at work);
    # the accuracy below must rest on nearly every frame of the run all the same
    assert numbers["frames_dropped"] == 0
    assert numbers["camera_vs_truth"]["rows"] >= 0.9 * numbers["frames"]
    # the design's accuracy target (1 mm RMS); quarter-size footage measures ~0.25 mm
    assert numbers["camera_vs_truth"]["rms_mm"] < 1.0
    assert numbers["pixels_vs_truth"]["rms_px"] < 0.1
    # vass align on the live track: the offset between the robot's clock and the host's is
    # found to the synthetic camera's latency (UDP on loopback and the demuxer: ~5 ms, which
    # the demo does not subtract) plus the alignment's own 2 ms
    assert abs(numbers["alignment"]["time_offset_error_ms"]) < 15.0
    assert numbers["alignment"]["reliable"] is True
    assert json.loads((tmp_path / "live_demo.json").read_text())["frames"] == numbers["frames"]
    assert len(summary_lines(numbers)) == 3
