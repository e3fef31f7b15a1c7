"""``vass live`` on a synthetic live camera, end to end: the poses over Zenoh (decoded with
rosbags), the Foxglove server's channels, ``live.mcap`` read back, and the live track equal to
``vass track`` of the recorded video."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from helpers.live_camera import run_live_retrying

pytestmark = pytest.mark.slow  # a 3.5 s stream plus the start of two processes: ~20 s

LED_HEIGHT = 0.3
DURATION_S = 3.5


def test_live_session_publishes_records_and_equals_offline(live_clip, tmp_path):
    from rosbags.highlevel import AnyReader

    from vass.cli.main import main
    from vass.live.messages import decode_pose, typestore

    # the camera streams once vass live's servers are up and the subscriber is connected (a
    # camera streaming from the moment vass live binds its port sends its 4 s clip away while
    # a loaded machine starts vass live up: the session then rightly says the stream stopped);
    # once more if the harness failed (helpers.live_camera.LiveRun.harness_failed)
    run = run_live_retrying(live_clip / "video.mp4", tmp_path,
                            ["--calib", str(live_clip / "camera.json"),
                             "--marker-height", str(LED_HEIGHT), "--duration", str(DURATION_S),
                             "--latency", "0.05"], foxglove=True, subscribe_first=True,
                            timeout=60)
    session, returncode, out, err = run.session, run.returncode, run.out, run.err
    messages, samples = run.messages, run.samples
    assert returncode == 0, run.explain()
    assert all(line.startswith("vass:") for line in err.splitlines()), err

    # Foxglove: the poses, the transform, the image and the status, with their schemas
    channels = {c["topic"]: c for m in messages if m["op"] == "advertise" for c in m["channels"]}
    assert channels["/vass/led/pose"]["schemaName"] == "foxglove.PoseInFrame"
    assert channels["/tf"]["schemaName"] == "foxglove.FrameTransform"
    assert channels["/vass/image"]["schemaName"] == "foxglove.CompressedImage"
    assert "/vass/status" in channels

    # the session: complete, nothing skipped (4 ms of work per quarter-size frame in 33 ms)
    info = json.loads((session / "track.json").read_text())
    assert info["status"] == "complete" and info["live"]["end"] == "duration"
    assert info["live"]["frames_skipped"] == 0 and info["live"]["frames_dropped"] == 0
    track = pd.read_csv(session / "track.csv")
    latency = pd.read_csv(session / "latency.csv")
    assert list(latency.columns) == ["frame", "arrival", "decoding", "decoded", "processed",
                                     "published", "poses"]
    assert len(latency) == len(track)
    assert (latency["arrival"] <= latency["decoding"]).all()
    assert (latency["decoding"] <= latency["decoded"]).all()
    assert (latency["decoded"] <= latency["processed"]).all()
    assert (latency["processed"] <= latency["published"]).all()

    # live.mcap: one PoseStamped per published pose, each the track's row of its frame; from
    # the tracker's acquisition on, every ok row was published as it came (the rows before it
    # are the acquisition's backfill, which cannot be published before the LED is known)
    with AnyReader([session / "live.mcap"], default_typestore=typestore()) as reader:
        bag = [(conn.topic, raw) for conn, _stamp, raw in reader.messages()]
    assert {topic for topic, _ in bag} == {"/vass/led/pose"}
    published = latency.loc[latency["poses"] > 0, "frame"]
    assert len(bag) == int(latency["poses"].sum()) == len(published)
    assert set(published) == set(track.loc[(track["flag"] == "ok")
                                           & (track["frame"] >= published.min()), "frame"])
    assert published.min() < 30  # the robot moves from the first frame: found within 1 s
    poses = [decode_pose(raw) for _, raw in bag]
    stamps = np.array([p.header.stamp.sec + 1e-9 * p.header.stamp.nanosec for p in poses])
    xyz = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in poses])
    rows = track.set_index("frame").loc[latency.loc[latency["poses"] > 0, "frame"]]
    # x, y: the same floats (track.csv keeps 7 decimals: 0.1 um); z the LED's plane
    np.testing.assert_allclose(xyz[:, 0], rows["x"], atol=1e-7)
    np.testing.assert_allclose(xyz[:, 1], rows["y"], atol=1e-7)
    assert np.all(xyz[:, 2] == LED_HEIGHT)
    # stamps: published with the host offset known then; track.csv uses the session's final
    # one (the smallest arrival delay): the two differ by at most the arrival jitter, and
    # every stamp lies before its frame's arrival (capture precedes arrival by the latency)
    assert np.all(np.abs(stamps - rows["t"].to_numpy()) < 0.1)
    arrival = latency.set_index("frame").loc[rows.index, "arrival"].to_numpy()
    assert np.all(stamps < arrival)

    # Zenoh: from the moment the subscriber connected (the session's first second), every pose
    # of the bag, byte for byte, in order
    pose_samples = [s for s in samples if s[0] == "vass/led/pose"]
    assert len(pose_samples) >= len(bag) - 30
    assert [s[2] for s in pose_samples] == [raw for _, raw in bag][-len(pose_samples):]
    assert all(s[1].startswith("application/cdr") for s in pose_samples)
    statuses = [json.loads(s[2]) for s in samples if s[0] == "vass/status"]
    assert statuses and statuses[-1]["frames_in"] > 0 and statuses[-1]["skipped"] == 0

    # the recording re-tracked offline: the same rows (u, v to 1e-6 px), t one constant apart
    offline_csv = tmp_path / "offline.csv"
    assert main(["track", str(session / "video.ts"), "--calib", str(live_clip / "camera.json"),
                 "--marker-height", str(LED_HEIGHT), "-o", str(offline_csv), "--quiet"]) == 0
    offline = pd.read_csv(offline_csv)
    # the recording keeps the packets still queued when the duration ran out: a few more rows
    assert len(track) <= len(offline) <= len(track) + 5
    offline = offline.iloc[:len(track)]
    assert (offline["flag"].to_numpy() == track["flag"].to_numpy()).all()
    for column in ("u", "v"):
        np.testing.assert_allclose(track[column], offline[column], atol=1e-6, rtol=0)
    for column in ("x", "y", "frame_time"):
        np.testing.assert_allclose(track[column], offline[column], atol=1e-9, rtol=0)
    shift = (track["t"] - offline["t"]).to_numpy()
    assert np.ptp(shift) < 1e-6  # t: 7 decimals in the CSV, 1.8e9 s: float64 keeps 0.2 us
    assert shift[0] == pytest.approx(info["live"]["host_offset_s"], abs=1e-6)
    assert "live " in out  # the status lines
