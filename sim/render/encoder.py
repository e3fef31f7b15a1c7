"""H.264 in MP4 through PyAV, GoPro-like, written atomically.

Settings and why (GoPro HERO5 Black records 2.7K30 as H.264 High profile at up to 60 Mbit/s,
4:2:0, BT.709):

- ``libx264`` in average-bitrate mode at 60 Mbit/s with a 60 Mbit/s VBV cap
  (``maxrate``/``bufsize``): a GoPro spends about its rate whatever the content, and constant
  quality (``crf``, optional) moved noise-free LED centres by up to 0.14 px.  The achieved
  bitrate is measured and recorded in ``render.json``.
- ``preset`` ultrafast with CABAC and 8x8 transforms put back (``x264_params``): a High
  profile CABAC stream like the camera's, without the motion search and B-frames that make
  ``veryfast`` slow.  At 60 Mbit/s of noisy 2.7K frames, on this project's 2-core machines,
  ``veryfast`` encodes ~5-6 frames/s, this ~20, plain ``ultrafast`` (CAVLC, Constrained
  Baseline) ~30; 20 frames/s is what lets ``vass demo`` render three 75 s runs in minutes.  At
  this bitrate the LED's centre moves by only a few hundredths of a pixel whichever preset is
  used (``benchmarks/bench_render.py`` prints the figure for the default).
- GOP of 15 frames (half a second) with B-frames, typical of cameras; yuv420p, BT.709, video
  range, tagged in the stream so decoders convert colours as intended.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from fractions import Fraction
from pathlib import Path

import av
import numpy as np

from vass_base.atomic import atomic_path
from vass_base.errors import InputError

# FFmpeg encoders of HEVC (H.265), as GoPro's HERO6 and later record it.
HEVC_ENCODERS = ("libx265", "hevc")


@dataclass(frozen=True)
class EncoderSettings:
    """x264 settings of the synthetic footage.

    Parameters
    ----------
    codec
        FFmpeg encoder name: ``libx264`` (H.264, default) or ``libx265`` (HEVC, 8 bit).
    preset
        x264 preset.
    x264_params
        Extra x264 options (``key=value:...``) applied over the preset; libx264 only.
    crf
        Constant rate factor (quality; lower is better).
    maxrate
        VBV maximum rate (bit/s); the camera's bitrate.
    gop
        Keyframe interval (frames).
    threads
        Encoder threads (0: as many as x264 likes).
    """

    codec: str = "libx264"
    preset: str = "ultrafast"
    x264_params: str = "cabac=1:8x8dct=1"
    crf: float | None = None
    maxrate: int = 60_000_000
    gop: int = 15
    threads: int = 0

    def __post_init__(self) -> None:
        if not self.maxrate > 0:
            raise InputError(f"the encoder's bit rate must be positive (bit/s), got "
                             f"{self.maxrate}")
        if self.gop < 1 or self.threads < 0:
            raise InputError(f"the keyframe interval must be >= 1 frame and the threads >= 0, "
                             f"got gop={self.gop}, threads={self.threads}")
        if self.crf is not None and not 0 <= self.crf <= 51:
            raise InputError(f"x264's CRF is between 0 and 51, got {self.crf}")

    def to_dict(self) -> dict:
        return asdict(self)


def yuv420p_frame(buffer: np.ndarray) -> av.VideoFrame:
    """A copy of a ``yuv420p`` buffer (1.5 H, W) uint8 as a BT.709, video-range frame."""
    frame = av.VideoFrame.from_ndarray(buffer, format="yuv420p")
    frame.color_range = av.video.reformatter.ColorRange.MPEG
    frame.colorspace = av.video.reformatter.Colorspace.ITU709
    return frame


def blank_yuv420p_frame(width: int, height: int
                        ) -> tuple[av.VideoFrame, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """A new BT.709, video-range ``yuv420p`` frame and writable views of its Y', Cb, Cr planes.

    The views (``(H, W)``, ``(H/2, W/2)``, ``(H/2, W/2)`` uint8) are the frame's own buffers, rows
    padded to the frame's line size: composing into them saves the copy of
    :func:`yuv420p_frame`.  Their content is undefined until written.
    """
    frame = av.VideoFrame(width, height, "yuv420p")
    frame.color_range = av.video.reformatter.ColorRange.MPEG
    frame.colorspace = av.video.reformatter.Colorspace.ITU709
    return frame, yuv420p_planes(frame)


def yuv420p_planes(frame: av.VideoFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Writable views of a ``yuv420p`` frame's Y', Cb, Cr planes (its buffers now: take them
    again after ``make_writable``)."""
    return tuple(np.frombuffer(plane, np.uint8).reshape(plane.height, plane.line_size)
                 [:, :plane.width] for plane in frame.planes)


class H264Writer:
    """An open MP4 file taking ``yuv420p`` buffers (1.5 H, W) uint8, one per frame.

    Frame n gets the presentation timestamp n / fps exactly (time base 1/fps).
    """

    def __init__(self, container: av.container.OutputContainer, stream: av.VideoStream) -> None:
        self.container = container
        self.stream = stream
        self.frames = 0

    def write(self, buffer: np.ndarray) -> None:
        """Encode one ``yuv420p`` buffer (1.5 H, W) uint8 as the next frame."""
        self.write_frame(yuv420p_frame(buffer))

    def write_frame(self, frame: av.VideoFrame) -> None:
        """Encode a frame made by :func:`yuv420p_frame` (its pts is set here)."""
        frame.pts = self.frames
        for packet in self.stream.encode(frame):
            self.container.mux(packet)
        self.frames += 1

    def flush(self) -> None:
        for packet in self.stream.encode():
            self.container.mux(packet)


@contextlib.contextmanager
def open_h264(path: str | Path, width: int, height: int, fps: Fraction,
              settings: EncoderSettings = EncoderSettings()) -> Iterator[H264Writer]:
    """Write an H.264 MP4 atomically: the file appears only when the context exits cleanly.

    Raises
    ------
    InputError
        If the output cannot be written or the encoder is not available.
    """
    with atomic_path(path) as tmp:
        try:
            container = av.open(str(tmp), mode="w", format="mp4")
        except OSError as exc:
            raise InputError(f"cannot write video {str(path)!r}: {exc}") from None
        try:
            try:
                stream = container.add_stream(settings.codec, rate=fps)
            except (ValueError, av.error.FFmpegError) as exc:
                raise InputError(f"video encoder {settings.codec!r} is not available ({exc})"
                                 ) from None
            stream.width, stream.height = width, height
            stream.pix_fmt = "yuv420p"
            stream.time_base = Fraction(1) / fps
            cc = stream.codec_context
            cc.color_range = av.video.reformatter.ColorRange.MPEG
            cc.colorspace = av.video.reformatter.Colorspace.ITU709
            cc.color_primaries = 1  # BT.709
            cc.color_trc = 1  # BT.709
            if settings.threads:
                cc.thread_count = settings.threads
            hevc = settings.codec in HEVC_ENCODERS
            options = {"preset": settings.preset, "maxrate": str(settings.maxrate),
                       "bufsize": str(settings.maxrate), "g": str(settings.gop),
                       "profile": "main" if hevc else "high"}
            if settings.x264_params and settings.codec == "libx264":
                options["x264-params"] = settings.x264_params
            if hevc:  # closed GOPs (chapters cut at keyframes), and x265 quiet on stderr
                options["x265-params"] = "log-level=error:open-gop=0"
            if settings.crf is None:
                stream.bit_rate = settings.maxrate
            else:
                options["crf"] = f"{settings.crf:g}"
            stream.options = options
            writer = H264Writer(container, stream)
            yield writer
            writer.flush()
        finally:
            container.close()
