"""Videos whose GoPro telemetry says electronic stabilisation is on, from real payloads.

The HERO7 Black's MP4 header (tests/data/gopro/gpmf-payloads/mp4header.raw) says ``EISE Y``
and ``EISA HS EIS`` (HyperSmooth on); HERO5 payloads say ``EISA N`` (hero5-black-karma.mp4:
off).  :func:`remux_with_met` puts a rendered clip's own video packets (not re-encoded) beside a
MET track of real HERO7 payloads and that header; :func:`grid_video` encodes a grid image as a
few frames of video with the same telemetry.  The pictures are the renderer's, every telemetry
byte the camera's (as in :mod:`helpers.gopro_files`).
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import av
import numpy as np

from helpers.gopro_files import KARMA, PAYLOAD_MS, PAYLOADS, add_udta_gpmf, real_payloads

HEADER = PAYLOADS / "mp4header.raw"


def _met_stream(out: av.container.OutputContainer) -> av.stream.Stream:
    with av.open(str(KARMA)) as source:
        template = next(s for s in source.streams
                        if "GoPro MET" in (s.metadata.get("handler_name") or ""))
        met = out.add_stream_from_template(template)
    met.metadata["handler_name"] = "GoPro MET"
    return met


def _mux_payloads(out: av.container.OutputContainer, met: av.stream.Stream,
                  payloads: list[bytes]) -> None:
    for k, data in enumerate(payloads):
        packet = av.Packet(data)
        packet.stream, packet.time_base = met, met.time_base
        packet.pts = packet.dts = round(k * PAYLOAD_MS / 1000 / met.time_base)
        packet.duration = round(PAYLOAD_MS / 1000 / met.time_base)
        out.mux(packet)


def remux_with_met(video: Path, path: Path, *, seconds: int = 3) -> Path:
    """``video``'s packets, unchanged, with ``seconds`` real HERO7 payloads and the HERO7
    header (HyperSmooth on) as its telemetry."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with av.open(str(video)) as source, av.open(str(path), "w") as out:
        stream = source.streams.video[0]
        copy = out.add_stream_from_template(stream)
        met = _met_stream(out)
        for packet in source.demux(stream):
            if packet.dts is None:
                continue
            packet.stream = copy
            out.mux(packet)
        _mux_payloads(out, met, real_payloads("hero7.raw")[:seconds])
    add_udta_gpmf(path, HEADER.read_bytes())
    return path


def grid_video(image: np.ndarray, path: Path, *, frames: int = 6) -> Path:
    """``frames`` frames of the RGB grid ``image`` at 30000/1001 fps, H.264 near-lossless,
    with one real HERO7 payload and the HERO7 header (HyperSmooth on)."""
    height, width = image.shape[:2]
    path.parent.mkdir(parents=True, exist_ok=True)
    with av.open(str(path), "w") as out:
        video = out.add_stream("libx264", rate=Fraction(30000, 1001))
        video.width, video.height, video.pix_fmt = width, height, "yuv420p"
        video.options = {"preset": "ultrafast", "crf": "8"}
        met = _met_stream(out)
        for k in range(frames):
            frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(image), format="rgb24")
            frame.pts = k
            for packet in video.encode(frame):
                out.mux(packet)
        for packet in video.encode():
            out.mux(packet)
        _mux_payloads(out, met, real_payloads("hero7.raw")[:1])
    add_udta_gpmf(path, HEADER.read_bytes())
    return path
