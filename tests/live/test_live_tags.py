"""``vass live --tags``: the tag arena streamed live, each robot's pose (position and its tag's
heading) received over Zenoh, and the session's track equal to ``vass track --tags`` of the
recorded video."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from helpers import tag_clips
from helpers.live_camera import LiveRun, run_live_retrying

#: The clip at a quarter of its rate: a whole-frame search of the half-size frame costs up to
#: ~100 ms on a loaded 2-core machine, and every frame must be tracked for the comparison.
SPEED = 0.25
FRAMES = 30


@pytest.fixture(scope="module")
def tag_clip(tmp_path_factory, render_cache):
    return tag_clips.tag_clip_folder(render_cache, tmp_path_factory.mktemp("tags") / "clip")


def _run_live(clip, tags, folder) -> LiveRun:
    """``vass live --tags`` on the clip at ``SPEED``, the subscriber connected before the
    camera streams (every pose is compared), for the clip and a second (the session ends on
    its duration, every frame that arrived in time tracked); once more if the harness failed
    (:meth:`helpers.live_camera.LiveRun.harness_failed`)."""
    return run_live_retrying(
        clip / "video.mp4", folder,
        ["--calib", str(clip / "camera.json"), "--tags", str(tags),
         "--duration", f"{FRAMES / 29.97 / SPEED + 1:.2f}", "--latency", "0"],
        speed=SPEED, subscribe_first=True)


@pytest.mark.slow  # a 5 s stream, two process starts and an offline track: ~30 s
def test_live_tags_publishes_each_robot_and_equals_offline(tag_clip, tmp_path):
    from rosbags.highlevel import AnyReader

    from vass.cli.main import main
    from vass.live.messages import decode_pose, typestore

    run = _run_live(tag_clip, tag_clip / "tags.json", tmp_path)
    session, code, samples = run.session, run.returncode, run.samples
    assert code == 0, run.explain()
    info = json.loads((session / "track.json").read_text())
    assert info["status"] == "complete" and info["method"] == "tags"
    assert info["live"]["frames_skipped"] == 0 and info["live"]["frames_dropped"] == 0
    track = pd.read_csv(session / "track.csv")
    tags = pd.read_csv(session / "tags.csv")
    frames = track["frame"].nunique()
    assert frames >= FRAMES - 2  # the stream's last frame or so may not arrive
    for robot in ("alpha", "beta"):
        assert (track.loc[track["robot"] == robot, "flag"] == "ok").all()

    # Zenoh: every pose of the bag, byte for byte, on its robot's key; each the one-frame fit
    # of its frame's tags, which the track refines by moving each corner to the row's time
    # (at 0.2 m/s, ~0.1 mm and ~1 mrad: 0.5 mm and 5 mrad leave room and catch a pose of
    # another frame, 6.7 mm away)
    with AnyReader([session / "live.mcap"], default_typestore=typestore()) as reader:
        bag = [(conn.topic, raw) for conn, _t, raw in reader.messages()]
    assert {topic for topic, _ in bag} == {"/vass/alpha/pose", "/vass/beta/pose"}
    for robot in ("alpha", "beta"):
        sent = [raw for topic, raw in bag if topic == f"/vass/{robot}/pose"]
        received = [s for s in samples if s[0] == f"vass/{robot}/pose"]
        assert [s[2] for s in received] == sent and len(sent) == frames
        poses = [decode_pose(raw) for raw in sent]
        xy = np.array([[p.pose.position.x, p.pose.position.y] for p in poses])
        yaw = np.array([2 * np.arctan2(p.pose.orientation.z, p.pose.orientation.w)
                        for p in poses])
        mine = track[track["robot"] == robot]
        assert np.max(np.hypot(*(xy - mine[["x", "y"]].to_numpy()).T)) < 5e-4
        assert np.max(np.abs(np.angle(np.exp(1j * (yaw - mine["theta"].to_numpy()))))) < 5e-3

    # the recording re-tracked offline with the tags file: the same table
    offline_csv = tmp_path / "offline.csv"
    assert main(["track", str(session / "video.ts"), "--calib", str(tag_clip / "camera.json"),
                 "--tags", str(tag_clip / "tags.json"), "-o", str(offline_csv),
                 "--quiet"]) == 0
    offline = pd.read_csv(offline_csv)
    offline_tags = pd.read_csv(tmp_path / "offline.tags.csv")
    # the recording may hold a frame or so more than the track (as the LED's session test:
    # packets recorded as the session ended); the frames the track has are the same
    assert set(track["frame"]) <= set(offline["frame"])
    offline_frames = offline["frame"].nunique()
    assert offline_frames <= frames + 5
    offline = offline[offline["frame"].isin(set(track["frame"]))].reset_index(drop=True)
    offline_tags = offline_tags[offline_tags["frame"].isin(set(tags["frame"]))
                                ].reset_index(drop=True)
    assert len(offline) == len(track) and len(offline_tags) == len(tags)
    for column in ("frame", "robot", "flag", "heading_flag"):
        assert (offline[column].to_numpy() == track[column].to_numpy()).all(), column
    # each row's corners are moved to its time with the velocity of the neighbouring frames
    # (central differences): the live track's last frame has no successor, the recording's
    # may, so that frame's numbers are compared only when both ended there
    same_end = offline_frames == frames
    both = track["frame"] < track["frame"].max() if not same_end else track["frame"] >= 0
    for column in ("u", "v", "x", "y", "theta", "sigma_x", "sigma_y", "sigma_theta"):
        np.testing.assert_allclose(track.loc[both, column], offline.loc[both, column],
                                   atol=1e-6, rtol=0)
    assert np.ptp((track.loc[both, "t"] - offline.loc[both, "t"]).to_numpy()) < 1e-6  # one offset
    assert (offline_tags[["frame", "tag", "flag"]].to_numpy()
            == tags[["frame", "tag", "flag"]].to_numpy()).all()
    tag_rows = tags["frame"] < tags["frame"].max() if not same_end else tags["frame"] >= 0
    np.testing.assert_allclose(tags.loc[tag_rows, "u0"], offline_tags.loc[tag_rows, "u0"],
                               atol=1e-6, rtol=0)


def test_tags_with_marker_is_one_error_line(tag_clip, tmp_path, capfd):
    from helpers.cli import run_vass

    (tmp_path / "marker.json").write_text(json.dumps({"robots": [{"name": "a", "lights": [
        {"colour": "red", "x": 0, "y": 0, "z": 0.3}]}]}))
    done = run_vass(capfd, "live", "udp://127.0.0.1:9", "--calib", tag_clip / "camera.json",
                    "--tags", tag_clip / "tags.json", "--marker", tmp_path / "marker.json",
                    "-o", tmp_path / "session")
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert lines[0].startswith("vass: error: ") and "--tags" in lines[0]
    assert not (tmp_path / "session").exists()


def _assert_kept_as_partial(session, line: str | None = None) -> None:
    """No session, but the stream as received under the partial names, the one line saying
    where: ``video.partial.ts`` readable to its last frame, and ``latency.partial.csv``
    (a row per frame that went through the loop: the recording may hold a few more)."""
    import av

    from vass.live.session import LATENCY_COLUMNS

    kept = session / "video.partial.ts"
    assert sorted(p.name for p in session.iterdir()) == ["latency.partial.csv",
                                                         "video.partial.ts"]
    if line is not None:
        assert f"is kept in {str(kept)!r}" in line, line
    with av.open(str(kept)) as container:
        frames = sum(1 for _ in container.decode(video=0))
    latency = pd.read_csv(session / "latency.partial.csv")
    assert list(latency.columns) == list(LATENCY_COLUMNS)
    assert 0 < len(latency) <= frames
    assert (latency["poses"] == 0).all()  # no robot was seen: nothing published


def test_tags_never_seen_is_one_error_line_and_the_stream_kept(tag_clip, tmp_path):
    """A tags file whose ids the stream never shows: as offline, one line naming the ids;
    no session, but what was received kept under names that cannot pass for one."""
    from vass_base.tag_file import read_tag_file, tag_set_to_dict

    data = tag_set_to_dict(read_tag_file(tag_clip / "tags.json"))
    data["tags"] = [dict(t, id=30 + k) for k, t in enumerate(data["tags"]) if t.get("robot")]
    (tmp_path / "tags.json").write_text(json.dumps(data))
    run = _run_live(tag_clip, tmp_path / "tags.json", tmp_path)
    session, err, code = run.session, run.err, run.returncode
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, run.explain()
    assert lines[0].startswith("vass: error: no tag of the tags file (ids 30, 31)"), err
    assert "ids seen that it does not name" in lines[0]
    _assert_kept_as_partial(session, lines[0])


def test_tags_never_seen_in_the_first_seconds_stop_the_session(tag_clip, tmp_path,
                                                               monkeypatch):
    """Within the stream (not at its end): the frame past the first seconds stops the session
    with the one error, and what arrived is kept under the partial names (the first seconds
    shortened to 0.3 s of the 1 s clip)."""
    from vass.live import LiveOptions, live
    from vass.tags import tracker
    from vass_base.errors import InputError
    from vass_base.tag_file import read_tag_file, tag_set_from_dict, tag_set_to_dict

    monkeypatch.setattr(tracker, "FIRST_SECONDS", 0.3)
    data = tag_set_to_dict(read_tag_file(tag_clip / "tags.json"))
    data["tags"] = [dict(t, id=30 + k) for k, t in enumerate(data["tags"]) if t.get("robot")]
    session = tmp_path / "session"
    with pytest.raises(InputError, match=r"first 0\.3 s") as raised:
        live(str(tag_clip / "video.mp4"), tag_clip / "camera.json", session,
             options=LiveOptions(tags=tag_set_from_dict(data), realtime=True, latency=0.0),
             status=None)
    _assert_kept_as_partial(session, str(raised.value))
    latency = pd.read_csv(session / "latency.partial.csv")
    assert latency["arrival"].max() - latency["arrival"].min() < 0.6  # stopped near 0.3 s
