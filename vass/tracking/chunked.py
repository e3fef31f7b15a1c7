"""One long recording tracked in chunks (in parallel) and stitched into the one-pass track.

A recording is split at key frames into chunks ``[start, end)`` of about ``chunk_seconds``
(:func:`plan_recording`: the key frames are listed from the packets' flags, without decoding).
Each chunk (:func:`track_chunk`, a task a Dask worker can run from the file's path) seeks to a
key frame ``warmup_seconds`` before its start, tracks from there with a fresh
:class:`~vass.tracking.tracker.LedTracker`, and keeps the rows of ``[start, end)`` only: the
warm-up lets the fresh tracker acquire the LED, learn the static lights and let its Kalman
filter converge.  It also keeps copies of its tracker (pickled, a few kB) at ``start - 1``,
every ``snapshot_seconds`` and at ``end - 1``.

Stitching (:func:`stitch`) is a rule that is checked, not assumed.  Chunk ``k`` is accepted at
its start when its warmed-up tracker is in the same state as the tracker that ended chunk
``k - 1`` (:func:`same_state`: both have the LED, the same misses, the same known lights with the
same static status and counts, positions and covariances equal to small tolerances), so that
from there on both make the same decisions.  Otherwise (the LED not yet acquired, lost at the
seam, a light first seen during the warm-up, ...) the seam is **repaired**: the previous
tracker itself continues through chunk ``k`` (decoding again, in the stitching process) until it
agrees with one of the chunk's snapshots, from which the chunk's rows are taken; if it never
agrees, the repair's rows replace the whole chunk.  The repaired part is exactly what one pass
computes (the same tracker, fed the same frames).

"Equal to one pass" therefore means: the same frames with the same numbers and times, the same
``flag`` per frame, and ``u, v`` (then ``t, x, y, sigma_*``, computed once for the stitched rows
as a one-pass track computes them, with the partial-exposure flags and ``interpolate_gaps``
across the seams) equal to floating-point tolerance: a chunk's Kalman filter differs from the
one-pass filter in the last bits, which can shift a search window by a pixel, and a centroid
summed in another window differs by ~1e-13 px.  The tests check it per frame.

A chunk whose frames are not the ones the packets announced (an undecodable packet, a
truncated file) raises :class:`ChunkingUnsafe`; :func:`track_chunked` then tracks the recording
in one pass.
"""

from __future__ import annotations

import math
import pickle
import time
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from calib.calibration import Calibration
from vass.detection import Spot
from vass.tracking.camera_motion import StaticSeries, merge_series
from vass.tracking.camera_watch import CameraWatch, check_stabilised_record, warn_record
from vass.tracking.frame_loop import new_counts, run_frame_loop
from vass.tracking.metric import scale_px_per_m
from vass.tracking.track_led import LedRows, led_step, led_table
from vass.tracking.track_video import (
    TrackingInterrupted,
    TrackOptions,
    TrackWarning,
    as_calibration,
    check_against_video,
    check_led_track,
    recording_timing,
    track,
    track_summary,
)
from vass.tracking.tracker import LedTracker
from vass.video.chapters import ChapteredSource, open_recording
from vass.video.source import LumaFrame, VideoInfo, VideoSource
from vass_base.errors import InputError

#: Tolerances of :func:`same_state`: positions (px), velocities (px/s), covariances (relative).
STATE_POSITION_TOL_PX = 0.05
STATE_VELOCITY_TOL_PX_S = 0.5
STATE_COVARIANCE_RTOL = 1e-3


#: track.json's note of a track stitched from chunk results that carry no static lights.
CHUNKS_UNCHECKED = ("the camera could not be checked for motion during the run: the chunks "
                    "were tracked without watching the static lights")

#: Shortest chunk ``vass track --workers`` makes (s): each chunk also decodes
#: :attr:`ChunkOptions.warmup_seconds` before its start, 17 % more at this length.
MIN_WORKER_CHUNK_S = 60.0


def worker_chunks(duration_s: float, workers: int) -> tuple[float, int]:
    """How ``workers`` workers share a recording: one chunk each, of at least
    :data:`MIN_WORKER_CHUNK_S`.

    Parameters
    ----------
    duration_s
        The recording's duration (s).
    workers
        Workers available (already bounded by the cores).

    Returns
    -------
    chunk_seconds, chunks
        The longest chunk (s), and the chunks :func:`plan_recording` makes of the recording
        with it (at least 1): more workers than that would have nothing to do.
    """
    seconds = max(MIN_WORKER_CHUNK_S, duration_s / max(1, workers))
    return seconds, max(1, math.ceil(duration_s / seconds - 1e-9))


class ChunkingUnsafe(InputError):
    """The frames decoded for a chunk are not those the packets announced."""


@dataclass(frozen=True)
class ChunkOptions:
    """How a recording is split.

    Parameters
    ----------
    chunk_seconds
        Longest chunk (s of video); the recording is cut into equal parts no longer than this,
        each starting at the key frame at or before its share's start.
    warmup_seconds
        Video tracked before a chunk's start and discarded (s): at least two surveys of the
        static lights (``survey_interval`` frames) and the ``static_time`` of a light.
    snapshot_seconds
        Interval between the chunk's tracker copies where a repaired seam can hand over (s).
    """

    chunk_seconds: float = 600.0
    warmup_seconds: float = 10.0
    snapshot_seconds: float = 10.0

    def __post_init__(self) -> None:
        for name in ("chunk_seconds", "warmup_seconds", "snapshot_seconds"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"{name} must be a number of seconds > 0, got {value}")


@dataclass(frozen=True)
class Segment:
    """The frames of a chunk inside one file (a chunk may run over a chapter join).

    Attributes
    ----------
    path
        The file.
    seek_pts
        Presentation timestamp of the key frame to seek to; None to decode from the file's start.
    first_index
        The recording's index of the first frame.
    count
        Frames to take.
    first_pts, last_pts
        Timestamps the first and the last of them must have.
    shift
        ``(offset, start_time)`` of a chapter (its time on the recording's clock is
        ``offset + time - start_time``, as :class:`ChapteredSource` computes it); None for a
        single file.
    """

    path: str
    seek_pts: int | None
    first_index: int
    count: int
    first_pts: int
    last_pts: int
    shift: tuple[float, float] | None


@dataclass(frozen=True)
class ChunkPlan:
    """One chunk: frames ``[warmup_start, end)`` decoded, ``[start, end)`` kept.

    Attributes
    ----------
    number
        Position in the recording (0 first).
    warmup_start, start, end
        Recording frame indices (``warmup_start`` and ``start`` are key frames).
    segments
        The frames per file, from ``warmup_start``.
    own_segments
        The frames per file from ``start`` (to re-track the chunk from its own start).
    snapshots
        Frame indices after which the tracker is copied (``start - 1``, then every
        ``snapshot_seconds``, and ``end - 1``).
    """

    number: int
    warmup_start: int
    start: int
    end: int
    segments: tuple[Segment, ...]
    own_segments: tuple[Segment, ...]
    snapshots: tuple[int, ...]

    @property
    def frames(self) -> int:
        """Frames the chunk contributes (s: its rows)."""
        return self.end - self.start


@dataclass(frozen=True)
class RecordingPlan:
    """A recording's chunks.

    Attributes
    ----------
    video
        The path given.
    frames
        Frames tracked (all of the recording's, or ``max_frames``).
    fps
        Nominal frame rate (frames/s).
    key_frames
        Key frames in the recording.
    chunks
        The chunks, in order.
    """

    video: str
    frames: int
    fps: float
    key_frames: int
    chunks: tuple[ChunkPlan, ...]


@dataclass
class ChunkResult:
    """What a chunk task returns (picklable; a few numbers per frame and a few tracker copies).

    Attributes
    ----------
    plan
        The chunk.
    frame_time, spot, flag, threshold
        Rows of ``[start, end)``.
    snapshots
        Frame index -> ``(pickled tracker, row of its last detection, counts so far)``.
    counts
        Lit frames and whole-frame searches of ``[start, end)``.
    seconds
        Wall time of the task (s).
    static
        The static lights' positions in ``[warmup_start, end)`` (the camera-motion check's,
        :mod:`vass.tracking.camera_watch`).
    """

    plan: ChunkPlan
    frame_time: list[float]
    spot: list[Spot | None]
    flag: list[str]
    threshold: list[float]
    snapshots: dict[int, tuple[bytes, float, dict[str, int]]]
    counts: dict[str, int]
    seconds: float = 0.0
    static: StaticSeries | None = None


# -- planning ------------------------------------------------------------------------------
@dataclass(frozen=True)
class _File:
    path: str
    pts: np.ndarray  # presentation order
    keys: np.ndarray
    first_index: int
    shift: tuple[float, float] | None


def _list_files(video: str | Path, stream: int | None, single_file: bool
                ) -> tuple[list[_File], VideoInfo]:
    """Every file of the recording with its packets' timestamps and key flags."""
    with open_recording(video, stream=stream, threads=False, single_file=single_file) as rec:
        info = rec.info
        if isinstance(rec, ChapteredSource):
            paths = [str(p) for p in rec.paths]
            shifts = [(offset, chapter.start_time or 0.0)
                      for offset, chapter in zip(rec.offsets, rec.chapter_infos, strict=True)]
        else:
            paths, shifts = [rec.path], [None]
    files, first = [], 0
    for path, shift in zip(paths, shifts, strict=True):
        with VideoSource(path, stream=stream, threads=False) as source:
            pts, keys = source.packet_timestamps()
        if len(pts) == 0:
            raise InputError(f"{path} holds no video packet; nothing to track")
        if not keys[0]:
            raise ChunkingUnsafe(f"{path} does not start with a key frame; it cannot be split "
                                 "(track it in one pass)")
        files.append(_File(path, pts, keys, first, shift))
        first += len(pts)
    return files, info


def _key_indices(files: list[_File]) -> np.ndarray:
    return np.concatenate([f.first_index + np.flatnonzero(f.keys) for f in files])


def _key_at_or_before(keys: np.ndarray, index: int) -> int:
    return int(keys[np.searchsorted(keys, index, side="right") - 1])


def _segments(files: list[_File], begin: int, end: int) -> tuple[Segment, ...]:
    """The frames ``[begin, end)`` per file (``begin`` a key frame)."""
    out = []
    for f in files:
        lo, hi = max(begin, f.first_index), min(end, f.first_index + len(f.pts))
        if lo >= hi:
            continue
        local = lo - f.first_index
        seek = None if local == 0 else int(f.pts[local])
        out.append(Segment(f.path, seek, lo, hi - lo, int(f.pts[local]),
                           int(f.pts[hi - 1 - f.first_index]), f.shift))
    return tuple(out)


def plan_recording(video: str | Path, fps: float | None = None,
                   chunks: ChunkOptions | None = None, *, stream: int | None = None,
                   single_file: bool = False, max_frames: int | None = None,
                   starts: Sequence[int] | None = None) -> RecordingPlan:
    """Split a recording at key frames into chunks (see module docs).

    Parameters
    ----------
    video
        The video, or any chapter of a GoPro recording.
    fps
        Frame rate used to turn seconds into frames; default: the stream's.
    chunks
        Chunk, warm-up and snapshot lengths.
    stream, single_file, max_frames
        As for :func:`vass.track`.
    starts
        Split at the key frames at or before these frames instead of into equal parts (e.g. at
        chapter joins).

    Returns
    -------
    RecordingPlan
        One chunk when the recording is no longer than ``chunk_seconds``.

    Raises
    ------
    InputError
        Not a video; :class:`ChunkingUnsafe` when a file does not start with a key frame.
    """
    chunks = chunks or ChunkOptions()
    files, info = _list_files(video, stream, single_file)
    rate = float(fps or info.fps or 30000 / 1001)
    total = files[-1].first_index + len(files[-1].pts)
    if max_frames is not None:
        total = min(total, int(max_frames))
    keys = _key_indices(files)
    if starts is None:
        count = max(1, math.ceil(total / (chunks.chunk_seconds * rate)))
        starts = [round(k * total / count) for k in range(1, count)]
    firsts = [0]
    for wanted in sorted(s for s in starts if 0 < s < total):
        start = _key_at_or_before(keys, wanted)
        if start > firsts[-1]:
            firsts.append(start)
    warmup = max(1, round(chunks.warmup_seconds * rate))
    every = max(1, round(chunks.snapshot_seconds * rate))
    plans = []
    for number, (start, end) in enumerate(zip(firsts, [*firsts[1:], total], strict=True)):
        begin = 0 if start == 0 else _key_at_or_before(keys, max(0, start - warmup))
        marks = sorted({start - 1, *range(start - 1 + every, end - 1, every), end - 1} - {-1})
        plans.append(ChunkPlan(number, begin, start, end, _segments(files, begin, end),
                               _segments(files, start, end), tuple(marks)))
    return RecordingPlan(str(video), total, rate, int(np.count_nonzero(keys < total)),
                         tuple(plans))


# -- one chunk -----------------------------------------------------------------------------
def _segment_frames(segments: tuple[Segment, ...], stream: int | None, threads: bool | int
                    ) -> Iterator[LumaFrame]:
    """The frames of ``segments``, numbered and timed as a one-pass decode numbers them."""
    for seg in segments:
        with VideoSource(seg.path, stream=stream, threads=threads) as source:
            base = source.info.time_base
            taken = 0
            for frame in source.frames_from(seg.seek_pts, seg.first_index):
                if frame.time != float((seg.first_pts if taken == 0 else seg.last_pts) * base) \
                        and taken in (0, seg.count - 1):
                    # The first and last frames must be the packets' (a lost frame shifts them).
                    raise ChunkingUnsafe(f"{seg.path}: frame {frame.index} decoded at "
                                         f"{frame.time:.4f} s, not at its packet's time: a "
                                         "frame was lost or the seek missed its key frame")
                if seg.shift is not None:
                    frame = LumaFrame(frame.index, seg.shift[0] + frame.time - seg.shift[1],
                                      frame.luma, frame.chroma)
                taken += 1
                yield frame
                if taken == seg.count:
                    break
            if taken != seg.count or source.skipped_packets:
                raise ChunkingUnsafe(f"{seg.path}: {taken} of the {seg.count} frames from "
                                     f"frame {seg.first_index} decoded "
                                     f"({source.skipped_packets} undecodable packets)")


class _Window:
    """The interface of a video source for :func:`~vass.tracking.frame_loop.run_frame_loop`:
    frames up to ``stop``."""

    def __init__(self, info: VideoInfo, frames: Iterator[LumaFrame], stop: int) -> None:
        self.info = info
        self._frames = frames
        self.stop = stop

    def frames(self) -> Iterator[LumaFrame]:
        for frame in self._frames:
            yield frame
            if frame.index + 1 >= self.stop:
                return


class _Snapshots:
    """Tracking's per-frame hook in a chunk: copies the tracker at the planned frames and
    passes the frames of ``[start, end)`` on to a progress counter."""

    def __init__(self, tracker: LedTracker, counts: dict[str, int], marks: tuple[int, ...],
                 start: int, height: int, counter: Any = None) -> None:
        self.tracker, self.counts, self.marks = tracker, counts, set(marks)
        self.start, self.counter = start, counter
        self.last_v = height / 2.0
        self.taken: dict[int, tuple[bytes, float, dict[str, int]]] = {}

    def add(self, index: int, luma: Any, spot: Spot | None) -> None:
        if spot is not None:
            self.last_v = spot.v
        if index in self.marks:
            self.taken[index] = (pickle.dumps(self.tracker, protocol=pickle.HIGHEST_PROTOCOL),
                                 self.last_v, dict(self.counts))
        if self.counter is not None and index >= self.start:
            self.counter.add(index - self.start, luma, spot)


def _run_or_raise(window: _Window, step: Any, opts: TrackOptions) -> None:
    """The frame loop over a chunk's frames; Ctrl-C goes on to the chunks' runner."""
    interrupted = run_frame_loop(window, step, max_frames=opts.max_frames)
    if interrupted is not None:
        raise interrupted


def _setup(video: str | Path, calibration: Calibration | str | Path, opts: TrackOptions
           ) -> tuple[Calibration, VideoInfo, Any, float, ChapteredSource | VideoSource]:
    calib = as_calibration(calibration)
    with open_recording(video, stream=opts.stream, threads=False,
                        single_file=opts.single_file) as source:
        info = source.info
        calib.intrinsics.check_image_size(info.width, info.height, f"the video {source.path!r}")
        check_against_video(opts, calib, info)
        timing = recording_timing(source, calib, video, opts)
    return calib, info, timing, scale_px_per_m(calib, opts.marker_height), source


def track_chunk(video: str | Path, calibration: Calibration | str | Path, chunk: ChunkPlan,
                options: dict[str, Any] | None = None, counter: Any = None) -> ChunkResult:
    """Track one chunk of a recording (a task: it carries paths and a plan, never frames).

    Parameters
    ----------
    video
        The recording (as given to :func:`plan_recording`).
    calibration
        A :class:`calib.Calibration` or the path of a ``calib.json``.
    chunk
        The chunk, from :func:`plan_recording`.
    options
        Keywords of :func:`vass.track`.
    counter
        Optional factory, ``counter(chunk)`` -> a hook with ``add(i, luma, spot)`` called for the
        chunk's own frames (``i`` from 0) and ``flush()`` at the end.

    Returns
    -------
    ChunkResult
        The rows of ``[start, end)`` and the tracker's copies.

    Raises
    ------
    ChunkingUnsafe
        The frames decoded are not those the packets announced.
    """
    began = time.perf_counter()
    opts = TrackOptions.from_keywords(**(options or {}))
    calib, info, timing, px_per_m, _ = _setup(video, calibration, opts)
    tracker = LedTracker(opts.tracker, px_per_m, (info.width, info.height))
    rows = LedRows(offset=chunk.warmup_start)
    counts = new_counts()
    progress = counter(chunk) if counter is not None else None
    hook = _Snapshots(tracker, counts, chunk.snapshots, chunk.start, info.height, progress)
    watch = CameraWatch(info, calib, opts.detection, opts.marker_height)
    frames = _segment_frames(chunk.segments, opts.stream, opts.threads)
    step = led_step(info, timing, opts, tracker, rows, counts, watch.recorder(hook))
    _run_or_raise(_Window(info, frames, chunk.end), step, opts)
    if progress is not None and hasattr(progress, "flush"):
        progress.flush()
    if len(rows.flag) != chunk.end - chunk.warmup_start:
        raise ChunkingUnsafe(f"chunk {chunk.number} gave {len(rows.flag)} rows for frames "
                             f"{chunk.warmup_start}-{chunk.end - 1}")
    skip = chunk.start - chunk.warmup_start
    at_start = hook.taken[chunk.start - 1][2] if chunk.start > 0 else new_counts()
    own = {key: counts[key] - at_start[key] for key in counts}
    return ChunkResult(chunk, rows.frame_time[skip:], rows.spot[skip:], rows.flag[skip:],
                       rows.threshold[skip:], hook.taken, own, time.perf_counter() - began,
                       watch.monitor.series())


# -- stitching -----------------------------------------------------------------------------
def _lights_agree(a: LedTracker, b: LedTracker) -> bool:
    """Both trackers know the same other lights, in the same standing (see :func:`same_state`)."""
    if len(a.lights) != len(b.lights):
        return False
    radius = a.config.static_radius_px
    static_a, static_b = a.static_lights(), b.static_lights()
    unmatched = list(b.lights)
    for light in a.lights:
        near = [o for o in unmatched if np.hypot(*(o.position - light.position)) <= radius]
        if len(near) != 1:
            return False
        other = near[0]
        unmatched.remove(other)
        if light.misses != other.misses or (light in static_a) != (other in static_b):
            return False
        if light in static_a:
            if np.hypot(*(light.origin - other.origin)) > radius:
                return False
        elif light.travel <= radius or other.travel <= radius:
            return False  # a still light too young to be static yet: it may become so apart
    return True


def same_state(a: LedTracker, b: LedTracker) -> bool:
    """True if two trackers will take the same decisions on the same frames: both have the LED,
    with the same misses, positions, velocities and covariances within
    :data:`STATE_POSITION_TOL_PX`, :data:`STATE_VELOCITY_TOL_PX_S` and
    :data:`STATE_COVARIANCE_RTOL`, the LED last seen at the same time, and the same other
    lights (matched within ``static_radius_px``) with the same misses and static standing (a
    still light not yet static in either is a disagreement)."""
    if a.state is None or b.state is None or a.misses != b.misses:
        return False
    if a.last_seen is None or b.last_seen is None or a.last_seen[0] != b.last_seen[0]:
        return False
    if np.abs(a.state.position - b.state.position).max() > STATE_POSITION_TOL_PX \
            or np.abs(a.state.velocity - b.state.velocity).max() > STATE_VELOCITY_TOL_PX_S \
            or not np.allclose(a.state.covariance, b.state.covariance,
                               rtol=STATE_COVARIANCE_RTOL, atol=0.0):
        return False
    return _lights_agree(a, b)


@dataclass
class _Chain:
    """The one-pass tracker's stand-in at the end of the stitched rows."""

    tracker: LedTracker
    last_v: float
    acquisition: str = "none"

    def advance(self, tracker: LedTracker, last_v: float) -> None:
        self.tracker, self.last_v = tracker, last_v
        if self.acquisition == "none":
            self.acquisition = tracker.acquisition


@dataclass
class Seam:
    """How a chunk joined the one before.

    Attributes
    ----------
    chunk
        The chunk's index in the plan.
    frame
        The recording's index of its first frame.
    repaired_frames
        Frames from its start re-tracked by the previous chunk's tracker (0: accepted as it
        was; the chunk's length: the two trackers never agreed).
    """

    chunk: int
    frame: int
    repaired_frames: int


@dataclass
class _Stitched:
    rows: LedRows = field(default_factory=LedRows)
    counts: dict[str, int] = field(default_factory=new_counts)
    seams: list[Seam] = field(default_factory=list)

    def extend(self, frame_time: list[float], spot: list[Spot | None], flag: list[str],
               threshold: list[float]) -> None:
        self.rows.frame_time += frame_time
        self.rows.spot += spot
        self.rows.flag += flag
        self.rows.threshold += threshold

    def backfill(self, decisions: list[tuple[int, Spot | None, str]]) -> None:
        for index, spot, flag in decisions:
            self.rows.set(index, spot, flag)

    def count(self, counts: dict[str, int], sign: int = 1) -> None:
        for key, value in counts.items():
            self.counts[key] += sign * value


def _repair(result: ChunkResult, chain: _Chain, out: _Stitched, info: VideoInfo, timing: Any,
            opts: TrackOptions) -> None:
    """Continue the previous tracker through the chunk until it agrees with one of the chunk's
    copies (then the chunk's rows follow), or to the chunk's end."""
    plan = result.plan
    rows = LedRows(offset=plan.start)
    counts = new_counts()
    frames = _segment_frames(plan.own_segments, opts.stream, opts.threads)
    tracker = chain.tracker
    step = led_step(info, timing, opts, tracker, rows, counts, start_v=chain.last_v)
    marks = [m for m in sorted(result.snapshots) if m >= plan.start]
    handover = None
    for mark in marks:
        _run_or_raise(_Window(info, frames, mark + 1), step, opts)
        if len(rows.flag) != mark + 1 - plan.start:
            raise ChunkingUnsafe(f"repairing chunk {plan.number}: frames ended early")
        copy = pickle.loads(result.snapshots[mark][0])
        if mark < plan.end - 1 and same_state(tracker, copy):
            handover = mark
            break
    frames.close()
    out.backfill(rows.before)
    out.extend(rows.frame_time, rows.spot, rows.flag, rows.threshold)
    out.count(counts)
    if handover is None:
        out.seams.append(Seam(plan.number, plan.start, plan.frames))
        chain.advance(tracker, step.last_v)
        return
    skip = handover + 1 - plan.start
    out.extend(result.frame_time[skip:], result.spot[skip:], result.flag[skip:],
               result.threshold[skip:])
    # The chunk's own counts after the handover: at its end minus at the handover.
    out.count(result.counts)
    out.count(result.snapshots[plan.start - 1][2])
    out.count(result.snapshots[handover][2], -1)
    out.seams.append(Seam(plan.number, plan.start, skip))
    end_tracker, end_v, _ = result.snapshots[plan.end - 1]
    chain.advance(pickle.loads(end_tracker), end_v)


def stitch(results: list[ChunkResult], video: str | Path, calibration: Calibration | str | Path,
           options: dict[str, Any] | None = None, *, interrupted: bool = False
           ) -> pd.DataFrame:
    """The chunks' rows as the one-pass track (see module docs for the rule and for "equal").

    Parameters
    ----------
    results
        Results of :func:`track_chunk` for consecutive chunks from the first (a prefix of the
        recording when ``interrupted``).
    video, calibration, options
        As given to :func:`track_chunk`.
    interrupted
        The results stop short of the recording's end: the track is a partial one.

    Returns
    -------
    DataFrame
        As :func:`vass.track`; ``attrs["summary"]["chunks"]`` lists the chunks and how each
        seam was joined.
    """
    opts = TrackOptions.from_keywords(**(options or {}))
    calib, info, timing, px_per_m, source = _setup(video, calibration, opts)
    results = sorted(results, key=lambda r: r.plan.start)
    out = _Stitched()
    chain: _Chain | None = None
    for result in results:
        plan = result.plan
        if plan.start != len(out.rows.flag):
            raise ValueError(f"chunk {plan.number} starts at frame {plan.start}, not "
                             f"{len(out.rows.flag)}: the chunks must be consecutive")
        if chain is not None:
            copy = pickle.loads(result.snapshots[plan.start - 1][0])
            if not same_state(chain.tracker, copy):
                _repair(result, chain, out, info, timing, opts)
                continue
            out.seams.append(Seam(plan.number, plan.start, 0))
        out.extend(result.frame_time, result.spot, result.flag, result.threshold)
        out.count(result.counts)
        end_tracker, end_v, _ = result.snapshots[plan.end - 1]
        if chain is None:
            chain = _Chain(pickle.loads(end_tracker), end_v)
            chain.acquisition = chain.tracker.acquisition
        else:
            chain.advance(pickle.loads(end_tracker), end_v)
    acquisition = "none" if chain is None else chain.acquisition
    if chain is not None and not interrupted:
        out.backfill(list(chain.tracker.finish()))
        if chain.tracker.acquisition == "steady":
            acquisition = "steady"
    # the chunks' static lights as one series: the camera checked as in one pass
    watch = CameraWatch(info, calib, opts.detection, opts.marker_height)
    parts = [r.static for r in results if r.static is not None]
    corrected = 0
    if len(parts) == len(results):
        watch.finish_series(merge_series(parts, len(out.rows.frame_time),
                                         watch.config.accept_px), out.rows.frame_time)
        corrected = watch.correct_led_rows(out.rows)
    table = led_table(out.rows, calib, timing, opts)
    summary = track_summary(table, source, out.counts, opts, px_per_m, acquisition, interrupted)
    summary["timing"] = timing.describe()
    summary["chunks"] = [{"chunk": r.plan.number, "warmup_start": r.plan.warmup_start,
                          "start": r.plan.start, "end": r.plan.end,
                          "seconds": round(r.seconds, 3)} for r in results]
    summary["seams"] = [vars(s) for s in out.seams]
    if watch.result is not None:
        watch.record(summary, corrected)
    else:  # chunk results made without the static lights: the camera is not checked
        summary["camera_motion"] = None
        summary["camera_check"] = {"note": CHUNKS_UNCHECKED}
    table.attrs["summary"] = summary
    return table


# -- the whole recording -------------------------------------------------------------------
def track_chunked(video_path: str | Path, calibration: Calibration | str | Path, *,
                  chunks: ChunkOptions | None = None, client: Any = None,
                  progress: bool = False, counter: Any = None, plan: RecordingPlan | None = None,
                  **options: Any) -> pd.DataFrame:
    """Track a recording in chunks, in parallel on a Dask ``client`` (or one after the other in
    this process), stitched into the one-pass track (module docs).

    Parameters
    ----------
    video_path
        The video, or any chapter of a GoPro recording.
    calibration
        A :class:`calib.Calibration` or the path of a ``calib.json``.
    chunks
        Chunk, warm-up and snapshot lengths.
    client
        A :class:`distributed.Client`; None tracks the chunks here, in turn.
    progress
        A progress bar of frames (counted per chunk done) on stderr.
    counter
        Optional picklable factory, ``counter(chunk_plan)`` -> a progress hook for
        :func:`track_chunk`, built where the chunk is tracked.
    plan
        The chunks (default: :func:`plan_recording` with ``chunks``).
    **options
        Keywords of :func:`vass.track` (not ``recorder``: no action shot from chunks).

    Returns
    -------
    DataFrame
        As :func:`vass.track`.

    Raises
    ------
    InputError
        As :func:`vass.track`.
    TrackingInterrupted
        On Ctrl-C, with the rows of the chunks finished from the first on.
    """
    opts = TrackOptions.from_keywords(**options)
    try:
        if plan is None:
            plan = plan_recording(video_path, chunks=chunks, stream=opts.stream,
                                  single_file=opts.single_file, max_frames=opts.max_frames)
        results = _run_chunks(plan, video_path, calibration, options, client, progress,
                              counter)
    except ChunkingUnsafe as exc:
        warnings.warn(f"{exc}; the recording is tracked in one pass", TrackWarning, stacklevel=2)
        return track(video_path, calibration, progress=progress, **options).table
    except _Interrupted as stop:
        table = stitch(stop.done, video_path, calibration, options, interrupted=True)
        raise TrackingInterrupted(table) from None
    table = stitch(results, video_path, calibration, options)
    check_stitched(table, video_path, opts)
    return table


def check_stitched(table: pd.DataFrame, video: str | Path, opts: TrackOptions) -> None:
    """What :func:`vass.track` refuses or warns about, for a stitched track."""
    summary = table.attrs["summary"]
    counts = {"lit_frames": summary["lit_frames"],
              "full_frame_searches": summary["full_frame_searches"]}
    with open_recording(video, stream=opts.stream, threads=False,
                        single_file=opts.single_file) as source:
        check_led_track(table, source, counts, summary, opts)
    check_stabilised_record(summary, opts.refuse_stabilised)
    warn_record(summary, stacklevel=3)


class _Interrupted(Exception):
    def __init__(self, done: list[ChunkResult]) -> None:
        super().__init__("interrupted")
        self.done = done


def _run_chunks(plan: RecordingPlan, video: str | Path, calibration: Calibration | str | Path,
                options: dict[str, Any], client: Any, progress: bool, counter: Any
                ) -> list[ChunkResult]:
    """Every chunk's result, in order; on Ctrl-C, :class:`_Interrupted` with the finished
    chunks from the first on."""
    from vass_base.progress import progress_bar

    done: dict[int, ChunkResult] = {}
    bar = progress_bar(plan.frames, "tracking in chunks", "frame", enabled=progress,
                       dynamic_ncols=True, leave=False)
    try:
        if client is None:
            for chunk in plan.chunks:
                done[chunk.number] = track_chunk(video, calibration, chunk, options, counter)
                bar.update(chunk.frames)
        else:
            from distributed import as_completed

            # A lost worker's chunk is run again by the scheduler (allowed-failures); an error
            # of the chunk's own (ChunkingUnsafe) is not worth a retry.
            futures = [client.submit(track_chunk, str(video), calibration, chunk, options,
                                     counter, pure=False, key=f"vass-chunk-{chunk.number}-"
                                     f"{Path(video).name}-{time.time_ns()}")
                       for chunk in plan.chunks]
            try:
                for future in as_completed(futures):
                    result = future.result()
                    done[result.plan.number] = result
                    bar.update(result.plan.frames)
            except KeyboardInterrupt:
                client.cancel(futures)
                raise
    except KeyboardInterrupt:
        prefix = []
        for chunk in plan.chunks:
            if chunk.number not in done:
                break
            prefix.append(done[chunk.number])
        raise _Interrupted(prefix) from None
    finally:
        bar.close()
    return [done[c.number] for c in plan.chunks]
