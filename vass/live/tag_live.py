"""``vass live --tags``: the AprilTag robots of ``tags.json`` tracked frame by frame as they
arrive, with the per-frame step of ``vass track --tags``
(:class:`vass.tags.tracker.TagFrameStep`).

Each frame's robots are published at once: a robot with a plausible tag in the frame gets its
pose from that frame's tags (:func:`vass.tags.pose.robot_pose`: position and the tags' heading),
stamped with the mean capture time of their corners.  At the end the session's ``track.csv``
and ``tags.csv`` are the offline tracker's tables of the frames tracked (its second pass moves
each corner to the row's time along the robot's motion over the neighbouring frames, which one
frame cannot: below 0.1 mm and ~1 mrad at 0.2 m/s).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from calib.calibration import Calibration
from vass.tags.pose import robot_pose
from vass.tags.tracker import TagFrameStep, TagTrackResult, check_tag_set, tags_csv_path
from vass_base.tag_file import TagSet


@dataclass(frozen=True)
class FramePose:
    """One robot's pose from one frame.

    Attributes
    ----------
    robot
        Its name.
    t
        Capture time: the mean of its tags' corners' (s, the stream's clock).
    x, y
        Position in the floor frame (m).
    theta
        Heading (rad).
    """

    robot: str
    t: float
    x: float
    y: float
    theta: float


class LiveTags:
    """The tag route of a live session.

    Parameters
    ----------
    tag_set
        ``tags.json``.
    calib
        The camera.
    timing
        The frames' timing (:func:`vass.tracking.frame_timing.resolve_timing`).
    source
        The stream's name (for the message when no named tag shows).
    """

    def __init__(self, tag_set: TagSet, calib: Calibration, timing, source: str) -> None:
        self.tag_set = tag_set
        self.robots = list(tag_set.robots)
        from vass.tags import tracker

        # read now, not at import: the offline tracker's limit, whatever it is set to
        self.step = TagFrameStep(tag_set, calib, timing, source=source,
                                 first_seconds=tracker.FIRST_SECONDS)

    @property
    def frame_time(self) -> list[float]:
        """The frames' times so far (s, the stream's clock), tracked or skipped."""
        return self.step.frame_times

    def track(self, index: int, time_s: float, luma: np.ndarray
              ) -> tuple[list[FramePose], list[tuple[float, float]]]:
        """Track one frame: each robot seen in it, and the centres of its tags (px, for the
        live image)."""
        per_robot = self.step(index, time_s, luma)
        poses, spots = [], []
        for name in self.robots:
            if name not in per_robot:
                continue
            seen, times = per_robot[name]
            pose = robot_pose(seen)
            poses.append(FramePose(name, float(np.mean(times)), pose.x, pose.y, pose.theta))
            spots += [tuple(np.mean(tag.detection.corners, axis=0)) for tag in seen]
        return poses, spots

    def skip(self, time_s: float) -> None:
        """A frame not tracked: its rows are ``missing``."""
        self.step.skip(time_s)

    def result(self, video: Path | str) -> TagTrackResult:
        """``track.csv``, ``tags.csv`` and ``track.json``'s content (the stream's clock);
        ``video`` names the stream in ``track.json`` and in the error when no named tag
        showed (InputError)."""
        return self.step.finish(video, stacklevel=4)


def check_tags(tag_set: TagSet, calib: Calibration) -> None:
    """Refuse a tags file without robots or with a tag above the camera (before the stream is
    opened)."""
    check_tag_set(tag_set, calib)


__all__ = ["FramePose", "LiveTags", "check_tags", "tags_csv_path"]
