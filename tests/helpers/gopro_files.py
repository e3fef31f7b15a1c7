"""GoPro-like MP4 files built from real GPMF payloads (tests/data/gopro/gpmf-payloads/).

:func:`mp4_with_met_track` writes a small H.264 clip (grey frames, not a camera's picture) with
a "GoPro MET" data track whose samples are real payloads, one per 1001 ms as a GoPro writes
them, and optionally the MP4 header's ``udta/GPMF`` box of global settings that HERO7 and later
cameras (and the MAX) write.  telemetry-parser reads that box as an extra first group with no
per-frame streams: the "empty first group" of a real HERO7+/MAX file.  The files are
constructed (the video and the muxing are ours); every telemetry byte is the camera's.
"""

from __future__ import annotations

import struct
from fractions import Fraction
from pathlib import Path

import av
import numpy as np

DATA = Path(__file__).resolve().parents[1] / "data" / "gopro"
PAYLOADS = DATA / "gpmf-payloads"
KARMA = DATA / "hero5-black-karma.mp4"
PAYLOAD_MS = 1001  # a GoPro's MET sample lasts 1001 ms at NTSC rates (karma.mp4's do)
RATE = Fraction(30000, 1001)


def real_payloads(name: str) -> list[bytes]:
    """The payloads (top-level DEVC entries) of one file of tests/data/gopro/gpmf-payloads/."""
    from vass.video.gpmf import split_payloads

    return split_payloads((PAYLOADS / name).read_bytes())


def _met_template(container: av.container.InputContainer) -> av.stream.Stream:
    return next(s for s in container.streams
                if "GoPro MET" in (s.metadata.get("handler_name") or ""))


def mp4_with_met_track(path: Path, payloads: list[bytes], *, header: bytes | None = None,
                       size: tuple[int, int] = (64, 48)) -> Path:
    """A clip as long as the payloads (1.001 s each) at 30000/1001 fps with them as its MET
    track; ``header`` (a udta GPMF box's content) added to the MP4's moov when given."""
    width, height = size
    frames = int(len(payloads) * PAYLOAD_MS / 1000 * float(RATE))
    with av.open(str(KARMA)) as source, av.open(str(path), "w") as out:
        video = out.add_stream("libx264", rate=RATE)
        video.width, video.height, video.pix_fmt = width, height, "yuv420p"
        video.options = {"preset": "ultrafast"}
        met = out.add_stream_from_template(_met_template(source))  # codec tag gpmd
        met.metadata["handler_name"] = "GoPro MET"
        for k in range(frames):
            image = np.full((height * 3 // 2, width), 128, np.uint8)
            image[:height] = 16 + k % 200
            frame = av.VideoFrame.from_ndarray(image, format="yuv420p")
            frame.pts = k
            for packet in video.encode(frame):
                out.mux(packet)
        for k, data in enumerate(payloads):
            packet = av.Packet(data)
            packet.stream, packet.time_base = met, met.time_base
            packet.pts = packet.dts = round(k * PAYLOAD_MS / 1000 / met.time_base)
            packet.duration = round(PAYLOAD_MS / 1000 / met.time_base)
            out.mux(packet)
        for packet in video.encode():
            out.mux(packet)
    if header is not None:
        add_udta_gpmf(path, header)
    return path


def _boxes(data: bytes | bytearray, start: int, end: int):
    at = start
    while at + 8 <= end:
        size, kind = struct.unpack(">I4s", data[at:at + 8])
        if size < 8:
            raise ValueError(f"MP4 box {kind!r} at {at} has no plain 32-bit size")
        yield kind, at, size
        at += size


def add_udta_gpmf(path: Path, header: bytes) -> None:
    """Put a ``GPMF`` box holding ``header`` in the moov's udta, the udta moved to right after
    the mvhd as a GoPro writes it (telemetry-parser reads the box's declared size past its
    end, harmless there).  The moov must be the file's last box, so that no chunk offset
    moves."""
    data = path.read_bytes()
    top = list(_boxes(data, 0, len(data)))
    kind, moov, moov_size = top[-1]
    if kind != b"moov":
        raise ValueError(f"{path}: the moov is not the last box; offsets would move")
    children = [(k, data[at:at + size]) for k, at, size in _boxes(data, moov + 8, moov + moov_size)]
    udta_body = b"".join(box[8:] for k, box in children if k == b"udta")
    udta_body += struct.pack(">I4s", 8 + len(header), b"GPMF") + header
    udta = struct.pack(">I4s", 8 + len(udta_body), b"udta") + udta_body
    rest = [box for k, box in children if k not in (b"udta", b"mvhd")]
    mvhd = [box for k, box in children if k == b"mvhd"]
    body = b"".join(mvhd) + udta + b"".join(rest)
    path.write_bytes(data[:moov] + struct.pack(">I4s", 8 + len(body), b"moov") + body)
