"""A knocked camera during a run: found from two static lights and undone, on rendered footage.

Simulates a HOST run, renders it with two static reference lights 2 cm above the floor near
opposite corners and a bump (``--realism``'s knock by default: 0.04 deg about the camera's x,
-0.02 about y) at ``--bump`` s, tracks it with the true camera (``camera.json``: the figures
are the camera-motion check's, not the calibration's) and prints, against the renderer's
truth (``truth.csv``, ``camera_motion.csv``):

- the bump's time error (s) and its image motion against the static lights' true motion (px);
- the LED's position RMS (mm) before the bump, after it corrected, and after it uncorrected
  (the same rows taken back through the fitted rotation: what a track without the check has);
- the monitor's cost: its per-frame work on the decoded frames against the decode alone.

Run: ``python benchmarks/bench_camera_motion.py [--scale 1] [--duration 20] [--bump 8]
[--folder DIR] [--quick]`` (``--quick``: quarter size, 8 s, bump at 4 s).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from results import emit  # benchmarks/results.py: the RESULT lines

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

STATIC = ["--static-light=-2.3,-1.2", "--static-light=2.0,1.0"]
HEIGHT = 0.3


def _render(folder: Path, scale: int, duration: float, bump: float, rotation: str) -> Path:
    import sim
    from vass.cli.main import main

    video = folder / f"x{scale}" / "video.mp4"
    if video.is_file():
        return video
    t0 = time.perf_counter()
    if not (folder / "run" / "truth.csv").is_file():
        sim.write_run(sim.simulate("host", duration=duration + 2.0, seed=3), folder / "run")
    assert main(["render", str(folder / "run"), "-o", str(video), "--scale", str(scale),
                 "--duration", str(duration), "--clock-offset", "0.3", *STATIC, "--bump",
                 str(bump), "--bump-rotation", rotation, "--quiet"]) == 0
    print(f"simulated and rendered {duration:g} s at 1/{scale} size in "
          f"{time.perf_counter() - t0:.0f} s", flush=True)
    return video


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if len(values) else float("nan")


def _monitor_cost(video: Path, calib) -> tuple[float, float]:
    """Seconds to decode the video, and the monitor's own seconds on the same frames."""
    from vass.detection import DetectionConfig
    from vass.tracking.camera_motion import StaticLightMonitor
    from vass.video import VideoSource

    with VideoSource(video) as source:
        info = source.info
        monitor = StaticLightMonitor((info.width, info.height), info.fps, DetectionConfig(),
                                     info.luma_max, info.full_range)
        decode = watch = 0.0
        t0 = time.perf_counter()
        for frame in source.frames():
            t1 = time.perf_counter()
            decode += t1 - t0
            monitor.add(frame.index, frame.luma)
            t0 = time.perf_counter()
            watch += t0 - t1
    return decode, watch


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scale", type=int, default=1)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--bump", type=float, default=8.0)
    parser.add_argument("--bump-rotation", default="0.04,-0.02,0")
    parser.add_argument("--folder", type=Path)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    if args.quick:
        args.scale, args.duration, args.bump = 4, 8.0, 4.0
    import cv2

    import vass
    from calib.calibration import Calibration
    from vass.tracking.camera_motion import undo_rotation

    with tempfile.TemporaryDirectory() as tmp:
        folder = args.folder or Path(tmp)
        video = _render(folder, args.scale, args.duration, args.bump, args.bump_rotation)
        here = video.parent
        calib = Calibration.load(here / "camera.json")
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            table = vass.track(video, calib, marker_height=HEIGHT).table
        seconds = time.perf_counter() - t0
        decode, watch = _monitor_cost(video, calib)
        offset = json.loads((here / "render.json").read_text())["clock_offset_s"]
        truth = pd.read_csv(folder / "run" / "truth.csv")
        motion = pd.read_csv(here / "camera_motion.csv")
        lights = pd.read_csv(here / "truth_lights.csv")
    events = table.attrs["summary"]["camera_motion"]
    print(f"tracked {len(table)} frames at {table.attrs['summary']['width']}x"
          f"{table.attrs['summary']['height']} in {seconds:.1f} s; events: {events}")
    bumped = int(motion.index[(motion[["rx", "ry", "rz"]] != 0).any(axis=1)][0])
    true_time = float(motion["t"].iloc[bumped])
    static = lights[lights["kind"] == "static"]
    step = (static[static["frame"] == bumped][["u", "v"]].to_numpy()
            - static[static["frame"] == bumped - 1][["u", "v"]].to_numpy())
    true_px = _rms(np.linalg.norm(step, axis=1))
    ok = table[table["flag"] == "ok"]
    t = ok["t"].to_numpy() - offset
    tx, ty = np.interp(t, truth["t"], truth["led_x"]), np.interp(t, truth["t"], truth["led_y"])
    error = 1e3 * np.hypot(ok["x"].to_numpy() - tx, ok["y"].to_numpy() - ty)
    if not events:
        emit("camera_bump_found", 0, "-", what="no bump was found: the check failed")
        return 1
    event = events[0]
    after = ok["frame"].to_numpy() >= event["frame"]
    rotation = cv2.Rodrigues(np.array(event["rotation_mrad"], float) / 1e3)[0]
    raw = undo_rotation(calib.intrinsics, ok[["u", "v"]].to_numpy()[after], rotation.T)
    raw_xy = calib.to_floor(raw, HEIGHT)
    uncorrected = 1e3 * np.hypot(raw_xy[:, 0] - tx[after], raw_xy[:, 1] - ty[after])
    emit("camera_bump_time_error", abs(event["time_s"] - true_time), "s",
         what="bump time found - true (target < 1 s)")
    emit("camera_bump_px", event["image_motion_px"], "px", baseline=true_px,
         what="the static lights' measured motion against their true motion")
    emit("camera_rms_before_mm", _rms(error[~after]), "mm",
         what="LED position RMS before the bump (target < 0.3 mm)")
    emit("camera_rms_after_corrected_mm", _rms(error[after]), "mm",
         baseline=_rms(error[~after]),
         what="after the bump, corrected, against before it (target < 0.3 mm)")
    emit("camera_rms_after_uncorrected_mm", _rms(uncorrected), "mm",
         baseline=_rms(error[after]), what="the same rows uncorrected, against corrected")
    emit("camera_monitor_cost", watch, "s", baseline=decode,
         what="the static-light monitor's per-frame work against the decode alone")
    return 0


if __name__ == "__main__":
    sys.exit(main())
