"""Split a rendered video into GoPro-named chapters, as a camera does at about 4 GB.

The packets are copied (no re-encoding) into a new file whenever the current one has reached
``chapter_size`` bytes and a keyframe comes, so every chapter starts decodable; each chapter's
timestamps start at zero, as a GoPro's do.  Names follow GoPro's convention (docs/recordings.md):
``GOPR0001.MP4, GP010001.MP4, ...`` for the HERO5 family, ``GH010001.MP4, GH020001.MP4, ...``
from HERO6 on (``GX`` for HEVC).
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

import av

from vass_base.atomic import atomic_path
from vass_base.errors import InputError
from vass_base.render_files import RENDER_TAG

_GOPRO = re.compile(r"^(GOPR|GP|GH|GX)(\d{2})?(\d{4})\.MP4$", re.IGNORECASE)


def chapter_name(family: str, chapter: int, recording: int) -> str:
    """GoPro's file name of chapter ``chapter`` (0-based for GOPR, 1-based for GH/GX)."""
    if family == "GP":
        return f"GOPR{recording:04d}.MP4" if chapter == 0 else f"GP{chapter:02d}{recording:04d}.MP4"
    return f"{family}{chapter:02d}{recording:04d}.MP4"


def naming_for(output: Path, codec: str) -> tuple[str, int]:
    """(family, recording number): from a GoPro-named output, else GH/GX (by codec) and 1."""
    match = _GOPRO.match(output.name)
    if match:
        prefix = match.group(1).upper()
        return ("GP" if prefix in ("GOPR", "GP") else prefix), int(match.group(3))
    return ("GX" if codec in ("hevc", "libx265", "h265") else "GH"), 1


def split_into_chapters(video: str | Path, chapter_size: int, family: str = "GH",
                        recording: int = 1, out_dir: str | Path | None = None) -> list[Path]:
    """Copy ``video`` into chapters of about ``chapter_size`` bytes; return their paths.

    Parameters
    ----------
    video
        The encoded video (one video stream).
    chapter_size
        Bytes of packets after which the next keyframe starts a new chapter.
    family
        ``GP`` (HERO5: GOPR, GP01, ...), ``GH`` or ``GX``.
    recording
        The four-digit recording number.
    out_dir
        Folder of the chapters (default: the video's).
    """
    if chapter_size <= 0:
        raise InputError(f"--chapter-size must be a positive number of bytes, got {chapter_size}")
    out_dir = Path(out_dir) if out_dir is not None else Path(video).parent
    first_chapter = 0 if family == "GP" else 1
    paths: list[Path] = []
    identity = _recording_id(Path(video))
    with av.open(str(video)) as source:
        template = source.streams.video[0]
        packets = [p for p in source.demux(template) if p.size]
        starts = _chapter_starts(packets, chapter_size)
        for number, (begin, end) in enumerate(zip(starts, starts[1:] + [len(packets)],
                                                  strict=True)):
            path = out_dir / chapter_name(family, first_chapter + number, recording)
            tag = {"recording": identity, "chapter": number, "chapters": len(starts),
                   "first_frame": begin}
            _write_chapter(path, template, packets[begin:end], tag)
            paths.append(path)
    return paths


def _recording_id(video: Path) -> str:
    """A short id of the rendered video (its size and a hash of its first MiB)."""
    digest = hashlib.sha256(str(video.stat().st_size).encode())
    with open(video, "rb") as f:
        digest.update(f.read(1 << 20))
    return digest.hexdigest()[:16]


def _chapter_starts(packets: list[av.Packet], chapter_size: int) -> list[int]:
    starts, size = [0], 0
    for index, packet in enumerate(packets):
        if index and size >= chapter_size and packet.is_keyframe:
            starts.append(index)
            size = 0
        size += packet.size
    return starts


def _write_chapter(path: Path, template: av.video.stream.VideoStream,
                   packets: list[av.Packet], tag: dict) -> None:
    shift = min(p.dts if p.dts is not None else p.pts for p in packets)
    with atomic_path(path) as tmp, av.open(str(tmp), mode="w", format="mp4") as out:
        out.metadata["comment"] = RENDER_TAG + json.dumps(tag, sort_keys=True)
        stream = out.add_stream_from_template(template)
        for packet in packets:
            packet.pts = packet.pts - shift if packet.pts is not None else None
            packet.dts = packet.dts - shift if packet.dts is not None else None
            packet.stream = stream
            out.mux(packet)
