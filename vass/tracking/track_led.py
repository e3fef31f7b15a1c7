"""The single LED's side of the frame loop: its rows, its association and its table.

:class:`LedAssociation` puts :class:`~vass.tracking.tracker.LedTracker` (the one association,
:class:`~vass.tracking.light_tracker.LightTracker`, on one light, with the LED's acquisition:
the light that moves, static and companion lights, the steady-light fallback) behind the
frame loop's :class:`~vass.tracking.frame_loop.Association`; :class:`LedRows` holds its per-frame
decisions; :func:`led_table` makes them the ``track.csv`` table (one light's columns,
:func:`vass.tracking.light_table.measure_light`, with the partial-exposure flags and the gap
filling).  ``vass track``, the chunked tracker and ``vass live`` build their LED tracking from
these.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from calib.calibration import Calibration
from vass.detection import Spot
from vass.tracking.flags import MISSING
from vass.tracking.frame_loop import FrameHook, FrameStep
from vass.tracking.frame_timing import FrameTiming
from vass.tracking.light_table import PHOTOMETRY, measure_light
from vass.tracking.tracker import LedTracker, StepResult


@dataclass
class LedRows:
    """Per-frame results, grown as the video is decoded (a few numbers per frame).

    Attributes
    ----------
    frame_time
        Each row's frame time (s, the video's clock).
    spot
        Each row's LED detection, or None (``missing``).
    flag
        Each row's flag (``ok``, ``ambiguous``, ``missing``).
    threshold
        Each frame's detection threshold (luma codes).
    offset
        The recording's index of the first row (a chunk of a recording starts later than 0).
    before
        Decisions ``(index, spot, flag)`` about frames before ``offset`` (an acquisition's
        backfill reaching back before the chunk).
    """

    frame_time: list[float] = field(default_factory=list)
    spot: list[Spot | None] = field(default_factory=list)
    flag: list[str] = field(default_factory=list)
    threshold: list[float] = field(default_factory=list)
    offset: int = 0
    before: list[tuple[int, Spot | None, str]] = field(default_factory=list)

    def add(self, time: float, threshold: float) -> None:
        """A new frame's row (``missing`` until decided)."""
        self.frame_time.append(time)
        self.spot.append(None)
        self.flag.append(MISSING)
        self.threshold.append(threshold)

    def set(self, index: int, spot: Spot | None, flag: str) -> None:
        """The decision about frame ``index`` (of the recording)."""
        if index < self.offset:
            self.before.append((index, spot, flag))
            return
        self.spot[index - self.offset] = spot
        self.flag[index - self.offset] = flag


class LedAssociation:
    """The LED tracker behind the frame loop (:class:`~vass.tracking.frame_loop.Association`).

    Parameters
    ----------
    tracker
        The LED's tracker.
    rows
        Where its decisions go.
    """

    #: A spot cut by its widened window: the whole frame is searched.
    whole_frame_if_cut = True

    def __init__(self, tracker: LedTracker, rows: LedRows) -> None:
        self.tracker, self.rows = tracker, rows

    def needs_full_frame(self, index: int) -> bool:
        return self.tracker.needs_full_frame(index)

    def search_boxes(self, time: float) -> list[tuple[int, int, int, int]] | None:
        box = self.tracker.search_box(time)
        return None if box is None else [box]

    def decide(self, frame: Any, threshold: float, time: float, spots: list[Spot],
               full_frame: bool) -> StepResult:
        self.rows.add(frame.time, threshold)
        result = self.tracker.step(frame.index, time, spots, full_frame=full_frame)
        self.rows.set(frame.index, result.spot, result.flag)
        for index, spot, flag in result.backfill:
            self.rows.set(index, spot, flag)
        return result

    def seen_row(self, result: StepResult) -> float | None:
        return None if result.spot is None else result.spot.v

    def hook_spot(self, result: StepResult) -> Spot | None:
        return result.spot

    def finish(self) -> None:
        """The end of the video: the tracker's last decisions (a steady light taken as the
        LED) into the rows."""
        for index, spot, flag in self.tracker.finish():
            self.rows.set(index, spot, flag)


def led_step(info: Any, timing: FrameTiming, opts: Any, tracker: LedTracker, rows: LedRows,
             counts: dict[str, int] | None = None, hook: FrameHook | None = None, *,
             start_v: float | None = None) -> FrameStep:
    """The frame step of the single LED (:class:`~vass.tracking.frame_loop.FrameStep`).

    Parameters
    ----------
    info
        The video's :class:`~vass.video.VideoInfo`.
    timing
        The frames' read-out and exposures.
    opts
        The :class:`~vass.tracking.track_video.TrackOptions` (its ``detection``).
    tracker, rows
        The LED's tracker and the rows it fills.
    counts
        Counters of lit frames and whole-frame searches, added to.
    hook
        Optional ``hook.add(index, luma, spot)`` after each frame.
    start_v
        Row of the last detection before the first frame (px); None: mid-frame.
    """
    return FrameStep(info, timing, opts.detection, LedAssociation(tracker, rows), counts, hook,
                     start_v=start_v)


def led_table(rows: LedRows, calib: Calibration, timing: FrameTiming, opts: Any
              ) -> pd.DataFrame:
    """All rows as the ``track.csv`` table: times, metres and uncertainties, vectorised
    (:func:`~vass.tracking.light_table.measure_light` at ``opts.marker_height``, with the
    partial-exposure flags and ``opts.interpolate_gaps``)."""
    n = len(rows.flag)
    frame_time = np.asarray(rows.frame_time, dtype=float)
    light = measure_light(rows.spot, rows.flag, frame_time, calib, timing, opts.marker_height,
                          opts.pixel_sigma_floor, partial_exposures=True,
                          interpolate_gaps=opts.interpolate_gaps)
    table = pd.DataFrame({
        "frame": np.arange(n, dtype=np.int64), "t": light["t"], "u": light["u"],
        "v": light["v"], "x": light["x"], "y": light["y"],
        "flag": pd.Series(light["flag"], dtype=object).astype(str),
        "sigma_x": light["sigma_x"], "sigma_y": light["sigma_y"], "frame_time": frame_time,
        "exposure": light["exposure"], "sigma_u": light["sigma_u"], "sigma_v": light["sigma_v"],
        **{name: light[name] for name in PHOTOMETRY},
        "threshold": np.asarray(rows.threshold, dtype=float)})
    missing = table["flag"] == MISSING
    table.loc[missing, ["sigma_u", "sigma_v"]] = np.nan
    return table
