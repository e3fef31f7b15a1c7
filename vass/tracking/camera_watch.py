"""The camera-motion check of ``vass track``: the static-light monitor fed with every frame
through the frame loop's ``recorder`` hook, its verdict, and the track's pixels corrected.

:func:`watch_recorder` composes the monitor with the caller's recorder (the frame loop is not
changed); after the loop :meth:`CameraWatch.finish` finds the motion
(:func:`vass.tracking.camera_motion.check_camera`), :meth:`CameraWatch.correct_led_rows` and
:meth:`CameraWatch.correct_marker_rows` take the detections after a bump back to the
calibration's camera before the track's tables are built from them (so metres, uncertainties
and the robots' poses are computed from the corrected pixels as from any others), and
:meth:`CameraWatch.summarise` writes ``camera_motion`` into the summary and warns.
"""

from __future__ import annotations

import dataclasses
import warnings
from typing import Any

import numpy as np

from calib.calibration import Calibration
from vass.tracking.camera_motion import (
    CameraCheck,
    StaticLightConfig,
    StaticLightMonitor,
    StaticSeries,
    describe_event,
    pair_noise_px,
)
from vass.video.stabilisation import MIN_JITTER_FRAMES, mark_unreliable, static_light_jitter
from vass_base.errors import InputError

#: The warning when no static light was seen.
UNCHECKED = ("the camera could not be checked for motion during the run: no static light was "
             "in view (place a small LED at two corners of the arena: docs/filming.md)")
#: The warning when the video is too short to tell a static light.
SHORT = ("the camera could not be checked for motion during the run: {seconds:.1f} s of video "
         "is too short to tell a static light (one still for {still:g} s)")
#: The warning when the static lights jitter frame to frame.
JITTER = ("the static lights jitter from frame to frame ({jitter:.2f} px against {noise:.2f} "
          "px of noise): the video looks electronically stabilised (HyperSmooth/EIS), and no "
          "calibration holds for a warped image")

#: How a refusal of jittering static lights ends.
REFUSAL = ("; film again with stabilisation off, or pass --allow-stabilised for results "
           "marked unreliable")


#: While tracking, the static lights' jitter is judged every this many frames on the last
#: :data:`EARLY_FRAMES` (a stabilised video is refused after seconds, not after the whole run).
EARLY_EVERY = 30
EARLY_FRAMES = 90


class _Both:
    """A recorder that feeds the monitor, judges its jitter now and then, and then feeds the
    caller's recorder."""

    def __init__(self, watch: CameraWatch, recorder: Any) -> None:
        self.watch, self.monitor, self.recorder = watch, watch.monitor, recorder

    def add(self, index: int, luma: np.ndarray, spot: Any) -> None:
        self.monitor.add(index, luma)
        if self.watch.refuse_stabilised and len(self.monitor.frames) % EARLY_EVERY == 0:
            self.watch.early_check()
        if self.recorder is not None:
            self.recorder.add(index, luma, spot)


class CameraWatch:
    """The camera-motion check of one track.

    Parameters
    ----------
    info
        The video's :class:`~vass.video.VideoInfo`.
    calibration
        The camera.
    detection
        The tracker's detection settings.
    height
        The LED's plane above the floor (m), for sizes in mm.
    config
        The monitor's settings.
    """

    def __init__(self, info: Any, calibration: Calibration, detection: Any, height: float,
                 config: StaticLightConfig | None = None, *,
                 refuse_stabilised: bool = False) -> None:
        self.calibration, self.height = calibration, height
        self.refuse_stabilised = refuse_stabilised
        self.config = config or StaticLightConfig()
        self.monitor = StaticLightMonitor((info.width, info.height), info.fps, detection,
                                          info.luma_max, info.full_range, self.config)
        self.result: CameraCheck | None = None
        self.stabilised: bool | None = None
        self.jitter: tuple[float, float] | None = None

    def recorder(self, recorder: Any = None) -> _Both:
        """The frame loop's recorder: the monitor, then ``recorder`` (may be None)."""
        return _Both(self, recorder)

    def early_check(self) -> None:
        """Refuse now (InputError) when the static lights confirmed so far jitter as under
        stabilisation over the last :data:`EARLY_FRAMES` frames (``refuse_stabilised``)."""
        lights = [light for light in self.monitor.lights
                  if light.confirmed and len(light.frames) >= MIN_JITTER_FRAMES]
        if len(lights) < 2:
            return
        recent = self.monitor.frames[-EARLY_FRAMES:]
        row = {f: n for n, f in enumerate(recent)}
        positions = np.full((len(recent), len(lights), 2), np.nan)
        for j, light in enumerate(lights):
            for f, u, v in zip(light.frames[-EARLY_FRAMES:], light.u[-EARLY_FRAMES:],
                               light.v[-EARLY_FRAMES:], strict=True):
                if f in row:
                    positions[row[f], j] = (u, v)
        if self._judge_jitter(positions):
            self.check_stabilised()

    def finish(self, frame_times: list[float] | np.ndarray) -> CameraCheck:
        """The verdict, from the frames' times (s, by frame number)."""
        return self.finish_series(self.monitor.series(), frame_times)

    def finish_series(self, series: StaticSeries, frame_times: list[float] | np.ndarray
                      ) -> CameraCheck:
        """The verdict from a series of the static lights (a track in chunks merges its
        chunks' series, :func:`~vass.tracking.camera_motion.merge_series`)."""
        times = np.asarray(frame_times, dtype=float)
        known = series.frames < len(times)
        series = dataclasses.replace(series, frames=series.frames[known],
                                     positions=series.positions[known])
        self.result = result = _check(series, times[series.frames], self.calibration,
                                      self.height, self.config, self.monitor.fps)
        self._judge_jitter(series.positions)
        return result

    def _judge_jitter(self, positions: np.ndarray) -> bool | None:
        """Whether the static lights jitter as under stabilisation (None: cannot tell), their
        noise measured from the angles between them (:func:`pair_noise_px`)."""
        if positions.shape[1] < 2 or len(positions) < MIN_JITTER_FRAMES:
            return None
        noise = pair_noise_px(self.calibration.intrinsics, positions)
        if noise is None:
            return None
        verdict = static_light_jitter(positions, noise_px=max(noise, 1e-3))
        self.stabilised = verdict.stabilised
        self.jitter = (float(np.nanmedian(verdict.jitter_px)), float(noise))
        return verdict.stabilised

    def after_loop(self, rows: Any) -> int:
        """After the frame loop: the verdict (:meth:`finish`) and the rows' detections after a
        corrected event moved back (a single LED's ``LedRows`` or a marker track's
        ``MarkerRows``); returns how many were."""
        self.finish(rows.frame_time)
        if hasattr(rows, "results"):
            return self.correct_marker_rows(rows)
        return self.correct_led_rows(rows)

    def correct_led_rows(self, rows: Any) -> int:
        """The single-LED tracker's spots after a corrected event moved back to the
        calibration's camera (``rows`` a :class:`vass.tracking.track_led.LedRows`); returns
        how many were."""
        result = self.result
        if result is None or not result.corrects:
            return 0
        indices = [k for k, spot in enumerate(rows.spot) if spot is not None]
        if not indices:
            return 0
        uv = np.array([[rows.spot[k].u, rows.spot[k].v] for k in indices])
        frames = np.asarray(indices) + rows.offset
        fixed = result.correct(frames, uv, self.calibration.intrinsics)
        changed = 0
        for k, (u, v), (u0, v0) in zip(indices, fixed, uv, strict=True):
            if u != u0 or v != v0:
                rows.spot[k] = dataclasses.replace(rows.spot[k], u=float(u), v=float(v))
                changed += 1
        return changed

    def correct_marker_rows(self, rows: Any) -> int:
        """Every light's spot after a corrected event moved back to the calibration's camera
        (``rows`` a :class:`vass.tracking.track_markers.MarkerRows`; each spot object once,
        whatever results share it); returns how many were."""
        result = self.result
        if result is None or not result.corrects:
            return 0
        done: set[int] = set()
        found = []
        for frame, results in enumerate(rows.results):
            for light in results:
                holder = light.spot
                if holder is not None and id(holder) not in done:
                    done.add(id(holder))
                    found.append((frame, holder))
        if not found:
            return 0
        uv = np.array([[h.spot.u, h.spot.v] for _, h in found])
        fixed = result.correct(np.array([f for f, _ in found]), uv,
                               self.calibration.intrinsics)
        changed = 0
        for (_, holder), (u, v), (u0, v0) in zip(found, fixed, uv, strict=True):
            if u != u0 or v != v0:
                holder.spot = dataclasses.replace(holder.spot, u=float(u), v=float(v))
                changed += 1
        return changed

    def record(self, summary: dict[str, Any], corrected: int) -> None:
        """``camera_motion`` (and its details, ``camera_check``) into a track's summary; from a
        video whose static lights jitter, ``reliable: false`` with the reason."""
        result = self.result
        if result is None:
            return
        summary["camera_motion"] = result.record()
        series = result.series
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            places = np.nanmedian(series.positions, axis=0) if len(series.frames) else \
                np.zeros((0, 2))
            seen = np.mean(np.all(np.isfinite(series.positions), axis=-1), axis=0) \
                if len(series.frames) else np.zeros(0)
        summary["camera_check"] = {
            "static_lights": [{"u": _finite(p[0]), "v": _finite(p[1]), "seen": float(s),
                               "noise_px": _finite(n)}
                              for p, s, n in zip(places, seen, result.noise_px, strict=True)],
            "corrected_detections": corrected,
            "stabilised": self.stabilised,
            "jitter_px": None if self.jitter is None else _finite(self.jitter[0]),
            "pair_noise_px": None if self.jitter is None else _finite(self.jitter[1]),
            "note": None if result.checked else self._unchecked()}
        if self.stabilised:
            mark_unreliable(summary, [self.jitter_text()])

    def _unchecked(self) -> str:
        """Why the camera could not be checked: no static light, or too short a video."""
        seconds = len(self.monitor.frames) / self.monitor.fps
        if seconds < self.config.still_s:
            return SHORT.format(seconds=seconds, still=self.config.still_s)
        return UNCHECKED

    def jitter_text(self) -> str:
        jitter, noise = self.jitter or (np.nan, np.nan)
        return JITTER.format(jitter=jitter, noise=noise)

    def check_stabilised(self) -> None:
        """Refuse a track whose static lights jitter (when built with ``refuse_stabilised``:
        ``vass track`` without ``--allow-stabilised``), as a recording whose telemetry says
        stabilised is."""
        if self.refuse_stabilised and self.stabilised:
            raise InputError(self.jitter_text() + REFUSAL)

    def warn(self) -> None:
        """A warning per event, or one that the camera could not be checked, or that its
        lights jitter (after the track's own checks, so a refused track says one line)."""
        if self.result is not None:
            summary: dict[str, Any] = {}
            self.record(summary, 0)
            warn_record(summary, stacklevel=4)


def check_stabilised_record(summary: dict[str, Any], refuse: bool) -> None:
    """:meth:`CameraWatch.check_stabilised` from a track's summary (a track in chunks)."""
    check = summary.get("camera_check") or {}
    if refuse and check.get("stabilised"):
        raise InputError(JITTER.format(jitter=check["jitter_px"] or np.nan,
                                       noise=check["pair_noise_px"] or np.nan) + REFUSAL)


def warn_record(summary: dict[str, Any], stacklevel: int = 3) -> None:
    """The camera-motion warnings of a track's summary (``camera_motion``, ``camera_check``):
    a warning per event, or one that the camera could not be checked, or that its static
    lights jitter."""
    check = summary.get("camera_check") or {}
    events = summary.get("camera_motion", [])
    if events is None and check.get("note"):
        warnings.warn(check["note"], _warning_class(), stacklevel=stacklevel)
    for event in events or []:
        warnings.warn(describe_event(event), _warning_class(), stacklevel=stacklevel)
    if check.get("stabilised"):
        warnings.warn("unreliable: " + JITTER.format(jitter=check["jitter_px"] or np.nan,
                                                     noise=check["pair_noise_px"] or np.nan),
                      _warning_class(), stacklevel=stacklevel)


def _check(series, times, calibration, height, config, fps) -> CameraCheck:
    from vass.tracking.camera_motion import check_camera

    return check_camera(series, times, calibration, height, config, fps=fps)


def _finite(value: float) -> float | None:
    value = float(value)
    return value if np.isfinite(value) else None


def _warning_class() -> type[Warning]:
    from vass.tracking.track_video import TrackWarning

    return TrackWarning
