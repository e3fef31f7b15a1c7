"""Benchmark of ``vass demo``: the whole chain's wall time against its floor, the encode and
decode of its footage alone.

Timed as a user runs it: ``vass demo -o DIR`` (``--quick``: ``vass demo --quick``, the first 8 s of
each run), start-up, simulation, rendering, calibration, tracking, alignment, figures and report
included.  Then, in the same run, the floor it cannot go below on this machine: for each
controller's video, as many 2.7K frames encoded alone with the demo's encoder settings (16
composed frames in turn, made beforehand, as ``benchmarks/bench_render.py`` does), and the video
decoded alone with FFmpeg's threads (no tracking).  Printed: the demo's time, the per-stage times
it reports (``demo.json``), the floor and the ratio floor / demo (1 = nothing but encode and
decode).  The load average is printed before and after: the machine is shared.

Run: ``.venv/bin/python benchmarks/bench_demo.py [--quick] [--folder DIR]``
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from results import emit  # noqa: E402

_SCRIPT = Path(sys.executable).with_name("vass")
VASS = [str(_SCRIPT)] if _SCRIPT.exists() else [sys.executable, "-m", "vass.cli.main"]


def encode_alone(frames: int) -> float:
    """Seconds to encode ``frames`` 2.7K frames with the demo's encoder settings, the frames
    made beforehand (16 in turn)."""
    import numpy as np

    from sim.render.dark_room import render_background
    from sim.render.encoder import open_h264, yuv420p_frame
    from sim.render.footage import RenderOptions, effective_camera
    from sim.render.frames import FrameComposer
    from sim.render.placement import default_camera
    from sim.render.truth import LedPath

    options = RenderOptions()
    camera = effective_camera(default_camera(), options.clock)
    t = np.arange(0.0, 30.0, 0.001)
    led = np.stack([np.cos(0.25 * t), np.sin(0.25 * t), np.full_like(t, 0.3)], axis=1)
    path = LedPath(t=t, led=led, pose=np.stack([led[:, 0], led[:, 1], 0.25 * t], axis=1))
    background = render_background(camera, options.room, options.floor)
    composer = FrameComposer(camera, background, options.room, options.led, path,
                             options.clock, options.events, options.seed)
    ready = [yuv420p_frame(composer.compose(n)) for n in range(16)]
    w, h = camera.intrinsics.size
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        with open_h264(Path(tmp) / "enc.mp4", w, h, options.clock.fps, options.encoder) as out:
            for n in range(frames):
                out.write_frame(ready[n % len(ready)])
        return time.perf_counter() - start


def decode_alone(video: Path) -> tuple[float, int]:
    """Seconds to decode ``video`` with FFmpeg's threads, and its frames."""
    import av

    start = time.perf_counter()
    with av.open(str(video)) as container:
        stream = container.streams.video[0]
        stream.thread_type = "AUTO"
        frames = sum(1 for _ in container.decode(stream))
    return time.perf_counter() - start, frames


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="vass demo --quick")
    parser.add_argument("--folder", type=Path, default=None,
                        help="where the demo writes (default: a temporary folder, removed)")
    args = parser.parse_args()
    folder = args.folder or Path(tempfile.mkdtemp(prefix="vass-bench-demo-"))
    shutil.rmtree(folder, ignore_errors=True)
    print(f"load average before: {os.getloadavg()[0]:.2f} ({os.cpu_count()} cores)")
    start = time.perf_counter()
    subprocess.run([*VASS, "demo", "-o", str(folder), *(["--quick"] if args.quick else [])],
                   check=True)
    demo_s = time.perf_counter() - start
    load_demo = os.getloadavg()[0]
    data = json.loads((folder / "demo.json").read_text())
    encode_s = decode_s = 0.0
    for entry in data["controllers"]:
        video = folder / entry["controller"] / "footage" / "video.mp4"
        seconds, frames = decode_alone(video)
        decode_s += seconds
        encode_s += encode_alone(frames)
        stages = ", ".join(f"{k} {v:.1f} s" for k, v in entry["seconds"].items())
        print(f"{entry['controller']}: {frames} frames; {stages}")
    floor = encode_s + decode_s
    print(f"vass demo{' --quick' if args.quick else ''}: {demo_s:.1f} s (load average at its "
          f"end {load_demo:.2f})")
    print(f"floor: encode alone {encode_s:.1f} s + decode alone {decode_s:.1f} s = {floor:.1f} s;"
          f" floor / demo {floor / demo_s:.2f}")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    name = "demo_quick_s" if args.quick else "demo_s"
    emit(name, demo_s, "s", baseline=floor, ratio=floor / demo_s,
         what=f"vass demo{' --quick' if args.quick else ''} wall time, against its footage's "
              "encode + decode alone (baseline, s; ratio floor / demo; targets: <= 60 s quick, "
              "<= 400 s full)")
    if args.folder is None:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
