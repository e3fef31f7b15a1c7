"""The tag route against the LED route on the same scene: the two robots of
:mod:`sim.render.tag_arena` (a circle and a weaving line at 0.2 m/s) filmed twice through the
default GoPro at 2.7K, once lit with a 10 cm AprilTag 0.3 m up on each robot
(:mod:`sim.render.tag_scene`), once in the dark room with a two-light marker 0.3 m up, lights
0.25 m apart (:func:`sim.render.scene_footage.render_scene`), each tracked by its own route
with the true camera (``vass.tags.track_tags``, ``vass.track(..., marker=...)``), and each
against its renderer's truth: position RMS (mm), heading RMS (mrad), frames with a pose.

Also, since the dark-room render leaves the lit grid beside it (``grid.png``, same camera):
a calibration from a grid and the floor tags together (``vass calibrate --tags`` with a grid
in view): the floor tags (their square and margin) of the tag footage's ``floor.png`` pasted
onto ``grid.png``, calibrated from the tags alone and from both, errors against the true
camera on the floor and 0.3 m up.

The robot paths are the same; what differs is what each route sees: the tag footage's
exposure is 1/120 s in a lit room (motion blur), the dark-room footage keeps the camera's
exposure; both have the default sensor noise and H.264.

Run: ``python benchmarks/bench_tags_vs_leds.py [--duration 6] [--folder DIR] [--quick]``
(``--quick``: 2 s).  Prints the JSON and RESULT lines.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

#: The marker of both robots: two lights 0.25 m apart, 0.3 m up (as docs/markers.md's).
MARKER = {"robots": [
    {"name": "alpha", "lights": [{"colour": "red", "x": 0.125, "y": 0.0, "z": 0.30},
                                 {"colour": "blue", "x": -0.125, "y": 0.0, "z": 0.30}]},
    {"name": "beta", "lights": [{"colour": "green", "x": 0.125, "y": 0.0, "z": 0.30},
                                {"colour": "white", "x": -0.125, "y": 0.0, "z": 0.30}]}]}


def _led_scene(folder: Path, duration: float) -> Path:
    """A scene folder of the arena's two robots carrying :data:`MARKER`."""
    from sim.render.tag_arena import arena_robots

    scene = folder / "scene"
    scene.mkdir(parents=True, exist_ok=True)
    robots = []
    for robot in arena_robots(duration + 1.0):
        run = scene / robot.name
        run.mkdir(exist_ok=True)
        path = robot.path
        pd.DataFrame({"t": path.t, "x": path.pose[:, 0], "y": path.pose[:, 1],
                      "theta": path.pose[:, 2], "led_x": path.led[:, 0],
                      "led_y": path.led[:, 1], "led_z": path.led[:, 2]}).to_csv(
            run / "truth.csv", index=False)
        robots.append({"name": robot.name, "run": robot.name, "d_m": 0.0})
    (scene / "marker.json").write_text(json.dumps(MARKER), encoding="utf-8")
    (scene / "scene.json").write_text(json.dumps(
        {"kind": "vass-scene", "scene": "tag-arena", "marker": "marker.json",
         "robots": robots}), encoding="utf-8")
    return scene


def _render_leds(folder: Path, duration: float) -> Path:
    from sim.render.footage import RenderOptions
    from sim.render.placement import default_camera
    from sim.render.scene_footage import render_scene
    from sim.render.timing import VideoClock

    video = folder / "leds" / "video.mp4"
    if not video.is_file():
        t0 = time.perf_counter()
        render_scene(_led_scene(folder, duration), video, default_camera(),
                     RenderOptions(clock=VideoClock(offset=0.0), duration=duration))
        print(f"rendered the dark-room footage in {time.perf_counter() - t0:.0f} s", flush=True)
    return video


def _render_tags(folder: Path, duration: float) -> Path:
    from bench_tags import _render

    (folder / "tags").mkdir(parents=True, exist_ok=True)
    return _render(folder / "tags", duration)


def _errors(table: pd.DataFrame, truth: pd.DataFrame) -> dict:
    from bench_tags import _pose_errors

    return {robot: {k: v for k, v in row.items()
                    if k in ("detection_rate", "position_rms_mm", "heading_rms_mrad")}
            for robot, row in _pose_errors(table, truth).items()}


def _grid_and_tags(folder: Path) -> dict:
    """Calibrations of the floor tags pasted onto the lit grid (see the module)."""
    import warnings

    import cv2
    from bench_tags import _calibration_errors

    from calib.calibration import Calibration
    from vass.tags.calibrate import calibrate_tags
    from vass.tags.detect import TagDetector

    tags_dir = folder / "tags"
    grid = cv2.imread(str(folder / "leds" / "grid.png"), cv2.IMREAD_GRAYSCALE)
    floor = cv2.imread(str(tags_dir / "floor.png"), cv2.IMREAD_GRAYSCALE)
    both = grid.copy()
    for det in TagDetector().detect(floor):
        if det.id < 20:
            continue
        centre = det.corners.mean(axis=0)
        outline = centre + (det.corners - centre) * 1.35  # the square and its white margin
        mask = np.zeros_like(floor)
        cv2.fillConvexPoly(mask, np.rint(outline).astype(np.int32), 255)
        both[mask > 0] = floor[mask > 0]
    truth = Calibration.load(tags_dir / "camera.json")
    out = {}
    for name, spacing in (("tags alone", None), ("grid and tags", 0.20)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            calibration, _ = calibrate_tags(both, tags_dir / "tags.json", spacing=spacing)
        out[name] = {"floor_rms_mm": _calibration_errors(calibration, truth, 0.0),
                     "plane_0.3m_rms_mm": _calibration_errors(calibration, truth, 0.3),
                     "grid": calibration.fit.get("grid")}
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=6.0)
    parser.add_argument("--folder", type=Path, default=None)
    parser.add_argument("--quick", action="store_true", help="2 s of footage (make bench)")
    args = parser.parse_args()
    if args.quick:
        args.duration = 2.0
    folder = args.folder or Path(tempfile.mkdtemp(prefix="bench_tags_vs_leds_"))
    from vass.tags import track_tags
    from vass.tracking.track_video import track

    tags_video = _render_tags(folder, args.duration)
    leds_video = _render_leds(folder, args.duration)
    tags = track_tags(tags_video, tags_video.parent / "camera.json",
                      tags_video.parent / "tags.json").table
    leds = track(leds_video, leds_video.parent / "camera.json",
                 marker=folder / "scene" / "marker.json").table
    results = {
        "folder": str(folder), "duration_s": args.duration,
        "tags": _errors(tags, pd.read_csv(tags_video.parent / "truth_pose.csv")),
        "leds": _errors(leds, pd.read_csv(leds_video.parent / "truth_pose.csv")),
        "calibration, floor tags on the grid": _grid_and_tags(folder)}
    print(json.dumps(results, indent=1))
    from results import emit

    for route in ("tags", "leds"):
        rows = results[route].values()
        emit(f"tags_vs_leds_{route}_position_mm", max(r["position_rms_mm"] for r in rows), "mm",
             what=f"{route} route, same two robot paths: position RMS, worst robot")
        emit(f"tags_vs_leds_{route}_heading_mrad", max(r["heading_rms_mrad"] for r in rows),
             "mrad", what=f"{route} route, same two robot paths: heading RMS, worst robot")
        emit(f"tags_vs_leds_{route}_detection_pct",
             100 * float(np.min([r["detection_rate"] for r in rows])), "%",
             what=f"{route} route: frames with a pose, worst robot")
    for name, row in results["calibration, floor tags on the grid"].items():
        emit(f"tags_calibration_{name.replace(' ', '_')}_plane_mm", row["plane_0.3m_rms_mm"],
             "mm", baseline=1.0, what=f"calibration from {name} (tags pasted on the grid): "
                                      "0.3 m plane RMS against the 1 mm target")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
