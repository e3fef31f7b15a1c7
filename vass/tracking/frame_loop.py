"""The one frame loop of tracking, and its per-frame step, for the LED and for marker files.

Per frame (:class:`FrameStep`, the hot loop, kept small next to the decoder's work):

1. the luma plane's dark level and threshold (:func:`vass.detection.frame_levels`, a histogram
   of a 1/256 subsample), which also says whether the frame is lit (not a dark room);
2. the capture time of the frame at the row of the last detection (the motion models run on
   capture times; a light's row moves < 10 px per frame, so this gives its delay to ~0.1 ms);
3. the spots in windows around the association's predictions, or in the whole frame when it
   asks for it (a light not yet known, lost, or a survey due), when the frame is lit, or when a
   spot runs out of its window;
4. the association's decision (:class:`Association` over the one association of tracking,
   :class:`~vass.tracking.light_tracker.LightTracker`: the single LED's
   :class:`~vass.tracking.tracker.LedTracker`, one light, or a marker file's
   :class:`~vass.tracking.marker_tracker.MarkerTracker`), written into its rows;
5. the per-frame hook, ``hook.add(index, luma, spot)`` (the action shot's trail, a chunk's
   tracker copies, a static-light monitor; ``spot`` the LED's, None with a marker file;
   :func:`combined_hooks` makes several one).

:func:`run_frame_loop` feeds a recording's decoded frames to a step, with a progress bar, up to
``max_frames``, and stops cleanly on Ctrl-C (or a stop signal raised as one).  ``vass track``
(with or without a marker file), each chunk of the chunked tracker and the seams it repairs
use it; ``vass live`` calls the same step on each frame as it arrives.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any, Protocol

import numpy as np

from vass.detection import DetectionConfig, FrameLevels, Spot, find_spots, find_spots_around
from vass.detection import frame_levels as measure_levels
from vass.tracking.frame_timing import FrameTiming

#: A search window ``(u0, v0, u1, v1)`` (px).
Box = tuple[int, int, int, int]


def new_counts() -> dict[str, int]:
    """The loop's counters: frames that were not dark, and whole-frame searches."""
    return {"lit_frames": 0, "full_frame_searches": 0}


class Association(Protocol):
    """Which spot of a frame is which light: what :class:`FrameStep` asks of a tracker.

    Attributes
    ----------
    whole_frame_if_cut
        Search the whole frame when a spot still runs out of its widened window (the single
        LED's rule; the marker tracker keeps the spots of its windows).
    """

    whole_frame_if_cut: bool

    def needs_full_frame(self, index: int) -> bool:
        """True if frame ``index`` must be searched whole."""

    def search_boxes(self, time: float) -> list[Box] | None:
        """Windows to search at capture time ``time`` (s); None for the whole frame."""

    def decide(self, frame: Any, threshold: float, time: float, spots: list[Spot],
               full_frame: bool) -> Any:
        """Decide frame ``frame`` (``index``, ``time``, ``luma``, ``chroma``) from its spots,
        write the decision (and any earlier frame's it resolves) into the rows; returns it."""

    def seen_row(self, result: Any) -> float | None:
        """The image row (px) of the lights found in ``result``, None when none was."""

    def hook_spot(self, result: Any) -> Spot | None:
        """The spot the per-frame hook is given (the single LED's), or None."""


class FrameHook(Protocol):
    """A per-frame hook: called after each frame's decision."""

    def add(self, index: int, luma: np.ndarray, spot: Spot | None) -> None:
        """Frame ``index``'s luma (a view, valid during the call) and the LED's spot."""


class _Hooks:
    """Several per-frame hooks called in turn."""

    def __init__(self, hooks: list[FrameHook]) -> None:
        self.hooks = hooks

    def add(self, index: int, luma: np.ndarray, spot: Spot | None) -> None:
        for hook in self.hooks:
            hook.add(index, luma, spot)


def combined_hooks(*hooks: FrameHook | None) -> FrameHook | None:
    """One per-frame hook calling each of ``hooks`` (None ones left out) in turn; None when
    there is none (e.g. an action shot's recorder and a static-light monitor on one loop)."""
    given = [hook for hook in hooks if hook is not None]
    if not given:
        return None
    return given[0] if len(given) == 1 else _Hooks(given)


class FrameStep:
    """One frame of tracking (see module docs), callable frame by frame: by
    :func:`run_frame_loop`, and by ``vass live`` as frames arrive.

    Parameters
    ----------
    info
        The video's :class:`~vass.video.VideoInfo` (size, luma range).
    timing
        The frames' read-out and exposures.
    detection
        Detection settings.
    association
        The tracker's side (:class:`Association`).
    counts
        Counters it adds to (:func:`new_counts`).
    hook
        Optional per-frame hook (:class:`FrameHook`).
    start_v
        Row of the last detection before the first frame (px; a chunk's repair continuing a
        tracker); None: mid-frame.
    """

    def __init__(self, info: Any, timing: FrameTiming, detection: DetectionConfig,
                 association: Association, counts: dict[str, int] | None = None,
                 hook: FrameHook | None = None, *, start_v: float | None = None) -> None:
        self.info, self.timing, self.detection = info, timing, detection
        self.association = association
        self.counts = new_counts() if counts is None else counts
        self.hook = hook
        self.scratch = np.empty((info.height, info.width), np.uint8)
        self.last_v = info.height / 2.0 if start_v is None else float(start_v)

    def levels(self, luma: np.ndarray) -> FrameLevels:
        """The frame's dark level, threshold and lit test."""
        return measure_levels(luma, self.detection, self.info.luma_max, self.info.full_range)

    def __call__(self, frame: Any) -> Any:
        """Track one decoded frame (``index``, ``time``, ``luma``, ``chroma``); returns the
        association's decision, already written to its rows."""
        association, luma = self.association, frame.luma
        levels = self.levels(luma)
        time = frame.time + self.timing.capture_delay(frame.index, frame.time, self.last_v)
        spots, full = self.spots(luma, levels, time,
                                 association.needs_full_frame(frame.index) or levels.lit)
        result = association.decide(frame, levels.threshold, time, spots, full)
        v = association.seen_row(result)
        if v is not None:
            self.last_v = v
        if self.hook is not None:
            self.hook.add(frame.index, luma, association.hook_spot(result))
        return result

    def spots(self, luma: np.ndarray, levels: FrameLevels, time: float, full: bool
              ) -> tuple[list[Spot], bool]:
        """The frame's spots in the association's windows or in the whole frame, and whether
        the whole frame was searched (counted)."""
        spots: list[Spot] = []
        if not full:
            boxes = self.association.search_boxes(time)
            if boxes is None:
                full = True
            else:
                spots, cut = spots_in_boxes(luma, levels, self.detection, boxes)
                full = cut and self.association.whole_frame_if_cut
        if full:
            self.counts["full_frame_searches"] += 1
            spots, lit = find_spots(luma, levels, self.detection, self.scratch)
            self.counts["lit_frames"] += int(lit)
        return spots, full


def spots_in_boxes(luma: np.ndarray, levels: FrameLevels, detection: DetectionConfig,
                   boxes: list[Box]) -> tuple[list[Spot], bool]:
    """The spots of every window (a spot found in two windows counted once), and whether a
    spot still ran out of its widened window (:func:`vass.detection.find_spots_around`)."""
    if len(boxes) == 1:
        return find_spots_around(luma, levels, detection, boxes[0])
    spots: list[Spot] = []
    cut = False
    for box in boxes:
        found, box_cut = find_spots_around(luma, levels, detection, box)
        spots.extend(found)
        cut |= box_cut
    return unique_spots(spots), cut


def unique_spots(spots: list[Spot]) -> list[Spot]:
    """Spots found twice (in two windows) counted once."""
    out: list[Spot] = []
    for spot in spots:
        if not any(abs(spot.u - s.u) < 0.5 and abs(spot.v - s.v) < 0.5 for s in out):
            out.append(spot)
    return out


def frames_up_to(frames: Iterable[Any], max_frames: int | None) -> Iterator[Any]:
    """The frames whose index is below ``max_frames`` (all of them for None)."""
    for frame in frames:
        if max_frames is not None and frame.index >= max_frames:
            return
        yield frame


def run_frame_loop(source: Any, step: Any, *, max_frames: int | None = None,
                   progress: bool = False) -> KeyboardInterrupt | None:
    """Feed every decoded frame of ``source`` (``info``, ``frames()``) to ``step``.

    Parameters
    ----------
    source
        A :class:`~vass.video.VideoSource`, a :class:`~vass.video.chapters.ChapteredSource`
        or anything with their ``info`` and ``frames()`` (a chunk's frames).
    step
        Called with each frame (a :class:`FrameStep`).
    max_frames
        Stop before the frame with this index (None: every frame).
    progress
        A progress bar with frames per second on stderr.

    Returns
    -------
    KeyboardInterrupt or None
        The interruption (Ctrl-C, or a stop signal raised as one) that ended the loop early,
        None when every frame was stepped; the rows hold the frames done either way.
    """
    from vass_base.progress import progress_bar

    total = source.info.frame_count
    if max_frames is not None:
        total = min(total or max_frames, max_frames)
    bar = progress_bar(total, "tracking", "frame", enabled=progress, dynamic_ncols=True,
                       leave=False)
    try:
        for frame in frames_up_to(source.frames(), max_frames):
            step(frame)
            bar.update(1)
    except KeyboardInterrupt as exc:
        return exc
    finally:
        bar.close()
    return None
