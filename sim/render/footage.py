"""A run's synthetic footage: ``video.mp4`` and, beside it, what is true about it.

:func:`render_run` reads ``truth.csv`` and writes (each file atomically; the video first, so a
failed render leaves nothing half-written):

- ``video.mp4`` — H.264, the camera's size and rate (:mod:`sim.render.encoder`);
- ``truth_px.csv`` — per frame: ``frame, t, u, v, visible`` (video time of the LED's capture,
  its true distorted pixel position at its own row's mid-exposure, and whether it is in the image
  and not occluded), plus ``robot_t`` and ``led_x, led_y, led_z`` at that instant;
- ``camera.json`` — the true camera in the ``calib.json`` schema;
- ``grid.png`` — the lit floor grid through the same camera, the robot standing at its start;
- ``render.json`` — clock offset and drift, fps "30000/1001", frame count, bitrate, all options.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field, is_dataclass, replace
from fractions import Fraction
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pandas as pd

from calib.calibration import Calibration
from calib.camera import Camera
from sim.defaults import DEFAULT_CLOCK_OFFSET_S
from sim.render.dark_room import DarkRoom, render_background
from sim.render.encoder import EncoderSettings, H264Writer, open_h264
from sim.render.exposure import ExposureSchedule
from sim.render.frames import FrameComposer, LedEvents, LightSource, noise_banks
from sim.render.grid import FloorMap, GridScene, floor_map, render_grid_image
from sim.render.led import LedModel, unclipped
from sim.render.prefetch import composed_frames
from sim.render.realism import (
    ExtraLight,
    LumaProcessor,
    Realism,
    extra_lights,
    floor_homography,
    frame_cameras,
    lights_truth,
    motion_record,
    motion_table,
    moving_frame_truth,
)
from sim.render.robot_body import RobotBox
from sim.render.timing import VideoClock
from sim.render.truth import LedPath, read_truth
from vass_base.atomic import atomic_path, ensure_writable_dir, write_json_atomic
from vass_base.errors import InputError
from vass_base.progress import progress_bar
from vass_base.render_files import sidecar_paths

#: The renderer's default clock offset (s; see :data:`sim.defaults.DEFAULT_CLOCK_OFFSET_S`).
DEFAULT_CLOCK_OFFSET = DEFAULT_CLOCK_OFFSET_S


@dataclass(frozen=True)
class RenderOptions:
    """Everything about the footage but the camera and the run.

    Parameters
    ----------
    clock
        Frame rate and the video clock against the robot's.
    led, room, events
        The LED's optics, the dark room and sensor, what happens to the LED's light.
    floor
        The floor and its tape (shared by ``grid.png`` and the dark background).
    encoder
        H.264 settings.
    duration
        Video seconds to render from video time 0 (None: until the run's end).
    seed
        Seed of the sensor noise (the floor's texture has ``floor.seed``).
    exposure
        A changing (or fixed) exposure (:mod:`sim.render.exposure`); None: the camera's.
    realism
        Real footage's effects (:mod:`sim.render.realism`): companion and static lights, a
        glossy floor, camera motion, in-camera processing; all off by default.
    led_peak
        When given, every marker light's strongest channel peaks at this value (still, at 3 m;
        fraction of saturation; :func:`sim.render.led.unclipped`): below ~0.7 the core is not
        clipped and keeps the light's colour.  None: ``led.brightness`` (and a coloured marker
        light's weakest channel saturating, :func:`sim.render.led.marker_light_model`).
    """

    clock: VideoClock = field(default_factory=lambda: VideoClock(offset=DEFAULT_CLOCK_OFFSET))
    led: LedModel = field(default_factory=LedModel)
    room: DarkRoom = field(default_factory=DarkRoom)
    events: LedEvents = field(default_factory=LedEvents)
    floor: GridScene = field(default_factory=GridScene)
    encoder: EncoderSettings = field(default_factory=EncoderSettings)
    duration: float | None = None
    seed: int = 0
    exposure: ExposureSchedule | None = None
    realism: Realism = field(default_factory=Realism)
    led_peak: float | None = None

    def run_led(self) -> LedModel:
        """The optics of a run's single LED (``led`` with ``led_peak`` applied)."""
        return self.led if self.led_peak is None else unclipped(self.led, self.led_peak)

    def frame_exposures(self, camera: Camera, frames: int) -> np.ndarray:
        """Each frame's exposure (s), at most one frame period."""
        times = self.clock.frame_time(np.arange(frames))
        if self.exposure is None:
            return np.full(frames, min(camera.intrinsics.exposure_time, self.clock.period))
        return np.minimum(self.exposure.at(times), self.clock.period)


@dataclass(frozen=True)
class RenderResult:
    """What a render produced.

    Attributes
    ----------
    video, truth_px, camera_json, grid_png, render_json
        Paths written (None for files not asked for).
    frames
        Number of frames.
    bitrate
        Achieved bitrate (bit/s): file size over duration.
    seconds
        Wall time of the video (s); ``frames / seconds`` is the throughput.
    """

    video: Path
    truth_px: Path | None
    camera_json: Path | None
    grid_png: Path | None
    render_json: Path | None
    frames: int
    bitrate: float
    seconds: float


def frame_count(path: LedPath, camera: Camera, options: RenderOptions) -> int:
    """Frames from video time 0 to the last whose every row is exposed before the run ends."""
    clock = options.clock
    intr = camera.intrinsics
    longest = intr.exposure_time if options.exposure is None else min(
        options.exposure.longest, clock.period)
    end = float(clock.to_video(path.end)) - intr.readout_time - longest
    if options.duration is not None:
        if not options.duration > 0:
            raise InputError(f"duration must be positive, got {options.duration} s")
        end = min(end, options.duration - clock.period)
    frames = int(np.floor(end / clock.period + 1e-9)) + 1
    if frames < 1:
        raise InputError("the run ends before the first frame is exposed; use a smaller "
                         "clock offset or a longer run")
    return frames


def effective_camera(camera: Camera, clock: VideoClock) -> Camera:
    """The camera with its exposure limited to one frame period (a shutter cannot stay open
    longer), and its read-out checked against the period."""
    intr = camera.intrinsics
    if intr.readout_time >= clock.period:
        raise InputError(f"rolling-shutter read-out {intr.readout_time * 1e3:.1f} ms does not "
                         f"fit in a frame period of {clock.period * 1e3:.1f} ms")
    if intr.exposure_time > clock.period:
        return Camera(replace(intr, exposure_time=clock.period), camera.pose)
    return camera


def truth_table(camera: Camera, path: LedPath, options: RenderOptions,
                frames: int) -> pd.DataFrame:
    """``truth_px.csv``'s rows for frames 0..frames-1."""
    exposures = None if options.exposure is None else options.frame_exposures(camera, frames)
    cameras = moving_cameras(camera, options, frames)[0]
    table = moving_frame_truth(cameras, path, options.clock, np.arange(frames),
                               exposures=exposures)
    robot_t = options.clock.to_robot(table["t"].to_numpy())
    hidden = options.events.hidden(robot_t)
    led = path.led_at(robot_t)
    table["visible"] = (table.pop("visible_in_image").to_numpy() & ~hidden).astype(int)
    table["robot_t"] = robot_t
    table["led_x"], table["led_y"], table["led_z"] = led[:, 0], led[:, 1], led[:, 2]
    return table


def moving_cameras(camera: Camera, options: RenderOptions, frames: int
                   ) -> tuple[list[Camera], np.ndarray, np.ndarray]:
    """Each frame's camera (the same object for frames that share a pose), rotation vector
    (rad) and shift (m) (:func:`sim.render.realism.frame_cameras`)."""
    index = np.arange(frames)
    return frame_cameras(camera, options.realism.motion, index,
                         options.clock.frame_time(index))


def composer_hooks(camera: Camera, options: RenderOptions, frames: int) -> dict[str, Any]:
    """The :class:`sim.render.frames.FrameComposer` keywords of the camera's motion and the
    in-camera processing (none when off: the composer then works as it always did)."""
    hooks: dict[str, Any] = {}
    motion = options.realism.motion
    if motion is not None and motion.moves:
        cameras = moving_cameras(camera, options, frames)[0]
        hooks["camera_of"] = lambda n: cameras[min(n, len(cameras) - 1)]
        hooks["background_of"] = lambda moved: floor_homography(camera, moved)
    processing = options.realism.processing
    if processing is not None and processing.active:
        hooks["post"] = LumaProcessor(processing)
    return hooks


def realism_sidecars(camera: Camera, options: RenderOptions, frames: int,
                     extras: list[ExtraLight], names: dict[str, Path],
                     floor_scene: GridScene) -> dict[str, Any]:
    """Write ``truth_lights.csv`` (extra lights), ``camera_motion.csv`` and ``grid_end.png``
    (a moving camera) and return ``render.json``'s ``realism`` record."""
    record: dict[str, Any] = {}
    cameras, rot, shift = moving_cameras(camera, options, frames)
    index = np.arange(frames)
    if extras:
        exposures = None if options.exposure is None else options.frame_exposures(camera,
                                                                                  frames)
        table = lights_truth(extras, cameras, options.clock, index, exposures,
                             camera.intrinsics.exposure_time)
        with atomic_path(names["truth_lights.csv"]) as tmp:
            table.to_csv(tmp, index=False, float_format="%.12g")
        record["lights"] = [{"light": e.name, "kind": e.kind, "robot": e.robot,
                             "colour": list(e.source.model.colour),
                             "brightness": e.source.model.brightness,
                             "diameter_m": e.source.model.diameter} for e in extras]
        record["truth_lights"] = names["truth_lights.csv"].name
    motion = options.realism.motion
    if motion is not None and motion.moves:
        times = options.clock.frame_time(index)
        table = motion_table(camera, cameras, rot, shift, index, times)
        with atomic_path(names["camera_motion.csv"]) as tmp:
            table.to_csv(tmp, index=False, float_format="%.12g")
        record["camera_motion"] = motion_record(motion, table)
        record["camera_motion"]["per_frame"] = names["camera_motion.csv"].name
        last = cameras[-1]
        grid = render_grid_image(last, floor_scene, floor_map(last, options.floor))
        with atomic_path(names["grid_end.png"]) as tmp:
            if not cv2.imwrite(str(tmp), cv2.cvtColor(grid, cv2.COLOR_RGB2BGR)):
                raise InputError(f"cannot write {str(names['grid_end.png'])!r}")
        record["camera_motion"]["grid_end"] = names["grid_end.png"].name
    return record


REALISM_SIDECARS = ("truth_lights.csv", "camera_motion.csv", "grid_end.png")


def realism_keep(record: dict[str, Any]) -> tuple[str, ...]:
    """The realism files a render wrote (kept by :func:`remove_stale`)."""
    return (("truth_lights.csv",) if "lights" in record else ()) + (
        ("camera_motion.csv", "grid_end.png") if "camera_motion" in record else ())


def render_video(path: LedPath, camera: Camera, video: str | Path, options: RenderOptions,
                 progress: bool = False, frames: int | None = None,
                 floor: FloorMap | None = None) -> RenderResult:
    """Render and encode the footage (only the video file).

    Parameters
    ----------
    path
        The LED's true path.
    camera
        The true camera.
    video
        Output ``.mp4`` (written atomically).
    options
        See :class:`RenderOptions`.
    progress
        Show a progress bar on stderr.
    frames
        Number of frames (default :func:`frame_count`).
    floor
        A precomputed :func:`sim.render.grid.floor_map` of this camera and ``options.floor``.
    """
    camera = effective_camera(camera, options.clock)
    frames = frame_count(path, camera, options) if frames is None else frames
    width, height = camera.intrinsics.size
    background = shared_background(camera, options, floor, progress=progress)
    schedule = None if options.exposure is None else options.exposure.clipped(
        options.clock.period)
    main = LightSource(path, options.run_led(), options.events)
    extras = extra_lights(options.realism, [("", 0, main)], options.led, camera.intrinsics.fx)
    composer = FrameComposer(camera, background, options.room, main.model, path, options.clock,
                             options.events, options.seed, exposure=schedule,
                             lights=(main, *(e.source for e in extras)) if extras else None,
                             **composer_hooks(camera, options, frames))
    started = time.perf_counter()
    with open_h264(video, width, height, options.clock.fps, options.encoder) as writer:
        compose_and_encode(composer, writer, frames, progress=progress)
    seconds = time.perf_counter() - started
    size = Path(video).stat().st_size
    bitrate = 8.0 * size / (frames * options.clock.period)
    return RenderResult(video=Path(video), truth_px=None, camera_json=None, grid_png=None,
                        render_json=None, frames=frames, bitrate=bitrate, seconds=seconds)


#: The last background made from a given floor map: (weak reference to the map, room, floor
#: scene, background).  Renders through one camera with one floor map (the demo's controllers)
#: share it instead of computing the same frame again.
_LAST_BACKGROUND: list[tuple[Any, Any, Any, Any]] = []


def shared_background(camera: Camera, options: RenderOptions, floor: FloorMap | None,
                      progress: bool = False):
    """:func:`sim.render.dark_room.render_background` of the camera, room and floor, reused when
    the same floor map (the same object: it is of one camera) was rendered in the same room
    last time; computed afresh without a floor map."""
    import weakref

    if floor is None:
        return render_background(camera, options.room, options.floor, progress=progress)
    for ref, room, scene, background in _LAST_BACKGROUND:
        if ref() is floor and room == options.room and scene == options.floor:
            return background
    background = render_background(camera, options.room, options.floor, progress=progress,
                                   floor_pixels=floor)
    _LAST_BACKGROUND[:] = [(weakref.ref(floor, lambda _: _LAST_BACKGROUND.clear()), options.room,
                            options.floor, background)]
    return background


def compose_and_encode(composer: FrameComposer, writer: H264Writer, frames: int,
                       progress: bool = False) -> None:
    """Compose frames ``0 .. frames - 1`` and encode them, the composition overlapping the encoder.

    See :mod:`sim.render.prefetch` for why a worker thread pays here.
    """
    with composed_frames(composer.compose_planes, frames, composer.width,
                         composer.height) as composed:
        bar = progress_bar(frames, "render", "frame", enabled=progress, leave=False)
        for frame in composed:
            writer.write_frame(frame)
            bar.update(1)
        bar.close()


def grid_scene_for_run(path: LedPath, floor: GridScene) -> GridScene:
    """The floor with the robot standing at the run's start pose (its body centred there)."""
    x, y, theta = path.pose_at(path.start)
    return replace(floor, robot=RobotBox(x=x, y=y, theta=theta))


def render_run(run: str | Path, video: str | Path, camera: Camera,
               options: RenderOptions = RenderOptions(), progress: bool = False,
               extra: dict[str, Any] | None = None,
               floor: FloorMap | None = None) -> RenderResult:
    """A run's footage and its truth: the video and, beside it, the files listed in the module.

    Parameters
    ----------
    run
        A run folder (holding ``truth.csv``) or a ``truth.csv``.
    video
        Output ``.mp4``.
    camera
        The true camera.
    options
        See :class:`RenderOptions`.
    progress
        Progress bars on stderr.
    extra
        Further fields recorded in ``render.json`` (e.g. the command line's options).
    floor
        The floor as this camera sees it (:func:`sim.render.grid.floor_map` of ``camera`` and
        ``options.floor``), to share between several renders through one camera; computed if
        None (a few seconds at 2.7K).
    """
    video = Path(video)
    if video.suffix.lower() != ".mp4":
        raise InputError(f"output {str(video)!r} must end in .mp4")
    path = read_truth(run)
    ensure_writable_dir(video.parent if str(video.parent) else Path("."))
    camera = effective_camera(camera, options.clock)
    frames = frame_count(path, camera, options)
    table = truth_table(camera, path, options, frames)  # cheap; fails before the long part
    # the sensor noise's banks (the seed's alone) are drawn on a thread of their own while the
    # floor is mapped (its texture is one thread's work); the lit grid image needs only the
    # floor: drawn on a thread of its own while the video is set up and encoded (x264 leaves
    # part of the second core idle), instead of after it
    with ThreadPoolExecutor(max_workers=2, thread_name_prefix="vass-render-setup") as pool:
        if options.room.noise:
            width, height = camera.intrinsics.size
            pool.submit(noise_banks, options.seed, height, width)
        if floor is None:
            floor = floor_map(camera, options.floor, progress=progress)
        grid_image = pool.submit(render_grid_image, camera,
                                 grid_scene_for_run(path, options.floor), floor)
        result = render_video(path, camera, video, options, progress=progress, frames=frames,
                              floor=floor)
        grid = grid_image.result()

    names = sidecar_paths(video)
    if options.exposure is not None:
        exposure_table = pd.DataFrame({"frame": table["frame"],
                                       "t": options.clock.frame_time(table["frame"].to_numpy()),
                                       "exposure_s": options.frame_exposures(camera, frames)})
        with atomic_path(names["exposure.csv"]) as tmp:
            exposure_table.to_csv(tmp, index=False, float_format="%.12g")
    extras = extra_lights(options.realism, [("", 0, LightSource(path, options.run_led(),
                                                                 options.events))],
                          options.led, camera.intrinsics.fx)
    realism = realism_sidecars(camera, options, frames, extras, names,
                               grid_scene_for_run(path, options.floor))
    remove_stale(names, keep=(("exposure.csv",) if options.exposure is not None else ())
                 + realism_keep(realism))
    truth_px = names["truth_px.csv"]
    with atomic_path(truth_px) as tmp:
        table.to_csv(tmp, index=False, float_format="%.12g")
    camera_json = Calibration(camera, extra={"source": "vass render (true camera)"}).save(
        names["camera.json"])
    grid_png = names["grid.png"]
    with atomic_path(grid_png) as tmp:
        if not cv2.imwrite(str(tmp), cv2.cvtColor(grid, cv2.COLOR_RGB2BGR)):
            raise InputError(f"cannot write {str(grid_png)!r}")
    record = render_record(camera, options, result, path, run, video, extra)
    if realism:
        record["realism"] = realism
    render_json = write_json_atomic(record, names["render.json"])
    return replace(result, truth_px=truth_px, camera_json=camera_json, grid_png=grid_png,
                   render_json=render_json)


def remove_stale(names: dict[str, Path], keep: tuple[str, ...] = ()) -> None:
    """Remove this video's per-render files that this render does not write (an
    ``exposure.csv`` or ``truth_pose.csv`` of an earlier render of the same video): the names
    are this video's (:func:`vass_base.render_files.sidecar_paths`), so nothing else's goes."""
    for name in ("exposure.csv", "truth_pose.csv", *REALISM_SIDECARS):
        if name not in keep and names[name].is_file():
            names[name].unlink()


def _jsonable(value: Any) -> Any:
    if is_dataclass(value):
        return {k: _jsonable(v) for k, v in asdict(value).items()}
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, Fraction):
        return f"{value.numerator}/{value.denominator}"
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


def render_record(camera: Camera, options: RenderOptions, result: RenderResult, path: LedPath,
                  run: str | Path, video: Path, extra: dict[str, Any] | None) -> dict[str, Any]:
    """The content of ``render.json``."""
    clock = options.clock
    pose = camera.pose
    return {
        "kind": "vass-render",
        "video": video.name,
        "video_bytes": video.stat().st_size if video.is_file() else None,
        "run": str(run),
        "clock_offset_s": clock.offset,
        "clock_drift_ppm": clock.drift_ppm,
        "fps": f"{clock.fps.numerator}/{clock.fps.denominator}",
        "frames": result.frames,
        "duration_s": result.frames * clock.period,
        "image_size": list(camera.intrinsics.size),
        "bitrate_bps": result.bitrate,
        "render_seconds": result.seconds,
        "render_fps": result.frames / result.seconds if result.seconds > 0 else None,
        "robot_time_span_s": [path.start, path.end],
        "camera": {"name": camera.intrinsics.name, "height_m": pose.height,
                   "tilt_rad": pose.tilt, "yaw_rad": pose.yaw,
                   "position_m": pose.position.tolist(),
                   "rolling_shutter_readout_s": camera.intrinsics.readout_time,
                   "exposure_s": camera.intrinsics.exposure_time},
        "options": _jsonable({"led": options.led, "room": options.room,
                              "events": options.events, "floor": options.floor,
                              "encoder": options.encoder, "duration": options.duration,
                              "seed": options.seed, "exposure": options.exposure,
                              **({"realism": options.realism} if options.realism.active
                                 else {}),
                              **({"led_peak": options.led_peak}
                                 if options.led_peak is not None else {})}),
        **({"command_line": _jsonable(extra)} if extra else {}),
    }
