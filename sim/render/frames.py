"""One video frame at a time: the static background, fresh noise, and the lights' neighbourhoods.

Per frame only what changes is computed: the noise (shifted views of pre-drawn fields, see
:mod:`sim.render.noise`) over the whole frame, and each light's linear light over the small
window it touches during the frame (:func:`sim.render.led.led_patch`), where the physical noise
of the brighter signal is drawn afresh.  Several lights (a scene's markers,
:class:`LightSource`, each with its own path, optics, colour and events) are painted together:
windows that overlap are merged, and over a merged window the lights' linear RGB is summed on
the background *before* the one noise draw and the transfer curve, as charge adds up in a pixel
before it is read.  The result is a 4:2:0 Y'CbCr buffer of shape (1.5 H, W), the layout PyAV's
``yuv420p`` frames take.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, replace

import cv2
import numpy as np

from calib.camera import Camera
from sim.render.dark_room import Background, DarkRoom, background_from_linear
from sim.render.exposure import ExposureSchedule
from sim.render.led import LedModel, SpotPatch, led_patch
from sim.render.noise import SCALE, NoiseBank
from sim.render.timing import VideoClock
from sim.render.truth import LedPath
from sim.render.yuv import rgb_to_ycbcr, subsample, transfer
from vass_base.errors import InputError


@dataclass(frozen=True)
class LedEvents:
    """What happens to the LED's light during the run.

    Parameters
    ----------
    occlusions
        Robot-time intervals (start, end) (s) during which the LED is hidden (a person or a
        cable in the way).  None by default.
    flicker_hz, flicker_depth
        Intensity modulation ``1 - depth (1 - cos 2 pi f T) / 2`` (T video time): a PWM-dimmed
        or mains-fed LED flickers, and with a rolling shutter that shows as bands.  Off (depth 0)
        by default: a battery-fed LED is steady.
    blink_period, blink_duty, blink_phase
        Blinking (a status light): lit for the first ``blink_duty`` of every ``blink_period``
        seconds of video time, shifted by ``blink_phase`` periods; period 0 (default): steady.
    """

    occlusions: tuple[tuple[float, float], ...] = ()
    flicker_hz: float = 0.0
    flicker_depth: float = 0.0
    blink_period: float = 0.0
    blink_duty: float = 0.5
    blink_phase: float = 0.0

    def __post_init__(self) -> None:
        for interval in self.occlusions:
            if len(interval) != 2 or not interval[1] > interval[0]:
                raise InputError(f"occlusion interval {interval} must be (start, end) with "
                                 "end > start (seconds of robot time)")
        if not 0 <= self.flicker_depth <= 1 or self.flicker_hz < 0:
            raise InputError("flicker depth must be in [0, 1] and its frequency >= 0 Hz")
        if not (self.blink_period >= 0 and 0 < self.blink_duty <= 1):
            raise InputError("blinking: period >= 0 s and 0 < duty <= 1 are required")

    def time_samples(self, robot_start: float, robot_end: float, exposure: float) -> int:
        """Time samples per exposure that resolve the flux's changes in ``[start, end]``: 16
        per flicker period, and 1/128 of the exposure when an occlusion starts or ends."""
        samples = 4
        if self.flicker_depth > 0 and self.flicker_hz > 0:
            samples = max(samples, int(np.ceil(16 * self.flicker_hz * exposure)))
        for start, end in self.occlusions:
            if robot_start <= start <= robot_end or robot_start <= end <= robot_end:
                samples = max(samples, 128)
        if self.blink_period > 0:
            samples = max(samples, 64)
        return samples

    def hidden(self, robot_time: np.ndarray) -> np.ndarray:
        """Whether the LED is hidden at robot times (bool, same shape)."""
        robot_time = np.asarray(robot_time, dtype=float)
        out = np.zeros(robot_time.shape, bool)
        for start, end in self.occlusions:
            out |= (robot_time >= start) & (robot_time < end)
        return out

    def flux_factor(self, video_time: np.ndarray, robot_time: np.ndarray) -> np.ndarray:
        """Relative LED flux at the given times (0 while hidden)."""
        factor = np.ones(np.shape(video_time))
        if self.flicker_depth > 0 and self.flicker_hz > 0:
            phase = 2 * np.pi * self.flicker_hz * np.asarray(video_time)
            factor = factor - self.flicker_depth * 0.5 * (1 - np.cos(phase))
        if self.blink_period > 0:
            cycle = np.mod(np.asarray(video_time) / self.blink_period + self.blink_phase, 1.0)
            factor = np.where(cycle < self.blink_duty, factor, 0.0)
        return np.where(self.hidden(robot_time), 0.0, factor)


@dataclass(frozen=True)
class LightSource:
    """One light the camera films: where it goes, its optics and colour, what happens to it.

    Parameters
    ----------
    path
        Its true path (robot clock; ``path.led`` is this light's position).
    model
        Its optics and colour (:func:`sim.render.led.marker_light_model`).
    events
        Its occlusions and flicker.
    """

    path: LedPath
    model: LedModel
    events: LedEvents = LedEvents()


def merged_windows(boxes: list[tuple[int, int, int, int]]) -> list[tuple[list[int], tuple]]:
    """Group overlapping windows ``(u0, v0, u1, v1)`` (end exclusive): each group's members and
    its bounding window, merged until no two groups overlap."""
    groups = [([i], box) for i, box in enumerate(boxes)]
    merged = True
    while merged:
        merged = False
        for a in range(len(groups)):
            for b in range(a + 1, len(groups)):
                (ia, ba), (ib, bb) = groups[a], groups[b]
                if ba[0] < bb[2] and bb[0] < ba[2] and ba[1] < bb[3] and bb[1] < ba[3]:
                    groups[a] = (ia + ib, (min(ba[0], bb[0]), min(ba[1], bb[1]),
                                           max(ba[2], bb[2]), max(ba[3], bb[3])))
                    del groups[b]
                    merged = True
                    break
            if merged:
                break
    return groups


# Static frames kept for as many exposure values (each ~90 MB at 2.7K; a schedule that
# returns to a value beyond these recomputes it, ~1 s).
_KEPT_STATICS = 4


@dataclass(frozen=True)
class _Static:
    """A static frame ready to compose: the background and its noise scales or its codes."""

    background: Background
    sy: np.ndarray | None
    scb: np.ndarray | None
    scr: np.ndarray | None
    quiet: np.ndarray | None

    @classmethod
    def of(cls, background: Background, noise: bool) -> _Static:
        if noise:
            return cls(background, background.sigma_y / SCALE, background.sigma_cb / SCALE,
                       background.sigma_cr / SCALE, None)
        width = background.y.shape[1]
        quiet = np.concatenate([cv2.convertScaleAbs(background.y),
                                cv2.convertScaleAbs(background.cb).reshape(-1, width),
                                cv2.convertScaleAbs(background.cr).reshape(-1, width)])
        return cls(background, None, None, None, quiet)


#: The last noise banks drawn: ((seed, height, width), (luma bank, chroma bank)).
_LAST_BANKS: list[tuple[tuple[int, int, int], tuple[NoiseBank, NoiseBank]]] = []


#: Held while the banks are drawn: a render that starts drawing them early on a thread of its
#: own (:func:`sim.render.footage.render_run`) and its composer, which needs them, draw once.
_BANKS_LOCK = threading.Lock()


def noise_banks(seed: int, height: int, width: int) -> tuple[NoiseBank, NoiseBank]:
    """The luma and chroma noise banks of a frame size and seed (drawn from the seed alone, so
    renders of several runs with one seed, as the demo's, draw them once; read-only).  Safe
    to call from several threads: the second waits for the first's draw."""
    key = (int(seed), int(height), int(width))
    with _BANKS_LOCK:
        for drawn, banks in _LAST_BANKS:
            if drawn == key:
                return banks
        rng = np.random.default_rng([seed, 1])
        banks = (NoiseBank.draw(height, width, rng),
                 NoiseBank.draw(height // 2, width // 2, rng))
        _LAST_BANKS[:] = [(key, banks)]
        return banks


class FrameComposer:
    """Builds frame n's Y'CbCr buffer from a precomputed background.

    Holds only immutable precomputed data (background, noise fields); frame n's random numbers
    come from ``(seed, n)``, so any frame can be rendered alone and the same frame twice is the
    same.
    """

    def __init__(self, camera: Camera, background: Background, room: DarkRoom, led: LedModel,
                 path: LedPath, clock: VideoClock, events: LedEvents, seed: int,
                 exposure: ExposureSchedule | None = None,
                 lights: tuple[LightSource, ...] | None = None,
                 camera_of: Callable[[int], Camera] | None = None,
                 background_of: Callable[[Camera], np.ndarray] | None = None,
                 post: Callable[[int, np.ndarray], None] | None = None) -> None:
        """``led``, ``path`` and ``events`` are the one LED of a run; ``lights``, when given,
        are every light of a scene instead (``led``, ``path``, ``events`` then name the first).

        ``camera_of`` gives frame n's camera when the camera moves (its lights are rendered
        through it, and the background is warped by ``background_of(camera)``, the 3 x 3
        homography from the nominal image to its); ``post`` processes frame n's finished Y'
        plane in place (in-camera sharpening, noise reduction)."""
        self.camera_of = camera_of
        self.background_of = background_of
        self.post = post
        self._moved: tuple[tuple, _Static] | None = None
        self.lights = (LightSource(path, led, events),) if lights is None else tuple(lights)
        if not self.lights:
            raise InputError("a frame needs at least one light")
        led, path, events = self.lights[0].model, self.lights[0].path, self.lights[0].events
        self.camera = camera
        self.exposure = exposure
        self.background = background
        self.room = room
        self.led = led
        self.path = path
        self.clock = clock
        self.events = events
        self.seed = seed
        width, height = camera.intrinsics.size
        self.width, self.height = width, height
        if room.noise:
            self.bank_y, self.bank_c = noise_banks(seed, height, width)
        # The static frame per light gain (1 = the nominal exposure), most recent last.
        self._statics: dict[float, _Static] = {1.0: _Static.of(background, room.noise)}

    def led_at(self, video_time: np.ndarray) -> np.ndarray:
        """LED position (..., 3) (m) at video times."""
        return self.path.led_at(self.clock.to_robot(video_time))

    def flux_at(self, video_time: np.ndarray) -> np.ndarray:
        return self.events.flux_factor(video_time, self.clock.to_robot(video_time))

    def compose(self, frame: int, out: np.ndarray | None = None) -> np.ndarray:
        """Frame ``frame``'s buffer (1.5 H, W) uint8: Y' rows, then Cb, then Cr."""
        h, w = self.height, self.width
        if out is None:
            out = np.empty((h * 3 // 2, w), np.uint8)
        self.compose_planes(frame, out[:h], out[h:h + h // 4].reshape(h // 2, w // 2),
                            out[h + h // 4:].reshape(h // 2, w // 2))
        return out

    def compose_planes(self, frame: int, y_plane: np.ndarray, cb_plane: np.ndarray,
                       cr_plane: np.ndarray) -> None:
        """Frame ``frame`` written into its three planes: Y' (H, W), Cb and Cr (H/2, W/2) uint8.

        The planes may be row-strided views (a ``VideoFrame``'s own buffers).
        """
        h = self.height
        rng = np.random.default_rng([self.seed, 2, frame])
        start = float(self.clock.frame_time(frame))
        camera, gain = self.frame_camera(start, frame)
        static = self._static(gain)
        if self.camera_of is not None:
            static = self._moved_static(static, gain, self.camera_of(frame))
        bg = static.background
        if self.room.noise:
            _noisy(bg.y, static.sy, self.bank_y.window(frame, rng), y_plane)
            _noisy(bg.cb, static.scb, self.bank_c.window(2 * frame, rng), cb_plane)
            _noisy(bg.cr, static.scr, self.bank_c.window(2 * frame + 1, rng), cr_plane)
        else:
            y_plane[:] = static.quiet[:h]
            cb_plane[:] = static.quiet[h:h + h // 4].reshape(cb_plane.shape)
            cr_plane[:] = static.quiet[h + h // 4:].reshape(cr_plane.shape)
        intr = camera.intrinsics
        span = intr.readout_time + intr.exposure_time
        patches = []
        for light in self.lights:
            patch = self._light_patch(light, camera, start, span, gain)
            if patch is not None:
                patches.append((patch, light.model.colour))
        if len(patches) == 1:
            self._paint_patch(patches[0][0], bg, rng, y_plane, cb_plane, cr_plane,
                              patches[0][1])
        elif patches:
            boxes = [(p.u0, p.v0, p.u0 + p.light.shape[1], p.v0 + p.light.shape[0])
                     for p, _ in patches]
            for members, (u0, v0, u1, v1) in merged_windows(boxes):
                light = np.zeros((v1 - v0, u1 - u0, 3))
                for k in members:
                    p, colour = patches[k]
                    ph, pw = p.light.shape
                    light[p.v0 - v0:p.v0 - v0 + ph, p.u0 - u0:p.u0 - u0 + pw] += (
                        p.light[..., None] * np.asarray(colour))
                self._paint_patch(SpotPatch(u0=u0, v0=v0, light=light), bg, rng, y_plane,
                                  cb_plane, cr_plane, None)
        if self.post is not None:
            self.post(frame, y_plane)

    def _moved_static(self, static: _Static, gain: float, moved: Camera) -> _Static:
        """The static frame as the moved camera sees it (the last one kept)."""
        if moved is self.camera or self.background_of is None:
            return static
        key = (round(float(gain), 9), id(moved))
        if self._moved is None or self._moved[0] != key:
            warped = warp_background(static.background, self.background_of(moved))
            self._moved = (key, _Static.of(warped, self.room.noise))
        return self._moved[1]

    def _light_patch(self, light: LightSource, camera: Camera, start: float, span: float,
                     gain: float) -> SpotPatch | None:
        """One light's linear light over its window in the frame stamped ``start``."""
        clock = self.clock
        samples = light.events.time_samples(float(clock.to_robot(start)),
                                            float(clock.to_robot(start + span)),
                                            camera.intrinsics.exposure_time)

        def led_at(video_time: np.ndarray) -> np.ndarray:
            return light.path.led_at(clock.to_robot(video_time))

        def flux_at(video_time: np.ndarray) -> np.ndarray:
            return light.events.flux_factor(video_time, clock.to_robot(video_time))

        patch = led_patch(camera, led_at, start, light.model, flux_at, min_samples=samples)
        if patch is not None and gain != 1.0:
            patch = SpotPatch(u0=patch.u0, v0=patch.v0, light=patch.light * gain)
        return patch

    def _static(self, gain: float) -> _Static:
        """The static frame with its light scaled by ``gain`` (every light of the room is
        collected for the frame's exposure); the last few gains are kept."""
        key = round(float(gain), 9)
        if key not in self._statics:
            if len(self._statics) >= _KEPT_STATICS:
                self._statics.pop(next(k for k in self._statics if k != 1.0))
            nominal = self._statics[1.0].background
            scaled = background_from_linear((nominal.linear * np.float32(key)), self.room)
            self._statics[key] = _Static.of(scaled, self.room.noise)
        return self._statics[key]

    def frame_camera(self, start: float, frame: int | None = None) -> tuple[Camera, float]:
        """The camera with the exposure of the frame stamped ``start`` (s) (and frame
        ``frame``'s pose when the camera moves), and the LED's light relative to the nominal
        exposure (charge is light x time)."""
        base = self.camera if self.camera_of is None or frame is None else self.camera_of(frame)
        if self.exposure is None:
            return base, 1.0
        nominal = self.camera.intrinsics.exposure_time
        exposure = float(self.exposure.at(start))
        camera = Camera(replace(base.intrinsics, exposure_time=exposure), base.pose)
        return camera, (exposure / nominal if nominal > 0 else 1.0)

    def _paint_patch(self, patch: SpotPatch, background: Background,
                     rng: np.random.Generator, y_plane: np.ndarray, cb_plane: np.ndarray,
                     cr_plane: np.ndarray, colour: tuple[float, float, float] | None) -> None:
        """Paint a window: background + light, one noise draw, transfer, 4:2:0.  ``colour``
        multiplies a (h, w) patch; None: the patch is already linear RGB (h, w, 3)."""
        ph, pw = patch.light.shape[:2]
        v0, u0 = patch.v0, patch.u0
        added = patch.light if colour is None else patch.light[..., None] * np.asarray(colour)
        linear = background.linear[v0:v0 + ph, u0:u0 + pw].astype(float) + added
        if self.room.noise:
            fw, rn = self.room.full_well, self.room.read_noise
            sigma = np.sqrt(np.maximum(linear, 0.0) * fw + rn * rn) / fw
            linear = linear + sigma * rng.standard_normal(linear.shape)
        y, cb, cr = rgb_to_ycbcr(transfer(linear))
        y_plane[v0:v0 + ph, u0:u0 + pw] = np.clip(np.rint(y), 0, 255).astype(np.uint8)
        cv0, cu0 = v0 // 2, u0 // 2
        ch, cw = ph // 2, pw // 2
        if ch and cw:
            cb_plane[cv0:cv0 + ch, cu0:cu0 + cw] = np.clip(
                np.rint(subsample(cb[:2 * ch, :2 * cw])), 0, 255).astype(np.uint8)
            cr_plane[cv0:cv0 + ch, cu0:cu0 + cw] = np.clip(
                np.rint(subsample(cr[:2 * ch, :2 * cw])), 0, 255).astype(np.uint8)


def warp_background(background: Background, homography: np.ndarray) -> Background:
    """The background seen through a camera whose image is ``homography`` (3 x 3, full-size
    pixels) of the nominal one (the floor plane's map; edges replicated)."""
    height, width = background.y.shape
    to_half = np.array([[0.5, 0.0, -0.25], [0.0, 0.5, -0.25], [0.0, 0.0, 1.0]])
    half = to_half @ homography @ np.linalg.inv(to_half)

    def warp(plane: np.ndarray, h: np.ndarray) -> np.ndarray:
        rows, cols = plane.shape[:2]
        return cv2.warpPerspective(plane, h, (cols, rows), flags=cv2.INTER_LINEAR,
                                   borderMode=cv2.BORDER_REPLICATE)

    return Background(linear=warp(background.linear, homography),
                      y=warp(background.y, homography), cb=warp(background.cb, half),
                      cr=warp(background.cr, half), sigma_y=warp(background.sigma_y, homography),
                      sigma_cb=warp(background.sigma_cb, half),
                      sigma_cr=warp(background.sigma_cr, half))


def _noisy(mean: np.ndarray, sigma_scaled: np.ndarray, unit: np.ndarray,
           out: np.ndarray) -> None:
    """out = round(mean + sigma * unit / SCALE), saturated to 0..255 (uint8).

    OpenCV rather than NumPy: vectorised mixed-type arithmetic, ~2.5x faster on a 2.7K plane.
    """
    value = cv2.multiply(unit, sigma_scaled, dtype=cv2.CV_32F)
    cv2.add(value, mean, dst=out, dtype=cv2.CV_8U)
