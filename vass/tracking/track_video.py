"""``track(video, calibration)``: the LED's path in a video, one row per frame (``track.csv``).

Per frame (the hot loop, kept small next to the decoder's work):

1. the luma plane's dark level and threshold (:func:`vass.detection.frame_levels`, a histogram of
   a 1/256 subsample);
2. the spots in a window around the motion model's prediction, or in the whole frame when the
   LED is not yet known, has been lost, or a survey of the other lights is due;
3. the tracker's decision (:class:`vass.tracking.tracker.LedTracker`): which spot is the LED, and
   the flag.

Then, for all rows at once: rows whose exposure an occlusion cut short
(:mod:`vass.tracking.exposure`), capture times (rolling shutter, mid-exposure), optional gap
filling, metres on the marker's plane and their uncertainty.

Bad input raises :class:`vass_base.errors.InputError`; a video that stops decoding part-way gives
the rows decoded so far and a :class:`TrackWarning`; an interrupted run raises
:class:`TrackingInterrupted` carrying the rows done.
"""

from __future__ import annotations

import contextlib
import dataclasses
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from calib.calibration import Calibration
from calib.marker import LED_HEIGHT_M
from vass.detection import DetectionConfig, Spot, find_spots, find_spots_around, frame_levels
from vass.markers.marker_file import MarkerSet, read_marker_file
from vass.markers.spacing_check import describe_mismatch
from vass.tracking.camera_watch import CameraWatch
from vass.tracking.darkroom import check_dark_room, not_dark_message
from vass.tracking.exposure import flag_partial_exposures_by_setting
from vass.tracking.flags import AMBIGUOUS, FLAGS, MISSING, OK
from vass.tracking.frame_timing import FrameTiming, resolve_timing
from vass.tracking.interpolate import interpolate_gaps
from vass.tracking.marker_tracker import MarkerTracker, MarkerTrackerConfig
from vass.tracking.metric import plane_jacobian, scale_px_per_m, to_metres
from vass.tracking.track_markers import MarkerRows, marker_tables, track_marker_frames
from vass.tracking.tracker import LedTracker, TrackerConfig
from vass.tracking.uncertainty import calibration_sigma, position_sigma
from vass.video import VideoSource
from vass.video.chapters import ChapteredSource, open_recording
from vass.video.recording import recording_telemetry
from vass_base.errors import InputError, VassWarning

#: Smallest video side the tracker takes (px): the dark level is the median of every 16th
#: pixel (DetectionConfig.dark_stride), so a side of 64 px gives it 4 x 4 samples at least,
#: and the band-pass centroid's 15 px disc with its search window fits several times over.
MIN_FRAME_SIDE_PX = 64


class TrackWarning(VassWarning):
    """Something the user should know about a track that was nevertheless produced."""


class TrackingInterrupted(KeyboardInterrupt):
    """Tracking was interrupted; :attr:`partial` holds the rows tracked until then (and
    :attr:`lights` a marker track's per-light detections)."""

    def __init__(self, partial: pd.DataFrame, lights: pd.DataFrame | None = None) -> None:
        super().__init__("tracking interrupted")
        self.partial = partial
        self.lights = lights


@dataclass(frozen=True)
class TrackOptions:
    """Options of :func:`track` beyond detection and association.

    Parameters
    ----------
    marker_height
        Height of the LED above the floor (m); positions are on that plane.
    interpolate_gaps
        Fill gaps of at most this many frames between ``ok`` rows (flagged ``interpolated``);
        0 (default) fills nothing.
    pixel_sigma_floor
        Standard deviation of a centre (px, per axis) that the white-noise formula does not see,
        added in quadrature: H.264's quantisation and the pixel locking of the clipped core.
        Measured on the renderer's full HOST footage (2.7K, 60 Mbit/s) with the weighted
        centroid: 0.030 px RMS error per axis, of which the pixel noise explains 0.011 px, hence
        0.028 px.  Kept for the band-pass centre (0.025 px RMS in 2-D on the demo footage, against
        the weighted centroid's 0.030), for which it is conservative.
    stream
        Video stream index; None picks the video stream.
    max_frames
        Stop after this many frames (None: the whole video).
    threads
        Decoder threads on (True: as many as FFmpeg picks; a number: that many; False: one).
    single_file
        Track only the file given, not every chapter of its GoPro recording.
    exposure_file
        A per-frame exposure table (``frame, exposure_s``) that overrides the telemetry's.
    camera_profile
        The lens database entry the camera is (for its measured read-out); default: the
        calibration's ``camera_profile``.
    detection
        Detection settings.
    tracker
        Association settings.
    marker
        A marker file's robots and lights (:func:`vass.markers.read_marker_file`; a path is
        read): every robot's pose from its lights, one row per frame per robot, and the lights'
        detections in ``attrs["lights"]`` (:mod:`vass.tracking.track_markers`).  None: the
        single LED, with ``marker_height``.
    marker_tracker
        Spacing gate and hidden-light settings of the marker tracker.
    refuse_stabilised
        Refuse (InputError) a video whose static lights jitter from frame to frame as an
        electronically stabilised one's do (``vass track`` without ``--allow-stabilised``);
        False: go on, the track marked ``reliable: false``.
    """

    marker_height: float = LED_HEIGHT_M
    interpolate_gaps: int = 0
    pixel_sigma_floor: float = 0.028
    stream: int | None = None
    max_frames: int | None = None
    threads: bool | int = True
    single_file: bool = False
    exposure_file: str | None = None
    camera_profile: str | None = None
    detection: DetectionConfig = field(default_factory=DetectionConfig)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    marker: MarkerSet | None = None
    marker_tracker: MarkerTrackerConfig = field(default_factory=MarkerTrackerConfig)
    refuse_stabilised: bool = False

    def __post_init__(self) -> None:
        if not (np.isfinite(self.marker_height) and 0.0 <= self.marker_height < 100.0):
            raise InputError(f"marker height must be >= 0 m (above the floor), got "
                             f"{self.marker_height}")
        if self.interpolate_gaps < 0:
            raise InputError("interpolate_gaps must be >= 0 frames")
        if not self.pixel_sigma_floor >= 0:
            raise InputError(f"pixel_sigma_floor must be >= 0 px, got {self.pixel_sigma_floor}")
        if self.max_frames is not None and self.max_frames < 1:
            raise InputError(f"max_frames must be at least 1, got {self.max_frames}")
        if self.marker is not None and not isinstance(self.marker, MarkerSet):
            object.__setattr__(self, "marker", read_marker_file(self.marker))

    @classmethod
    def from_keywords(cls, **options: Any) -> TrackOptions:
        """Options from flat keywords: any field of this class, of :class:`DetectionConfig`
        (``threshold``, ``method``, ...) or of :class:`TrackerConfig` (``max_speed``, ...)."""
        own = {f.name for f in dataclasses.fields(cls)}
        detection_fields = {f.name for f in dataclasses.fields(DetectionConfig)}
        tracker_fields = {f.name for f in dataclasses.fields(TrackerConfig)}
        mine, det, trk = {}, {}, {}
        for key, value in options.items():
            if key in own:
                mine[key] = value
            elif key in detection_fields:
                det[key] = value
            elif key in tracker_fields:
                trk[key] = value
            else:
                raise TypeError(f"track() got an unknown option {key!r}")
        detection = dataclasses.replace(mine.pop("detection", DetectionConfig()), **det)
        tracker = dataclasses.replace(mine.pop("tracker", TrackerConfig()), **trk)
        return cls(detection=detection, tracker=tracker, **mine)


@dataclass
class _Rows:
    """Per-frame results, grown as the video is decoded (a few numbers per frame).

    ``offset`` is the recording's index of the first row (a chunk of a recording starts
    later than 0); a decision about an earlier frame (an acquisition's backfill reaching back
    before the chunk) goes to ``before``.
    """

    frame_time: list[float] = field(default_factory=list)
    spot: list[Spot | None] = field(default_factory=list)
    flag: list[str] = field(default_factory=list)
    threshold: list[float] = field(default_factory=list)
    offset: int = 0
    before: list[tuple[int, Spot | None, str]] = field(default_factory=list)

    def add(self, time: float, threshold: float) -> None:
        self.frame_time.append(time)
        self.spot.append(None)
        self.flag.append(MISSING)
        self.threshold.append(threshold)

    def set(self, index: int, spot: Spot | None, flag: str) -> None:
        if index < self.offset:
            self.before.append((index, spot, flag))
            return
        self.spot[index - self.offset] = spot
        self.flag[index - self.offset] = flag


def _as_calibration(calibration: Calibration | str | Path) -> Calibration:
    if isinstance(calibration, Calibration):
        return calibration
    return Calibration.load(calibration)


def track(video_path: str | Path, calibration: Calibration | str | Path, *,
          progress: bool = False, recorder: Any = None, **options: Any) -> pd.DataFrame:
    """Track the LED through a video.

    Parameters
    ----------
    video_path
        The dark-room video.
    calibration
        A :class:`calib.Calibration` or the path of a ``calib.json`` (or a renderer's
        ``camera.json``); its image size must be the video's.
    progress
        Show a progress bar with frames per second on stderr.
    recorder
        Optional object with ``add(index, luma, spot)`` called for every frame (e.g. a
        :class:`vass.actionshot.TrailRecorder` for action shots).
    **options
        Fields of :class:`TrackOptions`, :class:`~vass.detection.DetectionConfig` or
        :class:`~vass.tracking.tracker.TrackerConfig`, e.g. ``marker_height=0.3``,
        ``threshold=40``, ``method="gaussian"``, ``interpolate_gaps=5``.

    Returns
    -------
    DataFrame
        The columns of ``track.csv`` (docs/design.md: ``frame, t, u, v, x, y, flag, sigma_x,
        sigma_y``) and extra ones (``frame_time``, ``sigma_u``, ``sigma_v``, ``flux``, ``peak``,
        ``area``, ``saturated``, ``radius``, ``background``, ``threshold``); ``attrs["summary"]``
        holds counts and settings.

    Raises
    ------
    InputError
        Not a video, a calibration of another image size, or no LED in any frame.
    TrackingInterrupted
        On Ctrl-C, with the rows tracked so far.
    """
    opts = TrackOptions.from_keywords(**options)
    calib = _as_calibration(calibration)
    with _checked_recording(video_path, calib, opts) as (source, timing):
        info = source.info
        if opts.marker is not None:
            return _track_markers(source, calib, timing, opts, progress, recorder)[0]
        px_per_m = scale_px_per_m(calib, opts.marker_height)
        tracker = LedTracker(opts.tracker, px_per_m, (info.width, info.height))
        rows = _Rows()
        counts = {"lit_frames": 0, "full_frame_searches": 0}
        interrupted: KeyboardInterrupt | None = None
        # the camera-motion check watches the static lights through the recorder hook
        watch = CameraWatch(info, calib, opts.detection, opts.marker_height,
                            refuse_stabilised=opts.refuse_stabilised)
        try:
            _track_frames(source, timing, opts, tracker, rows, counts,
                          watch.recorder(recorder), progress)
        except KeyboardInterrupt as exc:  # Ctrl-C, or a stop signal raised as one
            interrupted = exc
        for index, spot, flag in tracker.finish():
            rows.set(index, spot, flag)
        corrected = watch.after_loop(rows)
        table = _table(rows, calib, timing, opts)
        summary = _summary(table, source, counts, opts, px_per_m, tracker.acquisition,
                           interrupted is not None)
        summary["timing"] = timing.describe()
        watch.record(summary, corrected)
        table.attrs["summary"] = summary
    if interrupted is not None:
        raise TrackingInterrupted(table) from interrupted
    watch.check_stabilised(opts.refuse_stabilised)
    _check_and_warn(table, source, counts, summary, opts)
    watch.warn()
    return table


def _check_and_warn(table: pd.DataFrame, source: VideoSource | ChapteredSource,
                    counts: dict[str, int], summary: dict[str, Any], opts: TrackOptions) -> None:
    """Refuse a track without a frame or an LED; warn about what the user should know (the
    warnings point at the caller of :func:`track`)."""
    info, stop = source.info, source.stop
    n_frames = len(table)
    if n_frames == 0:
        reason = f": {stop.reason}" if stop else ""
        raise InputError(f"{source.path!r} has no decodable video frame{reason}")
    detected = int(table["flag"].isin((OK, AMBIGUOUS)).sum())
    if detected == 0:
        if counts["lit_frames"] == n_frames:
            raise InputError(not_dark_message(source.path, n_frames, every=True))
        lit = f"; {counts['lit_frames']} frames were not dark" if counts["lit_frames"] else ""
        raise InputError(
            f"no LED found in any of the {n_frames} frames of {source.path!r} (threshold "
            f"{np.nanmedian(table['threshold']):.1f} of {info.luma_max}{lit}): nothing bright "
            "moved; check that the LED is on and in view, or set the detection threshold")
    if stop is not None:
        warnings.warn(stop.message(source.path) + f"; the {n_frames} frames decoded are tracked",
                      TrackWarning, stacklevel=3)
    elif source.skipped_packets:
        warnings.warn(f"{source.path}: {source.skipped_packets} undecodable packets were "
                      "skipped; their frames are not in the track", TrackWarning, stacklevel=3)
    if counts["lit_frames"]:
        warnings.warn(f"{counts['lit_frames']} frames were not dark (lights on, or more than "
                      f"{opts.detection.max_bright_fraction:.0%} of the view lit) and are "
                      "flagged missing", TrackWarning, stacklevel=3)
    if summary["acquisition"] == "moving, among several":
        warnings.warn("more than one light moved when the LED was first sought: the brightest "
                      "was taken, and its rows up to then are flagged ambiguous", TrackWarning,
                      stacklevel=3)
    if summary["acquisition"] == "steady":
        warnings.warn("no light moved during the video: the brightest steady light was taken "
                      "as the LED and its rows are flagged ambiguous", TrackWarning, stacklevel=3)


def track_robots(video_path: str | Path, calibration: Calibration | str | Path,
                 marker: MarkerSet | str | Path, *, progress: bool = False,
                 recorder: Any = None, **options: Any) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Track every robot of a marker file: their poses and their lights' detections.

    Parameters
    ----------
    video_path
        The dark-room video.
    calibration
        A :class:`calib.Calibration` or the path of a ``calib.json``.
    marker
        The robots and their lights (:class:`vass.markers.MarkerSet` or ``marker.json``).
    progress
        Show a progress bar on stderr.
    recorder
        Optional object with ``add(index, luma, None)`` called for every frame (a
        :class:`vass.actionshot.TrailRecorder` for the light trail).
    **options
        As :func:`track` (detection, association and timing options).

    Returns
    -------
    track : DataFrame
        ``track.csv`` with a marker file (docs/design.md, "Files"): one row per frame per robot,
        ``frame, t, u, v, x, y, flag, sigma_x, sigma_y, robot, theta, sigma_theta,
        heading_flag`` (``x, y`` the robot's reference point, ``theta`` its heading, rad);
        ``attrs["summary"]`` holds counts and settings.
    lights : DataFrame
        ``lights.csv``: ``frame, t, robot, light, u, v, x, y, flag`` and ``sigma_x, sigma_y,
        colour, cb, cr, flux, height``, one row per frame per light.

    Raises
    ------
    InputError
        As :func:`track`, or no robot found in any frame.
    TrackingInterrupted
        On Ctrl-C, with the rows tracked so far (``partial`` and ``lights``).
    """
    opts = TrackOptions.from_keywords(marker=marker, **options)
    calib = _as_calibration(calibration)
    with _checked_recording(video_path, calib, opts) as (source, timing):
        return _track_markers(source, calib, timing, opts, progress, recorder)


@contextlib.contextmanager
def _checked_recording(video_path: str | Path, calib: Calibration, opts: TrackOptions
                       ) -> Iterator[tuple[VideoSource | ChapteredSource, FrameTiming]]:
    """The recording opened and checked against the calibration and the options (a lit or
    foreign-size video refused before any work), with its frames' timing."""
    with open_recording(video_path, stream=opts.stream, threads=opts.threads,
                        single_file=opts.single_file) as source:
        info = source.info
        if min(info.width, info.height) < MIN_FRAME_SIDE_PX:
            raise InputError(f"the video {source.path!r} is {info.width}x{info.height} px, too "
                             f"small to find a light in (at least {MIN_FRAME_SIDE_PX} px a "
                             "side); give the camera's recording")
        if (info.width, info.height) != calib.intrinsics.size:
            check_dark_room(video_path, opts.detection, stream=opts.stream)
        calib.intrinsics.check_image_size(info.width, info.height, f"the video {source.path!r}")
        _check_against_video(opts, calib, info)
        yield source, _timing(source, calib, video_path, opts)


def _track_markers(source: VideoSource | ChapteredSource, calib: Calibration,
                   timing: FrameTiming, opts: TrackOptions, progress: bool,
                   recorder: Any = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every robot of ``opts.marker`` (see :mod:`vass.tracking.track_markers`)."""
    markers = opts.marker
    heights = [light.z for robot in markers.robots for light in robot.lights]
    camera_height = float(calib.camera.pose.height)
    if max(heights) >= camera_height:
        raise InputError(f"a light of the marker file is {max(heights):g} m up, at or above "
                         f"the camera ({camera_height:.2f} m above the floor); heights are in "
                         "metres")
    info = source.info
    px_per_m = scale_px_per_m(calib, float(np.mean(heights)))
    tracker = MarkerTracker(markers, calib, opts.tracker, opts.marker_tracker, px_per_m,
                            (info.width, info.height))
    rows = MarkerRows()
    counts = {"lit_frames": 0, "full_frame_searches": 0}
    interrupted: KeyboardInterrupt | None = None
    watch = CameraWatch(info, calib, opts.detection, float(np.mean(heights)),
                        refuse_stabilised=opts.refuse_stabilised)
    try:
        track_marker_frames(source, timing, opts, tracker, rows, counts, progress,
                            watch.recorder(recorder))
    except KeyboardInterrupt as exc:
        interrupted = exc
    corrected = watch.after_loop(rows)
    table, lights = marker_tables(rows, markers, calib, timing, opts.pixel_sigma_floor)
    summary = _summary(table, source, counts, opts, px_per_m,
                       "marker", interrupted is not None)
    summary["frames"] = len(rows.frame_time)
    summary["robots"] = {
        robot.name: {"flags": {f: int(((table["robot"] == robot.name) & (table["flag"] == f))
                                      .sum()) for f in FLAGS},
                     "heading_flags": table.loc[table["robot"] == robot.name, "heading_flag"]
                     .value_counts().to_dict()}
        for robot in markers.robots}
    summary["marker"] = {"robots": [robot.name for robot in markers.robots],
                         "identical_markers": markers.identical_markers}
    summary["timing"] = timing.describe()
    checks = table.attrs.get("marker_check", {})
    summary["marker_check"] = {name: [c.to_json() for c in pairs]
                               for name, pairs in checks.items()}
    watch.record(summary, corrected)
    table.attrs["summary"] = summary
    if interrupted is not None:
        raise TrackingInterrupted(table, lights) from interrupted
    watch.check_stabilised(opts.refuse_stabilised)
    if not len(rows.frame_time):
        stop = source.stop
        raise InputError(f"{source.path!r} has no decodable video frame"
                         + (f": {stop.reason}" if stop else ""))
    if not table["flag"].isin((OK, AMBIGUOUS)).any():
        raise InputError(f"no robot of the marker file was found in any of the "
                         f"{len(rows.frame_time)} frames of {source.path!r}: check that the "
                         "lights are on and in view, and that the marker file's colours and "
                         "spacing are the robots' (lights in metres, x forward)")
    for robot in markers.robots:
        mine = table[table["robot"] == robot.name]
        if not mine["flag"].isin((OK, AMBIGUOUS)).any():
            warnings.warn(f"robot {robot.name!r} of the marker file was never found: its rows "
                          "are all missing", TrackWarning, stacklevel=3)
    for name, pairs in checks.items():
        for check in pairs:
            if check.agrees is False:
                warnings.warn(describe_mismatch(name, check), TrackWarning, stacklevel=3)
    if source.stop is not None:
        warnings.warn(source.stop.message(source.path) + f"; the {len(rows.frame_time)} frames "
                      "decoded are tracked", TrackWarning, stacklevel=3)
    if counts["lit_frames"]:
        warnings.warn(f"{counts['lit_frames']} frames were not dark and are flagged missing",
                      TrackWarning, stacklevel=3)
    watch.warn()
    return table, lights


def _period(info) -> float | None:
    """The frame period (s), None when the container gives no rate."""
    return 1.0 / info.fps if info.fps else None


def _timing(source: VideoSource | ChapteredSource, calib: Calibration, video_path: str | Path,
            opts: TrackOptions) -> FrameTiming:
    """The read-out and per-frame exposures of the recording (:mod:`frame_timing`)."""
    paths = getattr(source, "paths", [Path(source.path)])
    infos = getattr(source, "chapter_infos", [source.info])
    if not any(" data " in text for info in infos for text in info.streams):
        # No data stream, no GPMF: skip opening the files again (~0.2 s per 2.7K file).
        return resolve_timing(calib, video_path, None, exposure_file=opts.exposure_file,
                              profile=opts.camera_profile, frames=source.info.frame_count,
                              frame_period=_period(source.info))
    try:
        telemetry = recording_telemetry(paths, infos)
    except InputError as exc:  # timing falls back to the calibration's; say so
        warnings.warn(f"{exc}; capture times use the calibration's read-out and exposure",
                      TrackWarning, stacklevel=3)
        telemetry = None
    return resolve_timing(calib, video_path, telemetry, exposure_file=opts.exposure_file,
                          profile=opts.camera_profile, frames=source.info.frame_count,
                          frame_period=_period(source.info))


def _track_frames(source: VideoSource | ChapteredSource, timing: FrameTiming,
                  opts: TrackOptions,
                  tracker: LedTracker, rows: _Rows, counts: dict[str, int], recorder: Any,
                  progress: bool, start_v: float | None = None) -> float:
    """The per-frame loop (see module docs).  ``start_v`` is the row of the last detection
    before the first frame (a chunk continuing a tracker); returns the last detection's row."""
    from vass_base.progress import progress_bar

    info = source.info
    total = info.frame_count
    if opts.max_frames is not None:
        total = min(total or opts.max_frames, opts.max_frames)
    step = LedFrameStep(info, timing, opts, tracker, rows, counts, recorder, start_v=start_v)
    bar = progress_bar(total, "tracking", "frame", enabled=progress, dynamic_ncols=True,
                       leave=False)
    try:
        for frame in source.frames():
            if opts.max_frames is not None and frame.index >= opts.max_frames:
                break
            step(frame)
            bar.update(1)
    finally:
        bar.close()
    return step.last_v


class LedFrameStep:
    """One frame of the single-LED loop (see module docs), callable frame by frame (by
    :func:`_track_frames`, and by ``vass live`` as frames arrive).

    Parameters
    ----------
    info
        The video's :class:`~vass.video.VideoInfo` (size, luma range).
    timing, opts, tracker, rows, counts, recorder
        As :func:`_track_frames`: the frames' timing, the options, the LED tracker, the rows
        and counters it fills, and an optional ``recorder.add(index, luma, spot)``.
    start_v
        Row of the last detection before the first frame (px); None: mid-frame.
    """

    def __init__(self, info: Any, timing: FrameTiming, opts: TrackOptions, tracker: LedTracker,
                 rows: _Rows, counts: dict[str, int], recorder: Any = None, *,
                 start_v: float | None = None) -> None:
        self.info, self.timing, self.opts, self.tracker = info, timing, opts, tracker
        self.rows, self.counts, self.recorder = rows, counts, recorder
        self.scratch = np.empty((info.height, info.width), np.uint8)
        self.last_v = info.height / 2.0 if start_v is None else start_v

    def __call__(self, frame: Any) -> Any:
        """Track one decoded frame (``index``, ``time``, ``luma``); returns the tracker's
        result (``spot``, ``flag``, ``backfill``), already written to the rows."""
        info, detection, tracker, rows = self.info, self.opts.detection, self.tracker, self.rows
        luma = frame.luma
        levels = frame_levels(luma, detection, info.luma_max, info.full_range)
        rows.add(frame.time, levels.threshold)
        # The motion model runs on capture times; the LED's row moves < 10 px per frame, so
        # the last detection's row gives this frame's delay to ~0.1 ms.
        time = frame.time + self.timing.capture_delay(frame.index, frame.time, self.last_v)
        full = tracker.needs_full_frame(frame.index) or levels.lit
        spots: list[Spot] = []
        if not full:
            spots, full = find_spots_around(luma, levels, detection, tracker.search_box(time))
        if full:
            self.counts["full_frame_searches"] += 1
            spots, lit = find_spots(luma, levels, detection, self.scratch)
            self.counts["lit_frames"] += int(lit)
        result = tracker.step(frame.index, time, spots, full_frame=full)
        rows.set(frame.index, result.spot, result.flag)
        for index, spot, flag in result.backfill:
            rows.set(index, spot, flag)
        if result.spot is not None:
            self.last_v = result.spot.v
        if self.recorder is not None:
            self.recorder.add(frame.index, luma, result.spot)
        return result


def _table(rows: _Rows, calib: Calibration, timing: FrameTiming,
           opts: TrackOptions) -> pd.DataFrame:
    """All rows as the ``track.csv`` table: times, metres and uncertainties, vectorised."""
    n = len(rows.flag)
    nan = np.full(n, np.nan)

    def column(name: str) -> np.ndarray:
        return np.array([getattr(s, name) if s is not None else np.nan for s in rows.spot],
                        dtype=float) if n else nan.copy()

    frame_time = np.asarray(rows.frame_time, dtype=float)
    flags = np.asarray(rows.flag, dtype=object)
    uv = np.stack([column("u"), column("v")], axis=1) if n else np.zeros((0, 2))
    floor = opts.pixel_sigma_floor
    sigma_uv = np.sqrt(np.stack([column("sigma_u"), column("sigma_v")], axis=1) ** 2
                       + floor ** 2) if n else np.zeros((0, 2))
    t, exposure = timing.capture_times(frame_time, uv[:, 1])
    flags = flag_partial_exposures_by_setting(flags, column("flux"), exposure)
    if opts.interpolate_gaps > 0:
        # Each frame's mid-exposure offset goes into its "frame time", the row delay is left.
        t, uv, sigma_uv, flags = interpolate_gaps(frame_time + 0.5 * exposure, t, uv, sigma_uv,
                                                  flags, opts.interpolate_gaps,
                                                  timing.row_delay)
    xy = to_metres(calib, uv, opts.marker_height)
    sigma_x = nan.copy()
    sigma_y = nan.copy()
    finite = np.all(np.isfinite(uv), axis=1)
    if finite.any():
        jac = plane_jacobian(calib, uv[finite], opts.marker_height)
        sx, sy = position_sigma(jac, sigma_uv[finite, 0], sigma_uv[finite, 1],
                                calibration_sigma(calib, opts.marker_height))
        sigma_x[finite], sigma_y[finite] = sx, sy
    table = pd.DataFrame({
        "frame": np.arange(n, dtype=np.int64), "t": t, "u": uv[:, 0], "v": uv[:, 1],
        "x": xy[:, 0], "y": xy[:, 1], "flag": pd.Series(flags, dtype=object).astype(str),
        "sigma_x": sigma_x, "sigma_y": sigma_y, "frame_time": frame_time, "exposure": exposure,
        "sigma_u": sigma_uv[:, 0], "sigma_v": sigma_uv[:, 1], "flux": column("flux"),
        "peak": column("peak"), "area": column("area"), "saturated": column("saturated"),
        "radius": column("radius"), "background": column("background"),
        "threshold": np.asarray(rows.threshold, dtype=float)})
    missing = table["flag"] == MISSING
    table.loc[missing, ["sigma_u", "sigma_v"]] = np.nan
    return table


def _check_against_video(opts: TrackOptions, calib: Calibration, info: Any) -> None:
    """Options that only the camera and the video can refute: a marker above the camera (a
    height in cm typed for m), a threshold beyond the video's white."""
    camera_height = float(calib.camera.pose.height)
    if opts.marker_height >= camera_height:
        raise InputError(f"marker height {opts.marker_height:g} m is at or above the camera "
                         f"({camera_height:.2f} m above the floor); heights are in metres "
                         "(30 cm is 0.30)")
    threshold = opts.detection.threshold
    if threshold is not None and threshold >= info.luma_max:
        raise InputError(f"threshold {threshold:g} is at or above the video's white "
                         f"({info.luma_max}); give a luma code below it, or none to set it "
                         "from each frame")


def _frames_lost(decoded: int, in_index: int | None, source: VideoSource | ChapteredSource,
                 interrupted: bool) -> int:
    """Frames the container promised that could not be decoded (0 when none were lost, or
    when an interrupted run stopped on purpose)."""
    if interrupted:
        return 0
    lost = int(source.skipped_packets or 0)
    if source.stop is not None and in_index:
        lost = max(lost, int(in_index) - decoded)
    return lost


def _summary(table: pd.DataFrame, source: VideoSource | ChapteredSource, counts: dict[str, int],
             opts: TrackOptions, px_per_m: float, acquisition: str,
             interrupted: bool) -> dict[str, Any]:
    info = source.info
    flags = table["flag"].value_counts().to_dict() if len(table) else {}
    return {
        "video": str(info.path), "frames": int(len(table)),
        "chapters": [str(p) for p in getattr(source, "paths", [info.path])],
        "frames_in_index": info.frame_count, "fps": info.fps, "width": info.width,
        "height": info.height, "codec": info.codec, "pixel_format": info.pixel_format,
        "full_range": info.full_range,
        "flags": {name: int(flags.get(name, 0)) for name in FLAGS},
        "lit_frames": counts["lit_frames"],
        "full_frame_searches": counts["full_frame_searches"],
        "decode_stop": source.stop.reason if source.stop else None,
        "frames_lost": _frames_lost(len(table), info.frame_count, source, interrupted),
        "skipped_packets": source.skipped_packets, "interrupted": interrupted,
        "acquisition": acquisition,
        "marker_height_m": opts.marker_height, "px_per_m": px_per_m,
        "centroid_method": opts.detection.method,
    }
