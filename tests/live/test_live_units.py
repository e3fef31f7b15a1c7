"""The pieces of ``vass live`` that need no stream: the lag policy, the host clock, the status
line, the ROS 2 message encoding and the option checks."""

from __future__ import annotations

import io
import math

import pytest

from vass.live.pacing import LagPolicy
from vass.live.stamps import HostClock
from vass.live.status import StatusLine

PERIOD = 1001 / 30000


def _caught_up(policy: LagPolicy, now: float = 100.0) -> None:
    """Past the start-up: one frame tracked with nothing waiting."""
    assert policy.track_frame(now, now, waiting=0)


def test_a_late_frame_is_skipped_only_when_a_newer_one_waits():
    policy = LagPolicy(PERIOD)
    _caught_up(policy)
    late = 101.0 - 4 * PERIOD  # four frames old: beyond the 3-frame budget
    assert policy.track_frame(101.0, late, waiting=0)  # nothing newer: track it, however late
    assert not policy.track_frame(101.0, late, waiting=1)
    assert policy.track_frame(101.0, 101.0 - 2 * PERIOD, waiting=3)  # within the budget
    assert (policy.tracked, policy.skipped) == (3, 1)


def test_lag_stays_bounded_when_processing_is_slower_than_the_stream():
    # frames every period, each taking 1.5 periods to track: without skipping the lag would
    # grow by half a period per frame; with the policy it never exceeds the budget + 1 frame
    policy = LagPolicy(PERIOD)
    now, worst = 0.0, 0.0
    arrivals = [k * PERIOD for k in range(300)]
    for k, arrival in enumerate(arrivals):
        now = max(now, arrival)
        waiting = sum(1 for a in arrivals[k + 1:] if a <= now)
        if policy.track_frame(now, arrival, waiting):
            now += 1.5 * PERIOD
            worst = max(worst, now - arrival) if k > 60 else worst  # after the start-up
    assert policy.skipped > 0
    assert worst <= policy.max_lag_s + 1.5 * PERIOD + 1e-9


def test_start_up_backlog_is_caught_up_not_skipped():
    policy = LagPolicy(PERIOD)
    # ten frames queued while the session started (0.3 s old), tracked one by one
    for k in range(10):
        assert policy.track_frame(1.0 + 0.004 * k, 0.7, waiting=9 - k)
    assert policy.skipped == 0
    # then the rules apply
    assert not policy.track_frame(2.0, 2.0 - 4 * PERIOD, waiting=1)


def test_decoding_behind_drops_packets_to_a_fresh_key_frame():
    policy = LagPolicy(PERIOD)
    _caught_up(policy)
    assert policy.decode_packet(101.0, 101.0 - 0.1, is_key=False)
    assert not policy.decode_packet(101.0, 101.0 - 0.6, is_key=False)  # 0.6 s behind
    assert not policy.decode_packet(101.0, 101.0, is_key=False)  # until a key frame...
    assert not policy.decode_packet(101.0, 101.0 - 0.7, is_key=True)  # ...that is not stale
    assert not policy.decode_packet(101.0, 101.0, is_key=False)
    assert policy.decode_packet(101.0, 101.0 - 0.2, is_key=True)
    assert policy.decode_packet(101.0, 101.0, is_key=False)
    assert policy.dropped == 4


def test_host_clock_takes_the_fastest_arrival_and_subtracts_the_latency():
    clock = HostClock(latency=0.08)
    for k, delay in enumerate([0.030, 0.012, 0.045, 0.020]):  # arrival jitter
        clock.observe(1000.0 + k * PERIOD + delay, k * PERIOD)
    assert clock.offset == pytest.approx(1000.012)
    # a capture at stream time 1.0 s happened 0.08 s before it would have arrived at best
    assert clock.host_time(1.0) == pytest.approx(1000.012 + 1.0 - 0.08)


def test_status_line_is_a_plain_line_off_a_terminal():
    out = io.StringIO()
    status = StatusLine(out)
    assert not status.due(10.0)  # starts the first window
    for k in range(30):
        status.frame(10.0 + k * PERIOD, 0.005 + 0.001 * (k % 3))
    assert status.due(11.0)
    numbers = status.status(11.0, skipped=0, dropped=0, elapsed=1.0)
    status.show(numbers)
    line = out.getvalue()
    assert line.endswith("\n") and "\r" not in line
    assert "30.00 fps" in line and "skipped 0" in line and "latency   6.0 ms" in line
    assert numbers["latency_ms_max"] == pytest.approx(7.0)


def test_pose_is_a_ros2_cdr_pose_stamped():
    from vass.live.messages import FRAME_ID, decode_pose, pose_cdr

    data = pose_cdr(1797600000.25, 1.5, -0.25, 0.3, math.pi / 2)
    assert data[:4] == b"\x00\x01\x00\x00"  # CDR little-endian encapsulation header
    pose = decode_pose(data)
    assert (pose.header.stamp.sec, pose.header.stamp.nanosec) == (1797600000, 250000000)
    assert pose.header.frame_id == FRAME_ID
    assert (pose.pose.position.x, pose.pose.position.y, pose.pose.position.z) == (1.5, -0.25,
                                                                                   0.3)
    assert pose.pose.orientation.z == pytest.approx(math.sqrt(0.5))
    assert pose.pose.orientation.w == pytest.approx(math.sqrt(0.5))
    identity = decode_pose(pose_cdr(0.0, 0.0, 0.0, 0.3, None)).pose.orientation
    assert (identity.x, identity.y, identity.z, identity.w) == (0.0, 0.0, 0.0, 1.0)


@pytest.mark.parametrize(("argv", "words"), [
    (["--duration", "0"], "--duration"),
    (["--latency", "-0.1"], "--latency"),
])
def test_bad_options_are_one_error_line(tmp_path, capsys, argv, words):
    from vass.cli.main import main

    calib = tmp_path / "calib.json"
    calib.write_text("{}")
    status = main(["live", "udp://127.0.0.1:9", "--calib", str(calib), "--marker-height",
                   "0.3", "-o", str(tmp_path / "s"), *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and err[0].startswith("vass: error:")
    assert words in err[0]
    assert not (tmp_path / "s").exists()


def test_a_file_needs_realtime(tmp_path, capsys):
    from vass.cli.main import main

    video = tmp_path / "video.mp4"
    video.write_bytes(b"")
    status = main(["live", str(video), "--calib", str(tmp_path / "c.json"),
                   "--marker-height", "0.3", "-o", str(tmp_path / "s")])
    err = capsys.readouterr().err
    assert status == 2 and "--realtime" in err and err.count("\n") == 1
