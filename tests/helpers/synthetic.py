"""Small synthetic dark-room clips with known truth, for the tracking tests.

The LED moves on a known path over the floor at the marker's height; a pinhole camera looking
down (``camera()``) maps it to pixels.  Each frame is rendered with the same physics as the
renderer's footage, at a size small enough for quick tests: a Gaussian spot, motion blur over
the exposure (the mean of ``substeps`` instants), a rolling shutter (row ``v`` is exposed from
``t0 + readout * v / H``), optional saturation, background noise, static or moving distractor
lights and occlusions.  The truth is the LED's centre at its row's capture time (mid-exposure),
found by fixed-point iteration on the row, as the renderer defines it.

Clips are encoded with PyAV (libx264) with any first timestamp, a variable frame rate, and extra
audio and data streams, as GoPro files have.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import av
import numpy as np
import pandas as pd

from calib import Calibration, Camera, Intrinsics, Pose

WIDTH, HEIGHT = 640, 360
CAMERA_HEIGHT = 3.0
MARKER_HEIGHT = 0.30


def camera(width: int = WIDTH, height: int = HEIGHT, focal: float = 600.0,
           readout: float = 0.010, exposure: float = 0.020, tilt_deg: float = 1.0,
           yaw_deg: float = 5.0) -> Calibration:
    """A slightly tilted pinhole camera 3 m above the floor (about 2.2 px per cm at 0.3 m)."""
    intr = Intrinsics(width, height, focal, focal, width / 2 - 0.5, height / 2 - 0.5,
                      readout_time=readout, exposure_time=exposure, name="synthetic")
    pose = Pose.looking_down(CAMERA_HEIGHT, tilt=np.radians(tilt_deg), tilt_azimuth=0.4,
                             yaw=np.radians(yaw_deg))
    return Calibration(Camera(intr, pose))


def circle_path(radius: float = 0.35, speed: float = 0.25, centre=(0.0, 0.0),
                phase: float = 0.0) -> Callable[[np.ndarray], np.ndarray]:
    """Floor path (m) of an LED on a circle at ``speed`` (m/s): ``t (s) -> (N, 2)``."""
    omega = speed / radius

    def path(t: np.ndarray) -> np.ndarray:
        a = phase + omega * np.asarray(t, dtype=float)
        return np.stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)], axis=-1)

    return path


@dataclass
class Light:
    """A distractor: a static or moving spot (pixel path), visible in frames [start, end)."""

    uv: Callable[[np.ndarray], np.ndarray]
    amplitude: float = 120.0
    sigma: float = 1.8
    start: int = 0
    end: int = 10 ** 9


@dataclass
class Scene:
    """What a synthetic clip shows.

    Times in seconds, lengths in metres on the floor, intensities in 8-bit DN.
    """

    calibration: Calibration = field(default_factory=camera)
    path: Callable[[np.ndarray], np.ndarray] = field(default_factory=circle_path)
    frames: int = 60
    frame_times: np.ndarray | None = None  # default: 29.97 fps from 0
    amplitude: float = 400.0  # peak of the unblurred spot (saturates above 255)
    sigma: float = 1.6  # px
    background: float = 16.0
    noise: float = 1.2
    substeps: int = 12
    lights: Sequence[Light] = ()
    occluded: Sequence[tuple[int, int]] = ()  # frame ranges [a, b) with the LED hidden
    seed: int = 0

    def times(self) -> np.ndarray:
        if self.frame_times is not None:
            return np.asarray(self.frame_times, dtype=float)
        return np.arange(self.frames) * 1001 / 30000

    def led_pixels(self, t: np.ndarray) -> np.ndarray:
        xy = self.path(t)
        xyz = np.concatenate([xy.reshape(-1, 2), np.full((xy.size // 2, 1), MARKER_HEIGHT)],
                             axis=1)
        return self.calibration.to_pixel(xyz)


def _spot(u: np.ndarray, v: np.ndarray, centres: np.ndarray, amplitude: float,
          sigma: float) -> np.ndarray:
    """Mean over instants of Gaussian spots: centres (K, R, 2) for rows v (R,), columns u (C,)."""
    du = u[None, None, :] - centres[:, :, 0:1]
    dv = v[None, :, None] - centres[:, :, 1:2]
    return amplitude * np.exp(-(du * du + dv * dv) / (2 * sigma * sigma)).mean(axis=0)


def render(scene: Scene) -> tuple[list[np.ndarray], pd.DataFrame]:
    """Frames (uint8 luma) and truth (``frame, frame_time, t, u, v, visible``)."""
    intr = scene.calibration.intrinsics
    width, height = intr.width, intr.height
    rng = np.random.default_rng(scene.seed)
    times = scene.times()
    frames, truth = [], []
    rows = np.arange(height, dtype=float)
    cols = np.arange(width, dtype=float)
    fractions = (np.arange(scene.substeps) + 0.5) / scene.substeps
    for k, t0 in enumerate(times):
        image = scene.background + rng.normal(0.0, scene.noise, (height, width))
        # True centre: the position at the capture time of its own row.
        v_star = height / 2.0
        for _ in range(20):
            tc = t0 + intr.capture_delay(v_star)
            uv = scene.led_pixels(np.array([tc]))[0]
            v_star = float(np.clip(uv[1], 0, height))
        visible = not any(a <= k < b for a, b in scene.occluded) and \
            0 <= uv[0] < width and 0 <= uv[1] < height
        truth.append((k, t0, float(tc), float(uv[0]), float(uv[1]), int(visible)))
        if visible:
            _add_spot(image, rows, cols, t0, intr, fractions, scene.led_pixels, uv,
                      scene.amplitude, scene.sigma)
        for light in scene.lights:
            if light.start <= k < light.end:
                centre = light.uv(np.array([t0]))[0]
                _add_spot(image, rows, cols, t0, intr, fractions, light.uv, centre,
                          light.amplitude, light.sigma)
        frames.append(np.clip(np.round(image), 0, 255).astype(np.uint8))
    return frames, pd.DataFrame(truth, columns=["frame", "frame_time", "t", "u", "v",
                                                "visible"])


def _add_spot(image, rows, cols, t0, intr, fractions, uv_of_t, centre, amplitude, sigma):
    half = int(np.ceil(6 * sigma + 12))
    v0, v1 = max(0, int(centre[1]) - half), min(len(rows), int(centre[1]) + half)
    u0, u1 = max(0, int(centre[0]) - half), min(len(cols), int(centre[0]) + half)
    if v1 <= v0 or u1 <= u0:
        return
    band = rows[v0:v1]
    start = t0 + intr.rolling_shutter_delay(band)
    instants = start[None, :] + fractions[:, None] * intr.exposure_time
    centres = uv_of_t(instants.ravel()).reshape(len(fractions), len(band), 2)
    image[v0:v1, u0:u1] += _spot(cols[u0:u1], band, centres, amplitude, sigma)


def static(u: float, v: float) -> Callable[[np.ndarray], np.ndarray]:
    """A pixel path that does not move."""
    return lambda t: np.tile([u, v], (np.size(t), 1)).astype(float)


def encode(frames: Sequence[np.ndarray], path: Path, frame_times: np.ndarray | None = None,
           time_base: Fraction = Fraction(1, 30000), first_pts: int = 0, crf: int = 12,
           audio: bool = False, data: bool = False, faststart: bool = True,
           preset: str = "veryfast", gop: int | None = None) -> Path:
    """Encode grey frames as H.264 (yuv420p) in an MP4.

    ``frame_times`` (s) become the PTS (in ``time_base``) after ``first_pts``; default 29.97 fps.
    ``audio`` adds a silent AAC track before the video (so the video is not stream 0), ``data``
    a timecode track and a binary data track, as GoPro files have.  ``gop``: a key frame every
    ``gop`` frames exactly (default: the encoder's choice).
    """
    height, width = frames[0].shape
    if frame_times is None:
        frame_times = np.arange(len(frames)) * 1001 / 30000
    pts = [first_pts + int(round(t / time_base)) for t in frame_times]
    options = {"movflags": "faststart"} if faststart else {}
    with av.open(str(path), "w", options=options) as out:
        sound = out.add_stream("aac", rate=48000) if audio else None
        video = out.add_stream("libx264", rate=Fraction(30000, 1001))
        video.width, video.height, video.pix_fmt = width, height, "yuv420p"
        video.codec_context.time_base = time_base
        video.options = {"crf": str(crf), "preset": preset}
        if gop is not None:
            video.options = {**video.options, "g": str(gop), "keyint_min": str(gop),
                             "sc_threshold": "0"}
        if data:
            video.metadata["timecode"] = "01:00:00:00"
            binary = out.add_data_stream("bin_data")
        for k, (image, p) in enumerate(zip(frames, pts, strict=True)):
            buffer = np.full((height * 3 // 2, width), 128, np.uint8)
            buffer[:height] = image
            frame = av.VideoFrame.from_ndarray(buffer, format="yuv420p")
            frame.pts = p
            frame.time_base = time_base
            for packet in video.encode(frame):
                out.mux(packet)
            if sound is not None:
                silence = av.AudioFrame.from_ndarray(np.zeros((1, 1602), np.float32),
                                                     format="fltp", layout="mono")
                silence.sample_rate = 48000
                silence.pts = k * 1602
                for packet in sound.encode(silence):
                    out.mux(packet)
            if data:
                packet = av.Packet(b"GPMF%04d" % k)
                packet.stream = binary
                packet.pts = packet.dts = k
                packet.time_base = Fraction(1001, 30000)
                out.mux(packet)
        for packet in video.encode():
            out.mux(packet)
        if sound is not None:
            for packet in sound.encode():
                out.mux(packet)
    return path
