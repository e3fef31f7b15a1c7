"""``vass demo --live``: a short run rendered, streamed to this machine and tracked live.

The HOST controller's run is simulated, its footage rendered at quarter size (676x380: any
laptop decodes it in real time), streamed as MPEG-TS over UDP on 127.0.0.1 at its own rate by the
synthetic live camera (:mod:`vass.live.camera_sim`), and tracked by :func:`vass.live.live` with
the renderer's camera (the true calibration), its status lines on stdout.  Then the accuracy:
the session's track against the simulator's truth (after the rigid frame change only, at the true
clock offset), its pixels against the renderer's, the session's track aligned with the robot's
log by ``vass align``, and the latency of the poses.
"""

from __future__ import annotations

import json
import socket
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from calib.profiles import DEFAULT_CAMERA
from vass_base.errors import InputError

#: Seconds of video streamed.
LIVE_SECONDS = 12.0
#: Robot time of the video's first frame (s): the robot is moving when the stream starts.
ROBOT_START_S = 4.0
#: The renderer's frame rate (frames/s).
VIDEO_FPS = 30000 / 1001
#: The session stops this much before the stream ends (s), so it ends as asked (complete).
_END_MARGIN_S = 0.5


def run_live_demo(folder: str | Path, *, seconds: float = LIVE_SECONDS, seed: int = 0,
                  say: Callable[[str], None], status=sys.stdout) -> dict[str, Any]:
    """Run the live demo in ``folder``; returns (and writes to ``live_demo.json``) its numbers.

    Parameters
    ----------
    folder
        Output folder: ``run/``, ``footage/``, ``session/``, ``align/``, ``live_demo.json``.
    seconds
        Seconds of video streamed (at least 6: the alignment needs the robot's motion).
    seed
        Noise seed of the simulation and the footage.
    say
        Where the progress lines go.
    status
        Where the status lines of the live session go.
    """
    import sim
    from vass.demo.config import DemoConfig

    if not seconds >= 6.0:
        raise InputError(f"the live demo needs at least 6 s of video, got {seconds}")
    config = DemoConfig(seed=seed)
    folder = Path(folder)
    session = folder / "session"
    if session.exists():
        raise InputError(f"{str(session)!r} exists (a session is never overwritten); give "
                         "another -o")
    started = time.perf_counter()
    run = sim.simulate("host", "paper", duration=ROBOT_START_S + seconds + 1.0, seed=seed,
                       led_offset=config.led_offset, led_height=config.led_height)
    sim.write_run(run, folder / "run")
    say(f"[live] simulate: {folder / 'run'}")
    video = folder / "footage" / "video.mp4"
    _render_quarter_size(folder / "run", video, seconds, seed)
    say(f"[live] render: {video} (quarter size)")
    result = _stream_and_track(video, folder / "footage" / "camera.json", session,
                               seconds - _END_MARGIN_S, config.led_height, say, status)
    numbers = _accuracy(folder, result, config)
    numbers["seconds"] = time.perf_counter() - started
    (folder / "live_demo.json").write_text(json.dumps(numbers, indent=2) + "\n")
    return numbers


def _render_quarter_size(run: Path, video: Path, seconds: float, seed: int) -> None:
    """The run filmed as ``vass render RUN --scale 4 --duration S --clock-offset -START --seed
    SEED`` films it: the default camera binned 4x, its bitrate 1/16 of 60 Mbit/s."""
    from sim.render.encoder import EncoderSettings
    from sim.render.footage import RenderOptions, render_run
    from sim.render.grid import GridScene
    from sim.render.placement import render_camera
    from sim.render.timing import VideoClock

    scale = 4
    camera = render_camera(DEFAULT_CAMERA, scale=scale)
    options = RenderOptions(clock=VideoClock(offset=-ROBOT_START_S), floor=GridScene(seed=seed),
                            encoder=EncoderSettings(maxrate=int(round(60e6 / scale**2))),
                            duration=seconds, seed=seed)
    render_run(run, video, camera, options, extra={"scale": scale, "seed": seed})


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _stream_and_track(video: Path, camera: Path, session: Path, duration: float, height: float,
                      say, status):
    from vass.live import LiveOptions, live
    from vass.live.camera_sim import StreamedFile
    from vass.tracking.track_video import TrackOptions

    port = _free_udp_port()
    say(f"[live] streaming {video.name} to udp://127.0.0.1:{port}; tracking it live "
        f"({duration:.1f} s)")
    streamer = StreamedFile(video, port).start()
    try:
        return live(f"udp://127.0.0.1:{port}", camera, session,
                    options=LiveOptions(track=TrackOptions(marker_height=height),
                                        duration=duration, latency=0.0),
                    status=status)
    finally:
        streamer.stop()


def _accuracy(folder: Path, result, config) -> dict[str, Any]:
    from vass.alignment import align_files
    from vass.alignment.validation import against_truth
    from vass.demo.accuracy import camera_vs_truth, pixels_vs_truth

    live_info = result.summary["live"]
    host_offset = float(live_info["host_offset_s"])
    truth = pd.read_csv(folder / "run" / "truth.csv")
    truth_px = pd.read_csv(folder / "footage" / "truth_px.csv")
    video_time = result.table.assign(t=result.table["t"] - host_offset)
    # the session starts at the first key frame once it is ready: its frame 0 is the video's
    # frame at that presentation time (the stream carries the file's timestamps, from 0)
    video_frames = result.table.assign(
        frame=np.rint(result.table["frame_time"] * VIDEO_FPS).astype(np.int64))
    numbers: dict[str, Any] = {
        "frames": int(len(result.table)), "end": result.end,
        "frames_skipped": live_info["frames_skipped"],
        "frames_dropped": live_info["frames_dropped"],
        "latency_ms": live_info["latency_arrival_to_publication"],
        "camera_vs_truth": camera_vs_truth(video_time, truth, -ROBOT_START_S),
        "pixels_vs_truth": pixels_vs_truth(video_frames, truth_px)}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        aligned = align_files(result.folder / "track.csv", folder / "run" / "log.csv",
                              folder / "align", meta=folder / "run" / "meta.json",
                              figures=False, bag_format=None)
    # host time = robot time + (video offset) + host offset: the offset vass align should find
    expected = -ROBOT_START_S + host_offset
    checked = against_truth(aligned, truth, clock_offset_s=expected,
                            led_offset_m=config.led_offset)
    numbers["alignment"] = {"time_offset_error_ms": 1e3 * (aligned.time_offset_s - expected),
                            "ate_rmse_mm": 1e3 * aligned.report["ate_rmse_m"],
                            "reliable": aligned.report.get("reliable"),
                            "against_truth": checked}
    return numbers


def summary_lines(numbers: dict[str, Any]) -> list[str]:
    """The demo's closing lines: latency, frames, accuracy."""
    lat, cam, px = numbers["latency_ms"], numbers["camera_vs_truth"], numbers["pixels_vs_truth"]
    align = numbers["alignment"]
    return [
        f"live: {numbers['frames']} frames, {numbers['frames_skipped']} skipped, "
        f"{numbers['frames_dropped']} dropped; arrival to publication: median "
        f"{lat['median_ms']:.1f} ms, 99th percentile {lat['p99_ms']:.1f} ms",
        f"position vs truth: {cam['rms_mm']:.2f} mm RMS, {cam['max_mm']:.2f} mm max over "
        f"{cam['rows']} rows; pixels vs renderer: {px['rms_px']:.3f} px RMS",
        f"vass align on the session's track: time offset within "
        f"{abs(align['time_offset_error_ms']):.1f} ms of the clocks', ATE "
        f"{align['ate_rmse_mm']:.2f} mm RMS (reliable: {align['reliable']})",
    ]
