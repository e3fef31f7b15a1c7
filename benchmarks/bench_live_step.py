"""Is ``vass live``'s per-frame tracking slower than ``vass track``'s, and why: the LED step's
wall and CPU time per frame in a live session and offline on the same recording.

A 2.7K H.264 video (rendered as ``bench_live.py`` renders it, or given) is streamed over UDP by
the synthetic camera from a separate process to :func:`vass.live.live` run in this process
(Zenoh and Foxglove up, as ``vass live`` runs), with its frame step wrapped to time each call:
wall (``perf_counter``) and the loop thread's CPU (``thread_time``).  Then the session's
``video.ts`` is decoded as live decodes it and the same step runs on each frame in a plain loop
(no other thread).  Printed: per frame, the step's wall and CPU, live and offline, and the live
loop's other work in its tracking stage (``latency.csv``'s ``processed - decoded`` minus the
step).  CPU equal and wall apart says the live loop does no more work per frame, and its time
goes to waiting (other threads and processes on the cores, the GIL); the difference in wall
time, against the machine's load, says how much.

Run::

    .venv/bin/python benchmarks/bench_live_step.py --quick          # renders 4 s at 2.7K
    .venv/bin/python benchmarks/bench_live_step.py VIDEO --calib camera.json
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_live import _free_port, render
from results import emit  # benchmarks/results.py: the RESULT lines

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _timed(step, times: list[tuple[float, float]]):
    """``step`` with each call's wall and CPU time (s) appended to ``times``."""

    def timed(frame):
        wall, cpu = time.perf_counter(), time.thread_time()
        result = step(frame)
        times.append((time.perf_counter() - wall, time.thread_time() - cpu))
        return result

    timed.association = step.association
    return timed


def live_times(video: Path, calib: Path, session: Path, seconds: float) -> tuple[np.ndarray,
                                                                                np.ndarray]:
    """The step's (wall, CPU) per frame in a live session (ms), and the rest of each tracked
    frame's tracking stage (ms)."""
    import vass.live.loop as loop
    from vass.live.camera_sim import udp_port_bound
    from vass.live.receiver import LiveReceiver
    from vass.tracking.track_video import TrackOptions

    times: list[tuple[float, float]] = []
    real = loop.led_step
    loop.led_step = lambda *a, **k: _timed(real(*a, **k), times)
    try:
        udp = _free_port(socket.SOCK_DGRAM)
        receiver = LiveReceiver(f"udp://127.0.0.1:{udp}").start()
        while not udp_port_bound(udp):
            time.sleep(0.01)
        camera = subprocess.Popen(
            [sys.executable, "-c", "import sys; from vass.live.camera_sim import StreamedFile; "
             f"StreamedFile({str(video)!r}, {udp}).start().join()"],
            env=dict(os.environ, PYTHONPATH=str(ROOT)))
        options = loop.LiveOptions(track=TrackOptions(marker_height=0.3), latency=0.0,
                                   zenoh=f"tcp/127.0.0.1:{_free_port(socket.SOCK_STREAM)}",
                                   foxglove=0, duration=seconds)
        result = loop.live(receiver, calib, session, options=options, status=None)
        camera.wait()
    finally:
        loop.led_step = real
    latency = result.latency.dropna(subset=["processed"])
    stage = ((latency["processed"] - latency["decoded"]) * 1e3).to_numpy()
    steps = np.array(times) * 1e3
    if len(steps) != len(stage):  # one step call per tracked frame, in order
        raise SystemExit(f"{len(steps)} step calls for {len(stage)} tracked frames")
    return steps, stage - steps[:, 0]


def offline_times(recording: Path, calib_path: Path) -> np.ndarray:
    """The step's (wall, CPU) per frame (ms) on the recording, decoded as live decodes it."""
    import av

    from calib.calibration import Calibration
    from vass.live.receiver import _info, configure_decoder
    from vass.tracking.frame_loop import new_counts
    from vass.tracking.frame_timing import resolve_timing
    from vass.tracking.metric import scale_px_per_m
    from vass.tracking.track_led import LedRows, led_step
    from vass.tracking.track_video import TrackOptions
    from vass.tracking.tracker import LedTracker
    from vass.video.source import LumaFrame, luma_plane

    calib = Calibration.load(calib_path)
    times: list[tuple[float, float]] = []
    with av.open(str(recording)) as container:
        stream = container.streams.video[0]
        configure_decoder(stream.codec_context, 1)
        info = _info(container, stream, str(recording))
        opts = TrackOptions(marker_height=0.3)
        tracker = LedTracker(opts.tracker, scale_px_per_m(calib, 0.3), (info.width, info.height))
        step = _timed(led_step(info, resolve_timing(calib, recording, None), opts, tracker,
                               LedRows(), new_counts()), times)
        base, index = float(stream.time_base), 0
        for packet in container.demux(stream):
            for frame in stream.codec_context.decode(packet):
                step(LumaFrame(index, frame.pts * base, luma_plane(frame), None))
                index += 1
    return np.array(times) * 1e3


def _line(name: str, values: np.ndarray) -> str:
    return (f"{name:34s} median {np.median(values):6.2f} ms, p90 {np.percentile(values, 90):6.2f}"
            f" ms ({len(values)} frames)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("video", nargs="?", help="a 2.7K video (default: render one)")
    parser.add_argument("--calib", help="its calibration (with VIDEO)")
    parser.add_argument("--seconds", type=float, default=8.0, help="seconds to render/stream")
    parser.add_argument("--quick", action="store_true", help="render and stream 4 s")
    args = parser.parse_args()
    if args.quick and not args.video:
        args.seconds = min(args.seconds, 4.0)
    folder = Path(tempfile.mkdtemp(prefix="bench_live_step_"))
    print(f"load average before: {os.getloadavg()[0]:.1f} (2 cores)", flush=True)
    video, calib = ((Path(args.video), Path(args.calib)) if args.video
                    else render(folder, args.seconds, None))
    live, rest = live_times(video, calib, folder / "session", args.seconds - 0.5)
    offline = offline_times(folder / "session" / "video.ts", calib)
    print(_line("live step, wall", live[:, 0]))
    print(_line("live step, CPU", live[:, 1]))
    print(_line("live tracking stage minus the step", rest))
    print(_line("offline step, wall", offline[:, 0]))
    print(_line("offline step, CPU", offline[:, 1]))
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    emit("live_step_wall_over_offline", float(np.median(live[:, 0]) / np.median(offline[:, 0])),
         "x", what="vass live's LED step, wall time per frame, median, over the same step's "
                   "offline on the recording")
    emit("live_step_cpu_over_offline", float(np.median(live[:, 1]) / np.median(offline[:, 1])),
         "x", what="the same, CPU time of the loop's thread")


if __name__ == "__main__":
    main()
