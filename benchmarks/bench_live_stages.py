"""Where ``vass live``'s per-frame time goes at 2.7K: the CPU of each stage of its hot path.

The stages of :class:`vass.live.loop._Session` for every frame of a 2.7K H.264 video, decoded as
the live loop decodes (slice threads), in the live loop's order: decode the packet, track the
frame (:func:`~vass.tracking.track_led.led_step`), publish its pose (CDR over Zenoh,
Foxglove, no subscriber), then bag it (``live.mcap``) and record the packet (``video.ts``).
Printed per stage: the calling thread's CPU time per frame (``time.thread_time``: less
sensitive than wall time to the other jobs of a shared machine, though their cache traffic
still slows it), key frames apart from the others for decoding and recording; the decoder's
CPU on all its threads; and the collector's pauses.  Arrival-to-publication wall times of a real
session, by stage, come from ``bench_live.py``.

Run::

    .venv/bin/python benchmarks/bench_live_stages.py            # renders 8 s at 2.7K
    .venv/bin/python benchmarks/bench_live_stages.py --quick    # 3 s
    .venv/bin/python benchmarks/bench_live_stages.py VIDEO --calib camera.json
"""

from __future__ import annotations

import argparse
import gc
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from results import emit  # benchmarks/results.py: the RESULT lines

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _collector_pauses() -> list[float]:
    """Install a callback timing each collection (ms, appended to the returned list)."""
    pauses: list[float] = []
    started = [0.0]

    def timed(phase: str, _info: dict) -> None:
        if phase == "start":
            started[0] = time.perf_counter()
        else:
            pauses.append((time.perf_counter() - started[0]) * 1e3)

    gc.callbacks.append(timed)
    return pauses


def measure(video: Path, calib_path: Path, folder: Path) -> dict[str, np.ndarray]:
    """CPU per frame of each stage (ms)."""
    import av

    from calib.calibration import Calibration
    from vass.live.foxglove_out import FoxglovePublisher
    from vass.live.mcap_out import McapRecorder
    from vass.live.messages import pose_cdr, typestore
    from vass.live.receiver import _info
    from vass.live.recorder import Recorder
    from vass.live.zenoh_out import ZenohPublisher
    from vass.tracking.frame_timing import resolve_timing
    from vass.tracking.metric import scale_px_per_m, to_metres
    from vass.tracking.track_led import LedRows, led_step
    from vass.tracking.track_video import TrackOptions
    from vass.tracking.tracker import LedTracker
    from vass.video.source import LumaFrame, luma_plane

    container = av.open(str(video))
    stream = container.streams.video[0]
    codec = stream.codec_context
    codec.thread_type = "SLICE"  # as vass live decodes
    info = _info(container, stream, str(video))
    calib = Calibration.load(calib_path)
    opts = TrackOptions(marker_height=0.3)
    timing = resolve_timing(calib, folder / "video.ts", None)
    tracker = LedTracker(opts.tracker, scale_px_per_m(calib, 0.3), (info.width, info.height))
    step = led_step(info, timing, opts, tracker, LedRows(),
                    {"lit_frames": 0, "full_frame_searches": 0})
    typestore()
    recorder, bag = Recorder(folder, stream), McapRecorder(folder, ["led"])
    zenoh = ZenohPublisher("tcp/127.0.0.1:0", ["led"])
    foxglove = FoxglovePublisher(0, ["led"])
    stages: dict[str, list[float]] = {k: [] for k in (
        "decode_key", "decode_other", "decode_all_threads", "track", "publish", "bag",
        "record_key", "record_other")}
    pauses = _collector_pauses()
    gc.freeze()  # as vass live does
    clock = time.thread_time
    index = 0
    try:
        for packet in container.demux(stream):
            if not packet.size:
                continue
            kind = "key" if packet.is_keyframe else "other"
            started, everything = clock(), time.process_time()
            frames = codec.decode(packet)
            stages[f"decode_{kind}"].append(clock() - started)
            stages["decode_all_threads"].append(time.process_time() - everything)
            for frame in frames:
                started = clock()
                result = step(LumaFrame(index, float(frame.pts * stream.time_base),
                                        luma_plane(frame), None))
                stages["track"].append(clock() - started)
                index += 1
                if result.spot is None:
                    continue
                started = clock()
                x, y = to_metres(calib, np.array([[result.spot.u, result.spot.v]]), 0.3)[0]
                cdr = pose_cdr(time.time(), x, y, 0.3, None)
                zenoh.pose("led", cdr)
                foxglove.pose("led", time.time(), x, y, 0.3, None)
                stages["publish"].append(clock() - started)
                started = clock()
                bag.pose("led", time.time_ns(), cdr)
                stages["bag"].append(clock() - started)
            started = clock()
            recorder.write(packet)
            stages[f"record_{kind}"].append(clock() - started)
    finally:
        gc.callbacks.clear()
        gc.unfreeze()
        recorder.close()
        bag.close()
        zenoh.close()
        foxglove.close()
        container.close()
    out = {k: np.array(v) * 1e3 for k, v in stages.items()}
    out["collector_pauses"] = np.array(pauses)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("video", nargs="?", help="a 2.7K video (default: render one)")
    parser.add_argument("--calib", help="its calibration (with VIDEO)")
    parser.add_argument("--seconds", type=float, default=8.0, help="seconds to render")
    parser.add_argument("--quick", action="store_true", help="render 3 s")
    args = parser.parse_args()
    from bench_live import render

    folder = Path(tempfile.mkdtemp(prefix="bench_live_stages_"))
    print(f"load average before: {' '.join(f'{x:.1f}' for x in os.getloadavg())} (2 cores)",
          flush=True)
    if args.video:
        video, calib = Path(args.video), Path(args.calib)
    else:
        video, calib = render(folder, 3.0 if args.quick else args.seconds, None)
    session = folder / "session"
    session.mkdir()
    stages = measure(video, calib, session)
    print("CPU per frame of the calling thread (ms); decode_all_threads: the decoder's threads")
    for name, ms in stages.items():
        if len(ms):
            print(f"  {name:19s} median {np.median(ms):7.2f}  p99 {np.percentile(ms, 99):7.2f}"
                  f"  max {ms.max():7.2f}  ({len(ms)})")
    other = stages["decode_other"]
    emit("live_decode_cpu_ms", float(np.median(other)), "ms",
         what="vass live's hot path at 2.7K: decoding a frame that is not a key frame, CPU of "
              "the loop's thread (median; slice threads take the rest)")
    emit("live_track_cpu_ms", float(np.median(stages["track"])), "ms",
         what="the same: tracking a frame (led_step), CPU (median)")
    print(f"load average after: {' '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
