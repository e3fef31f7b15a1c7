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

import hashlib
import re
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import av

from vass.video.source import DecodeStop, LumaFrame, VideoInfo, VideoSource
from vass_base.errors import InputError
from vass_base.render_files import RENDER_TAG

# Chapters of one GoPro recording are consecutive: the next starts where the last ended, to
# a frame or so of rounding; a file of another recording is minutes to days apart.
TIMECODE_SLACK_S = 1.0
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


_HASHED = 1 << 20  # bytes hashed at each end of a chapter to find a copy


def chapter_infos(paths: list[Path], stream: int | None = None) -> list[VideoInfo]:
    """The video stream facts of each chapter."""
    infos = []
    for p in paths:
        with VideoSource(p, stream=stream, threads=False) as source:
            infos.append(source.info)
    return infos


def _fingerprint(path: Path) -> tuple[int, str]:
    """(size, hash of the first and last MiB): equal for a byte-identical copy."""
    size = path.stat().st_size
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        digest.update(f.read(_HASHED))
        if size > _HASHED:
            f.seek(max(_HASHED, size - _HASHED))
            digest.update(f.read(_HASHED))
    return size, digest.hexdigest()


@dataclass(frozen=True)
class _Identity:
    """What says which camera and which recording a chapter comes from."""

    timecode: str | None
    camera: str | None
    render: dict | None


def _identity(path: Path) -> _Identity:
    import json

    from vass.video.telemetry import read_telemetry

    with av.open(str(path)) as container:
        timecode = next((s.metadata["timecode"] for s in container.streams
                         if s.metadata.get("timecode")), None)
        comment = container.metadata.get("comment") or ""
    render = None
    if comment.startswith(RENDER_TAG):
        try:
            render = json.loads(comment[len(RENDER_TAG):])
        except ValueError:
            render = {"unreadable": comment}
    telemetry = read_telemetry(path)
    camera = None if telemetry is None else " ".join(
        x for x in (telemetry.brand, telemetry.model, telemetry.firmware) if x) or "unnamed"
    return _Identity(timecode, camera, render)


def _timecode_seconds(code: str, rate: float) -> float | None:
    """HH:MM:SS:FF (or ;FF, drop-frame) in seconds at ``rate`` frames/s."""
    match = re.match(r"^(\d+):(\d\d):(\d\d)[:;.](\d+)$", code.strip())
    if not match or not rate:
        return None
    h, m, sec, frames = (int(g) for g in match.groups())
    return h * 3600 + m * 60 + sec + frames / round(rate)


def _refuse(path: Path, why: str) -> InputError:
    return InputError(f"{path} is not a chapter of the same recording as the others: {why} "
                      "(pass --single-file to read one file, or move the stranger away)")


def check_chapters(paths: list[Path], infos: list[VideoInfo]) -> None:
    """Refuse files that are not the chapters of one recording.

    Chapters must have the same size, codec, pixel format and frame rate; none may be a copy
    of another (same size and the same first and last MiB); they must come from the same
    camera (GoPro telemetry: model and firmware) and all carry a timecode or none, each
    chapter's timecode continuing the previous one's (its start plus its duration, within
    :data:`TIMECODE_SLACK_S`); chapters written by ``vass render`` carry their recording's
    id and number, which must match.

    Raises
    ------
    InputError
        Naming the file that does not belong, and why.
    """
    if len(paths) < 2:
        return
    first = infos[0]
    for path, info in zip(paths[1:], infos[1:], strict=True):
        if (info.width, info.height, info.codec, info.pixel_format, info.average_rate) != (
                first.width, first.height, first.codec, first.pixel_format,
                first.average_rate):
            raise _refuse(path, f"it is {info.width}x{info.height} {info.codec} "
                          f"{info.pixel_format} at {info.fps} fps, {paths[0].name} is "
                          f"{first.width}x{first.height} {first.codec} {first.pixel_format} "
                          f"at {first.fps} fps")
    seen: dict[tuple[int, str], Path] = {}
    for path in paths:
        key = _fingerprint(path)
        if key in seen:
            raise _refuse(path, f"it is a copy of {seen[key].name} (the same bytes); its "
                          "frames would be counted twice")
        seen[key] = path
    identities = [_identity(p) for p in paths]
    _check_cameras(paths, identities)
    _check_timecodes(paths, infos, identities)
    _check_render_tags(paths, infos, identities)


def _check_cameras(paths: list[Path], identities: list[_Identity]) -> None:
    reference = identities[0].camera
    for path, identity in zip(paths[1:], identities[1:], strict=True):
        if identity.camera != reference:
            said = {None: "no GoPro telemetry"}
            raise _refuse(path, f"its camera is {said.get(identity.camera, identity.camera)}, "
                          f"{paths[0].name}'s is {said.get(reference, reference)}")


def _check_timecodes(paths: list[Path], infos: list[VideoInfo],
                     identities: list[_Identity]) -> None:
    codes = [i.timecode for i in identities]
    if all(c is None for c in codes):
        return
    rate = float(infos[0].average_rate or 0)
    for k in range(1, len(paths)):
        if codes[k] is None or codes[k - 1] is None:
            has = paths[k - 1] if codes[k] is None else paths[k]
            raise _refuse(paths[k], f"{has.name} has a timecode and the other has none")
        before, now = (_timecode_seconds(codes[k - 1], rate), _timecode_seconds(codes[k], rate))
        if before is None or now is None:
            continue
        expected = before + _stream_duration(infos[k - 1])
        gap = (now - expected + 43200) % 86400 - 43200  # across midnight
        if abs(gap) > TIMECODE_SLACK_S:
            raise _refuse(paths[k], f"its timecode {codes[k]} does not continue "
                          f"{paths[k - 1].name}'s ({codes[k - 1]} plus "
                          f"{_stream_duration(infos[k - 1]):.3f} s): {gap:+.1f} s apart")


def _check_render_tags(paths: list[Path], infos: list[VideoInfo],
                       identities: list[_Identity]) -> None:
    tags = [i.render for i in identities]
    if all(t is None for t in tags):
        return
    reference = next(t for t in tags if t is not None)
    frame = 0
    for k, (path, tag) in enumerate(zip(paths, tags, strict=True)):
        if tag is None:
            raise _refuse(path, "the others were written by vass render and it was not")
        if tag.get("recording") != reference.get("recording"):
            raise _refuse(path, f"it is of rendered recording {tag.get('recording')}, "
                          f"{paths[0].name} of {reference.get('recording')}")
        if tag.get("chapter") != k or tag.get("first_frame") != frame \
                or tag.get("chapters") != len(paths):
            raise _refuse(path, f"it is chapter {tag.get('chapter')} of "
                          f"{tag.get('chapters')} from frame {tag.get('first_frame')}, "
                          f"expected chapter {k} of {len(paths)} from frame {frame}")
        frame += infos[k].frame_count or 0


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
        A chapter unreadable, or not of the same recording (:func:`check_chapters`).
    """

    def __init__(self, paths: list[Path], stream: int | None = None,
                 threads: bool | int = True) -> None:
        self.paths = [Path(p) for p in paths]
        self.path = str(self.paths[0])
        self._stream_index = stream
        self._threads = threads
        self.stop: DecodeStop | None = None
        self.missing_timestamps = 0
        self.skipped_packets = 0
        infos = chapter_infos(self.paths, stream=stream)
        check_chapters(self.paths, infos)
        first = infos[0]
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


def open_recording(path: str | Path, stream: int | None = None, threads: bool | int = True,
                   single_file: bool = False) -> VideoSource | ChapteredSource:
    """A video, or the whole chaptered recording it is a chapter of (``single_file`` off)."""
    chapters = [Path(path)] if single_file else find_chapters(path)
    if len(chapters) == 1:
        return VideoSource(chapters[0], stream=stream, threads=threads)
    return ChapteredSource(chapters, stream=stream, threads=threads)
