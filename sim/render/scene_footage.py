"""A scene's footage: every robot's marker lights in one video, and the truth per light and robot.

:func:`render_scene` reads a scene folder (``scene.json``, ``marker.json`` and one run folder per
robot, :mod:`sim.scene`) and writes, beside the video (each file atomically, the video first):

- ``video.mp4`` -- every light of every robot, each with its colour or size
  (:func:`sim.render.led.marker_light_model`), at its own height, through the same sensor
  model as a single run's LED (:mod:`sim.render.frames`);
- ``truth_px.csv`` -- one row per frame per light: ``frame, t, robot, light, u, v, visible,
  robot_t, led_x, led_y, led_z`` (``light`` the index in the robot's marker list; ``t`` the video
  time of that light's capture at its own row's mid-exposure; ``robot_t`` the robot time then);
- ``truth_pose.csv`` -- one row per frame per robot: ``frame, robot, t, x, y, theta``, the
  robot's true pose (the point its log refers to) at ``t``, the mean of its lights' capture
  times in that frame;
- ``marker.json`` (the true marker), ``camera.json``, ``grid.png`` (every robot's body standing
  at its start, centred on its no-slip point, :mod:`sim.model.body`) and ``render.json``.

A light's position is its robot's true pose (``truth.csv``'s ``x, y, theta``, interpolated) and
the light's body-frame offset; its height is the marker's ``z``.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pandas as pd

from calib.calibration import Calibration
from calib.camera import Camera
from sim.model.body import body_centre
from sim.render.dark_room import render_background
from sim.render.encoder import open_h264
from sim.render.footage import (
    RenderOptions,
    RenderResult,
    compose_and_encode,
    composer_hooks,
    effective_camera,
    frame_count,
    moving_cameras,
    realism_keep,
    realism_sidecars,
    remove_stale,
    render_record,
)
from sim.render.frames import FrameComposer, LightSource
from sim.render.grid import FloorMap, floor_map, render_grid_image
from sim.render.led import marker_light_model
from sim.render.realism import extra_lights, moving_frame_truth
from sim.render.robot_body import RobotBox
from sim.render.truth import LedPath, read_truth
from vass_base.atomic import atomic_path, ensure_writable_dir, write_json_atomic
from vass_base.errors import InputError
from vass_base.marker_file import Light, MarkerSet, read_marker_file
from vass_base.render_files import sidecar_paths

TRUTH_PX_COLUMNS = ("frame", "t", "robot", "light", "u", "v", "visible", "robot_t", "led_x",
                    "led_y", "led_z")
TRUTH_POSE_COLUMNS = ("frame", "robot", "t", "x", "y", "theta")


def is_scene_folder(folder: str | Path) -> bool:
    """Whether ``folder`` holds a ``scene.json`` (a scene folder rather than a run folder)."""
    return (Path(folder) / "scene.json").is_file()


def read_scene(folder: str | Path) -> tuple[dict[str, Any], MarkerSet, dict[str, LedPath],
                                            dict[str, float]]:
    """A scene folder's record, its marker, each robot's truth and its body offset ``d``.

    Raises
    ------
    InputError
        ``scene.json`` unreadable or not a scene, a robot without a run folder or marker
        entry, or a marker robot the scene does not list.
    """
    folder = Path(folder)
    try:
        record = json.loads((folder / "scene.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read {str(folder / 'scene.json')!r} ({exc}); make the scene "
                         "again with vass simulate --scene") from None
    if not isinstance(record, dict) or record.get("kind") != "vass-scene" \
            or not isinstance(record.get("robots"), list) or not record["robots"]:
        raise InputError(f"{str(folder / 'scene.json')!r} is not a scene of vass simulate "
                         "--scene (kind 'vass-scene' with a robots list)")
    markers = read_marker_file(folder / str(record.get("marker", "marker.json")))
    by_name = {robot.name: robot for robot in markers.robots}
    paths, offsets = {}, {}
    for robot in record["robots"]:
        name = robot.get("name") if isinstance(robot, dict) else None
        if name not in by_name:
            raise InputError(f"scene robot {name!r} has no entry in the marker file; give "
                             "every robot its lights")
        paths[name] = read_truth(folder / str(robot.get("run", name)))
        offsets[name] = float(robot.get("d_m", 0.0))
    missing = [name for name in by_name if name not in paths]
    if missing:
        raise InputError(f"the marker file names robot(s) {', '.join(missing)} that the scene "
                         "does not simulate")
    return record, markers, paths, offsets


def light_path(pose_path: LedPath, light: Light) -> LedPath:
    """The path of one light of a robot: its pose's path moved by the body-frame offset."""
    x, y, th = pose_path.pose[:, 0], pose_path.pose[:, 1], pose_path.pose[:, 2]
    c, s = np.cos(th), np.sin(th)
    led = np.stack([x + c * light.x - s * light.y, y + s * light.x + c * light.y,
                    np.full(len(x), light.z)], axis=1)
    return LedPath(t=pose_path.t, led=led, pose=pose_path.pose)


def scene_lights(markers: MarkerSet, paths: dict[str, LedPath], options: RenderOptions,
                 camera: Camera) -> list[tuple[str, int, LightSource]]:
    """Every light of the scene as ``(robot, index, LightSource)``, in the marker's order."""
    out = []
    for robot in markers.robots:
        for index, light in enumerate(robot.lights):
            model = marker_light_model(light.colour, light.size, options.led,
                                       focal_px=camera.intrinsics.fx, peak=options.led_peak)
            out.append((robot.name, index, LightSource(light_path(paths[robot.name], light),
                                                       model, options.events)))
    return out


def scene_truth(camera: Camera, lights: list[tuple[str, int, LightSource]],
                options: RenderOptions, frames: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``truth_px.csv`` (per frame per light) and ``truth_pose.csv`` (per frame per robot)."""
    exposures = None if options.exposure is None else options.frame_exposures(camera, frames)
    index = np.arange(frames)
    cameras = moving_cameras(camera, options, frames)[0]
    tables = []
    for robot, k, source in lights:
        table = moving_frame_truth(cameras, source.path, options.clock, index,
                                   exposures=exposures)
        robot_t = options.clock.to_robot(table["t"].to_numpy())
        led = source.path.led_at(robot_t)
        hidden = source.events.hidden(robot_t)
        tables.append(pd.DataFrame({
            "frame": table["frame"], "t": table["t"], "robot": robot, "light": k,
            "u": table["u"], "v": table["v"],
            "visible": (table["visible_in_image"].to_numpy() & ~hidden).astype(int),
            "robot_t": robot_t, "led_x": led[:, 0], "led_y": led[:, 1], "led_z": led[:, 2]}))
    order = {name: i for i, name in enumerate(dict.fromkeys(r for r, _, _ in lights))}
    truth_px = pd.concat(tables, ignore_index=True)
    truth_px["_r"] = truth_px["robot"].map(order)
    truth_px = truth_px.sort_values(["frame", "_r", "light"], kind="stable").drop(
        columns="_r").reset_index(drop=True)
    poses = []
    for robot in order:
        rows = truth_px[truth_px["robot"] == robot]
        t = rows.groupby("frame", sort=True)["t"].mean().to_numpy()
        source = next(s for r, _, s in lights if r == robot)
        robot_t = options.clock.to_robot(t)
        pose = source.path.pose
        theta = np.unwrap(pose[:, 2])
        poses.append(pd.DataFrame({
            "frame": index, "robot": robot, "t": t,
            "x": np.interp(robot_t, source.path.t, pose[:, 0]),
            "y": np.interp(robot_t, source.path.t, pose[:, 1]),
            "theta": np.interp(robot_t, source.path.t, theta)}))
    truth_pose = pd.concat(poses, ignore_index=True)
    truth_pose["_r"] = truth_pose["robot"].map(order)
    truth_pose = truth_pose.sort_values(["frame", "_r"], kind="stable").drop(
        columns="_r").reset_index(drop=True)
    return truth_px[list(TRUTH_PX_COLUMNS)], truth_pose[list(TRUTH_POSE_COLUMNS)]


def start_bodies(paths: dict[str, LedPath], offsets: dict[str, float]) -> list[RobotBox]:
    """Each robot's body at its start pose, centred on its no-slip point."""
    boxes = []
    for name, path in paths.items():
        x, y, theta = path.pose_at(path.start)
        cx, cy = body_centre(x, y, theta, offsets[name])
        boxes.append(RobotBox(x=float(cx), y=float(cy), theta=theta))
    return boxes


def render_scene(scene: str | Path, video: str | Path, camera: Camera,
                 options: RenderOptions | None = None, progress: bool = False,
                 extra: dict[str, Any] | None = None,
                 floor: FloorMap | None = None) -> RenderResult:
    """A scene's footage and its truth (the files listed in the module).

    Parameters
    ----------
    scene
        A scene folder of ``vass simulate --scene``.
    video
        Output ``.mp4``.
    camera
        The true camera.
    options
        See :class:`sim.render.footage.RenderOptions` (None: its defaults); ``options.led``
        is the white, small light every marker light is derived from, ``options.events``
        apply to every light.
    progress
        Progress bars on stderr.
    extra
        Further fields for ``render.json``.
    floor
        A precomputed :func:`sim.render.grid.floor_map` of this camera and ``options.floor``.
    """
    options = options if options is not None else RenderOptions()
    video = Path(video)
    if video.suffix.lower() != ".mp4":
        raise InputError(f"output {str(video)!r} must end in .mp4")
    scene = Path(scene)
    record, markers, paths, offsets = read_scene(scene)
    ensure_writable_dir(video.parent if str(video.parent) else Path("."))
    camera = effective_camera(camera, options.clock)
    shortest = min(paths.values(), key=lambda p: p.end)
    frames = frame_count(shortest, camera, options)
    lights = scene_lights(markers, paths, options, camera)
    truth_px, truth_pose = scene_truth(camera, lights, options, frames)
    if floor is None:
        floor = floor_map(camera, options.floor, progress=progress)
    width, height = camera.intrinsics.size
    background = render_background(camera, options.room, options.floor, progress=progress,
                                   floor_pixels=floor)
    schedule = None if options.exposure is None else options.exposure.clipped(
        options.clock.period)
    extras = extra_lights(options.realism, lights, options.led, camera.intrinsics.fx)
    sources = tuple(source for _, _, source in lights) + tuple(e.source for e in extras)
    first = sources[0]
    composer = FrameComposer(camera, background, options.room, first.model, first.path,
                             options.clock, first.events, options.seed, exposure=schedule,
                             lights=sources, **composer_hooks(camera, options, frames))
    import time

    started = time.perf_counter()
    with open_h264(video, width, height, options.clock.fps, options.encoder) as writer:
        compose_and_encode(composer, writer, frames, progress=progress)
    seconds = time.perf_counter() - started
    bitrate = 8.0 * video.stat().st_size / (frames * options.clock.period)
    result = RenderResult(video=video, truth_px=None, camera_json=None, grid_png=None,
                          render_json=None, frames=frames, bitrate=bitrate, seconds=seconds)

    marker_src = scene / str(record.get("marker", "marker.json"))
    names = sidecar_paths(video, inputs=(marker_src,))
    bodies = start_bodies(paths, offsets)
    realism = realism_sidecars(camera, options, frames, extras, names,
                               replace(options.floor, robot=bodies[0]))
    remove_stale(names, keep=("truth_pose.csv",) + (
        ("exposure.csv",) if options.exposure is not None else ()) + realism_keep(realism))
    truth_px_path = names["truth_px.csv"]
    with atomic_path(truth_px_path) as tmp:
        truth_px.to_csv(tmp, index=False, float_format="%.12g")
    with atomic_path(names["truth_pose.csv"]) as tmp:
        truth_pose.to_csv(tmp, index=False, float_format="%.12g")
    if marker_src.resolve() != names["marker.json"].resolve():
        with atomic_path(names["marker.json"]) as tmp:
            shutil.copyfile(marker_src, tmp)
    if options.exposure is not None:
        with atomic_path(names["exposure.csv"]) as tmp:
            pd.DataFrame({"frame": np.arange(frames),
                          "t": options.clock.frame_time(np.arange(frames)),
                          "exposure_s": options.frame_exposures(camera, frames)}).to_csv(
                tmp, index=False, float_format="%.12g")
    camera_json = Calibration(camera, extra={"source": "vass render (true camera)"}).save(
        names["camera.json"])
    bodies = start_bodies(paths, offsets)
    grid = render_grid_image(camera, replace(options.floor, robot=bodies[0]), floor,
                             extra_robots=tuple(bodies[1:]))
    grid_png = names["grid.png"]
    with atomic_path(grid_png) as tmp:
        if not cv2.imwrite(str(tmp), cv2.cvtColor(grid, cv2.COLOR_RGB2BGR)):
            raise InputError(f"cannot write {str(grid_png)!r}")
    record_out = render_record(camera, options, result, shortest, scene, video, extra)
    record_out["scene"] = {"name": record.get("scene"),
                           "robots": [r.name for r in markers.robots],
                           "lights": [{"robot": r, "light": k, "colour": s.model.colour,
                                       "brightness": s.model.brightness,
                                       "diameter_m": s.model.diameter,
                                       "flux_scale": s.model.flux_scale}
                                      for r, k, s in lights]}
    if realism:
        record_out["realism"] = realism
    render_json = write_json_atomic(record_out, names["render.json"])
    return replace(result, truth_px=truth_px_path, camera_json=camera_json, grid_png=grid_png,
                   render_json=render_json)
