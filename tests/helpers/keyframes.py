"""Recording-test footage: grey frames encoded as H.264 or HEVC with a fixed keyframe interval,
and the truth of a circle run for ``vass render`` (shared by tests/video; formerly in its
conftest, which test modules must not import)."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import av
import numpy as np


def encode_with_keyframes(frames: list[np.ndarray], path: Path, gop: int = 10,
                          codec: str = "libx264", bits: int = 8,
                          rate: Fraction = Fraction(30000, 1001)) -> Path:
    """Grey frames as H.264 or HEVC (8 or 10 bit luma: 10-bit codes are the 8-bit ones x 4),
    at ``rate`` with frame k at pts k (time base 1/rate), a keyframe every ``gop`` frames."""
    height, width = frames[0].shape
    with av.open(str(path), "w") as out:
        video = out.add_stream(codec, rate=rate)
        video.width, video.height = width, height
        video.pix_fmt = "yuv420p10le" if bits == 10 else "yuv420p"
        video.options = {"crf": "12", "preset": "veryfast", "g": str(gop),
                         "keyint_min": str(gop), "sc_threshold": "0"}
        if codec == "libx265":
            video.options = {**video.options, "x265-params": "log-level=error:open-gop=0"}
        for k, image in enumerate(frames):
            frame = _yuv_frame(image, bits)
            frame.pts = k
            for packet in video.encode(frame):
                out.mux(packet)
        for packet in video.encode():
            out.mux(packet)
    return path


def _yuv_frame(image: np.ndarray, bits: int) -> av.VideoFrame:
    height, width = image.shape
    if bits == 8:
        buffer = np.full((height * 3 // 2, width), 128, np.uint8)
        buffer[:height] = image
        return av.VideoFrame.from_ndarray(buffer, format="yuv420p")
    frame = av.VideoFrame(width, height, "yuv420p10le")
    planes = (image.astype(np.uint16) * 4, np.full((height // 2, width // 2), 512, np.uint16),
              np.full((height // 2, width // 2), 512, np.uint16))
    for plane, data in zip(frame.planes, planes, strict=True):
        view = np.frombuffer(plane, np.uint16).reshape(-1, plane.line_size // 2)
        view[:data.shape[0], :data.shape[1]] = data
    return frame


def write_circle_truth(folder: Path, seconds: float = 4.0, speed: float = 0.25) -> Path:
    """A truth.csv of a 1 m circle at ``speed`` m/s, LED 0.1 m ahead and 0.3 m up, 1 kHz."""
    import pandas as pd

    folder.mkdir(parents=True, exist_ok=True)
    t = np.arange(0.0, seconds + 1e-9, 0.001)
    x, y, theta = np.cos(speed * t), np.sin(speed * t), speed * t + np.pi / 2
    pd.DataFrame({"t": t, "x": x, "y": y, "theta": theta,
                  "led_x": x + 0.1 * np.cos(theta), "led_y": y + 0.1 * np.sin(theta),
                  "led_z": np.full_like(t, 0.3)}).to_csv(folder / "truth.csv", index=False)
    return folder
