"""AprilTag robots and floor tags on rendered 2.7K footage: accuracy, identity, detection,
calibration and speed (issue 23's targets).

Renders (or takes, with ``--folder`` holding one) the ready-made arena of
:mod:`sim.render.tag_arena` through the default GoPro at full size: two robots with a 10 cm
tag 0.30 m up at 0.2 m/s (a circle and a weaving line), six 15 cm floor tags, 1/120 s
exposure, rolling shutter 15 ms, sensor noise, H.264.  Then prints, against the renderer's
truth:

- tracking with the true camera: per robot position RMS (mm) and heading RMS (mrad), their
  reported sigmas, detection rate (frames with a pose), wrong ids (a detection whose id the
  scene does not hold, or that sits more than 5 cm from where that id's tag truly is);
- with and without the rolling-shutter motion correction;
- corners against the truth (first 60 frames): OpenCV's AprilTag quad fit, the tag's four
  sides only, every edge of the tag (what is used);
- calibration from the six floor tags (a still: ``floor.png``, the first frame as rendered;
  and the video's lit frames averaged): pose only from the lens profile, and pose plus
  intrinsics; errors on the floor and on the plane 0.3 m up over the tags' rectangle, against
  the true camera, with no realignment (the tags define the frame);
- speed: tag tracking of the two robots against a bare decode of the same file, alternated
  ``--repeats`` times (ratio of the medians).

Run: ``python benchmarks/bench_tags.py [--duration 6] [--folder DIR] [--repeats 3]``.  The
machine is shared: a 6 s render takes some minutes at 2.7K.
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

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _render(folder: Path, duration: float) -> Path:
    from sim.render.placement import default_camera
    from sim.render.tag_arena import arena_robots, arena_tags
    from sim.render.tag_scene import TagRenderOptions, render_tag_footage

    video = folder / "video.mp4"
    if video.is_file():
        return video
    t0 = time.perf_counter()
    render_tag_footage(arena_robots(duration + 1.0), arena_tags(), default_camera(), video,
                       TagRenderOptions(duration=duration))
    print(f"rendered {duration:g} s at 2.7K in {time.perf_counter() - t0:.0f} s", flush=True)
    return video


def _pose_errors(table: pd.DataFrame, truth: pd.DataFrame) -> dict:
    out = {}
    for robot, rows in table.groupby("robot", sort=False):
        ok = rows[rows["flag"] == "ok"]
        true = truth[truth["robot"] == robot].set_index("frame").loc[ok["frame"]]
        t = ok["t"].to_numpy()
        ex = ok["x"].to_numpy() - np.interp(t, true["t"], true["x"])
        ey = ok["y"].to_numpy() - np.interp(t, true["t"], true["y"])
        et = ok["theta"].to_numpy() - np.interp(t, true["t"], true["theta"])
        et = (et + np.pi) % (2 * np.pi) - np.pi
        out[robot] = {
            "frames": int(len(rows)), "detected": int(len(ok)),
            "detection_rate": float(len(ok) / len(rows)),
            "position_rms_mm": float(1e3 * np.sqrt(np.mean(ex ** 2 + ey ** 2))),
            "position_bias_mm": [float(1e3 * ex.mean()), float(1e3 * ey.mean())],
            "heading_rms_mrad": float(1e3 * np.sqrt(np.mean(et ** 2))),
            "heading_bias_mrad": float(1e3 * et.mean()),
            "median_sigma_mm": float(1e3 * np.median(np.hypot(ok["sigma_x"], ok["sigma_y"]))),
            "median_sigma_theta_mrad": float(1e3 * ok["sigma_theta"].median())}
    return out


def _wrong_ids(tags: pd.DataFrame, truth_tags: pd.DataFrame) -> dict:
    """Detections whose id the scene does not hold, or whose centre is > 5 cm (~25 px) from
    where that id's tag truly is in that frame."""
    centres = truth_tags.groupby(["frame", "tag"])[["u", "v"]].mean()
    wrong = 0
    for row in tags.itertuples():
        key = (row.frame, row.tag)
        if key not in centres.index:
            wrong += 1
            continue
        u = np.mean([row.u0, row.u1, row.u2, row.u3])
        v = np.mean([row.v0, row.v1, row.v2, row.v3])
        true = centres.loc[key]
        if np.hypot(u - true["u"], v - true["v"]) > 25.0:
            wrong += 1
    return {"detections": int(len(tags)), "wrong": wrong,
            "flags": tags["flag"].value_counts().to_dict()}


def _calibration_errors(calibration, truth, height: float) -> float:
    x, y = np.meshgrid(np.linspace(-1.05, 0.85, 12), np.linspace(-1.05, 0.85, 12))
    xyz = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, height)])
    uv = truth.to_pixel(xyz)
    err = np.linalg.norm(calibration.to_floor(uv, height) - xyz[:, :2], axis=1)
    return float(1e3 * np.sqrt(np.mean(err ** 2)))


def _calibrations(folder: Path) -> dict:
    from calib.calibration import Calibration
    from calib.grid import FitConfig
    from vass.tags.calibrate import calibrate_tags

    truth = Calibration.load(folder / "camera.json")
    out = {}
    for source in ("floor.png", "video.mp4"):
        for name, fit in (("pose only", FitConfig(refine=())), ("pose + intrinsics", None),
                          ("pose + intrinsics, height measured +4 mm",
                           FitConfig(camera_height=round(truth.camera.pose.height + 0.004, 3)))):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                calibration, found = calibrate_tags(folder / source, folder / "tags.json",
                                                    fit=fit)
            stats = calibration.fit
            out[f"{source}: {name}"] = {
                "tags": len(found["used"]), "rms_px": stats["rms_px"],
                "floor_rms_mm": _calibration_errors(calibration, truth, 0.0),
                "plane_0.3m_rms_mm": _calibration_errors(calibration, truth, 0.3),
                "camera_height_error_mm": 1e3 * (calibration.camera.pose.height
                                                 - truth.camera.pose.height),
                "predicted_plane_rms_mm": stats["predicted_error_mm"]["plane_rms"]}
            if source == "video.mp4" and name == "pose + intrinsics":
                calibration.save(folder / "calib_from_tags.json")
    return out


def _turn(found: np.ndarray, truth: np.ndarray) -> float:
    """The rotation (rad) of corners ``found`` about their centre against ``truth``."""
    a, b = found - found.mean(axis=0), truth - truth.mean(axis=0)
    return float(np.arctan2(np.sum(b[:, 0] * a[:, 1] - b[:, 1] * a[:, 0]), np.sum(a * b)))


def _corners(folder: Path, frames: int) -> dict:
    """Corner errors against the truth (px; the tag's turn, mrad) of three refinements of
    the same candidates: OpenCV's AprilTag quad fit (in a crop around each), the tag's four
    sides, and every edge of the tag (what the tracker uses)."""
    import cv2

    from vass.tags.detect import TagDetector
    from vass.video import VideoSource

    truth = pd.read_csv(folder / "truth_tags.csv").set_index(["frame", "tag"]).sort_index()
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_APRILTAG
    quad_fit = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11), params)
    every, sides = TagDetector(), TagDetector(interior_edges=False)
    errors: dict[tuple[str, str], list] = {}

    def add(name, tag_id, uv, true):
        kind = "floor" if tag_id >= 20 else "robot"
        errors.setdefault((name, kind), []).append((uv - true, _turn(uv, true)))

    with VideoSource(folder / "video.mp4") as source:
        for frame in source.frames():
            if frame.index >= frames:
                break
            gray = np.ascontiguousarray(frame.luma)
            for quad, tag_id in every._candidates(gray, 0, 0, 1):
                true = truth.loc[(frame.index, tag_id)].sort_values("corner")[["u", "v"]]
                true = true.to_numpy()
                for name, detector in (("all edges", every), ("sides only", sides)):
                    found = detector._checked(gray, [(quad, tag_id)])
                    if found:
                        add(name, tag_id, found[0].corners, true)
                pad = 8 + 0.25 * float(np.ptp(quad[:, 0]))
                u0 = max(int(quad[:, 0].min() - pad) // 4 * 4, 0)
                v0 = max(int(quad[:, 1].min() - pad) // 4 * 4, 0)
                crop = np.ascontiguousarray(gray[v0:int(quad[:, 1].max() + pad) + 1,
                                                 u0:int(quad[:, 0].max() + pad) + 1])
                corners, ids, _ = quad_fit.detectMarkers(crop)
                if ids is not None and tag_id in ids.ravel():
                    k = list(ids.ravel()).index(tag_id)
                    add("AprilTag quad fit", tag_id, corners[k].reshape(4, 2) + [u0, v0], true)
    out = {}
    for (name, kind), rows in errors.items():
        e = np.concatenate([r[0] for r in rows])
        turn = 1e3 * np.array([r[1] for r in rows])
        out[f"{name}, {kind} tags"] = {
            "corners": len(e), "bias_px": e.mean(axis=0).round(3).tolist(),
            "scatter_px": e.std(axis=0).round(3).tolist(),
            "turn_rms_mrad": round(float(np.sqrt(np.mean(turn ** 2))), 3)}
    return out


def _with_true_exposure(folder: Path):
    """The calibration fitted from the video's floor tags, with the footage's exposure (1/120
    s) in place of the lens profile's (1/30 s): the image does not show the shutter, the user
    knows it; left at the profile's, every row's time would be 12.5 ms late, 2.5 mm at
    0.2 m/s."""
    from dataclasses import replace

    from calib.calibration import Calibration
    from calib.camera import Camera

    fitted = Calibration.load(folder / "calib_from_tags.json")
    true = Calibration.load(folder / "camera.json").camera.intrinsics
    intrinsics = replace(fitted.camera.intrinsics, exposure_time=true.exposure_time)
    return replace(fitted, camera=Camera(intrinsics, fitted.camera.pose))


def _speed(folder: Path, repeats: int) -> dict:
    """Tag tracking against a bare decode of the same file, alternated ``repeats`` times (the
    ratio of the medians: the shared machine's load moves both)."""
    import statistics

    from vass.tags import track_tags
    from vass.video import VideoSource

    decodes, tracks, frames = [], [], 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        with VideoSource(folder / "video.mp4") as source:
            frames = sum(1 for _ in source.frames())
        decodes.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        track_tags(folder / "video.mp4", folder / "camera.json", folder / "tags.json")
        tracks.append(time.perf_counter() - t0)
    decode, track = statistics.median(decodes), statistics.median(tracks)
    return {"frames": frames, "repeats": repeats, "decode_s": decodes, "track_s": tracks,
            "decode_fps": frames / decode, "track_fps": frames / track,
            "track_vs_decode": decode / track}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=6.0)
    parser.add_argument("--folder", type=Path, default=None)
    parser.add_argument("--repeats", type=int, default=3,
                        help="decode / track alternations of the speed figure")
    parser.add_argument("--quick", action="store_true",
                        help="2 s of footage (make bench): every figure, on fewer frames")
    args = parser.parse_args()
    if args.quick:
        args.duration = 2.0
    folder = args.folder or Path(tempfile.mkdtemp(prefix="bench_tags_"))
    folder.mkdir(parents=True, exist_ok=True)
    _render(folder, args.duration)
    from vass.tags import track_tags

    truth = pd.read_csv(folder / "truth_pose.csv")
    truth_tags = pd.read_csv(folder / "truth_tags.csv")
    results: dict = {"folder": str(folder), "duration_s": args.duration}
    for corrected in (True, False):
        result = track_tags(folder / "video.mp4", folder / "camera.json", folder / "tags.json",
                            motion_correction=corrected)
        key = "true camera" + ("" if corrected else ", no motion correction")
        results[key] = _pose_errors(result.table, truth)
        if corrected:
            results["ids"] = _wrong_ids(result.tags, truth_tags)
    results["corners"] = _corners(folder, min(60, int(30 * args.duration)))
    results["calibration"] = _calibrations(folder)

    chain = track_tags(folder / "video.mp4", _with_true_exposure(folder), folder / "tags.json")
    results["calibrated from the video's floor tags"] = _pose_errors(chain.table, truth)
    results["speed"] = _speed(folder, args.repeats)
    print(json.dumps(results, indent=1))
    (folder / "bench_tags.json").write_text(json.dumps(results, indent=1))
    _emit_headlines(results)
    return 0


def _emit_headlines(results: dict) -> None:
    """The RESULT lines of the issue's targets (benchmarks/results.py)."""
    from results import emit

    poses = results["true camera"]
    emit("tags_position_mm", max(r["position_rms_mm"] for r in poses.values()), "mm",
         baseline=0.3, what="tag robots' position RMS against the truth, worst robot (true "
                            "camera), against the 0.3 mm target")
    emit("tags_heading_mrad", max(r["heading_rms_mrad"] for r in poses.values()), "mrad",
         baseline=1.0, what="tag robots' heading RMS, worst robot, against 1 mrad")
    emit("tags_detection_pct", 100 * min(r["detection_rate"] for r in poses.values()), "%",
         baseline=99.0, what="frames with the robot's pose, worst robot, against 99 %")
    emit("tags_wrong_ids", results["ids"]["wrong"], "detections", baseline=0,
         what=f"wrong ids among {results['ids']['detections']} detections")
    speed = results["speed"]
    emit("tags_track_vs_decode", speed["track_vs_decode"], "x",
         baseline=speed["decode_fps"], ratio=speed["track_vs_decode"],
         what="tag tracking of two robots against a bare decode (baseline: decode fps)")


if __name__ == "__main__":
    raise SystemExit(main())
