"""Two robots with two-light markers on rendered 2.7K footage: accuracy, identity and speed.

Simulates ``vass simulate --scene two-robots`` (or takes a scene already rendered), renders it
through the default GoPro (2.7K, default noise, lights 0.25 m apart), tracks it with the marker
file and prints, against the renderer's truth (``truth_pose.csv``, ``truth_px.csv``):

- per robot: position RMS and max (mm), heading RMS and max (mrad), the median reported
  ``sigma_theta`` (is the tracker honest about its heading?), per light the centre's RMS (px);
- identity swaps (entries into a state where a track is nearer the other robot's truth) and the
  closest approach of the two robots' lights in the truth;
- speed: tracking against a bare decode of the same file, alternated ``--repeats`` times in the
  same run (ratios of medians; the machine's load moves both; the single-LED figures are
  ``benchmarks/bench_recordings.py``'s); and ``vass track --marker`` as a command (a fresh
  process: start-up, imports, writing the tables included) against the same bare decode, its
  start-up and finish the command's time less the in-process tracking's.

Run: ``python benchmarks/bench_markers.py [--duration 20] [--folder DIR] [--repeats 3] [--quick]``.
The true camera (``camera.json``) is used, so the figures are the tracker's, not the
calibration's (``vass demo --scene two-robots`` runs the chain with a fitted calibration).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from results import emit  # benchmarks/results.py: the RESULT lines

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _scene(folder: Path, duration: float) -> Path:
    from vass.cli.main import main

    footage = folder / "footage" / "video.mp4"
    if footage.is_file():
        return footage
    t0 = time.perf_counter()
    assert main(["simulate", "--scene", "two-robots", "--duration", str(duration), "-o",
                 str(folder / "scene"), "--quiet"]) == 0
    assert main(["render", str(folder / "scene"), "-o", str(footage), "--quiet"]) == 0
    print(f"simulated and rendered {duration:g} s in {time.perf_counter() - t0:.0f} s",
          flush=True)
    return footage


def _decode_seconds(video: Path) -> float:
    from vass.video import VideoSource

    t0 = time.perf_counter()
    with VideoSource(video) as source:
        for _ in source.frames():
            pass
    return time.perf_counter() - t0


def _command_seconds(video: Path, camera: Path, marker: Path) -> float:
    """Wall time of ``vass track VIDEO --marker`` in a fresh process."""
    import os
    import subprocess

    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "vass.cli.main", "track", str(video), "--calib",
                        str(camera), "--marker", str(marker), "-o", str(Path(tmp) / "track.csv"),
                        "--quiet"], check=True, env=env, stderr=subprocess.DEVNULL)
        return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--folder", type=Path, default=None)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="a 10 s scene, 2 repeats")
    args = parser.parse_args()
    if args.quick:
        args.duration, args.repeats = min(args.duration, 10.0), min(args.repeats, 2)

    import vass
    from vass.metrics.identity import identity_swaps, robot_pose_errors

    folder = args.folder or Path(tempfile.mkdtemp(prefix="bench_markers_"))
    video = _scene(folder, args.duration)
    camera = video.parent / "camera.json"
    marker = video.parent / "marker.json"
    vass.track(video, camera, marker=marker, max_frames=10)  # imports and caches warmed
    decode, tracking, command = [], [], []
    track = lights = None
    for _ in range(args.repeats):
        decode.append(_decode_seconds(video))
        t0 = time.perf_counter()
        result = vass.track(video, camera, marker=marker)
        track, lights = result.table, result.lights
        tracking.append(time.perf_counter() - t0)
        command.append(_command_seconds(video, camera, marker))
    frames = int(track["frame"].nunique())
    truth = pd.read_csv(video.parent / "truth_pose.csv")
    truth_px = pd.read_csv(video.parent / "truth_px.csv")
    print(f"{frames} frames, {track['robot'].nunique()} robots, folder {folder}")
    for robot, row in robot_pose_errors(track, truth).items():
        print(f"  {robot}: position RMS {1e3 * row['position_rms_m']:.3f} mm (max "
              f"{1e3 * row['position_max_m']:.3f}), heading RMS "
              f"{1e3 * row['heading_rms_rad']:.3f} mrad (max {1e3 * row['heading_max_rad']:.3f}),"
              f" median sigma_theta {1e3 * row['sigma_theta_median_rad']:.3f} mrad, "
              f"{row['heading_frames']}/{frames} frames with a measured heading")
    merged = lights[lights["flag"] == "ok"].merge(truth_px, on=["frame", "robot", "light"],
                                                  suffixes=("", "_true"))
    error = np.hypot(merged["u"] - merged["u_true"], merged["v"] - merged["v_true"])
    merged["error"] = error
    for (robot, light), rows in merged.groupby(["robot", "light"]):
        print(f"  {robot} light {light}: centre RMS "
              f"{float(np.sqrt(np.mean(rows['error'] ** 2))):.4f} px over {len(rows)} frames")
    swaps = identity_swaps(track, truth)
    xy = truth_px.pivot_table(index="frame", columns=["robot", "light"],
                              values=["led_x", "led_y"])
    robots = sorted(truth_px["robot"].unique())
    closest = np.inf
    if len(robots) == 2:
        for la in sorted(truth_px.loc[truth_px["robot"] == robots[0], "light"].unique()):
            for lb in sorted(truth_px.loc[truth_px["robot"] == robots[1], "light"].unique()):
                d = np.hypot(xy[("led_x", robots[0], la)] - xy[("led_x", robots[1], lb)],
                             xy[("led_y", robots[0], la)] - xy[("led_y", robots[1], lb)])
                closest = min(closest, float(d.min()))
    print(f"identity: {swaps['swap_events']} swaps ({swaps['swapped_frames']} of "
          f"{swaps['compared_frames']} robot-frames); closest lights of the two robots "
          f"{closest:.3f} m")
    ratio = statistics.median(decode) / statistics.median(tracking)
    print(f"speed: decode {frames / statistics.median(decode):.1f} fps, tracking "
          f"{frames / statistics.median(tracking):.1f} fps: tracking at {ratio:.2f}x a bare "
          f"decode (median of {args.repeats} alternating pairs; each: "
          + ", ".join(f"{d / t:.2f}" for d, t in zip(decode, tracking, strict=True)) + ")")
    whole = statistics.median(decode) / statistics.median(command)
    print(f"whole command: vass track --marker {statistics.median(command):.2f} s against a bare "
          f"decode's {statistics.median(decode):.2f} s: {whole:.2f}x (each: "
          + ", ".join(f"{d / c:.2f}" for d, c in zip(decode, command, strict=True))
          + f"); start-up and finish {statistics.median(command) - statistics.median(tracking):.2f}"
            " s beyond the in-process tracking")
    emit("markers_command_vs_decode", whole, "x", baseline=statistics.median(decode),
         ratio=whole,
         what=f"vass track --marker as a command (start-up and writing included), "
              f"{args.duration:g} s 2.7K scene of two robots, against a bare decode of the same "
              "file (baseline, s; target >= 0.8x on 10 s)")
    emit("markers_vs_decode", ratio, "x", baseline=statistics.median(decode), ratio=ratio,
         what=f"vass track of two robots (four lights), {args.duration:g} s 2.7K scene, speed "
              "against a bare decode of the same file (baseline, s; target >= 0.9x)")
    worst = max(1e3 * row["position_rms_m"] for row in robot_pose_errors(track, truth).values())
    emit("markers_position_mm", worst, "mm", baseline=0.1,
         what=f"two robots' positions against the truth, RMS, worst robot, against 0.1 mm; "
              f"{swaps['swap_events']} identity swaps")


if __name__ == "__main__":
    main()
