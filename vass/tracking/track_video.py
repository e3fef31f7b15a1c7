"""``track(video, calibration)``: the LED's path in a video, one row per frame (``track.csv``);
with a marker file, every robot's pose (:mod:`vass.tracking.track_markers`).

The recording is opened and checked (:func:`checked_recording`), its frames' timing resolved
(:func:`recording_timing`), and its frames fed to the one frame loop
(:func:`vass.tracking.frame_loop.run_frame_loop`) with the LED's step
(:func:`vass.tracking.track_led.led_step`: the tracker's decision per frame, which spot is the
LED and the flag).  Then, for all rows at once (:func:`vass.tracking.track_led.led_table`):
rows whose exposure an occlusion cut short (:mod:`vass.tracking.exposure`), capture times
(rolling shutter, mid-exposure), optional gap filling, metres on the marker's plane and their
uncertainty.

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
from vass.detection import DetectionConfig
from vass.markers.spacing_check import describe_mismatch
from vass.tracking.camera_watch import CameraWatch
from vass.tracking.darkroom import check_dark_room, not_dark_message
from vass.tracking.flags import AMBIGUOUS, FLAGS, OK
from vass.tracking.frame_loop import new_counts, run_frame_loop
from vass.tracking.frame_timing import FrameTiming, resolve_timing
from vass.tracking.marker_tracker import MarkerTracker, MarkerTrackerConfig
from vass.tracking.metric import scale_px_per_m
from vass.tracking.result import TrackResult
from vass.tracking.track_led import LedRows, led_step, led_table
from vass.tracking.track_markers import MarkerRows, marker_step, marker_tables
from vass.tracking.tracker import LedTracker, TrackerConfig
from vass.video import VideoSource
from vass.video.chapters import ChapteredSource, open_recording
from vass.video.recording import recording_telemetry
from vass_base.errors import InputError, VassWarning
from vass_base.marker_file import MarkerSet, read_marker_file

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

    @property
    def result(self) -> TrackResult:
        """The rows tracked so far as a :class:`TrackResult` (``result.write(path,
        partial=True)`` keeps them under the partial names)."""
        return TrackResult(self.partial, self.lights)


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
        detections (:attr:`TrackResult.lights`, :mod:`vass.tracking.track_markers`).  None: the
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
        """Options from the keywords of :func:`track` (all but ``progress`` and
        ``recorder``): this class's fields, and ``threshold``, ``method``, ``transfer`` and
        ``max_speed``, which replace the field of ``detection`` or ``tracker`` they name
        (None: the config's own).  For options kept as a dict (a campaign's, a chunk task's)."""
        own = {f.name for f in dataclasses.fields(cls)}
        detection = {k: options.pop(k) for k in DETECTION_KEYWORDS if k in options}
        tracker = {k: options.pop(k) for k in TRACKER_KEYWORDS if k in options}
        unknown = sorted(set(options) - own)
        if unknown:
            raise TypeError(f"track() got an unknown option {unknown[0]!r}")
        return cls(**{**options,
                      "detection": _replaced(options.get("detection") or DetectionConfig(),
                                             **detection),
                      "tracker": _replaced(options.get("tracker") or TrackerConfig(),
                                           **tracker),
                      "marker_tracker": options.get("marker_tracker") or MarkerTrackerConfig()})


#: Keywords of :func:`track` that set one field of its ``detection`` or ``tracker``.
DETECTION_KEYWORDS = ("threshold", "method", "transfer")
TRACKER_KEYWORDS = ("max_speed",)


def _replaced(config: Any, **values: Any) -> Any:
    """``config`` with the ``values`` given (not None) in place of its own."""
    given = {name: value for name, value in values.items() if value is not None}
    return dataclasses.replace(config, **given) if given else config


def as_calibration(calibration: Calibration | str | Path) -> Calibration:
    """A :class:`calib.Calibration`, loaded when given as a path."""
    if isinstance(calibration, Calibration):
        return calibration
    return Calibration.load(calibration)


def track(video_path: str | Path, calibration: Calibration | str | Path, *,
          marker: MarkerSet | str | Path | None = None, marker_height: float = LED_HEIGHT_M,
          interpolate_gaps: int = 0, threshold: float | None = None, method: str | None = None,
          transfer: str | None = None, max_speed: float | None = None,
          detection: DetectionConfig | None = None, tracker: TrackerConfig | None = None,
          marker_tracker: MarkerTrackerConfig | None = None, pixel_sigma_floor: float = 0.028,
          stream: int | None = None, max_frames: int | None = None, threads: bool | int = True,
          single_file: bool = False, exposure_file: str | None = None,
          camera_profile: str | None = None, refuse_stabilised: bool = False,
          progress: bool = False, recorder: Any = None) -> TrackResult:
    """Track the LED (or, with ``marker``, every robot of a marker file) through a video.

    Parameters
    ----------
    video_path
        The dark-room video (any chapter of a GoPro recording tracks the whole recording).
    calibration
        A :class:`calib.Calibration` or the path of a ``calib.json`` (or a renderer's
        ``camera.json``); its image size must be the video's.
    marker
        A marker file's robots and lights (:class:`vass.markers.MarkerSet` or the path of a
        ``marker.json``): every robot's pose from its lights, one row per frame per robot, and
        the lights' detections in :attr:`TrackResult.lights`
        (:mod:`vass.tracking.track_markers`).  None: the single LED at ``marker_height``.
    marker_height
        Height of the LED above the floor (m, default 0.30); positions are on that plane.  Not
        used with ``marker`` (each light's ``z``).
    interpolate_gaps
        Fill gaps of at most this many frames between ``ok`` rows (flagged ``interpolated``);
        0 (default) fills nothing.  A single LED only.
    threshold
        Fixed luma threshold (DN); None: ``detection``'s (by default set from each frame's dark
        level).
    method
        Sub-pixel centre: ``"bandpass"``, ``"weighted"`` or ``"gaussian"``; None:
        ``detection``'s (``"bandpass"`` by default).
    transfer
        How luma codes map back to light for the centre: ``"srgb"`` or ``"linear"``; None:
        ``detection``'s (``"srgb"`` by default).
    max_speed
        Fastest the LED can move (m/s), for re-acquisition; None: ``tracker``'s (2.5 m/s by
        default).
    detection
        Every detection setting (:class:`~vass.detection.DetectionConfig`); ``threshold``,
        ``method`` and ``transfer``, when given, replace its own.  None: the defaults.
    tracker
        Every association setting (:class:`~vass.tracking.tracker.TrackerConfig`);
        ``max_speed``, when given, replaces its own.  None: the defaults.
    marker_tracker
        Spacing gate and hidden-light settings of the marker tracker
        (:class:`~vass.tracking.marker_tracker.MarkerTrackerConfig`); None: the defaults.
    pixel_sigma_floor
        Standard deviation of a centre (px, per axis) added in quadrature to the white-noise
        formula's (see :class:`TrackOptions`; default 0.028 px).
    stream
        Video stream index; None picks the video stream.
    max_frames
        Stop after this many frames (None: the whole video).
    threads
        Decoder threads (True: as many as FFmpeg picks; a number: that many; False: one).
    single_file
        Track only the file given, not every chapter of its GoPro recording.
    exposure_file
        A per-frame exposure table (``frame, exposure_s``) that overrides the telemetry's.
    camera_profile
        The lens database entry the camera is (for its measured read-out); None: the
        calibration's ``camera_profile``.
    refuse_stabilised
        Refuse (InputError) a video whose static lights jitter from frame to frame as an
        electronically stabilised one's do (``vass track`` without ``--allow-stabilised``);
        False (default): go on, with a warning, and the track marked ``reliable: false``.
    progress
        Show a progress bar with frames per second on stderr.
    recorder
        Optional object with ``add(index, luma, spot)`` called for every frame (e.g. a
        :class:`vass.actionshot.TrailRecorder` for action shots; ``spot`` is None with a
        marker file).

    Returns
    -------
    TrackResult
        ``.table`` the ``track.csv`` table (docs/design.md: ``frame, t, u, v, x, y, flag,
        sigma_x, sigma_y`` and, with a marker file, ``robot, theta, sigma_theta,
        heading_flag``), ``.lights`` the per-light detections of a marker track (None for a
        single LED), ``.info`` what ``track.json`` records (counts and settings),
        ``.camera_motion`` (None: the camera was not checked); ``.write(path)`` writes the
        files as ``vass track`` does.

    Raises
    ------
    InputError
        Not a video, a calibration of another image size, bad options, or no LED (no robot)
        in any frame.
    TrackingInterrupted
        On Ctrl-C, with the rows tracked so far (``partial``, ``lights``, ``result``).
    """
    opts = TrackOptions.from_keywords(
        marker=marker, marker_height=marker_height, interpolate_gaps=interpolate_gaps,
        threshold=threshold, method=method, transfer=transfer, max_speed=max_speed,
        detection=detection, tracker=tracker, marker_tracker=marker_tracker,
        pixel_sigma_floor=pixel_sigma_floor, stream=stream, max_frames=max_frames,
        threads=threads, single_file=single_file, exposure_file=exposure_file,
        camera_profile=camera_profile, refuse_stabilised=refuse_stabilised)
    calib = as_calibration(calibration)
    with checked_recording(video_path, calib, opts) as (source, timing):
        info = source.info
        if opts.marker is not None:
            return TrackResult(*_track_markers(source, calib, timing, opts, progress, recorder))
        px_per_m = scale_px_per_m(calib, opts.marker_height)
        tracker = LedTracker(opts.tracker, px_per_m, (info.width, info.height))
        rows = LedRows()
        counts = new_counts()
        # the camera-motion check watches the static lights through the per-frame hook
        watch = CameraWatch(info, calib, opts.detection, opts.marker_height,
                            refuse_stabilised=opts.refuse_stabilised)
        step = led_step(info, timing, opts, tracker, rows, counts, watch.recorder(recorder))
        interrupted = run_frame_loop(source, step, max_frames=opts.max_frames,
                                     progress=progress)
        step.association.finish()
        corrected = watch.after_loop(rows)
        table = led_table(rows, calib, timing, opts)
        summary = track_summary(table, source, counts, opts, px_per_m, tracker.acquisition,
                                interrupted is not None)
        summary["timing"] = timing.describe()
        watch.record(summary, corrected)
        table.attrs["summary"] = summary
    if interrupted is not None:
        raise TrackingInterrupted(table) from interrupted
    watch.check_stabilised()
    check_led_track(table, source, counts, summary, opts)
    watch.warn()
    return TrackResult(table)


def check_led_track(table: pd.DataFrame, source: VideoSource | ChapteredSource,
                    counts: dict[str, int], summary: dict[str, Any], opts: TrackOptions) -> None:
    """Refuse a track without a frame or an LED; warn about what the user should know (the
    warnings point at the caller of :func:`track`, two frames up)."""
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


@contextlib.contextmanager
def checked_recording(video_path: str | Path, calib: Calibration, opts: TrackOptions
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
        check_against_video(opts, calib, info)
        yield source, recording_timing(source, calib, video_path, opts)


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
    counts = new_counts()
    watch = CameraWatch(info, calib, opts.detection, float(np.mean(heights)),
                        refuse_stabilised=opts.refuse_stabilised)
    step = marker_step(info, timing, opts, tracker, rows, counts, watch.recorder(recorder))
    interrupted = run_frame_loop(source, step, max_frames=opts.max_frames, progress=progress)
    corrected = watch.after_loop(rows)
    table, lights = marker_tables(rows, markers, calib, timing, opts.pixel_sigma_floor)
    summary = track_summary(table, source, counts, opts, px_per_m, "marker",
                            interrupted is not None)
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
    watch.check_stabilised()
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


def recording_timing(source: VideoSource | ChapteredSource, calib: Calibration,
                     video_path: str | Path, opts: TrackOptions) -> FrameTiming:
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


def check_against_video(opts: TrackOptions, calib: Calibration, info: Any) -> None:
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


def track_summary(table: pd.DataFrame, source: VideoSource | ChapteredSource,
                  counts: dict[str, int], opts: TrackOptions, px_per_m: float, acquisition: str,
                  interrupted: bool) -> dict[str, Any]:
    """``track.json``'s description of a track: the video, the flags' counts, the loop's
    counters and the settings (``acquisition``: how the LED was identified, or ``marker``)."""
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
