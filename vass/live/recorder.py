"""The session's recording: every video packet as received, remuxed without re-encoding.

Packets go into MPEG-TS (``video.ts``: a cut-off file stays readable to its last packet) for the
codecs it carries, MP4 otherwise; the file is written under a hidden name and takes its final
name only when the session is finalised (:meth:`Recorder.close`).  Packets are copied as they
are (timestamps included), so ``vass track`` on the recording decodes the very frames the live
loop decoded, with the same presentation times.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

import av

from vass_base.atomic import partial_path
from vass_base.errors import InputError

#: Codecs MPEG-TS carries; anything else (MJPEG from a webcam) is recorded as MP4.
_TS_CODECS = ("h264", "hevc", "mpeg2video", "mpeg4", "mpeg1video")


def recording_name(codec: str) -> str:
    """``video.ts`` or ``video.mp4`` for a stream of ``codec``."""
    return "video.ts" if codec in _TS_CODECS else "video.mp4"


class Recorder:
    """Writes a stream's packets, as received, to ``folder/video.ts`` (or ``.mp4``).

    Parameters
    ----------
    folder
        The session folder.
    stream
        The input video stream (its codec parameters are copied).
    """

    def __init__(self, folder: Path, stream: av.video.stream.VideoStream) -> None:
        if stream.codec_context.name == "rawvideo":
            raise InputError("the source sends raw video, which cannot be recorded without "
                             "re-encoding; set the camera to MJPEG or H.264 (for a V4L2 "
                             "device: v4l2-ctl --set-fmt-video=pixelformat=MJPG)")
        self.name = recording_name(stream.codec_context.name)
        self.path = Path(folder) / self.name
        self.temporary = Path(folder) / f".{self.name}.recording"
        self.packets = 0
        fmt = "mpegts" if self.name.endswith(".ts") else "mp4"
        try:
            self._out = av.open(str(self.temporary), mode="w", format=fmt)
            self._stream = self._out.add_stream_from_template(stream)
        except (av.error.FFmpegError, ValueError) as exc:
            with contextlib.suppress(OSError):
                self.temporary.unlink()
            raise InputError(f"the stream's {stream.codec_context.name} video cannot be "
                             f"recorded as {self.name} ({exc}); vass live needs a stream it "
                             "can keep for re-tracking") from None

    def write(self, packet: av.Packet) -> None:
        """Append one packet (FFmpeg takes its data: call after decoding it)."""
        packet.stream = self._stream
        self._out.mux(packet)
        self.packets += 1

    def close(self, *, partial: bool = False) -> Path | None:
        """Finish the file and give it its final name (with ``partial``, the partial name
        ``video.partial.ts``: what arrived in a session that failed); None (and no file) if
        nothing arrived."""
        self._out.close()
        if not self.packets:
            self.temporary.unlink(missing_ok=True)
            return None
        path = partial_path(self.path) if partial else self.path
        os.replace(self.temporary, path)
        return path

    def discard(self) -> None:
        """Remove the unfinished file (bad input found before the first frame)."""
        with contextlib.suppress(Exception):
            self._out.close()
        self.temporary.unlink(missing_ok=True)
