"""The live source: a stream opened with FFmpeg (PyAV), its video packets stamped on arrival.

A thread demuxes the stream and puts each video packet, with the host's clock (``time.time()``,
s) when the demuxer handed it over, on a queue; the tracking loop takes them from there.  A file
given with ``realtime`` is paced at its own rate (each packet released at its decode time after
the first), so it behaves as a camera would.

Arrival is when the demuxer delivers a packet: for MPEG-TS that is when the packet's last byte
(or the next packet's header) has been read, so the stream's latency (``--latency``) covers the
camera's encoder, the network and the demuxer.
"""

from __future__ import annotations

import contextlib
import queue
import threading
import time
from collections import deque
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import av

from vass.live.udp_loss import udp_drops, udp_port
from vass.video.source import VideoInfo, _describe_stream, _ffmpeg_reason, _luma_dtype
from vass_base.errors import InputError

#: How long a source may take to answer before it is declared unreachable (s); the contract
#: allows 5 s for the one error line, and the process needs a moment to start (~0.5 s to here:
#: the command line opens the source before it loads the trackers).
OPEN_TIMEOUT_S = 3.0
#: How long the stream may stay silent before it is declared stopped (s): a GoPro's stream
#: sends 30 frames a second, so 2 s of nothing is a cut, not a slow frame.
STALL_TIMEOUT_S = 2.0
#: Most packets kept before the session is ready (a stream without key frames: ~30 s).
_PREROLL_MAX = 1000
#: How much of a live stream FFmpeg reads to find its size and rate (us).
PROBE_US = 100_000
#: Receive buffer asked of a UDP source's socket (bytes; FFmpeg's default is 384 KiB).  The
#: datagrams of a frame arrive in a burst, and a 2.7K H.264 key frame at 60 Mbit/s is up to
#: 1.5 MB: what does not fit while the reader is off the core is lost, and the frame damaged
#: (its recording too; the decoders of ``vass live`` and ``vass track`` conceal the damage
#: differently).  The system caps it at ``net.core.rmem_max``.
UDP_BUFFER_BYTES = 8 * 1024 * 1024
#: Sources that are files on disk: without ``realtime`` they would arrive all at once.
_NETWORK_PREFIXES = ("udp:", "rtp:", "rtsp:", "rtsps:", "srt:", "tcp:", "http:", "https:",
                     "rtmp:", "/dev/video")


@dataclass
class Arrival:
    """One item of the receiver's queue: a video packet and when it arrived, or the end.

    Attributes
    ----------
    packet
        The demuxed packet (None at the end).
    arrival
        Host clock when the demuxer delivered it (s, Unix epoch).
    end
        At the end: why the stream ended (``"end of file"`` for a file played to its end).
    """

    packet: av.Packet | None
    arrival: float
    end: str | None = None


def is_file_source(source: str) -> bool:
    """True if ``source`` names a file on disk (not a URL or a capture device)."""
    return not source.startswith(_NETWORK_PREFIXES) and "://" not in source


class LiveReceiver:
    """A live stream opened for tracking, its packets queued with their arrival times.

    Parameters
    ----------
    source
        Anything FFmpeg opens: ``udp://@:8554``, ``rtsp://...``, ``srt://...``, ``tcp://...``,
        ``/dev/video0``, or a file (with ``realtime``).
    realtime
        Play a file at its own frame rate.
    open_timeout, stall_timeout
        Seconds the source may take to answer, and to send the next packet.
    decoder_threads
        1 (default): the decoder uses slice threads only, so each frame comes out as soon as
        its packet is decoded; N > 1: N frame threads, N times the throughput for a stream one
        core cannot decode in real time, at N - 1 frames of added latency.

    Raises
    ------
    InputError
        The source does not answer within ``open_timeout``, cannot be read, has no video stream,
        or is a file without ``realtime``.
    """

    def __init__(self, source: str, *, realtime: bool = False,
                 open_timeout: float = OPEN_TIMEOUT_S,
                 stall_timeout: float = STALL_TIMEOUT_S, decoder_threads: int = 1) -> None:
        if not 1 <= decoder_threads <= 16:
            raise InputError(f"--decoder-threads must be 1..16, got {decoder_threads}")
        self.decoder_threads = decoder_threads
        self.source = source
        self.is_file = is_file_source(source)
        if self.is_file:
            _check_file(source, realtime)
        elif realtime:
            raise InputError(f"--realtime plays a file at its own rate; {source!r} is a live "
                             "source already: drop --realtime")
        self.realtime = realtime
        self.open_timeout, self.stall_timeout = open_timeout, stall_timeout
        self.queue: queue.Queue[Arrival] = queue.Queue()
        self._stop = threading.Event()
        self._opened = threading.Event()
        self._ready = threading.Event()
        self._open_error: BaseException | None = None
        self._thread: threading.Thread | None = None
        self.container: av.container.InputContainer | None = None

    def start(self) -> LiveReceiver:
        """Open the source and receive its packets, in a daemon thread (so that what the caller
        sets up meanwhile costs no packet its arrival time); a second call does nothing."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._open_and_receive,
                                            name="vass-live-receiver", daemon=True)
            self._thread.start()
        return self

    def wait_open(self) -> LiveReceiver:
        """Wait until the source is open (started if it was not).

        Raises
        ------
        InputError
            The source did not answer within the open timeout, or is not a video.
        """
        self.start()
        self._opened.wait()
        if self._open_error is not None:
            raise self._open_error
        return self

    @property
    def codec_context(self) -> av.CodecContext:
        """The decoder of the tracked stream."""
        return self.stream.codec_context

    def stop(self, timeout: float = STALL_TIMEOUT_S + 1.0) -> None:
        """Stop receiving and wait for the thread (at most ``timeout`` s: a silent stream
        returns from the demuxer only at its stall timeout)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)

    def close(self) -> None:
        """Stop and close the stream."""
        self.stop()
        if self.container is not None and (self._thread is None
                                           or not self._thread.is_alive()):
            with contextlib.suppress(Exception):
                self.container.close()

    def _open_and_receive(self) -> None:
        try:
            self._open()
        except BaseException as exc:  # noqa: BLE001 - handed to wait_open's caller
            self._open_error = exc
            self._opened.set()
            return
        self._opened.set()
        self._receive()

    def _open(self) -> None:
        self.container = _open(self.source, self.is_file, self.open_timeout, self.stall_timeout)
        try:
            self.stream = _video_stream(self.container, self.source)
            configure_decoder(self.stream.codec_context, self.decoder_threads)
            self.info = _info(self.container, self.stream, self.source)
        except BaseException:
            self.container.close()
            self.container = None
            raise

    def datagrams_lost(self) -> int | None:
        """UDP datagrams of the stream the kernel dropped since the source was opened (its
        socket's receive buffer was full: those frames are damaged); None for other sources,
        or where it cannot be read (:mod:`vass.live.udp_loss`).  Read it before
        :meth:`close`."""
        port = udp_port(self.source)
        return udp_drops(port) if port is not None else None

    def begin(self) -> None:
        """The session is ready for packets: from now on every packet is queued (before, only
        those since the last key frame are kept, see :meth:`_receive`)."""
        self._ready.set()

    def _receive(self) -> None:
        """Queue the packets with their arrival times.  Until :meth:`begin`, a live stream's
        packets are kept only from its last key frame on (a camera streams whether or not the
        session is ready: what came before that key frame would only be a backlog, latency to
        work off, not frames it could decode on its own); a file is not read before."""
        start: tuple[float, float] | None = None  # (monotonic clock, stream time) of packet 1
        tb = float(self.stream.time_base or Fraction(1, 90000))
        end = "the stream ended"
        preroll: deque[Arrival] = deque(maxlen=_PREROLL_MAX)
        if self.is_file:
            while not self._ready.wait(0.05):
                if self._stop.is_set():
                    self.queue.put(Arrival(None, time.time(), end="stopped"))
                    return
        try:
            for packet in self.container.demux(self.stream):
                if self._stop.is_set():
                    end = "stopped"
                    break
                if packet.size == 0:  # the demuxer's flush packet
                    continue
                if self.realtime and packet.dts is not None:
                    stamp = packet.dts * tb
                    if start is None:
                        start = (time.monotonic(), stamp)
                    delay = start[0] + (stamp - start[1]) - time.monotonic()
                    if delay > 0 and self._stop.wait(delay):
                        end = "stopped"
                        break
                arrival = Arrival(packet, time.time())
                if not self._ready.is_set():
                    if packet.is_keyframe:
                        preroll.clear()
                    preroll.append(arrival)
                    continue
                while preroll:
                    self.queue.put(preroll.popleft())
                self.queue.put(arrival)
            else:
                if self.is_file:
                    end = "end of file"
        except av.error.ExitError:
            end = (f"no data for {STALL_TIMEOUT_S:g} s" if not self._stop.is_set()
                   else "stopped")
        except av.error.FFmpegError as exc:
            end = f"the stream broke ({_ffmpeg_reason(exc)})"
        while preroll:
            self.queue.put(preroll.popleft())
        self.queue.put(Arrival(None, time.time(), end=end))


def configure_decoder(context: av.CodecContext, decoder_threads: int) -> None:
    """Thread a decoder as ``vass live`` does: 1, slice threads only (FFmpeg's count); N > 1,
    N frame threads (which hold frames back, one per thread).  Call before the first packet."""
    if decoder_threads > 1:
        context.thread_type = "FRAME"
        context.thread_count = decoder_threads
    else:
        context.thread_type = "SLICE"


def _check_file(source: str, realtime: bool) -> None:
    path = Path(source)
    if not path.exists():
        raise InputError(f"source {source!r} is neither a stream URL (udp://, rtsp://, srt://, "
                         "tcp://) nor a device nor an existing file; check the address")
    if not realtime:
        raise InputError(f"source {source!r} is a file: add --realtime to play it at its own "
                         "frame rate, or track it offline with 'vass track'")


def _open(source: str, is_file: bool, open_timeout: float, stall_timeout: float
          ) -> av.container.InputContainer:
    # FFmpeg buffers what it reads while it probes the stream and hands it over at once: 0.1 s
    # of probing (the default is up to 5 s) finds a camera's size and rate, and keeps that
    # first burst to a few frames, which the loop catches up without skipping.
    options: dict[str, str] = {} if is_file else {"analyzeduration": str(PROBE_US)}
    if source.startswith("udp:"):
        options["overrun_nonfatal"] = "1"  # a burst that overflows FFmpeg's buffer is a loss
        options["buffer_size"] = str(UDP_BUFFER_BYTES)
    fmt = "v4l2" if source.startswith("/dev/video") else None
    started = time.monotonic()
    try:
        return av.open(source, mode="r", format=fmt, options=options,
                       timeout=None if is_file else (open_timeout, stall_timeout))
    except av.error.ExitError:
        waited = time.monotonic() - started
        raise InputError(f"source {source!r} did not answer within {waited:.1f} s: check that "
                         "the camera is streaming to this address (for udp://@:PORT, to this "
                         "machine's port PORT) and that no firewall is in the way") from None
    except av.error.FFmpegError as exc:
        raise InputError(f"cannot open source {source!r} ({_ffmpeg_reason(exc)}): check the "
                         "address, or that the file is a video FFmpeg can read") from None


def _video_stream(container: av.container.InputContainer, source: str
                  ) -> av.video.stream.VideoStream:
    videos = [s for s in container.streams if s.type == "video"]
    if not videos:
        described = ", ".join(_describe_stream(s) for s in container.streams) or "none"
        raise InputError(f"source {source!r} carries no video stream (streams: {described})")
    stream = max(videos, key=lambda s: (s.codec_context.width or 0) * (s.codec_context.height
                                                                       or 0))
    if not stream.codec_context.width:
        raise InputError(f"source {source!r}: the video's size could not be read from the first "
                         "packets (no key frame yet?); check the stream and start again")
    return stream


def _info(container: av.container.InputContainer, stream: av.video.stream.VideoStream,
          source: str) -> VideoInfo:
    cc = stream.codec_context
    pixel_format = cc.format.name if cc.format else (cc.pix_fmt or "unknown")
    _, depth = _luma_dtype(pixel_format)
    color_range = str(getattr(cc, "color_range", "")).lower()
    full_range = pixel_format.startswith(("yuvj", "gray")) or color_range in ("2", "pc", "jpeg")
    time_base = stream.time_base or Fraction(1, 90000)
    rate = stream.average_rate or stream.guessed_rate
    return VideoInfo(
        path=source, stream_index=stream.index, width=int(cc.width), height=int(cc.height),
        codec=cc.name, pixel_format=pixel_format,
        average_rate=Fraction(rate) if rate else None, time_base=Fraction(time_base),
        frame_count=None, duration=None,
        start_time=float(stream.start_time * time_base) if stream.start_time is not None
        else None, bit_rate=int(stream.bit_rate or cc.bit_rate or 0) or None, bit_depth=depth,
        full_range=full_range, streams=tuple(_describe_stream(x) for x in container.streams))
