"""A lit arena with AprilTags on the robots and on the floor, and its exact truth.

Every pixel is traced: its ray (from a ray map tabulated once per camera at the pixel centres,
moved to sub-pixel sample positions by the map's local slope) meets the robots' top plates (a
rectangle the size of a P3-AT's top, at the height of its tags, centred on the body's no-slip
point) or, past them, the floor.  What it sees there:

- on a robot's top: the plate's grey, or a tag (its 36h11 bits from OpenCV's dictionary,
  ``cv2.aruco.getPredefinedDictionary(DICT_APRILTAG_36h11).generateImageMarker``, one cell per
  bit, inside a one-cell white margin as a printed tag has), sampled exactly (each sample falls
  in one cell);
- on the floor: a concrete texture (:func:`sim.render.texture.make_floor_texture`), the floor
  tags, and the shadow of every robot's top plate cast by the room light (a point light; the
  sample is shadowed when the segment to the light crosses a plate).

Lighting: the room light's irradiance falls as ``cos / r^2`` from the light, plus an ambient
part (light off walls and ceiling) that also fills the shadows.  Each pixel integrates
``samples x samples`` positions over its area and, over its own row's exposure (rolling
shutter: row v starts ``readout * v / H`` after the frame's timestamp), ``time_samples``
instants of the robots' motion (motion blur).  The robots' windows (their plates and shadows)
are traced per frame; the rest is the static floor, traced once.  Sensor noise (shot and read
noise, :class:`sim.render.noise.NoiseBank`), the sRGB transfer and BT.709 video-range luma
follow, grey (Cb = Cr = 128); H.264 through :func:`sim.render.encoder.open_h264`.

Truth (``truth_tags.csv``): per frame, tag and corner, the corner's pixel at its own row's
mid-exposure (the time/row fixed point), its time and floor position; ``truth_pose.csv``: per
frame and robot the true pose at the mean of its tags' corner times (what a tag tracker's row
time is).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pandas as pd

from calib.calibration import Calibration
from calib.camera import Camera
from sim.model.body import P3AT_LENGTH_M, P3AT_WIDTH_M
from sim.render.encoder import EncoderSettings, open_h264
from sim.render.noise import SCALE, NoiseBank
from sim.render.texture import FloorTexture, make_floor_texture
from sim.render.timing import VideoClock
from sim.render.truth import LedPath
from sim.render.yuv import Y_SCALE, transfer, transfer_slope
from vass_base.atomic import atomic_path, ensure_writable_dir, write_json_atomic
from vass_base.errors import InputError
from vass_base.progress import progress_bar
from vass_base.tag_file import Tag, TagSet, tag_set_to_dict

TRUTH_TAG_COLUMNS = ("frame", "tag", "robot", "corner", "t", "u", "v", "x", "y", "z")
TRUTH_POSE_COLUMNS = ("frame", "robot", "t", "x", "y", "theta")
#: Cells of a 36h11 tag across its black square (6 data bits and a one-bit black border).
TAG_CELLS = 8
#: The printed white margin around the black square (cells).
QUIET_CELLS = 1


def tag_bits(tag_id: int) -> np.ndarray:
    """The (8, 8) cells of tag36h11 ``tag_id`` from OpenCV's dictionary (True: white), row 0 at
    the tag's top, column 0 at its left."""
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    image = dictionary.generateImageMarker(int(tag_id), TAG_CELLS, borderBits=1)
    return image > 127


@dataclass(frozen=True)
class Arena:
    """The lit room.

    Parameters
    ----------
    light
        The room light's position in the floor frame (m).
    direct
        Linear brightness (0..1 of the sensor's full scale) of a white surface right under the
        light, from the light alone, at the camera's exposure.
    ambient
        Linear brightness of a white surface from the ambient light alone (the shadows' level).
    floor_albedo, floor_texture
        The floor's mean albedo and its texture's relative strength (sealed concrete).
    body_albedo
        The robots' top plates.
    white, black
        The printed tag's paper and ink albedo.
    body_size
        Length (along the heading) and width of the top plates (m).
    full_well, read_noise
        Sensor electrons at full scale and read noise (electrons).
    noise
        Whether to add sensor noise.
    seed
        The floor texture's and the noise's seed.
    """

    light: tuple[float, float, float] = (0.9, -0.7, 2.8)
    direct: float = 0.55
    ambient: float = 0.18
    floor_albedo: float = 0.55
    floor_texture: float = 0.12
    body_albedo: float = 0.30
    white: float = 0.88
    black: float = 0.05
    body_size: tuple[float, float] = (P3AT_LENGTH_M, P3AT_WIDTH_M)
    full_well: float = 6000.0
    read_noise: float = 6.0
    noise: bool = True
    seed: int = 0


@dataclass(frozen=True)
class TagRenderOptions:
    """Options of :func:`render_tag_footage`.

    Parameters
    ----------
    arena
        The room.
    clock
        Frame rate and video clock against the robots'.
    exposure
        Exposure of each row (s); None keeps the camera's.
    duration
        Video seconds (None: until the shortest path's end).
    samples
        Sub-pixel samples per axis where tags are (the rest of a robot's window takes 2).
    time_samples
        Instants per exposure where tags are (the rest takes 2).
    encoder
        H.264 settings.
    """

    arena: Arena = field(default_factory=Arena)
    clock: VideoClock = field(default_factory=VideoClock)
    exposure: float | None = 1.0 / 120.0
    duration: float | None = None
    samples: int = 4
    time_samples: int = 6
    encoder: EncoderSettings = field(default_factory=EncoderSettings)


@dataclass(frozen=True)
class RobotPath:
    """A robot's true motion for the renderer.

    Parameters
    ----------
    name
        The robot (``tags.json``'s ``robot``).
    path
        Its pose over robot time (``pose`` is the point its log refers to).
    body_offset
        Distance from the body's centre (no-slip point) back from that point (m; the model's d).
    """

    name: str
    path: LedPath
    body_offset: float = 0.0

    def pose(self, robot_time: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x, y, theta (m, m, rad) at robot times (any shape)."""
        t = np.asarray(robot_time, dtype=float)
        return (np.interp(t, self.path.t, self.path.pose[:, 0]),
                np.interp(t, self.path.t, self.path.pose[:, 1]),
                np.interp(t, self.path.t, self._theta))

    @property
    def _theta(self) -> np.ndarray:
        cached = self.__dict__.get("_unwrapped")
        if cached is None:
            cached = np.unwrap(self.path.pose[:, 2])
            object.__setattr__(self, "_unwrapped", cached)
        return cached


class _TagPrint:
    """Albedo of a tag's print at points of its own frame (vectorised)."""

    def __init__(self, tag: Tag, arena: Arena) -> None:
        self.tag = tag
        self.bits = tag_bits(tag.id)
        self.cell = tag.size / TAG_CELLS
        self.half_margin = tag.size / 2 + QUIET_CELLS * self.cell
        self.c, self.s = np.cos(tag.yaw), np.sin(tag.yaw)
        self.white, self.black = arena.white, arena.black

    def paint(self, px: np.ndarray, py: np.ndarray, albedo: np.ndarray) -> None:
        """Overwrite ``albedo`` where points ``(px, py)`` of the parent frame fall on the print."""
        reach = 1.5 * self.half_margin
        if px.size == 0 or px.min() > self.tag.x + reach or px.max() < self.tag.x - reach \
                or py.min() > self.tag.y + reach or py.max() < self.tag.y - reach:
            return
        dx, dy = px - self.tag.x, py - self.tag.y
        a = self.c * dx + self.s * dy
        b = -self.s * dx + self.c * dy
        inside = (np.abs(a) < self.half_margin) & (np.abs(b) < self.half_margin)
        if not inside.any():
            return
        h = self.tag.size / 2
        ai, bi = a[inside], b[inside]
        col = np.floor((ai + h) / self.cell).astype(int)
        row = np.floor((h - bi) / self.cell).astype(int)
        on = (col >= 0) & (col < TAG_CELLS) & (row >= 0) & (row < TAG_CELLS)
        value = np.full(ai.shape, self.white)
        cells = self.bits[np.clip(row, 0, 7), np.clip(col, 0, 7)]
        value[on] = np.where(cells[on], self.white, self.black)
        albedo[inside] = value


class TagScene:
    """The arena, its floor tags and its robots as seen through one camera."""

    def __init__(self, camera: Camera, tags: TagSet, robots: list[RobotPath],
                 options: TagRenderOptions) -> None:
        names = {r.name for r in robots}
        missing = [n for n in tags.robots if n not in names]
        if missing:
            raise InputError(f"the tags file names robot(s) {', '.join(missing)} that have no "
                             "path to render")
        self.camera = camera
        self.options = options
        self.arena = options.arena
        self.robots = robots
        self.tags = tags
        self.texture: FloorTexture = make_floor_texture(self.arena.seed,
                                                        strength=self.arena.floor_texture)
        self.floor_prints = [_TagPrint(t, self.arena) for t in tags.floor_tags]
        self.robot_prints = {r.name: [_TagPrint(t, self.arena) for t in tags.robot_tags(r.name)]
                             for r in robots}
        self.plate_height = {r.name: max([t.z for t in tags.robot_tags(r.name)], default=0.3)
                             for r in robots}
        width, height = camera.intrinsics.size
        grid = np.stack(np.meshgrid(np.arange(width, dtype=float),
                                    np.arange(height, dtype=float)), axis=-1).reshape(-1, 2)
        origin, directions = camera.unproject(grid)
        self.origin = origin
        # float32: 1e-7 of a ray is a third of a micrometre at 3 m
        self.rays = directions.reshape(height, width, 3).astype(np.float32)
        self.ray_du = np.gradient(self.rays, axis=1)
        self.ray_dv = np.gradient(self.rays, axis=0)

    # -- what a ray sees -------------------------------------------------------------------
    def _irradiance(self, x: np.ndarray, y: np.ndarray, z: np.ndarray | float) -> np.ndarray:
        lx, ly, lz = self.arena.light
        dz = lz - z
        r2 = (x - lx) ** 2 + (y - ly) ** 2 + dz ** 2
        return self.arena.direct * (dz / np.sqrt(r2)) * (lz * lz / r2)

    def _on_plate(self, name: str, x: np.ndarray, y: np.ndarray, pose) -> tuple:
        """Body-frame coordinates (of the log's point) and whether each point is on the plate."""
        px, py, th = pose
        c, s = np.cos(th), np.sin(th)
        dx, dy = x - px, y - py
        bx = c * dx + s * dy
        by = -s * dx + c * dy
        robot = next(r for r in self.robots if r.name == name)
        length, width = self.arena.body_size
        inside = (np.abs(bx + robot.body_offset) < length / 2) & (np.abs(by) < width / 2)
        return bx, by, inside

    def radiance(self, rays: np.ndarray, robot_time: np.ndarray | None) -> np.ndarray:
        """Linear brightness of rays (..., 3) from the camera, robots at ``robot_time`` (same
        shape as ``rays[..., 0]``; None: no robots)."""
        o = self.origin
        out = np.zeros(rays.shape[:-1])
        hit = np.zeros(rays.shape[:-1], bool)
        poses = {}
        if robot_time is not None:
            for robot in self.robots:
                poses[robot.name] = robot.pose(robot_time)
            for robot in self.robots:
                h = self.plate_height[robot.name]
                scale = (h - o[2]) / rays[..., 2]
                x, y = o[0] + scale * rays[..., 0], o[1] + scale * rays[..., 1]
                bx, by, inside = self._on_plate(robot.name, x, y, poses[robot.name])
                inside &= ~hit
                if not inside.any():
                    continue
                albedo = np.full(int(inside.sum()), self.arena.body_albedo)
                for tag_print in self.robot_prints[robot.name]:
                    tag_print.paint(bx[inside], by[inside], albedo)
                out[inside] = albedo * (self._irradiance(x[inside], y[inside], h)
                                        + self.arena.ambient)
                hit |= inside
        floor = ~hit
        if not floor.any():
            return out
        scale = -o[2] / rays[..., 2][floor]
        x, y = o[0] + scale * rays[..., 0][floor], o[1] + scale * rays[..., 1][floor]
        albedo = self.arena.floor_albedo * self.texture.sample(np.stack([x, y], axis=1))
        for tag_print in self.floor_prints:
            tag_print.paint(x, y, albedo)
        direct = self._irradiance(x, y, 0.0)
        if robot_time is not None:
            lx, ly, lz = self.arena.light
            for robot in self.robots:
                h = self.plate_height[robot.name]
                f = h / lz
                sx, sy = x + (lx - x) * f, y + (ly - y) * f
                pose = tuple(np.broadcast_to(p, rays.shape[:-1])[floor] for p in
                             poses[robot.name])
                _, _, shadow = self._on_plate(robot.name, sx, sy, pose)
                direct = np.where(shadow, 0.0, direct)
        out[floor] = albedo * (direct + self.arena.ambient)
        return out

    # -- pixels ----------------------------------------------------------------------------
    def trace(self, u0: int, v0: int, u1: int, v1: int, samples: int, time_samples: int,
              start: float | None, camera: Camera) -> np.ndarray:
        """Mean linear brightness of the pixels ``[u0, u1) x [v0, v1)`` over their area and,
        when ``start`` (the frame's video timestamp) is given, their rows' exposures (all the
        samples traced at once)."""
        rays = self.rays[v0:v1, u0:u1]
        du, dv = self.ray_du[v0:v1, u0:u1], self.ray_dv[v0:v1, u0:u1]
        offsets = ((np.arange(samples) + 0.5) / samples - 0.5).astype(np.float32)
        oy, ox = (g.ravel() for g in np.meshgrid(offsets, offsets, indexing="ij"))
        sample = (rays[None] + ox[:, None, None, None] * du[None]
                  + oy[:, None, None, None] * dv[None])
        if start is None:
            return self.radiance(sample, None).mean(axis=0)
        intr = camera.intrinsics
        rows = np.arange(v0, v1, dtype=float)[None, :, None] + oy[:, None, None]
        row_start = start + intr.rolling_shutter_delay(rows)
        total = np.zeros(rays.shape[:2])
        for k in range(time_samples):
            video_t = row_start + intr.exposure_time * (k + 0.5) / time_samples
            total += self.radiance(sample, self.options.clock.to_robot(video_t)).mean(axis=0)
        return total / time_samples

    def robot_windows(self, start: float, camera: Camera) -> list[tuple[tuple, list[tuple]]]:
        """Per robot: its window (plate and shadow over the frame) and its tags' windows."""
        intr = camera.intrinsics
        clock = self.options.clock
        span = intr.readout_time + intr.exposure_time
        times = clock.to_robot(np.array([start, start + span / 2, start + span]))
        lx, ly, lz = self.arena.light
        length, width = self.arena.body_size
        out = []
        for robot in self.robots:
            x, y, th = robot.pose(times)
            h = self.plate_height[robot.name]
            corners = np.array([[-length / 2, -width / 2], [length / 2, -width / 2],
                                [length / 2, width / 2], [-length / 2, width / 2]])
            corners[:, 0] -= robot.body_offset
            points = []
            for k in range(len(times)):
                c, s = np.cos(th[k]), np.sin(th[k])
                world = corners @ np.array([[c, s], [-s, c]]) + [x[k], y[k]]
                points.append(np.column_stack([world, np.full(4, h)]))
                # the plate's shadow on the floor: from the light through the corners
                f = lz / (lz - h)
                shadow = np.column_stack([lx + (world[:, 0] - lx) * f,
                                          ly + (world[:, 1] - ly) * f, np.zeros(4)])
                points.append(shadow)
            box = self._box(camera, np.concatenate(points), margin=3)
            tag_boxes = []
            for tag_print in self.robot_prints[robot.name]:
                m = tag_print.half_margin
                local = np.array([[-m, -m], [m, -m], [m, m], [-m, m]])
                cz, sz = tag_print.c, tag_print.s
                on_body = local @ np.array([[cz, sz], [-sz, cz]]) + [tag_print.tag.x,
                                                                       tag_print.tag.y]
                pts = []
                for k in range(len(times)):
                    c, s = np.cos(th[k]), np.sin(th[k])
                    world = on_body @ np.array([[c, s], [-s, c]]) + [x[k], y[k]]
                    pts.append(np.column_stack([world, np.full(4, tag_print.tag.z)]))
                tag_box = self._box(camera, np.concatenate(pts), margin=2)
                if tag_box is not None:
                    tag_boxes.append(tag_box)
            if box is not None:
                out.append((box, tag_boxes))
        return out

    def _box(self, camera: Camera, xyz: np.ndarray, margin: int) -> tuple | None:
        uv = camera.project(xyz)
        if not np.all(np.isfinite(uv)):
            return None
        width, height = camera.intrinsics.size
        u0 = max(int(np.floor(uv[:, 0].min())) - margin, 0)
        v0 = max(int(np.floor(uv[:, 1].min())) - margin, 0)
        u1 = min(int(np.ceil(uv[:, 0].max())) + margin + 1, width)
        v1 = min(int(np.ceil(uv[:, 1].max())) + margin + 1, height)
        if u1 <= u0 or v1 <= v0:
            return None
        return u0, v0, u1, v1


def _luma(linear: np.ndarray) -> np.ndarray:
    return 16.0 + Y_SCALE * transfer(linear)


def corner_truth(camera: Camera, tags: TagSet, robots: list[RobotPath], clock: VideoClock,
                 frames: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``truth_tags.csv`` and ``truth_pose.csv`` (see the module)."""
    intr = camera.intrinsics
    starts = clock.frame_time(np.arange(frames))
    rows, poses = [], []
    by_name = {r.name: r for r in robots}
    for tag in tags.tags:
        corners = np.array(tag.corners_in_parent())
        if tag.on_floor:
            xyz = np.column_stack([corners, np.zeros(4)])
            uv = camera.project(xyz)
            t = starts[:, None] + intr.capture_delay(uv[:, 1])[None, :]
            for k in range(4):
                rows.append(pd.DataFrame({"frame": np.arange(frames), "tag": tag.id,
                                          "robot": "", "corner": k, "t": t[:, k],
                                          "u": uv[k, 0], "v": uv[k, 1], "x": xyz[k, 0],
                                          "y": xyz[k, 1], "z": 0.0}))
            continue
        robot = by_name[tag.robot]
        for k in range(4):
            t = starts + intr.capture_delay(intr.height / 2)
            for _ in range(4):  # the row/time fixed point: converges in a few steps
                x, y, th = robot.pose(clock.to_robot(t))
                c, s = np.cos(th), np.sin(th)
                wx = x + c * corners[k, 0] - s * corners[k, 1]
                wy = y + s * corners[k, 0] + c * corners[k, 1]
                xyz = np.column_stack([wx, wy, np.full(frames, tag.z)])
                uv = camera.project(xyz)
                t = starts + intr.capture_delay(uv[:, 1])
            rows.append(pd.DataFrame({"frame": np.arange(frames), "tag": tag.id,
                                      "robot": tag.robot, "corner": k, "t": t, "u": uv[:, 0],
                                      "v": uv[:, 1], "x": wx, "y": wy, "z": tag.z}))
    truth = pd.concat(rows, ignore_index=True).sort_values(
        ["frame", "tag", "corner"], kind="stable").reset_index(drop=True)
    for robot in robots:
        mine = truth[truth["robot"] == robot.name]
        if mine.empty:
            continue
        t = mine.groupby("frame")["t"].mean().to_numpy()
        x, y, th = robot.pose(clock.to_robot(t))
        poses.append(pd.DataFrame({"frame": np.arange(frames), "robot": robot.name, "t": t,
                                   "x": x, "y": y, "theta": th}))
    pose = pd.concat(poses, ignore_index=True).sort_values(["frame", "robot"], kind="stable")
    return truth[list(TRUTH_TAG_COLUMNS)], pose[list(TRUTH_POSE_COLUMNS)].reset_index(drop=True)


@dataclass(frozen=True)
class TagRenderResult:
    """What :func:`render_tag_footage` wrote.

    Attributes
    ----------
    video
        The footage.
    frames
        Frames rendered.
    seconds
        Wall time the render took (s).
    still
        The still of the first frame (``floor.png``).
    """

    video: Path
    frames: int
    seconds: float
    still: Path


def render_tag_footage(robots: list[RobotPath], tags: TagSet, camera: Camera,
                       video: str | Path, options: TagRenderOptions | None = None, *,
                       progress: bool = False, extra: dict[str, Any] | None = None
                       ) -> TagRenderResult:
    """Film the arena: ``video.mp4`` and beside it ``truth_tags.csv``, ``truth_pose.csv``,
    ``tags.json``, ``camera.json``, ``floor.png`` (the first frame's luma as rendered, before
    compression: a still of the floor tags for a calibration) and ``render.json``.

    Parameters
    ----------
    robots
        Every robot's path (each robot of ``tags`` must have one).
    tags
        The tags: those of the robots and those on the floor.
    camera
        The true camera (its exposure replaced by ``options.exposure``).
    video
        Output ``.mp4``.
    options
        See :class:`TagRenderOptions`.
    progress
        A progress bar on stderr.
    extra
        Further fields of ``render.json``.
    """
    options = options or TagRenderOptions()
    video = Path(video)
    if video.suffix.lower() != ".mp4":
        raise InputError(f"output {str(video)!r} must end in .mp4")
    out_dir = ensure_writable_dir(video.parent if str(video.parent) else Path("."))
    if options.exposure is not None:
        camera = Camera(replace(camera.intrinsics, exposure_time=float(options.exposure)),
                        camera.pose)
    clock = options.clock
    end = min(float(clock.to_video(r.path.end)) for r in robots)
    span = camera.intrinsics.readout_time + camera.intrinsics.exposure_time
    last = end - span if options.duration is None else min(options.duration, end - span)
    frames = int(np.floor(last / clock.period)) + 1
    if frames < 1:
        raise InputError("the robots' paths end before the first frame; simulate longer runs")
    truth, pose = corner_truth(camera, tags, robots, clock, frames)
    scene = TagScene(camera, tags, robots, options)
    width, height = camera.intrinsics.size
    arena = options.arena
    static = np.concatenate([scene.trace(0, v, width, min(v + 64, height), 2, 1, None, camera)
                             for v in range(0, height, 64)])
    fw, rn = arena.full_well, arena.read_noise
    sigma_lin = np.sqrt(np.maximum(static, 0.0) * fw + rn * rn) / fw
    static_y = _luma(static).astype(np.float32)
    static_sigma = (Y_SCALE * transfer_slope(static) * sigma_lin / SCALE).astype(np.float32)
    rng = np.random.default_rng(arena.seed + 1)
    bank = NoiseBank.draw(height, width, rng, banks=4) if arena.noise else None
    buffer = np.full((height * 3 // 2, width), 128, np.uint8)
    started = time.perf_counter()
    bar = progress_bar(frames, "render (tags)", "frame", enabled=progress)
    with open_h264(video, width, height, clock.fps, options.encoder) as writer:
        for frame in range(frames):
            bar.update(1)
            start = float(clock.frame_time(frame))
            y = static_y.copy()
            sigma = static_sigma
            windows = scene.robot_windows(start, camera)
            if windows:
                sigma = static_sigma.copy()
            for (u0, v0, u1, v1), tag_boxes in windows:
                linear = scene.trace(u0, v0, u1, v1, 2, 2, start, camera)
                for (a0, b0, a1, b1) in tag_boxes:
                    linear[b0 - v0:b1 - v0, a0 - u0:a1 - u0] = scene.trace(
                        a0, b0, a1, b1, options.samples, options.time_samples, start, camera)
                y[v0:v1, u0:u1] = _luma(linear)
                sig = np.sqrt(np.maximum(linear, 0.0) * fw + rn * rn) / fw
                sigma[v0:v1, u0:u1] = Y_SCALE * transfer_slope(linear) * sig / SCALE
            if bank is not None:
                y += bank.window(frame, rng).astype(np.float32) * sigma
            buffer[:height] = np.clip(np.rint(y), 0, 255).astype(np.uint8)
            if frame == 0:
                still = buffer[:height].copy()
            writer.write(buffer)
    bar.close()
    seconds = time.perf_counter() - started
    with atomic_path(out_dir / "truth_tags.csv") as tmp:
        truth.to_csv(tmp, index=False, float_format="%.12g")
    with atomic_path(out_dir / "truth_pose.csv") as tmp:
        pose.to_csv(tmp, index=False, float_format="%.12g")
    write_json_atomic(tag_set_to_dict(tags), out_dir / "tags.json")
    Calibration(camera, extra={"source": "vass render (true camera)"}).save(
        out_dir / "camera.json")
    still_path = out_dir / "floor.png"
    with atomic_path(still_path) as tmp:
        if not cv2.imwrite(str(tmp), still):
            raise InputError(f"cannot write {str(still_path)!r}")
    record = {"kind": "vass-render-tags", "video": video.name, "frames": frames,
              "fps": f"{clock.fps.numerator}/{clock.fps.denominator}",
              "clock_offset_s": clock.offset, "image_size": [width, height],
              "exposure_s": camera.intrinsics.exposure_time,
              "rolling_shutter_readout_s": camera.intrinsics.readout_time,
              "render_seconds": seconds, "samples": options.samples,
              "time_samples": options.time_samples,
              "arena": json.loads(json.dumps(arena.__dict__, default=list)),
              "robots": [r.name for r in robots],
              **({"command_line": extra} if extra else {})}
    write_json_atomic(record, out_dir / "render.json")
    return TagRenderResult(video=video, frames=frames, seconds=seconds, still=still_path)
