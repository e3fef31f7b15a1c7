"""``vass demo --scene two-robots``: several robots, their markers, heading and identity.

In ``DIR/``:

1. ``scene/`` — ``vass simulate --scene NAME``: each robot its own run (controller, reference,
   start, seed) and ``marker.json``;
2. ``footage/`` — ``vass render`` of the scene: every robot's lights (coloured LEDs through
   the sensor model), ``truth_px.csv`` per light and ``truth_pose.csv`` per robot;
3. ``calib/calib.json`` — the camera calibrated from the footage's lit grid (``grid.png``),
   with the camera height a tape measure would give (the true one + 4 mm);
4. ``track.csv`` and ``lights.csv`` — every robot's pose from its marker
   (:func:`vass.track` with its marker file), ``strobe.png`` — each robot's heading every second;
5. ``align/`` — ``vass align track.csv NAME=LOG ...``: which robot is which from their own logs
   (the assignment and its margin) and each robot's alignment with heading;
6. ``scene_report.md`` and ``scene.json`` — against the truth the chain never saw: each robot's
   position and heading error, identity swaps, the odometry's end drift and heading error
   recovered by the alignment.
"""

from __future__ import annotations

import json
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from vass_base.atomic import atomic_path, ensure_writable_dir, write_json_atomic
from vass_base.errors import InputError

#: The scenes ``vass demo --scene`` knows (those of ``vass simulate --scene``).
SCENES = ("two-robots", "two-robots-twins")
#: ``--quick``: the first seconds of the scene.
QUICK_SCENE_DURATION = 10.0
#: What the user's tape measure is off by (m): the single-robot demo's 4 mm.
CAMERA_HEIGHT_ERROR_M = 0.004


@dataclass
class SceneOutcome:
    """What the scene demo produced and measured.

    Attributes
    ----------
    folder
        The demo's output folder.
    scene
        The scene's name (``two-robots``).
    seconds
        Wall time of each step (s), by step name.
    numbers
        What was measured (each robot's accuracy, identity, tracking speed), by name.
    """

    folder: Path
    scene: str
    seconds: dict[str, float] = field(default_factory=dict)
    numbers: dict[str, Any] = field(default_factory=dict)


def run_scene_demo(folder: str | Path, scene: str = "two-robots", *, quick: bool = False,
                   seed: int = 0, progress: bool = False,
                   say: Callable[[str], None] | None = None,
                   duration: float | None = None) -> SceneOutcome:
    """Run the chain on a several-robot scene and write ``scene_report.md``.

    Parameters
    ----------
    folder
        Output folder (created).
    scene
        One of :data:`SCENES`.
    quick
        Only the first :data:`QUICK_SCENE_DURATION` seconds.
    seed
        The simulation's and the renderer's noise seed.
    progress
        Progress bars on stderr.
    say
        Called with one line per finished stage.
    duration
        Seconds of the scene (overrides ``quick``; None: the scene's own, 75.4 s).
    """
    if scene not in SCENES:
        raise InputError(f"unknown scene {scene!r}; choose one of {', '.join(SCENES)}")
    out = ensure_writable_dir(folder)
    say = say or (lambda line: None)
    outcome = SceneOutcome(out, scene)
    start = time.perf_counter()
    try:
        _simulate(outcome, QUICK_SCENE_DURATION if quick and duration is None else duration,
                  seed, say)
        _render(outcome, seed, progress, say)
        calibration = _calibrate(outcome, say)
        track = _track(outcome, calibration, progress, say)
        _align(outcome, track, say)
        _accuracy(outcome, track)
        _strobe(outcome, calibration, track)
    finally:
        outcome.seconds["total"] = time.perf_counter() - start
        _write_scene_report(outcome)
    return outcome


def _timed(outcome: SceneOutcome, stage: str, say: Callable[[str], None], what: str,
           work: Callable[[], Any]) -> Any:
    t0 = time.perf_counter()
    value = work()
    outcome.seconds[stage] = time.perf_counter() - t0
    say(f"[{outcome.scene}] {stage}: {what} ({outcome.seconds[stage]:.0f} s)")
    return value


def _simulate(outcome: SceneOutcome, duration: float | None, seed: int, say) -> None:
    """The scene as ``vass simulate --scene NAME --seed SEED`` makes it (its defaults)."""
    from sim.scene import make_scene, simulate_scene, write_scene

    folder = outcome.folder / "scene"

    def work():
        scene = make_scene(outcome.scene, seed=seed)
        result = simulate_scene(scene, duration=duration)
        write_scene(result, folder, options={"duration": duration, "seed": seed})

    _timed(outcome, "simulate", say, str(folder), work)
    outcome.numbers["scene"] = json.loads((folder / "scene.json").read_text())


def _render(outcome: SceneOutcome, seed: int, progress: bool, say) -> None:
    """The scene's footage as ``vass render SCENE --seed SEED`` films it (the default camera,
    clock, lights, floor and encoder)."""
    from sim.render.footage import RenderOptions
    from sim.render.grid import GridScene
    from sim.render.placement import default_camera
    from sim.render.scene_footage import render_scene

    video = outcome.folder / "footage" / "video.mp4"
    options = RenderOptions(floor=GridScene(seed=seed), seed=seed)

    def work():
        return render_scene(outcome.folder / "scene", video, default_camera(), options,
                            progress=progress, extra={"seed": seed})

    rendered = _timed(outcome, "render", say, str(video), work)
    record = json.loads((video.parent / "render.json").read_text())
    outcome.numbers["render"] = {"frames": rendered.frames,
                                 "render_fps": record.get("render_fps"),
                                 "clock_offset_s": record.get("clock_offset_s")}


def taped_camera_height(footage: Path) -> float:
    """The camera's height as a lab's tape measure gives it (m): the true camera's
    (``footage/camera.json``) off by ``CAMERA_HEIGHT_ERROR_M``, to the millimetre."""
    from calib.calibration import Calibration

    true_camera = Calibration.load(footage / "camera.json")
    return round(float(true_camera.camera.pose.height) + CAMERA_HEIGHT_ERROR_M, 3)


def _calibrate(outcome: SceneOutcome, say):
    from calib.calibration import Calibration
    from calib.grid import FitConfig
    from vass.grid_calibration.calibrate_grid import calibrate_file

    footage = outcome.folder / "footage"
    measured = taped_camera_height(footage)
    target = outcome.folder / "calib" / "calib.json"

    def work():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return calibrate_file(footage / "grid.png", target,
                                  fit=FitConfig(camera_height=measured))

    done = _timed(outcome, "calibrate", say, str(target), work)
    fit = dict(done.result.calibration.fit or {})
    outcome.numbers["calibration"] = {"rms_px": fit.get("rms_px"), "rms_mm": fit.get("rms_mm"),
                                      "measured_camera_height_m": measured}
    return Calibration.load(target)


def _track(outcome: SceneOutcome, calibration, progress: bool, say) -> pd.DataFrame:
    from vass.tracking.track_video import TrackWarning, track
    from vass.video import VideoSource

    video = outcome.folder / "footage" / "video.mp4"
    target = outcome.folder / "track.csv"

    def work():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TrackWarning)
            result = track(video, calibration, marker=outcome.folder / "scene" / "marker.json",
                           progress=progress)
        result.write(target)
        return result.table

    table = _timed(outcome, "track", say, str(target), work)
    frames = int(table["frame"].nunique())
    t0 = time.perf_counter()
    with VideoSource(video) as source:
        for _ in source.frames():
            pass
    decode = time.perf_counter() - t0
    outcome.numbers["tracking_speed"] = {
        "frames": frames, "track_fps": frames / max(outcome.seconds["track"], 1e-9),
        "decode_fps": frames / max(decode, 1e-9),
        "track_vs_decode": decode / max(outcome.seconds["track"], 1e-9)}
    return table


def _accuracy(outcome: SceneOutcome, track: pd.DataFrame) -> None:
    """The track against the truth, each track robot taken as the robot whose log it fits
    (identical markers: the tracker's names are arbitrary, the logs tell)."""
    from vass.metrics.identity import identity_swaps, robot_pose_errors, truth_in_track_frame

    names = outcome.numbers.get("identity", {}).get("pairs") or {}
    truth = pd.read_csv(outcome.folder / "footage" / "truth_pose.csv")
    moved = truth_in_track_frame(track, truth, names)
    outcome.numbers["pose_vs_truth"] = robot_pose_errors(track, moved, names)
    outcome.numbers["identity_vs_truth"] = identity_swaps(track, moved, names)


def _align(outcome: SceneOutcome, track: pd.DataFrame, say) -> None:
    from vass.alignment.align_log import write_alignment_report
    from vass.alignment.identity import assign_logs
    from vass.alignment.validation import against_truth

    scene_dir = outcome.folder / "scene"
    robots = [r["name"] for r in outcome.numbers["scene"]["robots"]]
    runs = {r["name"]: scene_dir / r.get("run", r["name"]) for r in
            outcome.numbers["scene"]["robots"]}
    logs = {name: runs[name] / "log.csv" for name in robots}

    def work():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return assign_logs(outcome.folder / "track.csv", logs)

    assignment = _timed(outcome, "align", say, f"{outcome.folder / 'align'}", work)
    align_dir = outcome.folder / "align"
    ensure_writable_dir(align_dir)
    write_json_atomic(assignment.to_json(), align_dir / "assignment.json")
    clock_offset = outcome.numbers["render"]["clock_offset_s"]
    per_robot = {}
    for robot, log_name in assignment.pairs.items():
        result = assignment.results[log_name]
        write_alignment_report(result, align_dir / log_name)
        truth = pd.read_csv(runs[log_name] / "truth.csv")
        checked = against_truth(result, truth, clock_offset_s=clock_offset)
        report = result.report
        heading = report.get("odometry_heading_error") or {}
        heading_error_mrad = None
        if heading.get("end_rad") is not None:
            from vass.metrics import wrap_angle

            t_end = float(result.aligned["t_log"].iloc[-1])
            log = result.log.table
            true_end = float(wrap_angle(
                np.interp(t_end, log["t"], log["theta"])
                - np.interp(t_end, truth["t"], np.unwrap(truth["theta"]))))
            heading_error_mrad = 1e3 * abs(heading["end_rad"] - true_end)
        per_robot[log_name] = {
            "track_robot": robot, "reliable": report.get("reliable"),
            "reliability_notes": list(report.get("reliability_notes", [])),
            "time_offset_error_ms": checked.get("time_offset_error_ms"),
            "ate_rmse_m": report.get("ate_rmse_m"),
            "drift_end_mm": checked.get("drift_end_mm"),
            "odometry_heading_error_end_rad": heading.get("end_rad"),
            "odometry_heading_error_end_sigma_rad": heading.get("end_sigma_rad"),
            "heading_end_error_mrad": heading_error_mrad,
        }
    outcome.numbers["identity"] = {"pairs": assignment.pairs, "margin": assignment.margin}
    outcome.numbers["alignment"] = per_robot


def _strobe(outcome: SceneOutcome, calibration, track: pd.DataFrame) -> None:
    from vass.actionshot import draw_robot_strobe, read_background
    from vass.markers import read_marker_file

    markers = read_marker_file(outcome.folder / "scene" / "marker.json")
    height = float(np.mean([light.z for robot in markers.robots for light in robot.lights]))
    background = read_background(outcome.folder / "footage" / "grid.png",
                                 calibration.image_size)
    trail = np.full(tuple(reversed(calibration.image_size)), 16, np.uint8)
    every = 30  # frames: a second at 29.97 fps
    draw_robot_strobe(trail, calibration, height, outcome.folder / "strobe.png", track, every,
                      background, title=f"{outcome.scene}: every robot's pose each second "
                                        "(the camera's measurement)")


def _fmt(value: Any, scale: float = 1.0, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "n/a"
    return f"{value * scale:.{digits}f}"


def _write_scene_report(outcome: SceneOutcome) -> None:
    numbers = outcome.numbers
    lines = [f"# vass demo --scene {outcome.scene}", ""]
    pose = numbers.get("pose_vs_truth", {})
    if pose:
        lines += ["## The camera against the truth (per robot)", "",
                  "| robot | frames ok | position RMS (mm) | heading RMS (mrad) | "
                  "median sigma_theta (mrad) |", "| --- | --- | --- | --- | --- |"]
        for robot, row in pose.items():
            lines.append(f"| {robot} | {row['frames']} | {_fmt(row['position_rms_m'], 1e3)} | "
                         f"{_fmt(row['heading_rms_rad'], 1e3)} | "
                         f"{_fmt(row['sigma_theta_median_rad'], 1e3)} |")
        swaps = numbers.get("identity_vs_truth", {})
        lines += ["", f"Identity swaps against the truth: {swaps.get('swap_events')} "
                      f"({swaps.get('swapped_frames')} of {swaps.get('compared_frames')} "
                      "robot-frames).", ""]
    speed = numbers.get("tracking_speed")
    if speed:
        lines += [f"Tracking {speed['frames']} frames: {speed['track_fps']:.1f} fps, "
                  f"{speed['track_vs_decode']:.2f}x a bare decode ({speed['decode_fps']:.1f} "
                  "fps) measured in the same run.", ""]
    identity = numbers.get("identity")
    if identity:
        lines += ["## Which robot is which, from their logs", "",
                  f"Assignment {identity['pairs']}, margin {_fmt(identity['margin'], 1, 1)}.",
                  ""]
    alignment = numbers.get("alignment", {})
    if alignment:
        lines += ["## Alignment with heading (per log)", "",
                  "| log | reliable | offset error (ms) | odometry ATE (mm) | end drift error "
                  "(mm) | odometry heading error at the end (mrad) | its error (mrad) |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        for name, row in alignment.items():
            drift = row.get("drift_end_mm") or {}
            lines.append(f"| {name} | {row['reliable']} | "
                         f"{_fmt(row.get('time_offset_error_ms'), 1, 2)} | "
                         f"{_fmt(row.get('ate_rmse_m'), 1e3, 2)} | "
                         f"{_fmt(drift.get('error'), 1, 2)} | "
                         f"{_fmt(row.get('odometry_heading_error_end_rad'), 1e3, 1)} ± "
                         f"{_fmt(row.get('odometry_heading_error_end_sigma_rad'), 1e3, 2)} | "
                         f"{_fmt(row.get('heading_end_error_mrad'), 1, 2)} |")
        lines.append("")
    lines += ["Stage times (s): " + ", ".join(f"{k} {v:.0f}" for k, v in
                                              outcome.seconds.items()), ""]
    with atomic_path(outcome.folder / "scene_report.md") as tmp:
        tmp.write_text("\n".join(lines), encoding="utf-8")
    write_json_atomic({"scene": outcome.scene, "seconds": outcome.seconds, **numbers},
                      outcome.folder / "scene.json")
