"""What real footage has and the idealised render lacks, each with its exact truth.

Every effect is off by default (the default render is unchanged, byte for byte); each is a
frozen dataclass, gathered in :class:`Realism` (``RenderOptions.realism``):

- :class:`CompanionLight` -- a robot's own status LED at a fixed offset from its marker light in
  the robot's frame (it turns and moves rigidly with the robot), any colour, steady or blinking.
- :class:`StaticLight` -- a small reference light at a fixed floor position (an arena corner).
- :class:`GlossyFloor` -- each light's mirror image in a glossy floor: the light's point
  mirrored in the floor plane (z -> -z), dimmer by the floor's reflectance, blurred by its
  roughness, moving with the light.
- :class:`CameraMotion` -- a bump (the camera's pose changes by a small rotation and/or shift
  from a given time on), a slow sag (a steady rotation rate), and stabilisation-like per-frame
  warps (a small random rotation per frame, as electronic image stabilisation leaves).
- :class:`ImageProcessing` -- the camera's own processing of the luma: an unsharp mask (GoPro
  sharpening) and a motion-adaptive temporal noise reduction.

Truth: every extra light has a row per frame in ``truth_lights.csv`` (its true pixel at its own
row's mid-exposure, as ``truth_px.csv``'s), and the camera's pose per frame, when it moves, is in
``camera_motion.csv``; both are computed with the same per-frame camera the frame is rendered
with, so after a bump ``truth_px.csv`` is the new camera's projection.

Approximations (documented in ``docs/renderer.md``): the camera moves between frames, never
within one (a bump lands on a frame boundary); the dim background (floor, ambient, static
reflection) of a moved camera is the nominal background warped by the plane-induced homography
of the floor (fitted to projected floor points, so distortion is followed to a small fraction of
a pixel for sub-degree motions) -- the lights, whose truth matters, are rendered exactly through
the moved camera.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np
import pandas as pd

from calib.camera import Camera
from calib.pose import Pose
from sim.render.frames import LedEvents, LightSource
from sim.render.led import LIGHT_COLOURS, LedModel
from sim.render.truth import LedPath, frame_truth
from vass_base.errors import InputError

RGB = tuple[float, float, float]


def colour_rgb(colour: str | RGB) -> RGB:
    """Relative linear RGB of a colour name (:data:`sim.render.led.LIGHT_COLOURS`) or a triple."""
    if isinstance(colour, str):
        if colour not in LIGHT_COLOURS:
            raise InputError(f"light colour {colour!r} is not one of {', '.join(LIGHT_COLOURS)}")
        return LIGHT_COLOURS[colour]
    rgb = tuple(float(c) for c in colour)
    if len(rgb) != 3 or not all(c >= 0 for c in rgb) or max(rgb) <= 0:
        raise InputError(f"a light colour is three non-negative numbers, not all 0; got {colour}")
    return rgb  # type: ignore[return-value]


@dataclass(frozen=True)
class CompanionLight:
    """A robot's own indicator LED, beside its marker light.

    Parameters
    ----------
    offset
        Position relative to the marker light (its first light in a scene), in the robot's
        frame: forward, left, up (m).  ``(0.0, 0.012, 0.0)``: 12 mm to the left, ~6 px at 2.7K.
    colour
        A colour name or relative linear RGB (blue: the common status LED).
    peak
        Peak of its strongest channel, still, at 3 m (fraction of saturation).
    diameter
        Its emitter's diameter (m); an SMD indicator is ~3 mm.
    period, duty, phase
        Blinking: on for the first ``duty`` of every ``period`` seconds of video time, shifted
        by ``phase`` periods; ``period`` 0 is steady.
    """

    offset: tuple[float, float, float] = (0.0, 0.012, 0.0)
    colour: str | RGB = "blue"
    peak: float = 2.0
    diameter: float = 0.003
    period: float = 0.0
    duty: float = 0.5
    phase: float = 0.0

    def __post_init__(self) -> None:
        colour_rgb(self.colour)
        if not (len(self.offset) == 3 and self.peak > 0 and self.diameter >= 0
                and self.period >= 0 and 0 < self.duty <= 1):
            raise InputError("companion light: offset (forward, left, up) in m, peak > 0, "
                             "diameter >= 0, period >= 0 s and 0 < duty <= 1 are required")

    def model(self, base: LedModel) -> LedModel:
        rgb = colour_rgb(self.colour)
        return replace(base, diameter=self.diameter, colour=rgb, flux_scale=1.0,
                       brightness=self.peak / max(rgb))

    def events(self) -> LedEvents:
        return LedEvents(blink_period=self.period, blink_duty=self.duty,
                         blink_phase=self.phase)


@dataclass(frozen=True)
class StaticLight:
    """A small reference light that never moves (a lab's corner LED, an equipment LED).

    Parameters
    ----------
    x, y, z
        Its position in the floor frame (m).
    colour, peak, diameter
        As :class:`CompanionLight`'s.
    """

    x: float
    y: float
    z: float = 0.02
    colour: str | RGB = "white"
    peak: float = 2.0
    diameter: float = 0.005

    def __post_init__(self) -> None:
        colour_rgb(self.colour)
        if not (self.peak > 0 and self.diameter >= 0 and np.isfinite([self.x, self.y, self.z]
                                                                       ).all()):
            raise InputError("static light: a finite x, y, z (m), peak > 0 and diameter >= 0 "
                             "are required")

    def model(self, base: LedModel) -> LedModel:
        rgb = colour_rgb(self.colour)
        return replace(base, diameter=self.diameter, colour=rgb, flux_scale=1.0,
                       brightness=self.peak / max(rgb))

    def path(self) -> LedPath:
        """A still path (the renderer holds a path still outside its samples)."""
        xyz = np.array([[self.x, self.y, self.z]] * 2)
        return LedPath(t=np.array([-1e9, 1e9]), led=xyz, pose=np.zeros((2, 3)))


@dataclass(frozen=True)
class GlossyFloor:
    """A glossy floor's mirror image of every light.

    Parameters
    ----------
    reflectance
        Share of a light's flux the image carries (sealed or epoxy floors reflect a few % at
        the near-normal angles of an overhead camera).
    blur
        Roughness blur: the image is a spot of this diameter on the mirrored light's plane (m).
    """

    reflectance: float = 0.05
    blur: float = 0.03

    def __post_init__(self) -> None:
        if not (0 < self.reflectance < 1 and self.blur >= 0):
            raise InputError("glossy floor: 0 < reflectance < 1 and blur >= 0 m are required")

    def model(self, light: LedModel, focal_px: float) -> LedModel:
        """The mirror image's optics: wider, no bloom of its own, ``reflectance`` of the flux."""
        image = replace(light, diameter=light.diameter + self.blur, bloom_fraction=0.0)
        at_3m = np.array(3.0)
        spread = (light.spot_sigma(focal_px, at_3m) / image.spot_sigma(focal_px, at_3m)) ** 2
        share = self.reflectance * (1.0 - light.bloom_fraction)
        return replace(image, flux_scale=float(light.flux_scale * share * spread))

    @staticmethod
    def path(path: LedPath) -> LedPath:
        """The light's mirror point in the floor plane."""
        led = path.led * np.array([1.0, 1.0, -1.0])
        return LedPath(t=path.t, led=led, pose=path.pose)


def _rotation(rotvec_rad: np.ndarray) -> np.ndarray:
    return cv2.Rodrigues(np.asarray(rotvec_rad, dtype=float).reshape(3, 1))[0]


@dataclass(frozen=True)
class CameraMotion:
    """How the camera moves during the run (video time).

    Rotations are rotation vectors in the camera's frame (x right, y down, z the optical axis;
    degrees): about x tilts the image up/down, about y left/right, about z rolls it.  A
    rotation of ``a`` degrees about x or y moves the image by ~``fx * a * pi / 180`` px.

    Parameters
    ----------
    bump_time
        Video time (s) of a knock: from the first frame stamped at or after it, the camera is
        turned by ``bump_rotation`` and moved by ``bump_shift``.  None: no bump.
    bump_rotation
        The knock's rotation (deg, camera frame).
    bump_shift
        The knock's shift of the optical centre (m, floor frame).
    sag_rate
        A steady rotation from video time 0 (deg per minute, camera frame): a sagging mount.
    jitter
        Standard deviation (deg) of an independent random rotation per frame about each of
        the camera's x and y axes, and ``jitter_roll`` about z: the residual warp of electronic
        stabilisation.  0: none.
    jitter_roll
        As ``jitter``, about the optical axis (deg).
    seed
        Seed of the jitter.
    """

    bump_time: float | None = None
    bump_rotation: tuple[float, float, float] = (0.04, 0.0, 0.0)
    bump_shift: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sag_rate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    jitter: float = 0.0
    jitter_roll: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.bump_time is not None and not self.bump_time >= 0:
            raise InputError(f"the bump's time must be >= 0 s of video, got {self.bump_time}")
        if not (self.jitter >= 0 and self.jitter_roll >= 0):
            raise InputError("stabilisation jitter must be >= 0 degrees")
        if not (len(self.bump_rotation) == 3 and len(self.bump_shift) == 3
                and len(self.sag_rate) == 3):
            raise InputError("bump rotation, bump shift and sag rate take three numbers each")

    @property
    def moves(self) -> bool:
        return (self.bump_time is not None or any(self.sag_rate) or self.jitter > 0
                or self.jitter_roll > 0)

    def bump_frame(self, frame_times: np.ndarray) -> int | None:
        """The first frame the bump applies to (None: no bump, or after the last frame)."""
        if self.bump_time is None:
            return None
        after = np.flatnonzero(np.asarray(frame_times) >= self.bump_time - 1e-9)
        return int(after[0]) if len(after) else None

    def offsets(self, frames: np.ndarray, frame_times: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """Per frame: the rotation vector (N, 3) (rad, camera frame) and the optical centre's
        shift (N, 3) (m, floor frame) from the nominal camera (the jitter drawn per frame from
        ``(seed, frame)``, so any frame's pose is known alone)."""
        frames = np.asarray(frames, dtype=int)
        times = np.asarray(frame_times, dtype=float)
        rot = np.zeros((len(frames), 3))
        shift = np.zeros((len(frames), 3))
        if any(self.sag_rate):
            rot += np.radians(np.asarray(self.sag_rate))[None] * (times[:, None] / 60.0)
        if self.bump_time is not None:
            after = times >= self.bump_time - 1e-9
            rot[after] += np.radians(np.asarray(self.bump_rotation))
            shift[after] += np.asarray(self.bump_shift, dtype=float)
        if self.jitter > 0 or self.jitter_roll > 0:
            sd = np.radians([self.jitter, self.jitter, self.jitter_roll])
            for n, frame in enumerate(frames):
                rot[n] += sd * np.random.default_rng([self.seed, 7, int(frame)]).standard_normal(3)
        return rot, shift

    def camera(self, camera: Camera, rotvec: np.ndarray, shift: np.ndarray) -> Camera:
        """The camera turned by ``rotvec`` (rad, camera frame) about its optical centre and
        moved by ``shift`` (m, floor frame)."""
        if not np.any(rotvec) and not np.any(shift):
            return camera
        rotation = _rotation(rotvec) @ camera.pose.rotation
        position = camera.pose.position + np.asarray(shift, dtype=float)
        return Camera(camera.intrinsics, Pose(rotation, -rotation @ position))


def floor_homography(nominal: Camera, moved: Camera) -> np.ndarray:
    """The homography (3 x 3) taking the nominal image's floor pixels to the moved camera's:
    fitted to a lattice of floor points seen by both (distortion included, to first order)."""
    width, height = nominal.intrinsics.size
    uu, vv = np.meshgrid(np.linspace(0, width - 1, 9), np.linspace(0, height - 1, 7))
    uv = np.stack([uu.ravel(), vv.ravel()], axis=1)
    floor = nominal.to_plane(uv, 0.0)
    moved_uv = moved.project(floor)
    good = np.isfinite(moved_uv).all(axis=1) & np.isfinite(floor).all(axis=1)
    h, _ = cv2.findHomography(uv[good], moved_uv[good], 0)
    return h


@dataclass(frozen=True)
class ImageProcessing:
    """The camera's processing of the luma plane (after the sensor, before the encoder).

    Parameters
    ----------
    sharpen
        Unsharp-mask amount: Y' + amount (Y' - blur(Y')); 0 off.  GoPro's default sharpening
        is strong (halos of a few code values round tape edges).
    sharpen_sigma
        Standard deviation of the mask's blur (px of the output image).
    denoise
        Temporal noise reduction: the share (0..1) of the previous output frame blended in
        where the frame differs from it by less than ``denoise_threshold`` (a still pixel); a
        moving light differs by far more and is not blended (no trail).  0 off.
    denoise_threshold
        The stillness threshold (Y' code values).
    """

    sharpen: float = 0.0
    sharpen_sigma: float = 1.0
    denoise: float = 0.0
    denoise_threshold: float = 6.0

    def __post_init__(self) -> None:
        if not (self.sharpen >= 0 and self.sharpen_sigma > 0 and 0 <= self.denoise < 1
                and self.denoise_threshold > 0):
            raise InputError("image processing: sharpen >= 0, sharpen_sigma > 0 px, "
                             "0 <= denoise < 1 and denoise_threshold > 0 are required")

    @property
    def active(self) -> bool:
        return self.sharpen > 0 or self.denoise > 0


class LumaProcessor:
    """Applies :class:`ImageProcessing` frame after frame (the noise reduction remembers the
    previous output; it starts afresh when a frame does not follow the last one)."""

    def __init__(self, processing: ImageProcessing) -> None:
        self.processing = processing
        self._last: tuple[int, np.ndarray] | None = None

    def __call__(self, frame: int, y_plane: np.ndarray) -> None:
        p = self.processing
        y = y_plane.astype(np.float32)
        if p.sharpen > 0:
            blur = cv2.GaussianBlur(y, (0, 0), p.sharpen_sigma)
            y = y + np.float32(p.sharpen) * (y - blur)
        if p.denoise > 0 and self._last is not None and self._last[0] == frame - 1:
            previous = self._last[1]
            still = np.abs(y - previous) < p.denoise_threshold
            y = np.where(still, y + np.float32(p.denoise) * (previous - y), y)
        if p.denoise > 0:
            self._last = (frame, y)
        np.copyto(y_plane, np.clip(np.rint(y), 0, 255).astype(np.uint8))


@dataclass(frozen=True)
class Realism:
    """Real footage's effects (all off by default).

    Parameters
    ----------
    companions
        Each robot's own status lights (beside its marker light).
    static_lights
        Reference lights at fixed floor positions.
    glossy
        A glossy floor's moving mirror image of every light, or None.
    motion
        The camera's motion, or None.
    processing
        In-camera sharpening and temporal noise reduction, or None.
    """

    companions: tuple[CompanionLight, ...] = ()
    static_lights: tuple[StaticLight, ...] = ()
    glossy: GlossyFloor | None = None
    motion: CameraMotion | None = None
    processing: ImageProcessing | None = None

    @property
    def active(self) -> bool:
        return bool(self.companions or self.static_lights or self.glossy is not None
                    or (self.motion is not None and self.motion.moves)
                    or (self.processing is not None and self.processing.active))


@dataclass(frozen=True)
class ExtraLight:
    """A light beside the marker lights.

    Parameters
    ----------
    name
        Its name in ``truth_lights.csv`` (``companion0``, ``static1``, ``alpha.reflection``).
    kind
        ``companion``, ``static`` or ``reflection``.
    robot
        The robot it rides on ("" for a light of the room).
    source
        Its path and emission.
    """

    name: str
    kind: str
    robot: str
    source: LightSource


def companion_path(marker: LedPath, offset: tuple[float, float, float]) -> LedPath:
    """A light at ``offset`` (forward, left, up; m) from a marker light in the robot's frame."""
    theta = marker.pose[:, 2]
    c, s = np.cos(theta), np.sin(theta)
    dx, dy, dz = offset
    led = marker.led + np.stack([c * dx - s * dy, s * dx + c * dy, np.full(len(c), dz)],
                                axis=1)
    return LedPath(t=marker.t, led=led, pose=marker.pose)


def extra_lights(realism: Realism, markers: list[tuple[str, int, LightSource]],
                 base: LedModel, focal_px: float) -> list[ExtraLight]:
    """The companions (per robot, beside its first marker light), the static lights, and the
    glossy floor's images of every light (markers, companions and static lights alike).

    Parameters
    ----------
    realism
        The effects.
    markers
        ``(robot, index, source)`` of every marker light (one ``("", 0, ...)`` for a run).
    base
        The white marker light the others' optics derive from (bloom, PSF).
    focal_px
        The camera's focal length (px), for the glossy images' blur.
    """
    out: list[ExtraLight] = []
    firsts = {}
    for robot, _, source in markers:
        firsts.setdefault(robot, source)
    for robot, source in firsts.items():
        for k, companion in enumerate(realism.companions):
            # what hides the marker light (a person, a cable) hides its companion too
            events = replace(companion.events(), occlusions=source.events.occlusions)
            out.append(ExtraLight(f"companion{k}", "companion", robot, LightSource(
                companion_path(source.path, companion.offset), companion.model(base), events)))
    for k, light in enumerate(realism.static_lights):
        out.append(ExtraLight(f"static{k}", "static", "", LightSource(light.path(),
                                                                      light.model(base))))
    if realism.glossy is not None:
        originals = [(f"marker{k}", robot, s) for robot, k, s in markers] + [
            (e.name, e.robot, e.source) for e in out]
        for name, robot, s in originals:
            out.append(ExtraLight(f"{name}.reflection", "reflection", robot, LightSource(
                GlossyFloor.path(s.path), realism.glossy.model(s.model, focal_px), s.events)))
    return out


def frame_cameras(camera: Camera, motion: CameraMotion | None, frames: np.ndarray,
                  frame_times: np.ndarray) -> tuple[list[Camera], np.ndarray, np.ndarray]:
    """Each frame's camera, rotation vector (rad) and shift (m) (the nominal one without
    motion)."""
    frames = np.asarray(frames, dtype=int)
    if motion is None or not motion.moves:
        zeros = np.zeros((len(frames), 3))
        return [camera] * len(frames), zeros, zeros
    rot, shift = motion.offsets(frames, frame_times)
    cameras, last_key, last = [], None, camera
    for r, s in zip(rot, shift, strict=True):
        key = (tuple(r), tuple(s))
        if key != last_key:
            last, last_key = motion.camera(camera, r, s), key
        cameras.append(last)
    return cameras, rot, shift


def moving_frame_truth(cameras: list[Camera], path: LedPath, clock, frames: np.ndarray,
                       exposures: np.ndarray | None = None) -> pd.DataFrame:
    """:func:`sim.render.truth.frame_truth` with each frame's own camera (runs of frames that
    share a camera are computed together)."""
    frames = np.asarray(frames, dtype=int)
    if all(c is cameras[0] for c in cameras):
        return frame_truth(cameras[0], path, clock, frames, exposures=exposures)
    parts, start = [], 0
    for end in range(1, len(frames) + 1):
        if end == len(frames) or cameras[end] is not cameras[start]:
            parts.append(frame_truth(cameras[start], path, clock, frames[start:end],
                                     exposures=None if exposures is None
                                     else exposures[start:end]))
            start = end
    return pd.concat(parts, ignore_index=True)


def lights_truth(extras: list[ExtraLight], cameras: list[Camera], clock, frames: np.ndarray,
                 exposures: np.ndarray | None, exposure_s: float) -> pd.DataFrame:
    """``truth_lights.csv``: per frame per extra light ``frame, t, light, kind, robot, u, v,
    visible, on, x, y, z`` -- ``on`` the share of its exposure it was lit (blinking), ``x, y,
    z`` its true position (a reflection's: the mirror point, z < 0)."""
    tables = []
    for extra in extras:
        table = moving_frame_truth(cameras, extra.source.path, clock, frames, exposures)
        t = table["t"].to_numpy()
        robot_t = clock.to_robot(t)
        xyz = extra.source.path.led_at(robot_t)
        half = 0.5 * (np.full(len(t), exposure_s) if exposures is None else exposures)
        tau = np.linspace(-1.0, 1.0, 65)[None, :] * half[:, None] + t[:, None]
        on = extra.source.events.flux_factor(tau, clock.to_robot(tau)).mean(axis=1)
        tables.append(pd.DataFrame({
            "frame": table["frame"], "t": t, "light": extra.name, "kind": extra.kind,
            "robot": extra.robot, "u": table["u"], "v": table["v"],
            "visible": (table["visible_in_image"].to_numpy() & (on > 0)).astype(int),
            "on": on, "x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2]}))
    out = pd.concat(tables, ignore_index=True)
    order = {e.name + "|" + e.robot: i for i, e in enumerate(extras)}
    out["_k"] = (out["light"] + "|" + out["robot"]).map(order)
    return out.sort_values(["frame", "_k"], kind="stable").drop(columns="_k").reset_index(
        drop=True)


def motion_table(camera: Camera, cameras: list[Camera], rot: np.ndarray, shift: np.ndarray,
                 frames: np.ndarray, frame_times: np.ndarray) -> pd.DataFrame:
    """``camera_motion.csv``: per frame the rotation vector (rad, camera frame) and shift (m,
    floor frame) from ``camera.json``'s camera, and the resulting image shift of the image
    centre's floor point (px)."""
    width, height = camera.intrinsics.size
    centre = np.array([[0.5 * (width - 1), 0.5 * (height - 1)]])
    floor = camera.to_plane(centre, 0.0)
    moved = np.array([c.project(floor)[0] for c in cameras]) if len(cameras) else np.zeros(
        (0, 2))
    return pd.DataFrame({"frame": frames, "t": frame_times, "rx": rot[:, 0], "ry": rot[:, 1],
                         "rz": rot[:, 2], "dx": shift[:, 0], "dy": shift[:, 1],
                         "dz": shift[:, 2], "du": moved[:, 0] - centre[0, 0],
                         "dv": moved[:, 1] - centre[0, 1]})


def motion_record(motion: CameraMotion, table: pd.DataFrame) -> dict:
    """``render.json``'s ``camera_motion``: the bump (time, frame, rotation, shift, image
    shift), the sag and the jitter."""
    times = table["t"].to_numpy()
    record: dict = {"sag_deg_per_min": list(motion.sag_rate),
                    "jitter_deg": motion.jitter, "jitter_roll_deg": motion.jitter_roll,
                    "per_frame": "camera_motion.csv"}
    frame = motion.bump_frame(times)
    if motion.bump_time is not None:
        record["bump"] = {"time_s": motion.bump_time, "frame": frame,
                          "frame_time_s": None if frame is None else float(times[frame]),
                          "rotation_deg": list(motion.bump_rotation),
                          "shift_m": list(motion.bump_shift)}
        if frame is not None and frame > 0:
            step = table.iloc[frame][["du", "dv"]].to_numpy(float) - table.iloc[frame - 1][
                ["du", "dv"]].to_numpy(float)
            record["bump"]["image_shift_px"] = [float(step[0]), float(step[1])]
    return record
