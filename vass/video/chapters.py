"""GoPro chapters: one recording split into files of about 4 GB, found and read as one video.

Names (GoPro's convention): HERO5 and earlier write ``GOPR0042.MP4`` then ``GP010042.MP4``,
``GP020042.MP4``; HERO6 on write ``GH010042.MP4``, ``GH020042.MP4`` (``GX`` for HEVC).  The last
four digits are the recording, the two after the prefix the chapter.  Chapters are grouped by
the prefix family and the recording number, in the same folder, and ordered by chapter number
(not by name: ``GOPR`` sorts after ``GP01``).

:class:`ChapteredSource` decodes them one after the other as one stream: frame numbers continue,
and each chapter's times are shifted so that its first frame comes one frame period after the
previous chapter's last (chapter k starts at the sum of the durations of chapters 0..k-1, each
stream's duration being its frames times the period).  It has the interface of
:class:`vass.video.VideoSource`.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path

from vass.video.source import DecodeStop, LumaFrame, VideoInfo, VideoSource
from vass_base.errors import InputError

_NAME = re.compile(r"^(GOPR|GP|GH|GX)(\d{2})?(\d{4})\.(MP4|MOV)$", re.IGNORECASE)


@dataclass(frozen=True)
class ChapterName:
    """What a GoPro file name says.

    Attributes
    ----------
    family
        ``GP`` (HERO5 and earlier: GOPR + GPnn), ``GH`` (H.264, HERO6 on) or ``GX`` (HEVC).
    chapter
        Chapter number: 0 for ``GOPR``, nn for the others.
    recording
        The four-digit recording number.
    """

    family: str
    chapter: int
    recording: str

    @property
    def first_chapter(self) -> int:
        """The number of the first chapter in this family (0 for GOPR, 1 for GH/GX)."""
        return 0 if self.family == "GP" else 1

    def file_name(self, chapter: int, suffix: str = ".MP4") -> str:
        """The name of chapter ``chapter`` of the same recording."""
        if self.family == "GP":
            stem = f"GOPR{self.recording}" if chapter == 0 else f"GP{chapter:02d}{self.recording}"
        else:
            stem = f"{self.family}{chapter:02d}{self.recording}"
        return stem + suffix


def parse_chapter_name(path: str | Path) -> ChapterName | None:
    """The GoPro chapter a file name denotes, None for any other name."""
    match = _NAME.match(Path(path).name)
    if not match:
        return None
    prefix, number, recording, _ = match.groups()
    prefix = prefix.upper()
    if prefix == "GOPR":
        if number is not None:  # GOPRnn0042 is not a GoPro name
            return None
        return ChapterName("GP", 0, recording)
    if number is None:
        return None
    return ChapterName(prefix, int(number), recording)


def find_chapters(path: str | Path) -> list[Path]:
    """Every chapter of the recording ``path`` belongs to, in order; ``[path]`` for other names.

    Raises
    ------
    InputError
        If a chapter between the first and the last found is missing (naming it), or the
        first chapter is missing.
    """
    path = Path(path)
    name = parse_chapter_name(path)
    if name is None or not path.parent.is_dir():
        return [path]
    found: dict[int, Path] = {}
    for candidate in path.parent.iterdir():
        other = parse_chapter_name(candidate)
        if other is not None and other.family == name.family \
                and other.recording == name.recording and candidate.is_file():
            found.setdefault(other.chapter, candidate)
    if len(found) <= 1:
        return [path]
    first, last = name.first_chapter, max(found)
    missing = [n for n in range(first, last + 1) if n not in found]
    if missing:
        names = ", ".join(name.file_name(n, path.suffix) for n in missing)
        raise InputError(f"recording {name.recording} is missing chapter(s) {names} in "
                         f"{path.parent}: copy every chapter of the recording there, or pass "
                         "--single-file to read only the file given")
    return [found[n] for n in sorted(found)]


def _stream_duration(info: VideoInfo) -> float:
    """A chapter's span on the recording's clock: its stream duration, else frames x period."""
    if info.duration:
        return float(info.duration)
    if info.frame_count and info.average_rate:
        return info.frame_count / float(info.average_rate)
    raise InputError(f"{info.path} says neither its duration nor its frame rate; its chapters "
                     "cannot be joined (pass --single-file)")


def chapter_offsets(infos: list[VideoInfo]) -> list[float]:
    """Start of each chapter on the recording's clock (s): the sum of the previous spans."""
    offsets, total = [], 0.0
    for info in infos:
        offsets.append(total)
        total += _stream_duration(info)
    return offsets


class ChapteredSource:
    """Several chapter files decoded as one video (the interface of :class:`VideoSource`).

    Parameters
    ----------
    paths
        The chapters, in order.
    stream, threads
        As for :class:`VideoSource`.

    Raises
    ------
    InputError
        A chapter unreadable, or of another size, codec or frame rate than the first.
    """

    def __init__(self, paths: list[Path], stream: int | None = None,
                 threads: bool = True) -> None:
        self.paths = [Path(p) for p in paths]
        self.path = str(self.paths[0])
        self._stream_index = stream
        self._threads = threads
        self.stop: DecodeStop | None = None
        self.missing_timestamps = 0
        self.skipped_packets = 0
        infos = []
        for p in self.paths:
            with VideoSource(p, stream=stream, threads=False) as source:
                infos.append(source.info)
        first = infos[0]
        for info in infos[1:]:
            if (info.width, info.height, info.codec, info.average_rate) != (
                    first.width, first.height, first.codec, first.average_rate):
                raise InputError(f"chapter {info.path} is {info.width}x{info.height} "
                                 f"{info.codec} at {info.fps} fps, unlike {first.path} "
                                 f"({first.width}x{first.height} {first.codec} at {first.fps} "
                                 "fps): not chapters of one recording (pass --single-file)")
        self.chapter_infos = infos
        self.offsets = chapter_offsets(infos)
        counts = [i.frame_count for i in infos]
        self.info = replace(
            first, frame_count=sum(counts) if all(counts) else None,
            duration=self.offsets[-1] + _stream_duration(infos[-1]),
            bit_rate=first.bit_rate)

    def frames(self) -> Iterator[LumaFrame]:
        """Decode the chapters in turn; frame numbers and times continue across them."""
        index = 0
        for path, offset in zip(self.paths, self.offsets, strict=True):
            with VideoSource(path, stream=self._stream_index, threads=self._threads) as source:
                start = source.info.start_time or 0.0
                for frame in source.frames():
                    yield LumaFrame(index, offset + frame.time - start, frame.luma, frame.chroma)
                    index += 1
                self.skipped_packets += source.skipped_packets
                self.missing_timestamps += source.missing_timestamps
                if source.stop is not None:
                    self.stop = replace(source.stop, frames_decoded=index)
                    return

    def close(self) -> None:
        """Nothing stays open between chapters."""

    def __enter__(self) -> ChapteredSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_recording(path: str | Path, stream: int | None = None, threads: bool = True,
                   single_file: bool = False) -> VideoSource | ChapteredSource:
    """A video, or the whole chaptered recording it is a chapter of (``single_file`` off)."""
    chapters = [Path(path)] if single_file else find_chapters(path)
    if len(chapters) == 1:
        return VideoSource(chapters[0], stream=stream, threads=threads)
    return ChapteredSource(chapters, stream=stream, threads=threads)
