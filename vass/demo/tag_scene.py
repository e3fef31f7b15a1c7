"""``vass demo --scene tags``: the two-robot scene in a lit room, with AprilTags.

In ``DIR/``:

1. ``scene/`` — ``vass simulate --scene two-robots`` (each robot its own run and log);
2. ``footage/`` — the lit arena (:mod:`sim.render.tag_scene`): each robot a 10 cm tag 0.30 m
   up at the point its log refers to (``tags.json``: alpha id 3, beta id 4), six 15 cm floor
   tags; ``truth_tags.csv`` per corner, ``truth_pose.csv`` per robot;
3. ``calib/calib.json`` — the camera from the floor tags alone (the video's lit frames, the
   lens profile refined, the camera height a tape measure gives: the true one + 4 mm);
4. ``track.csv``, ``tags.csv``, ``track.json`` — every robot's pose from its tag;
5. ``align/`` — each log aligned with heading (the identity is free: the tag's id names the
   robot, and the logs' assignment confirms it); a scene shorter than the time-offset search
   needs (a few seconds) is not aligned, and ``scene.json`` says why
   (``alignment_not_run``);
6. ``scene_report.md`` and ``scene.json`` — against the truth, as ``--scene two-robots``.
"""

from __future__ import annotations

import json
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import pandas as pd

from vass.demo.scene import (
    QUICK_SCENE_DURATION,
    SceneOutcome,
    _accuracy,
    _align,
    _timed,
    _write_scene_report,
    taped_camera_height,
)
from vass_base.atomic import ensure_writable_dir
from vass_base.errors import InputError

#: Seconds of the scene by default: 2.7K tag footage renders at ~0.5 fps on one core.
DEFAULT_DURATION = 20.0


def run_tag_scene_demo(folder: str | Path, *, quick: bool = False, seed: int = 0,
                       progress: bool = False, say: Callable[[str], None] | None = None,
                       duration: float | None = None, scale: int = 1,
                       clock_offset: float | None = None) -> SceneOutcome:
    """Run the chain on the two-robot scene filmed with tags; write ``scene_report.md``.

    Parameters
    ----------
    folder
        Output folder (created).
    quick
        Only the first :data:`vass.demo.scene.QUICK_SCENE_DURATION` seconds.
    seed
        The simulation's and the renderer's seed.
    progress
        Progress bars on stderr.
    say
        Called with one line per finished stage.
    duration
        Seconds of the scene (overrides ``quick``; default :data:`DEFAULT_DURATION`).
    scale
        Film at 1/scale of 2.7K (tests: 2; a 10 cm tag is then 25 px across).
    clock_offset
        Video time at robot time 0 (s; default the renderer's, 2.3174 s); the video starts
        that long before the robots move and lasts ``duration`` after.
    """
    from sim.defaults import DEFAULT_CLOCK_OFFSET_S

    offset = DEFAULT_CLOCK_OFFSET_S if clock_offset is None else float(clock_offset)
    out = ensure_writable_dir(folder)
    say = say or (lambda line: None)
    outcome = SceneOutcome(out, "tags")
    seconds = duration if duration is not None else (QUICK_SCENE_DURATION if quick
                                                     else DEFAULT_DURATION)
    start = time.perf_counter()
    try:
        _simulate(outcome, seconds, seed, say)
        _render(outcome, seconds, offset, seed, scale, progress, say)
        calibration = _calibrate(outcome, say)
        track = _track(outcome, calibration, progress, say)
        try:
            _align(outcome, track, say)
        except InputError as exc:  # a scene too short for the time-offset search
            outcome.numbers["alignment_not_run"] = str(exc)
            say(f"[tags] align: not run ({exc})")
        _accuracy(outcome, track)
    finally:
        outcome.seconds["total"] = time.perf_counter() - start
        _write_scene_report(outcome)
    return outcome


def _simulate(outcome: SceneOutcome, duration: float, seed: int, say) -> None:
    from sim.scene import make_scene, simulate_scene, write_scene

    folder = outcome.folder / "scene"

    def work():
        result = simulate_scene(make_scene("two-robots", seed=seed), duration=duration + 1.0)
        write_scene(result, folder, options={"duration": duration + 1.0, "seed": seed})

    _timed(outcome, "simulate", say, str(folder), work)
    outcome.numbers["scene"] = json.loads((folder / "scene.json").read_text())


def _tags(robots: list[str]):
    from sim.render.tag_arena import arena_tags

    return arena_tags(tuple(robots))


def _render(outcome: SceneOutcome, duration: float, offset: float, seed: int, scale: int,
            progress: bool, say) -> None:
    from calib.camera import Camera
    from sim.render.placement import default_camera, scaled_intrinsics
    from sim.render.tag_scene import Arena, RobotPath, TagRenderOptions, render_tag_footage
    from sim.render.timing import VideoClock
    from sim.render.truth import read_truth

    record = outcome.numbers["scene"]
    scene_dir = outcome.folder / "scene"
    robots = [RobotPath(r["name"], read_truth(scene_dir / r.get("run", r["name"])),
                        float(r.get("d_m", 0.0))) for r in record["robots"]]
    camera = default_camera()
    camera = Camera(scaled_intrinsics(camera.intrinsics, scale), camera.pose)
    options = TagRenderOptions(arena=Arena(seed=seed),
                               clock=VideoClock(offset=offset),
                               duration=duration + offset)
    video = outcome.folder / "footage" / "video.mp4"

    def work():
        return render_tag_footage(robots, _tags([r.name for r in robots]), camera, video,
                                  options, progress=progress, extra={"seed": seed})

    rendered = _timed(outcome, "render", say, str(video), work)
    outcome.numbers["render"] = {"frames": rendered.frames,
                                 "render_fps": rendered.frames / max(rendered.seconds, 1e-9),
                                 "clock_offset_s": offset, "scale": scale}


def _calibrate(outcome: SceneOutcome, say):
    from calib.grid import FitConfig
    from vass.tags.calibrate import calibrate_tags

    footage = outcome.folder / "footage"
    measured = taped_camera_height(footage)
    target = outcome.folder / "calib" / "calib.json"

    def work():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            calibration, _ = calibrate_tags(footage / "video.mp4", footage / "tags.json",
                                            fit=FitConfig(camera_height=measured))
        ensure_writable_dir(target.parent)
        calibration.save(target)
        return calibration

    calibration = _timed(outcome, "calibrate", say, str(target), work)
    fit = calibration.fit or {}
    outcome.numbers["calibration"] = {"rms_px": fit.get("rms_px"), "rms_mm": fit.get("rms_mm"),
                                      "floor_tags": fit.get("tags", {}).get("used"),
                                      "measured_camera_height_m": measured}
    return calibration


def _track(outcome: SceneOutcome, calibration, progress: bool, say) -> pd.DataFrame:
    from vass.formats.track_csv import write_track_csv, write_track_sidecar
    from vass.tags import track_tags, write_tags_csv
    from vass.video import VideoSource

    video = outcome.folder / "footage" / "video.mp4"
    target = outcome.folder / "track.csv"

    def work():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = track_tags(video, calibration, outcome.folder / "footage" / "tags.json",
                                progress=progress)
        write_track_csv(result.table, target)
        write_tags_csv(result.tags, outcome.folder / "tags.csv")
        write_track_sidecar(result.info, target)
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
