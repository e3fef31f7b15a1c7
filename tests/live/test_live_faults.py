"""``vass live``'s faults: a source that does not answer, a calibration of another size, a
stream cut mid-run, and SIGTERM."""

from __future__ import annotations

import json
import signal
import time

import av
import pandas as pd
import pytest
from helpers.live_camera import free_port, start_live, wait_for_udp_bind

GOP = 15  # the renderer's key frame interval (frames)


def _session_readable(session) -> tuple[dict, pd.DataFrame, int, int]:
    """track.json, track.csv, the recording's decodable frames and live.mcap's messages: the
    session a fault left behind, read back."""
    from rosbags.highlevel import AnyReader

    from vass.live.messages import typestore

    info = json.loads((session / "track.json").read_text())
    track = pd.read_csv(session / "track.csv")
    with av.open(str(session / "video.ts")) as container:
        frames = sum(1 for _ in container.decode(video=0))
    with AnyReader([session / "live.mcap"], default_typestore=typestore()) as reader:
        messages = sum(1 for _ in reader.messages())
    leftovers = [p.name for p in session.iterdir() if p.name.startswith(".")]
    assert not leftovers, leftovers  # no temporary file survives the finalisation
    return info, track, frames, messages


def test_unreachable_source_is_one_error_line_within_5_s(live_clip, tmp_path):
    session = tmp_path / "session"
    started = time.monotonic()
    process = start_live([f"udp://127.0.0.1:{free_port(2)}", "--calib",
                          str(live_clip / "camera.json"), "--marker-height", "0.3",
                          "-o", str(session), "--latency", "0"])
    _out, err = process.communicate(timeout=30)
    elapsed = time.monotonic() - started
    assert process.returncode == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vass: error: ") and "did not answer" in err
    # 5 s from the command's start: the interpreter's own start-up is in this figure too
    assert elapsed < 5.0, elapsed
    assert not session.exists()


def test_size_of_another_camera_is_refused_before_any_frame(live_clip, tmp_path):
    from vass.live.camera_sim import StreamedFile

    calib = json.loads((live_clip / "camera.json").read_text())
    calib["image_size"] = [2 * n for n in calib["image_size"]]
    other = tmp_path / "other.json"
    other.write_text(json.dumps(calib))
    udp = free_port(2)
    session = tmp_path / "session"
    process = start_live([f"udp://127.0.0.1:{udp}", "--calib", str(other),
                          "--marker-height", "0.3", "-o", str(session), "--latency", "0"])
    camera = StreamedFile(live_clip / "video.mp4", udp, stop_after=2.0)
    try:
        wait_for_udp_bind(udp, process)
        camera.start()
        _out, err = process.communicate(timeout=30)
    finally:
        camera.stop()
        if process.poll() is None:
            process.kill()
    assert process.returncode == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vass: error: ") and "676" in err, err
    assert not session.exists()


@pytest.mark.slow  # 1.5 s of stream, the 2 s stall timeout and two process starts: ~15 s
def test_stream_cut_mid_run_finalises_the_session_exit_3(live_clip, tmp_path):
    from vass.live.camera_sim import StreamedFile

    udp = free_port(2)
    session = tmp_path / "session"
    process = start_live([f"udp://127.0.0.1:{udp}", "--calib", str(live_clip / "camera.json"),
                          "--marker-height", "0.3", "-o", str(session), "--latency", "0"])
    camera = StreamedFile(live_clip / "video.mp4", udp, stop_after=1.5)
    try:
        wait_for_udp_bind(udp, process)
        camera.start()
        out, err = process.communicate(timeout=60)
    finally:
        camera.stop()
        if process.poll() is None:
            process.kill()
    assert process.returncode == 3, err
    assert "stream stopped" in err and all(line.startswith("vass:") for line in
                                           err.splitlines())
    info, track, frames, messages = _session_readable(session)
    assert info["status"] == "partial" and info["live"]["end"].startswith("no data for")
    # every frame from the session's first key frame on (what came before is not kept: the
    # session was still starting) arrived, was recorded and has its row (loopback UDP loses
    # nothing); the clip has a key frame every 15 frames
    assert len(track) == frames >= 15
    assert (camera.sent - frames) % GOP == 0
    assert messages > 0


@pytest.mark.slow  # a few seconds of stream and two process starts: ~12 s
def test_sigterm_finalises_the_session_exit_143(live_clip, tmp_path):
    from vass.live.camera_sim import StreamedFile

    udp = free_port(2)
    session = tmp_path / "session"
    process = start_live([f"udp://127.0.0.1:{udp}", "--calib", str(live_clip / "camera.json"),
                          "--marker-height", "0.3", "-o", str(session), "--latency", "0"])
    camera = StreamedFile(live_clip / "video.mp4", udp)
    try:
        wait_for_udp_bind(udp, process)
        camera.start()
        # the session is running (its recording growing: the folder exists once the trackers
        # are loaded), then a second more of stream
        recording = session / ".video.ts.recording"
        while not (recording.exists() and recording.stat().st_size > 0):
            assert process.poll() is None and camera.error is None
            time.sleep(0.05)
        time.sleep(1.0)
        process.send_signal(signal.SIGTERM)
        out, err = process.communicate(timeout=30)
    finally:
        camera.stop()
        if process.poll() is None:
            process.kill()
    assert process.returncode == 128 + signal.SIGTERM, err
    assert "signal 15" in err
    info, track, frames, messages = _session_readable(session)
    assert info["status"] == "partial" and info["live"]["signal"] == signal.SIGTERM
    # the recording keeps every packet that arrived, the track every frame decoded before
    assert frames >= len(track) >= 25
    assert messages > 0
