"""Decode a video's luma plane, frame by frame, with presentation times from the stream.

The tracker needs brightness only, so each frame is handed over as a zero-copy view of the
decoder's Y plane (``frame.planes[0]`` with its line stride): no colour conversion and no copy.
Measured on 2.7K H.264 at 60 Mbit/s, ``to_ndarray(format="gray")`` costs ~2 ms per frame (a
swscale pass and a copy) while the plane view costs nothing, see ``benchmarks/bench_track.py``.

Times are ``pts * time_base`` of each decoded frame (exact for 30000/1001 fps, variable frame
rates and streams whose first timestamp is not zero).  A file that stops decoding part-way
(truncated, corrupt) yields every frame it can and records why it stopped in
:attr:`VideoSource.stop`.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import av
import numpy as np

from vass_base.errors import InputError

# Planar formats whose first plane is the luma (Y) plane, by bytes per sample.
_LUMA_8BIT_PREFIXES = ("yuv420p", "yuvj420p", "yuv422p", "yuvj422p", "yuv444p", "yuvj444p",
                       "yuv440p", "yuvj440p", "yuv411p", "yuv410p", "nv12", "nv21", "nv16",
                       "gray")
_STILL_IMAGE_FORMATS = ("image2", "png_pipe", "jpeg_pipe", "bmp_pipe", "tiff_pipe", "webp_pipe",
                        "gif", "apng")
# Consecutive undecodable packets after which the rest of the file is taken to be lost.
_MAX_CONSECUTIVE_ERRORS = 50
# Frames a complete file may decode short of its index's count (edit lists trim a frame or two).
_INDEX_SLACK_FRAMES = 1


@dataclass(frozen=True)
class VideoInfo:
    """What the tracker needs to know about the chosen video stream.

    Attributes
    ----------
    path
        The file.
    stream_index
        Index of the chosen video stream in the container.
    width, height
        Frame size (px).
    codec, pixel_format
        Decoder and its output pixel format (e.g. ``h264``, ``yuvj420p``).
    average_rate
        Nominal frame rate (frames/s) as a fraction (30000/1001 for 29.97), None if unknown.
    time_base
        Unit of the stream's timestamps (s).
    frame_count
        Frames according to the container's index (None if the container does not say).
    duration
        Stream duration (s), None if unknown.
    start_time
        First presentation time (s), None if unknown.
    bit_rate
        Stream bit rate (bit/s), None if unknown.
    bit_depth
        Bits per luma sample (8 for the usual H.264 footage).
    full_range
        True for full-range (0-255, "pc"/"jpeg") luma, False for limited-range (16-235).
    streams
        A one-line description of each stream of the container (for messages).
    """

    path: str
    stream_index: int
    width: int
    height: int
    codec: str
    pixel_format: str
    average_rate: Fraction | None
    time_base: Fraction
    frame_count: int | None
    duration: float | None
    start_time: float | None
    bit_rate: int | None
    bit_depth: int
    full_range: bool
    streams: tuple[str, ...]

    @property
    def fps(self) -> float | None:
        """Nominal frame rate (frames/s) as a float."""
        return float(self.average_rate) if self.average_rate else None

    @property
    def luma_max(self) -> int:
        """Largest code value of a luma sample (255 for 8-bit)."""
        return (1 << self.bit_depth) - 1


@dataclass(frozen=True)
class LumaFrame:
    """One decoded frame's luma.

    Attributes
    ----------
    index
        Position of the frame in presentation order, from 0.
    time
        Presentation time (s): ``pts * time_base``, when the frame's first row starts exposing.
    luma
        (height, width) array of luma samples (uint8, or uint16 for >8-bit video).  A view of the
        decoder's buffer: valid until the next frame is requested; copy what must be kept.
    chroma
        The (Cb, Cr) planes as views of the decoder's buffers (each (height / 2, width / 2) for
        4:2:0 video), for planar Y'CbCr formats; None otherwise (a packed or grey format).
    """

    index: int
    time: float
    luma: np.ndarray
    chroma: tuple[np.ndarray, np.ndarray] | None = None


@dataclass(frozen=True)
class DecodeStop:
    """Why decoding ended before the end the container's index announced.

    Attributes
    ----------
    frames_decoded
        Frames delivered before the stop.
    last_time
        Presentation time of the last frame delivered (s), None if none was.
    expected_frames
        Frames the container's index announced (None if unknown).
    reason
        The decoder's or demuxer's message.
    """

    frames_decoded: int
    last_time: float | None
    expected_frames: int | None
    reason: str

    def message(self, path: str) -> str:
        """A one-line explanation for the user."""
        expected = (f" of the {self.expected_frames} its index announces"
                    if self.expected_frames else "")
        when = f" (last good frame at t = {self.last_time:.3f} s)" if self.last_time is not None \
            else ""
        return (f"{path}: decoding stopped after {self.frames_decoded} frames{expected}{when}: "
                f"{self.reason}; the file is probably truncated or corrupt")


def _describe_stream(stream: av.stream.Stream) -> str:
    context = getattr(stream, "codec_context", None)
    codec = getattr(context, "name", None) if context else None
    return f"#{stream.index} {stream.type} {codec or getattr(stream, 'codec_tag', None) or '?'}"


def _pick_video_stream(container: av.container.InputContainer, path: str,
                       index: int | None) -> av.video.stream.VideoStream:
    """The video stream to track: ``index`` if given, else the largest non-cover-art one."""
    described = ", ".join(_describe_stream(s) for s in container.streams) or "none"
    if index is not None:
        matches = [s for s in container.streams if s.index == index]
        if not matches or matches[0].type != "video":
            raise InputError(f"{path} has no video stream #{index} (streams: {described}); "
                             "pick one of its video streams")
        return matches[0]
    candidates = []
    for stream in container.streams.video:
        disposition = getattr(stream, "disposition", 0)
        attached = bool(int(disposition) & int(av.stream.Disposition.attached_pic)) \
            if hasattr(av.stream, "Disposition") else False
        if attached or not stream.codec_context:
            continue
        candidates.append(stream)
    if not candidates:
        raise InputError(f"{path} holds no video stream (streams: {described}); "
                         "give the tracker a video file")
    return max(candidates, key=lambda s: (s.codec_context.width * s.codec_context.height,
                                          -s.index))


def _luma_dtype(pixel_format: str) -> tuple[np.dtype | None, int]:
    """(dtype of the Y plane view, bit depth), dtype None when the plane cannot be viewed."""
    if pixel_format.startswith(_LUMA_8BIT_PREFIXES) and not pixel_format.endswith(("le", "be")):
        return np.dtype(np.uint8), 8
    for depth in (9, 10, 12, 14, 16):
        if pixel_format.startswith(("yuv", "yuvj", "gray")) and pixel_format.endswith(
                f"{depth}le"):
            return np.dtype("<u2"), depth
    return None, 8


def decoder_thread_count(threads: bool | int) -> int:
    """FFmpeg's ``thread_count`` for a ``threads`` option: 0 (FFmpeg's own choice) for True,
    1 for False, else the number given (at least 1)."""
    if threads is True:
        return 0
    if threads is False:
        return 1
    return max(1, int(threads))


class VideoSource:
    """A video file opened for luma decoding.

    Parameters
    ----------
    path
        The video file.
    stream
        Index of the video stream to decode; default: the largest video stream that is not a
        cover picture.
    threads
        Let the decoder use frame and slice threads (``thread_type = "AUTO"``, as many as
        FFmpeg picks); a number N > 1: N such threads; False (or 1) decodes on one thread
        (``thread_count = 1``: FFmpeg's default would slice-thread), for a worker that shares
        the machine with one worker per core.

    Raises
    ------
    InputError
        If the file is missing, is not a video FFmpeg can read, or has no video stream.
    """

    def __init__(self, path: str | Path, stream: int | None = None,
                 threads: bool | int = True) -> None:
        self.path = str(path)
        self.stop: DecodeStop | None = None
        self.missing_timestamps = 0
        self.skipped_packets = 0
        self._tail_decoded = False
        file = Path(path)
        if not file.exists():
            raise InputError(f"video {self.path!r} does not exist")
        if file.is_dir():
            raise InputError(f"{self.path!r} is a folder, not a video file")
        if not os.access(file, os.R_OK):
            raise InputError(f"video {self.path!r} cannot be read (permission denied); check "
                             "its permissions")
        try:
            self._container = av.open(self.path, mode="r")
        except av.error.FFmpegError as exc:
            raise InputError(
                f"cannot read {self.path!r} as a video ({_ffmpeg_reason(exc)}): not a video "
                "FFmpeg can read, or an MP4 whose index (moov atom) was never written because "
                "the recording was cut off (repair such a file with untrunc)") from None
        try:
            if self._container.format.name in _STILL_IMAGE_FORMATS:
                raise InputError(f"{self.path!r} is a still image, not a video; give the "
                                 "tracker the dark-room video")
            self._stream = _pick_video_stream(self._container, self.path, stream)
            count = decoder_thread_count(threads)
            if count != 1:
                self._stream.thread_type = "AUTO"
                if count:
                    self._stream.codec_context.thread_count = count
            else:  # one thread: FFmpeg's default would still slice-thread over every core
                self._stream.codec_context.thread_count = 1
            self.info = self._read_info()
        except BaseException:
            self._container.close()
            raise

    def _read_info(self) -> VideoInfo:
        s = self._stream
        cc = s.codec_context
        time_base = s.time_base or Fraction(1, 90000)
        pixel_format = cc.format.name if cc.format else (cc.pix_fmt or "unknown")
        _, depth = _luma_dtype(pixel_format)
        color_range = str(getattr(cc, "color_range", "")).lower()
        full_range = pixel_format.startswith(("yuvj", "gray")) or color_range in ("2", "pc",
                                                                               "jpeg")
        duration = float(s.duration * time_base) if s.duration else (
            self._container.duration / 1e6 if self._container.duration else None)
        return VideoInfo(
            path=self.path, stream_index=s.index, width=int(cc.width), height=int(cc.height),
            codec=cc.name, pixel_format=pixel_format,
            average_rate=Fraction(s.average_rate) if s.average_rate else None,
            time_base=Fraction(time_base), frame_count=int(s.frames) or None,
            duration=duration,
            start_time=float(s.start_time * time_base) if s.start_time is not None else None,
            bit_rate=int(s.bit_rate or cc.bit_rate or 0) or None, bit_depth=depth,
            full_range=full_range,
            streams=tuple(_describe_stream(x) for x in self._container.streams))

    # -- decoding --------------------------------------------------------------------------
    def frames(self) -> Iterator[LumaFrame]:
        """Decode the stream, yielding each frame's luma in presentation order.

        Decoding errors do not raise: undecodable packets are skipped (counted in
        :attr:`skipped_packets`), and when the file cannot be read further the iteration ends and
        :attr:`stop` says where and why.
        """
        index = 0
        last_pts: int | None = None
        last_time: float | None = None
        last_error: str | None = None  # the most recent decoding error
        trailing = False  # no good frame came after that error
        passes = [_decode(self._container, self._stream)]
        while passes:
            for frame, error in passes.pop():
                if frame is None:
                    self.skipped_packets += 1
                    last_error, trailing = error, True
                    continue
                trailing = False
                time = self._frame_time(frame, last_time)
                yield LumaFrame(index, time, self._luma(frame), self._chroma(frame))
                last_pts, last_time = frame.pts, time
                index += 1
            short = bool(self.info.frame_count) and \
                index < self.info.frame_count - _INDEX_SLACK_FRAMES
            if short and not self._tail_decoded:
                # A frame-threaded decoder drops the frames in flight when a packet is cut short
                # and does not say why: decode the end again on one thread for those frames and
                # the reason.
                self._tail_decoded = True
                passes.append(self._decode_tail(last_pts))
            elif short or trailing:
                self.stop = DecodeStop(
                    frames_decoded=index, last_time=last_time,
                    expected_frames=self.info.frame_count,
                    reason=last_error or "the file ends before the last frames its index lists")

    def _frame_time(self, frame: av.VideoFrame, last_time: float | None) -> float:
        if frame.pts is not None:
            return float(frame.pts * self.info.time_base)
        # Some streams do not stamp every frame: continue at the nominal rate.
        self.missing_timestamps += 1
        period = float(1 / self.info.average_rate) if self.info.average_rate else 1 / 30
        return (last_time + period) if last_time is not None else 0.0

    def _decode_tail(self, after_pts: int | None) -> Iterator[tuple[av.VideoFrame | None,
                                                                   str | None]]:
        """Frames after ``after_pts``, decoded again from the keyframe before it, one thread."""
        try:
            container = av.open(self.path, mode="r")
        except av.error.FFmpegError as exc:
            yield None, _ffmpeg_reason(exc)
            return
        with container:
            stream = container.streams[self._stream.index]
            if after_pts is not None:
                try:
                    container.seek(after_pts, stream=stream, backward=True, any_frame=False)
                except av.error.FFmpegError as exc:
                    yield None, _ffmpeg_reason(exc)
                    return
            for frame, error in _decode(container, stream):
                if frame is None or after_pts is None or frame.pts is None \
                        or frame.pts > after_pts:
                    yield frame, error

    def _luma(self, frame: av.VideoFrame) -> np.ndarray:
        return luma_plane(frame)

    def _chroma(self, frame: av.VideoFrame) -> tuple[np.ndarray, np.ndarray] | None:
        return chroma_planes(frame)

    # -- key frames and seeking (for tracking a recording in chunks) ---------------------------
    def packet_timestamps(self) -> tuple[np.ndarray, np.ndarray]:
        """The stream's packets read without decoding: presentation timestamps (in
        :attr:`VideoInfo.time_base` units) in presentation order, and which are key frames.

        Reads the whole file (demuxing only); leaves the stream at its end, so decode with
        :meth:`frames_from` afterwards, not :meth:`frames`.

        Raises
        ------
        InputError
            A packet has no timestamp, or the file cannot be read to its end.
        """
        pts, keys = [], []
        try:
            for packet in self._container.demux(self._stream):
                if not packet.size:  # the demuxer's final empty packet
                    continue
                if packet.pts is None:
                    raise InputError(f"{self.path}: a video packet has no timestamp; the "
                                     "recording cannot be split at key frames (track it in "
                                     "one pass)")
                pts.append(int(packet.pts))
                keys.append(bool(packet.is_keyframe))
        except av.error.FFmpegError as exc:
            raise InputError(f"{self.path}: cannot read its packets ({_ffmpeg_reason(exc)}); "
                             "track it in one pass") from None
        order = np.argsort(np.asarray(pts, dtype=np.int64), kind="stable")
        return np.asarray(pts, dtype=np.int64)[order], np.asarray(keys, dtype=bool)[order]

    def frames_from(self, pts: int | None, first_index: int = 0) -> Iterator[LumaFrame]:
        """Decode from the key frame whose presentation timestamp is ``pts`` (None: the start),
        numbering frames from ``first_index``; times as :meth:`frames` gives them.

        Undecodable packets, and a read error that ends the iteration, are counted in
        :attr:`skipped_packets`; the caller checks that the frames are the ones it expected.
        """
        if pts is not None:
            try:
                self._container.seek(int(pts), stream=self._stream, backward=True,
                                     any_frame=False)
            except av.error.FFmpegError as exc:
                self.stop = DecodeStop(0, None, self.info.frame_count, _ffmpeg_reason(exc))
                return
        index = first_index
        last_time: float | None = None
        for frame, _error in _decode(self._container, self._stream):
            if frame is None:
                self.skipped_packets += 1
                continue
            if pts is not None and frame.pts is not None and frame.pts < pts:
                continue  # decoded from an earlier key frame than asked for
            time = self._frame_time(frame, last_time)
            yield LumaFrame(index, time, self._luma(frame), self._chroma(frame))
            last_time = time
            index += 1

    # -- lifetime --------------------------------------------------------------------------
    def close(self) -> None:
        """Release the file and the decoder."""
        with contextlib.suppress(Exception):
            self._container.close()

    def __enter__(self) -> VideoSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def luma_plane(frame: av.VideoFrame) -> np.ndarray:
    """A decoded frame's luma: a zero-copy view of its Y plane (grey made by swscale, a copy,
    for packed or RGB formats)."""
    dtype, _ = _luma_dtype(frame.format.name)
    if dtype is None:
        return frame.to_ndarray(format="gray")
    plane = frame.planes[0]
    stride = plane.line_size // dtype.itemsize
    buffer = np.frombuffer(plane, dtype=dtype)
    return buffer[: frame.height * stride].reshape(frame.height, stride)[:, : frame.width]


def chroma_planes(frame: av.VideoFrame) -> tuple[np.ndarray, np.ndarray] | None:
    """A decoded frame's Cb and Cr planes (zero-copy views), None for formats without them."""
    name = frame.format.name
    dtype, _ = _luma_dtype(name)
    if dtype is None or not name.startswith(("yuv", "yuvj")) or len(frame.planes) < 3:
        return None
    planes = []
    for plane in frame.planes[1:3]:
        stride = plane.line_size // dtype.itemsize
        buffer = np.frombuffer(plane, dtype=dtype)
        planes.append(buffer[: plane.height * stride].reshape(plane.height, stride)
                      [:, : plane.width])
    return planes[0], planes[1]


def open_video(path: str | Path, stream: int | None = None, threads: bool = True) -> VideoSource:
    """Open ``path`` for luma decoding (see :class:`VideoSource`).

    Parameters
    ----------
    path
        The video file.
    stream
        Video stream index; None picks the video stream.
    threads
        Let the decoder use threads.
    """
    return VideoSource(path, stream=stream, threads=threads)


def _decode(container: av.container.InputContainer, stream: av.video.stream.VideoStream
            ) -> Iterator[tuple[av.VideoFrame | None, str | None]]:
    """Decoded frames of ``stream`` with the first error since the last good frame.

    Yields ``(frame, None)`` for each frame and ``(None, reason)`` after an undecodable packet;
    ends when the demuxer ends or fails, or after too many undecodable packets in a row.
    """
    consecutive = 0
    packets = container.demux(stream)
    while True:
        try:
            packet = next(packets)
        except StopIteration:
            return
        except av.error.FFmpegError as exc:  # the demuxer cannot read on: the file ends here
            yield None, _ffmpeg_reason(exc)
            return
        try:
            decoded = packet.decode()
        except av.error.FFmpegError as exc:
            consecutive += 1
            yield None, _ffmpeg_reason(exc)
            if consecutive >= _MAX_CONSECUTIVE_ERRORS:
                return
            continue
        consecutive = 0
        for frame in decoded:
            yield frame, None


def _ffmpeg_reason(exc: Exception) -> str:
    text = getattr(exc, "strerror", None) or str(exc)
    return str(text).rstrip(".")
