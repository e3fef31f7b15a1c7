"""Tag tracking of a video: every robot's pose per frame from its tags, and every tag seen.

Per frame: detect (:class:`vass.tags.detect.TagDetector`), keep the tags ``tags.json`` names
(others are counted, not used), check each tag's bits (hamming, decision margin) and its size
on its plane (:mod:`vass.tags.pose`), and fit each robot's pose to all its plausible tags'
corners.  Each corner has its own capture time (its row's read-out delay plus half the
exposure, :class:`vass.tracking.frame_timing.FrameTiming`); the robot's row takes their mean.
Within one tag the rows differ by a few hundred microseconds, in which a robot at 0.2 m/s
moves ~0.1 mm: enough to shear the tag's image and tilt the heading by ~1 mrad.  So a second
pass moves every corner to the row's time with the robot's velocity and yaw rate from the
first pass (central differences of the neighbouring frames) before fitting again.

Search: the whole frame every :data:`FULL_SEARCH_EVERY` frames (new robots, the floor tags)
and whenever a robot was lost in the frame before (at most every :data:`LOST_SEARCH_EVERY`
frames); in between only a window around each robot's tags where its last poses put them
(:data:`SEARCH_REACH_M` of motion around them).  So the floor tags appear in ``tags.csv`` on the
full searches only.

Output: the marker-track table (``track.csv`` columns, one row per frame per robot) and the
per-tag table (``tags.csv``: ``frame, t, tag, robot, u0, v0 .. u3, v3, hamming,
uncertain, margin, edge_error, flag``; ``robot`` empty for a floor tag; ``flag`` ``ok``, ``floor``,
``untrusted`` (bits), ``implausible`` (size on its plane), ``unnamed`` (an id the file does
not name)).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from calib.calibration import Calibration
from vass.formats.track_csv import MARKER_TRACK_COLUMNS
from vass.markers.pose import HEADING_MISSING, HEADING_OK
from vass.tags.detect import Detection, TagDetector
from vass.tags.pose import TagOnPlane, on_planes, robot_pose
from vass.tracking.frame_timing import resolve_timing
from vass.tracking.track_video import as_calibration
from vass.video.chapters import open_recording
from vass_base.errors import InputError, VassWarning
from vass_base.tag_file import TagSet, read_tag_file

TAG_COLUMNS = ("frame", "t", "tag", "robot", "u0", "v0", "u1", "v1", "u2", "v2", "u3", "v3",
               "hamming", "uncertain", "margin", "edge_error", "flag")
#: Seconds of video in which at least one named tag must show, or tracking stops.
FIRST_SECONDS = 5.0
#: Frames between searches of the whole frame (one second at 29.97 fps).
FULL_SEARCH_EVERY = 30
#: Frames between whole-frame searches while a robot is lost.
LOST_SEARCH_EVERY = 5
#: How far (m) around its predicted place a robot's tags are looked for: 2.5 m/s (the LED
#: tracker's re-acquisition speed) over one frame at 29.97 fps is 8 cm; 0.15 m leaves room.
SEARCH_REACH_M = 0.15
#: Smallest robot tag (px) for which whole frames are searched at half size (its candidates
#: are then 20 px; OpenCV's quad search finds 36h11 tags from ~12 px).
HALF_SCALE_MIN_PX = 40.0


class _SearchPlan:
    """Where to look for the robots' tags in the next frame (see the module)."""

    def __init__(self, tag_set: TagSet, calib: Calibration) -> None:
        self.tag_set = tag_set
        self.calib = calib
        self.last: dict[str, list[tuple[int, float, float, float]]] = {
            name: [] for name in tag_set.robots}
        self.last_full = -10 ** 9
        self.lost = True
        self.scale = _search_scale(tag_set, calib)

    def whole_frame_due(self, index: int) -> bool:
        """Whether frame ``index`` is searched whole (and then counts as searched)."""
        due = index - self.last_full >= FULL_SEARCH_EVERY
        if due or (self.lost and index - self.last_full >= LOST_SEARCH_EVERY):
            self.last_full = index
            return True
        return False

    def _predicted(self, name: str, index: int) -> tuple[float, float, float] | None:
        """The robot's pose in frame ``index`` from its last two (constant velocity)."""
        history = self.last[name]
        if not history:
            return None
        k, x, y, th = history[-1]
        if len(history) >= 2 and history[-2][0] < k:
            k0, x0, y0, th0 = history[-2]
            steps = (index - k) / (k - k0)
            x, y, th = x + (x - x0) * steps, y + (y - y0) * steps, th + (th - th0) * steps
        return x, y, th

    def predicted_quads(self, index: int) -> dict[str, list[tuple[int, np.ndarray]]]:
        """Per robot with a recent pose: each of its tags' id and predicted corners (px)."""
        out = {}
        for name in self.tag_set.robots:
            pose = self._predicted(name, index)
            if pose is None:
                continue
            x, y, th = pose
            c, s = np.cos(th), np.sin(th)
            quads = []
            for tag in self.tag_set.robot_tags(name):
                body = np.array(tag.corners_in_parent())
                xyz = np.column_stack([x + c * body[:, 0] - s * body[:, 1],
                                       y + s * body[:, 0] + c * body[:, 1],
                                       np.full(4, tag.z)])
                quads.append((tag.id, self.calib.to_pixel(xyz)))
            out[name] = quads
        return out

    def wide_boxes(self, names: list[str], index: int) -> list[tuple[int, int, int, int]]:
        """Boxes (px) :data:`SEARCH_REACH_M` of motion around the named robots' tags."""
        boxes = []
        for name in names:
            pose = self._predicted(name, index)
            if pose is None:
                continue
            x, y, th = pose
            c, s = np.cos(th), np.sin(th)
            for tag in self.tag_set.robot_tags(name):
                reach = tag.size * 0.75 + SEARCH_REACH_M
                cx = x + c * tag.x - s * tag.y
                cy = y + s * tag.x + c * tag.y
                box = np.array([[cx - reach, cy - reach, tag.z], [cx + reach, cy - reach, tag.z],
                                [cx + reach, cy + reach, tag.z], [cx - reach, cy + reach, tag.z]])
                uv = self.calib.to_pixel(box)
                if not np.all(np.isfinite(uv)):
                    continue
                boxes.append((int(np.floor(uv[:, 0].min())), int(np.floor(uv[:, 1].min())),
                              int(np.ceil(uv[:, 0].max())) + 1, int(np.ceil(uv[:, 1].max())) + 1))
        return boxes

    def update(self, index: int, seen: dict[str, list[TagOnPlane]]) -> None:
        """Record the robots found in frame ``index``."""
        self.lost = False
        for name in self.tag_set.robots:
            if name in seen and seen[name]:
                pose = robot_pose(seen[name])
                self.last[name] = (self.last[name] + [(index, pose.x, pose.y, pose.theta)])[-2:]
            else:
                self.last[name] = []
                self.lost = True


def _search_scale(tag_set: TagSet, calib: Calibration) -> int:
    """2 (search whole frames shrunk by half) if every robot tag spans
    :data:`HALF_SCALE_MIN_PX` or more at the image's centre, else 1."""
    from vass.tags.pose import metres_per_pixel

    centre = np.array([[calib.intrinsics.width / 2, calib.intrinsics.height / 2]])
    smallest = min(tag.size / float(metres_per_pixel(calib, centre, tag.z)[0])
                   for tag in tag_set.tags if not tag.on_floor)
    return 2 if smallest >= HALF_SCALE_MIN_PX else 1


def _detect_frame(detector: TagDetector, plan: _SearchPlan, luma: np.ndarray,
                  index: int) -> list[Detection]:
    """The frame's detections: the whole frame when due, else each tracked robot's tags at
    their predicted corners, and a wider window around the robots not found there."""
    if plan.whole_frame_due(index):
        return detector.detect(luma, scale=plan.scale)
    predicted = plan.predicted_quads(index)
    found = detector.detect_near(luma, [q for quads in predicted.values() for q in quads])
    ids = {d.id for d in found if d.trusted}
    missing = [name for name, quads in predicted.items()
               if not any(tag_id in ids for tag_id, _ in quads)]
    if missing:
        have = {d.id for d in found}
        found += [d for d in detector.detect(luma, plan.wide_boxes(missing, index))
                  if d.id not in have]
    return found


class TagTrackWarning(VassWarning):
    """Something about a tag track the user should know."""


@dataclass
class TagTrackResult:
    """What :func:`track_tags` found.

    Attributes
    ----------
    table
        ``track.csv`` (marker-track columns).
    tags
        ``tags.csv`` (see the module).
    info
        What ``track.json`` holds.
    """

    table: pd.DataFrame
    tags: pd.DataFrame
    info: dict[str, Any] = field(default_factory=dict)


@dataclass
class _FrameFit:
    frame: int
    time: float
    seen: list[TagOnPlane]
    times: np.ndarray  # (4 * len(seen),) corner capture times


def _as_tags(tags: TagSet | str | Path) -> TagSet:
    return tags if isinstance(tags, TagSet) else read_tag_file(tags)


def track_tags(video: str | Path, calibration: Calibration | str | Path,
               tags: TagSet | str | Path, *, progress: bool = False,
               max_frames: int | None = None, first_seconds: float = FIRST_SECONDS,
               motion_correction: bool = True, single_file: bool = False) -> TagTrackResult:
    """Track every robot of ``tags.json`` through a (lit) video.

    Parameters
    ----------
    video
        The recording.
    calibration
        The camera (``calib.json`` or a :class:`calib.Calibration`).
    tags
        ``tags.json`` or a :class:`vass_base.tag_file.TagSet`; it must name at least one
        robot's tag.
    progress
        A progress bar on stderr.
    max_frames
        Track only the first N frames.
    first_seconds
        If no tag the file names shows in this many seconds of video, stop with one error.
    motion_correction
        Move each corner to the robot row's time before the fit (see the module).
    single_file
        Read only this file, not every chapter of its GoPro recording.

    Raises
    ------
    InputError
        A tags file without robots, a video of another size than the calibration, or no named
        tag in the first ``first_seconds``.
    """
    from vass_base.progress import progress_bar

    tag_set = _as_tags(tags)
    calib = as_calibration(calibration)
    check_tag_set(tag_set, calib)
    with open_recording(video, single_file=single_file) as source:
        info = source.info
        calib.intrinsics.check_image_size(info.width, info.height, f"the video {source.path!r}")
        timing = resolve_timing(calib, video, None)
        step = TagFrameStep(tag_set, calib, timing, source=video, first_seconds=first_seconds)
        total = info.frame_count if max_frames is None else min(info.frame_count or max_frames,
                                                                max_frames)
        bar = progress_bar(total, "tracking tags", "frame", enabled=progress, leave=False)
        try:
            for frame in source.frames():
                if max_frames is not None and frame.index >= max_frames:
                    break
                bar.update(1)
                step(frame.index, frame.time, frame.luma)
        finally:
            bar.close()
    return step.finish(video, motion_correction, stacklevel=3)


def check_tag_set(tag_set: TagSet, calib: Calibration) -> None:
    """Refuse a tags file without robots, or with a tag at or above the camera.

    Raises
    ------
    InputError
        With the one line that says what to fix.
    """
    if not tag_set.robots:
        raise InputError("the tags file names no robot's tag (only floor tags); add the "
                         "robots' tags (id, robot, size, x, y, z, yaw) to track them")
    camera_height = float(calib.camera.pose.height)
    high = max(t.z for t in tag_set.tags)
    if high >= camera_height:
        raise InputError(f"a tag of the tags file is {high:g} m up, at or above the camera "
                         f"({camera_height:.2f} m above the floor); heights are in metres")


class TagFrameStep:
    """The per-frame work of :func:`track_tags`, one frame at a time (``vass live --tags``
    calls it on each frame as it arrives; :func:`track_tags` on each frame of the video).

    Parameters
    ----------
    tag_set
        The robots' (and floor) tags; at least one robot's tag.
    calib
        The camera.
    timing
        The frames' rolling-shutter and exposure timing
        (:func:`vass.tracking.frame_timing.resolve_timing`).
    source
        The video's or stream's name, for the messages.
    first_seconds
        If no tag the file names shows in this many seconds (s), the next frame raises.

    Raises
    ------
    InputError
        A tags file without robots, or a tag at or above the camera.
    """

    def __init__(self, tag_set: TagSet, calib: Calibration, timing, *, source: str | Path,
                 first_seconds: float = FIRST_SECONDS) -> None:
        check_tag_set(tag_set, calib)
        self.tag_set, self.calib, self.timing = tag_set, calib, timing
        self.source, self.first_seconds = source, first_seconds
        self.by_id = tag_set.by_id()
        self.detector = TagDetector(tag_set.family)
        self.plan = _SearchPlan(tag_set, calib)
        self.fits: dict[str, list[_FrameFit]] = {name: [] for name in tag_set.robots}
        self.rows: list[tuple] = []
        self.frame_times: list[float] = []
        self.unnamed: dict[int, int] = {}
        self.named_seen = False

    def __call__(self, index: int, time: float, luma: np.ndarray
                 ) -> dict[str, tuple[list[TagOnPlane], np.ndarray]]:
        """Track frame ``index`` (its time ``time``, s; its luma plane).

        Returns
        -------
        dict
            Per robot with a plausible tag in the frame: its tags on their planes and their
            corners' capture times (s, the frame's clock; four per tag).

        Raises
        ------
        InputError
            No named tag in the first ``first_seconds``.
        """
        self.frame_times.append(time)
        if luma.dtype != np.uint8:
            luma = (luma >> (8 * luma.itemsize - 8)).astype(np.uint8)
        found = _detect_frame(self.detector, self.plan, np.ascontiguousarray(luma), index)
        per_robot = _frame_tags(found, self.by_id, self.calib, index, time, self.timing,
                                self.rows, self.unnamed)
        self.plan.update(index, {name: seen for name, (seen, _) in per_robot.items()})
        self.named_seen = self.named_seen or any(d.id in self.by_id for d in found)
        for name, (seen, times) in per_robot.items():
            self.fits[name].append(_FrameFit(index, time, seen, times))
        if not self.named_seen and time >= self.first_seconds:
            raise InputError(_none_seen(self.source, self.first_seconds, self.tag_set,
                                        self.unnamed))
        return per_robot

    def skip(self, time: float) -> None:
        """A frame not tracked (``vass live`` falling behind): its rows are ``missing``."""
        self.frame_times.append(time)

    def finish(self, video: str | Path, motion_correction: bool = True, *,
               stacklevel: int = 2) -> TagTrackResult:
        """The track of the frames so far (see :func:`track_tags`).

        Raises
        ------
        InputError
            No frame, or no named tag in any frame.
        """
        if not self.frame_times:
            raise InputError(f"{str(video)!r} has no decodable video frame")
        if not self.named_seen:
            raise InputError(_none_seen(video, self.frame_times[-1], self.tag_set,
                                        self.unnamed))
        tag_set = self.tag_set
        table = _robot_rows(self.fits, tag_set, self.frame_times, self.calib, self.timing,
                            motion_correction)
        tag_table = pd.DataFrame(self.rows, columns=list(TAG_COLUMNS))
        for name in tag_set.robots:
            if not (table.loc[table["robot"] == name, "flag"] == "ok").any():
                warnings.warn(f"robot {name!r} of the tags file was never seen: its rows are "
                              "all missing", TagTrackWarning, stacklevel=stacklevel)
        info_out = _summary(video, table, tag_table, tag_set, self.unnamed, self.timing,
                            motion_correction, len(self.frame_times))
        table.attrs["summary"] = info_out
        return TagTrackResult(table=table, tags=tag_table, info=info_out)


def _none_seen(video: str | Path, seconds: float, tag_set: TagSet,
               unnamed: dict[int, int]) -> str:
    others = (f" (ids seen that it does not name: {', '.join(map(str, sorted(unnamed)))})"
              if unnamed else " (no tag of the family at all)")
    ids = ", ".join(str(t.id) for t in tag_set.tags)
    return (f"no tag of the tags file (ids {ids}) was seen in the first {seconds:.1f} s of "
            f"{str(video)!r}{others}; check the ids and family ({tag_set.family}), that the "
            "tags are in view and lit, and that they are printed large enough")


def _frame_tags(found: list[Detection], by_id: dict, calib: Calibration, index: int,
                time: float, timing, rows: list, unnamed: dict[int, int]
                ) -> dict[str, tuple[list[TagOnPlane], np.ndarray]]:
    """The frame's tags checked and written to ``rows``; each robot's plausible tags."""
    per_robot: dict[str, tuple[list[TagOnPlane], list[float]]] = {}
    exposure = timing.exposure(index, time)
    named = [(by_id[d.id], d) for d in found if d.id in by_id]
    placed_all = iter(on_planes(calib, named))
    for det in found:
        corners = det.corners.ravel().tolist()
        tag = by_id.get(det.id)
        if tag is None:
            unnamed[det.id] = unnamed.get(det.id, 0) + 1
            rows.append((index, time, det.id, "", *corners, det.hamming, det.uncertain,
                         det.margin, np.nan, "unnamed"))
            continue
        placed = next(placed_all)
        if not det.trusted:
            flag = "untrusted"
        elif not placed.plausible:
            flag = "implausible"
        else:
            flag = "floor" if tag.on_floor else "ok"
        t_corners = time + timing.row_delay(det.corners[:, 1]) + 0.5 * exposure
        rows.append((index, float(np.mean(t_corners)), det.id, tag.robot or "", *corners,
                     det.hamming, det.uncertain, det.margin, placed.edge_error, flag))
        if flag == "ok":
            seen, times = per_robot.setdefault(tag.robot, ([], []))
            seen.append(placed)
            times.extend(t_corners.tolist())
    return {name: (seen, np.array(times)) for name, (seen, times) in per_robot.items()}


def _robot_rows(fits: dict[str, list[_FrameFit]], tag_set: TagSet, frame_times: list[float],
                calib: Calibration, timing, motion_correction: bool) -> pd.DataFrame:
    """One row per frame per robot (missing where the robot showed no plausible tag)."""
    tables = []
    n = len(frame_times)
    for name in tag_set.robots:
        by_frame = {f.frame: f for f in fits[name]}
        first = _fit_all(by_frame, None)
        if motion_correction and len(first) >= 3:
            first = _fit_all(by_frame, _rates(first))
        z = float(np.mean([t.z for t in tag_set.robot_tags(name)]))
        out = np.full((n, 7), np.nan)
        flags = np.array(["missing"] * n, dtype=object)
        times = np.array(frame_times, dtype=float) + timing.row_delay(
            calib.intrinsics.height / 2) + 0.5 * np.array(
            [timing.exposure(k, t) for k, t in enumerate(frame_times)])
        for k, (t, pose) in first.items():
            out[k] = (t, pose.x, pose.y, pose.theta, pose.sigma_x, pose.sigma_y,
                      pose.sigma_theta)
            times[k] = t
            flags[k] = "ok"
        ok = flags == "ok"
        theta = out[:, 3]
        if ok.any():
            theta[ok] = np.unwrap(theta[ok])
        uv = np.full((n, 2), np.nan)
        if ok.any():
            uv[ok] = calib.to_pixel(np.column_stack([out[ok, 1], out[ok, 2],
                                                     np.full(ok.sum(), z)]))
        tables.append(pd.DataFrame({
            "frame": np.arange(n), "t": times, "u": uv[:, 0], "v": uv[:, 1], "x": out[:, 1],
            "y": out[:, 2], "flag": flags, "sigma_x": out[:, 4], "sigma_y": out[:, 5],
            "robot": name, "theta": theta, "sigma_theta": out[:, 6],
            "heading_flag": np.where(ok, HEADING_OK, HEADING_MISSING)}))
    table = pd.concat(tables, ignore_index=True)
    order = {name: i for i, name in enumerate(tag_set.robots)}
    table["_r"] = table["robot"].map(order)
    table = table.sort_values(["frame", "_r"], kind="stable").drop(columns="_r")
    return table[list(MARKER_TRACK_COLUMNS)].reset_index(drop=True)


def _fit_all(by_frame: dict[int, _FrameFit], rates: dict[int, np.ndarray] | None) -> dict:
    """Each frame's pose; with ``rates`` (per frame: vx, vy, omega, x, y) the corners moved to
    the row's time first."""
    out = {}
    for k, fit in by_frame.items():
        t_row = float(np.mean(fit.times))
        seen = fit.seen
        if rates is not None and k in rates:
            vx, vy, omega, cx, cy = rates[k]
            moved = []
            for j, tag in enumerate(seen):
                dt = t_row - fit.times[4 * j:4 * j + 4]
                p = tag.points
                # rigid motion over dt: translation plus rotation about the robot's point
                rel = p - [cx, cy]
                shift = np.column_stack([vx * dt - omega * dt * rel[:, 1],
                                         vy * dt + omega * dt * rel[:, 0]])
                moved.append(TagOnPlane(tag.tag, tag.detection, p + shift, tag.sigma,
                                        tag.edge_error))
            seen = moved
        out[k] = (t_row, robot_pose(seen))
    return out


def _rates(poses: dict) -> dict[int, np.ndarray]:
    """Velocity (m/s), yaw rate (rad/s) and position per frame, from the neighbouring
    frames' poses (central differences where both exist)."""
    frames = np.array(sorted(poses))
    t = np.array([poses[k][0] for k in frames])
    x = np.array([poses[k][1].x for k in frames])
    y = np.array([poses[k][1].y for k in frames])
    th = np.unwrap(np.array([poses[k][1].theta for k in frames]))
    out = {}
    for i, k in enumerate(frames):
        lo, hi = max(i - 1, 0), min(i + 1, len(frames) - 1)
        if frames[hi] - frames[lo] > 2 or hi == lo:
            continue  # a gap: no velocity to trust
        dt = t[hi] - t[lo]
        out[int(k)] = np.array([(x[hi] - x[lo]) / dt, (y[hi] - y[lo]) / dt,
                                (th[hi] - th[lo]) / dt, x[i], y[i]])
    return out


def _summary(video: str | Path, table: pd.DataFrame, tag_table: pd.DataFrame, tag_set: TagSet,
             unnamed: dict[int, int], timing, motion_correction: bool, frames: int
             ) -> dict[str, Any]:
    flags = tag_table["flag"].value_counts().to_dict() if len(tag_table) else {}
    return {
        "video": str(video), "method": "tags", "family": tag_set.family, "frames": frames,
        "frames_lost": 0,
        "robots": {name: {"ok_frames": int(((table["robot"] == name)
                                            & (table["flag"] == "ok")).sum())}
                   for name in tag_set.robots},
        "tag_detections": {str(k): int(v) for k, v in flags.items()},
        "unnamed_ids": {str(k): v for k, v in sorted(unnamed.items())},
        "motion_correction": motion_correction,
        "timing": timing.describe(),
        "dark_room_check": "not applicable (lit-room tag tracking)",
        "camera_motion": None,
    }


def write_tags_csv(tags: pd.DataFrame, path: str | Path) -> Path:
    """Write ``tags.csv`` atomically."""
    from vass_base.atomic import atomic_path

    out = tags.round({c: 4 for c in TAG_COLUMNS if c.startswith(("u", "v"))}
                     | {"t": 7, "margin": 4, "edge_error": 5})
    with atomic_path(path) as tmp:
        out.to_csv(tmp, index=False, na_rep="")
    return Path(path)


def tags_csv_path(track_path: str | Path) -> Path:
    """``track.csv`` -> ``tags.csv`` beside it; any other ``NAME.csv`` -> ``NAME.tags.csv``."""
    path = Path(track_path)
    return path.with_name("tags.csv") if path.name == "track.csv" else path.with_name(
        f"{path.stem}.tags.csv")
