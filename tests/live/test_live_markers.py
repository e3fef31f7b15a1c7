"""``vass live --marker``: two robots' poses (position and heading) published per robot and the
live track equal to ``vass track --marker`` of the recorded video."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from helpers import synthetic
from helpers.live_camera import free_port, start_live, wait_for_udp_bind
from helpers.marker_clips import MarkerClip, circle_pose, render_clip, two_robot_marker

pytestmark = pytest.mark.slow  # an 8 s stream and two process starts: ~25 s

FRAMES = 60
SPEED = 0.25

MARKER_JSON = {"robots": [
    {"name": "alpha", "lights": [{"colour": "red", "x": 0.125, "y": 0, "z": 0.3},
                                 {"colour": "blue", "x": -0.125, "y": 0, "z": 0.3}]},
    {"name": "beta", "lights": [{"colour": "green", "x": 0.125, "y": 0, "z": 0.3},
                                {"colour": "white", "x": -0.125, "y": 0, "z": 0.3}]}]}


def test_live_marker_session_equals_offline(tmp_path):
    from rosbags.highlevel import AnyReader

    from vass.cli.main import main
    from vass.live.camera_sim import StreamedFile
    from vass.live.messages import decode_pose, typestore

    calib = synthetic.camera(640, 360, focal=600.0)
    calib.save(tmp_path / "calib.json")
    clip = MarkerClip(calib, two_robot_marker(),
                      {"alpha": circle_pose((-0.7, 0.0), 0.4, 0.3, 0.0, 1.0),
                       "beta": circle_pose((0.7, 0.0), 0.4, 0.3, np.pi, -1.0)}, frames=FRAMES)
    render_clip(clip, tmp_path / "clip.mp4")
    (tmp_path / "marker.json").write_text(json.dumps(MARKER_JSON))
    udp = free_port(2)
    session = tmp_path / "session"
    process = start_live([f"udp://127.0.0.1:{udp}", "--calib", str(tmp_path / "calib.json"),
                          "--marker", str(tmp_path / "marker.json"), "-o", str(session),
                          "--duration", f"{FRAMES / 29.97 / SPEED - 0.4:.2f}", "--latency", "0"])
    # at a quarter of the frame rate: the marker tracker's frame (colour of each halo, the
    # assignment) costs 20-60 ms on a loaded 2-core machine, which must keep up for the
    # comparison of every frame with the offline track
    camera = StreamedFile(tmp_path / "clip.mp4", udp, speed=SPEED)
    try:
        wait_for_udp_bind(udp, process)
        camera.start()
        _out, err = process.communicate(timeout=60)
    finally:
        camera.stop()
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, err
    info = json.loads((session / "track.json").read_text())
    assert info["live"]["frames_skipped"] == 0 and info["live"]["frames_dropped"] == 0
    track = pd.read_csv(session / "track.csv")
    assert (session / "lights.csv").exists()

    # per robot, each published pose is the live pose of its frame: position and heading
    latency = pd.read_csv(session / "latency.csv")
    with AnyReader([session / "live.mcap"], default_typestore=typestore()) as reader:
        bag = [(conn.topic, decode_pose(raw)) for conn, _t, raw in reader.messages()]
    assert {topic for topic, _ in bag} == {"/vass/alpha/pose", "/vass/beta/pose"}
    assert len(bag) == int(latency["poses"].sum()) > 0
    for robot in ("alpha", "beta"):
        poses = [p for topic, p in bag if topic == f"/vass/{robot}/pose"]
        yaw = np.array([2 * np.arctan2(p.pose.orientation.z, p.pose.orientation.w)
                        for p in poses])
        xy = np.array([[p.pose.position.x, p.pose.position.y] for p in poses])
        frames = latency.loc[latency["poses"] > 0, "frame"]  # frames with a pose each
        mine = track[track["robot"] == robot].set_index("frame")
        mine = mine.loc[mine.index.intersection(frames)]
        mine = mine[mine["flag"] == "ok"]
        # every ok row of a frame that published (of 60 frames, ~10 go to the acquisition)
        assert len(mine) == len(poses) > 30
        # the published pose is the one-frame fit; the track's brings the lights to one
        # instant first: lights ~100 rows apart are ~1 ms apart (readout 15 ms / 360 rows),
        # 0.3 mm at the 0.3 m/s of the clip
        assert np.max(np.hypot(*(xy - mine[["x", "y"]].to_numpy()).T)) < 5e-4
        assert np.max(np.abs(np.angle(np.exp(1j * (yaw - mine["theta"].to_numpy()))))) < 5e-3

    # the recording re-tracked offline with the marker file: the same rows
    offline_csv = tmp_path / "offline.csv"
    assert main(["track", str(session / "video.ts"), "--calib", str(tmp_path / "calib.json"),
                 "--marker", str(tmp_path / "marker.json"), "-o", str(offline_csv),
                 "--quiet"]) == 0
    offline = pd.read_csv(offline_csv).iloc[:len(track)]
    assert (offline["robot"].to_numpy() == track["robot"].to_numpy()).all()
    assert (offline["flag"].to_numpy() == track["flag"].to_numpy()).all()
    for column in ("u", "v"):
        np.testing.assert_allclose(track[column], offline[column], atol=1e-6, rtol=0)
    for column in ("x", "y", "theta"):
        np.testing.assert_allclose(track[column], offline[column], atol=1e-9, rtol=0)
    assert np.ptp((track["t"] - offline["t"]).to_numpy()) < 1e-6
