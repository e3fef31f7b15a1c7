"""Small synthetic colour clips of robots carrying two-light markers, with known truth.

Each robot follows a pose path ``t -> (x, y, theta)`` (m, rad); its lights sit at the marker's
body-frame offsets and heights.  A light is drawn in linear RGB as a bright Gaussian core (its
weakest channel still clipping, so the core is white) plus a wide glare halo that carries the
colour, through the sRGB curve to BT.709 video-range Y'CbCr, chroma averaged 2 x 2 (4:2:0),
and encoded as H.264.  Each light is drawn where it is at the capture time of its own row
(rolling shutter), which is what the truth gives (no smear within the exposure: the centroid of
a uniformly moving spot is its mid-exposure position anyway).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import av
import numpy as np
import pandas as pd

from calib import Calibration
from vass.markers import MarkerSet, marker_set_from_dict

#: Relative linear RGB of each colour after white balance (a camera's filters leak).
RGB = {"red": (1.0, 0.18, 0.10), "green": (0.20, 1.0, 0.30), "blue": (0.12, 0.25, 1.0),
       "white": (1.0, 1.0, 1.0)}

PosePath = Callable[[np.ndarray], np.ndarray]


def two_robot_marker(alpha=("red", "blue"), beta=("green", "white"), spacing: float = 0.25,
                     height: float = 0.30) -> MarkerSet:
    """Two robots, front and rear light ``spacing`` apart on the body x axis."""
    def robot(name, colours):
        return {"name": name, "lights": [
            {"colour": colours[0], "x": spacing / 2, "y": 0.0, "z": height},
            {"colour": colours[1], "x": -spacing / 2, "y": 0.0, "z": height}]}
    return marker_set_from_dict({"robots": [robot("alpha", alpha), robot("beta", beta)]})


def circle_pose(centre=(0.0, 0.0), radius: float = 0.45, speed: float = 0.25,
                phase: float = 0.0, direction: float = 1.0) -> PosePath:
    """Driving on a circle (counter-clockwise for ``direction`` 1), heading along the path."""
    omega = direction * speed / radius

    def pose(t: np.ndarray) -> np.ndarray:
        a = phase + omega * np.asarray(t, dtype=float)
        x = centre[0] + radius * np.cos(a)
        y = centre[1] + radius * np.sin(a)
        theta = a + direction * np.pi / 2
        return np.stack([x, y, theta], axis=-1)
    return pose


def line_pose(start=(0.0, 0.0), heading: float = 0.0, speed: float = 0.25) -> PosePath:
    """Driving straight from ``start`` (m) along ``heading`` (rad) at ``speed`` (m/s)."""
    def pose(t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return np.stack([start[0] + speed * np.cos(heading) * t,
                         start[1] + speed * np.sin(heading) * t,
                         np.full(t.shape, heading)], axis=-1)
    return pose


def size_marker(spacing: float = 0.25, height: float = 0.30) -> MarkerSet:
    """One robot with a large front light and a small rear one (a monochrome set-up)."""
    return marker_set_from_dict({"robots": [{"name": "solo", "lights": [
        {"size": "large", "x": spacing / 2, "y": 0.0, "z": height},
        {"size": "small", "x": -spacing / 2, "y": 0.0, "z": height}]}]})


#: A large light's flux and size relative to a small one's (a 20 mm diffuser against 10 mm).
LARGE_FLUX, LARGE_SIGMA = 4.0, 1.6


@dataclass
class MarkerClip:
    """A clip to render: camera, marker, each robot's pose path, and the sensor."""

    calibration: Calibration
    marker: MarkerSet
    poses: dict[str, PosePath]
    frames: int = 90
    fps: Fraction = Fraction(30000, 1001)
    core_sigma: float = 1.2
    brightness: float = 30.0  # peak linear value of the core (full well = 1)
    halo_fraction: float = 0.06
    halo_sigma: float = 4.0
    background: float = 0.004  # linear floor level
    noise: float = 0.002  # linear noise per channel
    hidden: dict[tuple[str, int], tuple[int, int]] = field(default_factory=dict)
    seed: int = 0

    def light_xyz(self, robot: str, index: int, t: np.ndarray) -> np.ndarray:
        light = next(r for r in self.marker.robots if r.name == robot).lights[index]
        p = self.poses[robot](t)
        c, s = np.cos(p[..., 2]), np.sin(p[..., 2])
        return np.stack([p[..., 0] + c * light.x - s * light.y,
                         p[..., 1] + s * light.x + c * light.y,
                         np.full(np.shape(t), light.z)], axis=-1)


def _srgb(linear: np.ndarray) -> np.ndarray:
    linear = np.clip(linear, 0.0, 1.0)
    return np.where(linear <= 0.0031308, 12.92 * linear,
                    1.055 * np.power(np.maximum(linear, 0.0031308), 1 / 2.4) - 0.055)


def _ycbcr420(rgb_linear: np.ndarray) -> np.ndarray:
    e = _srgb(rgb_linear)
    y = 0.2126 * e[..., 0] + 0.7152 * e[..., 1] + 0.0722 * e[..., 2]
    cb = (e[..., 2] - y) / 1.8556
    cr = (e[..., 0] - y) / 1.5748
    h, w = y.shape
    out = np.empty((h * 3 // 2, w), np.uint8)
    out[:h] = np.clip(np.rint(16 + 219 * y), 0, 255)
    sub = [(128 + 224 * c).reshape(h // 2, 2, w // 2, 2).mean(axis=(1, 3)) for c in (cb, cr)]
    out[h:h + h // 4] = np.clip(np.rint(sub[0]), 0, 255).reshape(-1, w)
    out[h + h // 4:] = np.clip(np.rint(sub[1]), 0, 255).reshape(-1, w)
    return out


def render_clip(clip: MarkerClip, path: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Encode the clip to ``path``; returns the per-light truth (``frame, robot, light, t, u,
    v, x, y, visible``) and the per-robot truth (``frame, robot, t, x, y, theta``, at the mean
    of its lights' capture times)."""
    intr = clip.calibration.intrinsics
    width, height = intr.size
    rng = np.random.default_rng(clip.seed)
    rows = np.arange(height, dtype=float)[:, None]
    cols = np.arange(width, dtype=float)[None, :]
    light_rows, pose_rows = [], []
    period = 1.0 / float(clip.fps)
    with av.open(str(path), "w") as out:
        stream = out.add_stream("libx264", rate=clip.fps)
        stream.width, stream.height, stream.pix_fmt = width, height, "yuv420p"
        stream.options = {"crf": "12", "preset": "veryfast"}
        for k in range(clip.frames):
            t0 = k * period
            image = clip.background + rng.normal(0.0, clip.noise, (height, width, 3))
            for robot in clip.marker.robots:
                times = []
                for j, light in enumerate(robot.lights):
                    v_star = height / 2.0
                    for _ in range(10):
                        tc = t0 + intr.capture_delay(v_star)
                        uv = clip.calibration.to_pixel(clip.light_xyz(robot.name, j,
                                                                      np.array([tc])))[0]
                        v_star = float(np.clip(uv[1], 0, height - 1))
                    a, b = clip.hidden.get((robot.name, j), (0, 0))
                    visible = not (a <= k < b) and 0 <= uv[0] < width and 0 <= uv[1] < height
                    xyz = clip.light_xyz(robot.name, j, np.array([tc]))[0]
                    light_rows.append((k, robot.name, j, tc, uv[0], uv[1], xyz[0], xyz[1],
                                       int(visible)))
                    times.append(tc)
                    if visible:
                        rgb = RGB[light.colour or "white"]
                        flux, size = (LARGE_FLUX, LARGE_SIGMA) if light.size == "large" \
                            else (1.0, 1.0)
                        _paint(image, rows, cols, uv, rgb, clip, flux, size)
                tm = float(np.mean(times))
                pose = clip.poses[robot.name](np.array([tm]))[0]
                pose_rows.append((k, robot.name, tm, pose[0], pose[1], pose[2]))
            frame = av.VideoFrame.from_ndarray(_ycbcr420(image), format="yuv420p")
            frame.pts = k
            frame.time_base = 1 / clip.fps
            for packet in stream.encode(frame):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)
    lights = pd.DataFrame(light_rows, columns=["frame", "robot", "light", "t", "u", "v", "x",
                                               "y", "visible"])
    poses = pd.DataFrame(pose_rows, columns=["frame", "robot", "t", "x", "y", "theta"])
    return lights, poses


def _paint(image, rows, cols, uv, rgb, clip: MarkerClip, flux: float = 1.0,
           size: float = 1.0) -> None:
    half = int(np.ceil(5 * clip.halo_sigma)) + 2
    u0, u1 = max(0, int(uv[0]) - half), min(image.shape[1], int(uv[0]) + half)
    v0, v1 = max(0, int(uv[1]) - half), min(image.shape[0], int(uv[1]) + half)
    du = cols[:, u0:u1] - uv[0]
    dv = rows[v0:v1] - uv[1]
    r2 = du * du + dv * dv
    core_sigma = clip.core_sigma * size
    core = np.exp(-r2 / (2 * core_sigma ** 2))
    halo = clip.halo_fraction * (core_sigma / clip.halo_sigma) ** 2 * np.exp(
        -r2 / (2 * clip.halo_sigma ** 2))
    light = clip.brightness * flux / size ** 2 * (core + halo)
    image[v0:v1, u0:u1] += light[..., None] * np.asarray(rgb)
