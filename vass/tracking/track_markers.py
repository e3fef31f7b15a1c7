"""``track(video, calibration, marker=...)``: every robot's pose in a video, from its marker.

Per frame, the one frame loop (:mod:`vass.tracking.frame_loop`) with
:class:`MarkerAssociation`: the spots in windows around every tracked light's prediction (or in
the whole frame while a robot is sought), each with its halo's colour
(:func:`vass.detection.chroma.halo_chroma`, measured where it decides), and the marker tracker's
decision (:class:`vass.tracking.marker_tracker.MarkerTracker`, the one association with the
marker's pattern search).  Then, vectorised per light
(:func:`vass.tracking.light_table.measure_light`, the single LED's table writer too): capture
times (rolling shutter: each light at its own row), metres on the light's own plane (its height
from the marker file) and their uncertainty; per robot: the lights brought to one instant (each
moved along its own velocity to the mean of their capture times: two lights 100 rows apart are
read ~1 ms apart, 0.25 mm at 0.25 m/s) and the rigid pose (:func:`vass.markers.pose.pose_track`:
position, heading and their sigmas; a hidden light's heading predicted and flagged; a swap
repaired).

Two tables: the per-robot track (``track.csv``: ``frame, t, u, v, x, y, flag, sigma_x,
sigma_y, robot, theta, sigma_theta, heading_flag``, one row per frame per robot) and the
per-light detections (``lights.csv``: ``frame, t, robot, light, u, v, x, y, flag`` and
``sigma_x, sigma_y, colour, cb, cr, flux``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from calib.calibration import Calibration
from vass.detection import Spot
from vass.detection.chroma import HaloChroma, colour_of, halo_chroma
from vass.formats.track_csv import LIGHT_COLUMNS
from vass.markers.pose import HEADING_MISSING, pose_track
from vass.markers.spacing_check import PairCheck, check_pair
from vass.tracking.flags import AMBIGUOUS, MISSING, OK
from vass.tracking.frame_loop import FrameHook, FrameStep
from vass.tracking.frame_timing import FrameTiming
from vass.tracking.light_table import measure_light
from vass.tracking.marker_tracker import LightResult, LightSpot, MarkerTracker
from vass.tracking.metric import scale_px_per_m, to_metres
from vass.tracking.uncertainty import calibration_sigma
from vass_base.marker_file import MarkerSet


@dataclass
class MarkerRows:
    """Per-frame results of the marker tracker, grown as the video is decoded.

    Attributes
    ----------
    frame_time
        Each frame's presentation time (s).
    results
        Each frame's results, one per light in the tracker's order.
    """

    frame_time: list[float] = field(default_factory=list)
    results: list[list[LightResult]] = field(default_factory=list)

    def add(self, time: float, results: list[LightResult]) -> None:
        self.frame_time.append(time)
        self.results.append(results)


#: ``core_radius`` of :func:`~vass.detection.chroma.halo_chroma` for a light without a clipped
#: pixel: its ring starts half a pixel beyond it, at the centre.
UNCLIPPED_CORE = -0.5


def light_spots(luma: np.ndarray, chroma: tuple[np.ndarray, np.ndarray] | None,
                spots: list[Spot], colours: tuple[str, ...], scale: float) -> list[LightSpot]:
    """Each spot, with the measurement of its halo's chroma and colour among ``colours``
    (made when the tracker first asks for it, within the frame)."""
    if chroma is None or not colours:
        return [LightSpot(spot) for spot in spots]

    def measurer(spot: Spot):
        def measure() -> tuple[HaloChroma | None, str | None]:
            # A clipped core is white whatever the light's colour: the colour is read from
            # the halo beyond it.  A core that is not clipped (a short exposure) keeps the
            # colour, and holds most of the light: the ring then starts at the centre.
            core = max(float(np.sqrt(spot.saturated / np.pi)), 1.0) if spot.saturated \
                else UNCLIPPED_CORE
            measured = halo_chroma(luma, chroma[0], chroma[1], spot.u, spot.v, core,
                                   scale=scale)
            return measured, colour_of(measured, colours)
        return measure

    return [LightSpot(spot, measurer(spot)) for spot in spots]


class MarkerAssociation:
    """The marker tracker behind the frame loop (:class:`~vass.tracking.frame_loop.Association`):
    each spot with its halo's colour (measured where the tracker asks for it), and every
    light's decision.

    Parameters
    ----------
    tracker
        The marker tracker.
    rows
        Where its decisions go.
    scale
        The video's luma range over 8 bits (``(luma_max + 1) / 256``).
    """

    #: A spot cut by its widened window: the spots of the windows are kept.
    whole_frame_if_cut = False

    def __init__(self, tracker: MarkerTracker, rows: MarkerRows, scale: float) -> None:
        self.tracker, self.rows, self.scale = tracker, rows, scale

    def needs_full_frame(self, index: int) -> bool:
        return self.tracker.needs_full_frame(index)

    def search_boxes(self, time: float) -> list[tuple[int, int, int, int]] | None:
        return self.tracker.search_boxes(time)

    def decide(self, frame: Any, threshold: float, time: float, spots: list[Spot],
               full_frame: bool) -> list[LightResult]:
        tracker, rows = self.tracker, self.rows
        found = light_spots(frame.luma, frame.chroma, spots, tracker.colours, self.scale)
        results = tracker.step(frame.index, time, found, full_frame=full_frame)
        for light_spot in found:
            light_spot.settle()
        rows.add(frame.time, results)
        for index, k, result in tracker.take_backfill():
            rows.results[index][k] = result
        return results

    def seen_row(self, result: list[LightResult]) -> float | None:
        seen = [r.spot.spot.v for r in result if r.spot is not None]
        return float(np.mean(seen)) if seen else None

    def hook_spot(self, result: list[LightResult]) -> None:
        return None


def marker_step(info: Any, timing: FrameTiming, opts: Any, tracker: MarkerTracker,
                rows: MarkerRows, counts: dict[str, int] | None = None,
                hook: FrameHook | None = None) -> FrameStep:
    """The frame step with a marker file (:class:`~vass.tracking.frame_loop.FrameStep`).

    Parameters
    ----------
    info
        The video's :class:`~vass.video.VideoInfo`.
    timing
        The frames' read-out and exposures.
    opts
        The :class:`~vass.tracking.track_video.TrackOptions` (its ``detection``).
    tracker, rows
        The marker tracker and the rows it fills.
    counts
        Counters of lit frames and whole-frame searches, added to.
    hook
        Optional ``hook.add(index, luma, None)`` after each frame (the light trail of the
        action shots).
    """
    association = MarkerAssociation(tracker, rows, (info.luma_max + 1) / 256.0)
    return FrameStep(info, timing, opts.detection, association, counts, hook)


def marker_tables(rows: MarkerRows, markers: MarkerSet, calib: Calibration,
                  timing: FrameTiming, pixel_sigma_floor: float
                  ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The per-robot track and the per-light detections (see module docs).

    The track's ``attrs["marker_check"]`` holds, per robot, its lights' measured spacing
    against the marker file's (:func:`spacing_checks`); a robot whose lights disagree beyond
    the noise has its ``ok`` rows flagged ``ambiguous`` (its positions rest on the file).
    """
    n = len(rows.frame_time)
    frame_time = np.asarray(rows.frame_time, dtype=float)
    per_light = []
    for robot in markers.robots:  # the tracker's light order: robot by robot
        for index, light in enumerate(robot.lights):
            per_light.append(_light_table(rows, len(per_light), robot.name, index, light.z,
                                          frame_time, calib, timing, pixel_sigma_floor))
    lights = (pd.concat(per_light, ignore_index=True) if per_light
              else pd.DataFrame(columns=LIGHT_COLUMNS))
    lights = lights.sort_values(["frame", "robot", "light"], kind="stable",
                                key=_robot_order_key(markers)).reset_index(drop=True)
    robots, checks = [], {}
    for robot in markers.robots:
        table, synchronised = _robot_table(robot, lights[lights["robot"] == robot.name], n,
                                           calib)
        checks[robot.name] = spacing_checks(robot, synchronised, calib, pixel_sigma_floor)
        if any(c.agrees is False for c in checks[robot.name]):
            table["flag"] = np.where(table["flag"] == OK, AMBIGUOUS, table["flag"])
        robots.append(table)
    track = pd.concat(robots, ignore_index=True)
    track = track.sort_values(["frame", "robot"], kind="stable",
                              key=_robot_order_key(markers)).reset_index(drop=True)
    track.attrs["marker_check"] = checks
    return track, lights


def spacing_checks(robot: Any, synchronised: np.ndarray, calib: Calibration,
                   pixel_sigma_floor: float) -> list[PairCheck]:
    """Every pair of a robot's lights measured against the marker file
    (:func:`vass.markers.spacing_check.check_pair`).

    Parameters
    ----------
    robot
        The robot's marker entry.
    synchronised
        (T, N, 2) its lights' floor positions brought to one instant, NaN where a light was not
        measured with flag ok (m).
    calib
        The camera.
    pixel_sigma_floor
        The tracker's per-centre noise floor (px), taken as the bound of a centre's bias.
    """
    camera = np.asarray(calib.camera.pose.position, dtype=float)
    out = []
    lights = robot.lights
    for i in range(len(lights)):
        for j in range(i + 1, len(lights)):
            height = (lights[i].z + lights[j].z) / 2.0
            declared = float(np.hypot(lights[i].x - lights[j].x, lights[i].y - lights[j].y))
            out.append(check_pair(
                synchronised[:, i], synchronised[:, j], declared, (lights[i].z, lights[j].z),
                camera, centroid_bias_m=pixel_sigma_floor / scale_px_per_m(calib, height),
                scale_sigma=_calibration_scale_sigma(calib, height), indices=(i, j)))
    return out


def _calibration_scale_sigma(calib: Calibration, height: float) -> float:
    """The calibration's relative scale uncertainty on the plane at ``height``: its stated
    position error (:func:`vass.tracking.uncertainty.calibration_sigma`, a length) taken as
    all scale, over the RMS distance of the view from its centre (an upper bound: part of that
    error is placement, which moves both lights alike)."""
    sigma = calibration_sigma(calib, height) * np.sqrt(2.0)
    if sigma <= 0:
        return 0.0
    w, h = calib.image_size
    uu, vv = np.meshgrid(np.linspace(0, w - 1, 5), np.linspace(0, h - 1, 5))
    floor = to_metres(calib, np.column_stack([uu.ravel(), vv.ravel()]), height)
    floor = floor[np.all(np.isfinite(floor), axis=1)]
    if len(floor) < 3:
        return 0.0
    radius = float(np.sqrt(np.mean(np.sum((floor - floor.mean(axis=0)) ** 2, axis=1))))
    return sigma / radius if radius > 0 else 0.0


def _robot_order_key(markers: MarkerSet):
    order = {robot.name: i for i, robot in enumerate(markers.robots)}

    def key(column: pd.Series) -> pd.Series:
        if column.name == "robot":
            return column.map(order)
        return column
    return key


def _light_table(rows: MarkerRows, k: int, robot: str, index: int, height: float,
                 frame_time: np.ndarray, calib: Calibration, timing: FrameTiming,
                 pixel_sigma_floor: float) -> pd.DataFrame:
    n = len(frame_time)
    spots = [r[k].spot for r in rows.results]
    light = measure_light([s.spot if s is not None else None for s in spots],
                          [r[k].flag for r in rows.results], frame_time, calib, timing, height,
                          pixel_sigma_floor)
    chroma = [s.chroma if s is not None and s.measured else None for s in spots]
    return pd.DataFrame({
        "frame": np.arange(n, dtype=np.int64), "t": light["t"], "robot": robot, "light": index,
        "u": light["u"], "v": light["v"], "x": light["x"], "y": light["y"],
        "flag": pd.Series(light["flag"], dtype=object).astype(str),
        "sigma_x": light["sigma_x"], "sigma_y": light["sigma_y"],
        "colour": [s.colour if s is not None and s.measured and s.colour else ""
                   for s in spots],
        "cb": [c.cb if c is not None else np.nan for c in chroma],
        "cr": [c.cr if c is not None else np.nan for c in chroma],
        "flux": light["flux"], "height": height, "pixel_sigma": light["pixel_sigma"],
        "calibration_sigma": light["calibration_sigma"]})


def synchronise(t: np.ndarray, xy: np.ndarray, target: np.ndarray) -> np.ndarray:
    """A light's positions moved along its own velocity from its capture times ``t`` to
    ``target`` (s); the velocity by central differences of neighbouring detections (one-sided
    at a gap).  (N, 2) m; NaN where the light was not seen."""
    out = xy.copy()
    seen = np.isfinite(t) & np.all(np.isfinite(xy), axis=1)
    idx = np.flatnonzero(seen)
    if len(idx) < 2:
        return out
    ts, ps = t[idx], xy[idx]
    velocity = np.gradient(ps, ts, axis=0)
    out[idx] = ps + velocity * (target[idx] - ts)[:, None]
    return out


def _robot_table(robot: Any, lights: pd.DataFrame, n: int, calib: Calibration
                 ) -> tuple[pd.DataFrame, np.ndarray]:
    """A robot's rows of the track, and its lights' positions brought to one instant where
    they were measured with flag ok ((T, N, 2) m, NaN elsewhere: the spacing check's)."""
    body = np.array([[light.x, light.y] for light in robot.lights])
    heights = np.array([light.z for light in robot.lights])
    count = len(robot.lights)
    t_light = np.full((n, count), np.nan)
    xy = np.full((n, count, 2), np.nan)
    sigma = np.full((n, count), np.nan)
    flags = np.full((n, count), MISSING, dtype=object)
    for j in range(count):
        mine = lights[lights["light"] == j].sort_values("frame")
        frames = mine["frame"].to_numpy()
        seen = mine["flag"].isin((OK, AMBIGUOUS)).to_numpy()
        t_light[frames[seen], j] = mine["t"].to_numpy()[seen]
        xy[frames[seen], j] = mine[["x", "y"]].to_numpy()[seen]
        sigma[frames[seen], j] = mine["pixel_sigma"].to_numpy()[seen]
        flags[frames, j] = mine["flag"].to_numpy()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN rows: no light seen
        t_common = np.nanmean(t_light, axis=1) if n else np.zeros(0)
    # a frame without any light: the time its lights' rows would have had (the timing's default)
    default_t = lights.groupby("frame")["t"].mean().reindex(np.arange(n)).to_numpy()
    t_common = np.where(np.isfinite(t_common), t_common, default_t)
    for j in range(count):
        xy[:, j] = synchronise(t_light[:, j], xy[:, j], t_common)
    clean = np.where((flags == OK)[..., None], xy, np.nan)
    if count >= 2:
        poses = pose_track(np.where(np.isfinite(t_common), t_common, 0.0), body, xy, sigma)
    else:
        # one light: its point, no heading (the light is taken to be the robot's point)
        poses = pd.DataFrame({"x": xy[:, 0, 0], "y": xy[:, 0, 1], "theta": np.nan,
                              "sigma_x": sigma[:, 0], "sigma_y": sigma[:, 0],
                              "sigma_theta": np.nan, "heading_flag": HEADING_MISSING})
    # The calibration's error is a smooth field over the floor: lights 0.25 m apart share it
    # (it moves the robot, it hardly turns it), so the rigid fit and its heading sigma take the
    # lights' own (pixel) noise, and the position's sigma adds the calibration's in quadrature.
    common = float(np.nanmax(lights["calibration_sigma"])) if len(lights) else 0.0
    poses["sigma_x"] = np.hypot(poses["sigma_x"].to_numpy(dtype=float), common)
    poses["sigma_y"] = np.hypot(poses["sigma_y"].to_numpy(dtype=float), common)
    ok = (flags == OK).any(axis=1)
    ambiguous = (flags == AMBIGUOUS).any(axis=1)
    flag = np.where(ok & ~ambiguous, OK, np.where(ok | ambiguous, AMBIGUOUS, MISSING))
    x, y = poses["x"].to_numpy(), poses["y"].to_numpy()
    flag = np.where(np.isfinite(x), flag, MISSING)
    uv = np.full((n, 2), np.nan)
    finite = np.isfinite(x) & np.isfinite(y)
    if finite.any():
        points = np.column_stack([x[finite], y[finite], np.full(finite.sum(), heights.mean())])
        uv[finite] = calib.to_pixel(points)
    return pd.DataFrame({
        "frame": np.arange(n, dtype=np.int64), "t": t_common, "u": uv[:, 0], "v": uv[:, 1],
        "x": x, "y": y, "flag": flag.astype(str), "sigma_x": poses["sigma_x"].to_numpy(),
        "sigma_y": poses["sigma_y"].to_numpy(), "robot": robot.name,
        "theta": poses["theta"].to_numpy(), "sigma_theta": poses["sigma_theta"].to_numpy(),
        "heading_flag": poses["heading_flag"].astype(str).to_numpy(),
        "lights_seen": np.isfinite(t_light).sum(axis=1)}), clean
