"""A robot's pose from its tags' corners: each corner's ray met with the tag's plane, then one
weighted planar rigid fit of every corner of every tag the robot shows.

A tag lies flat at its height ``z`` on the robot, so each refined corner (distorted px) maps
through the calibration to a point on the plane ``z`` (:meth:`calib.Calibration.to_floor`):
parallax is exact, whatever the tag's place in the image.  The corners' body-frame positions
(the tag's pose on the robot and its size) against those points is the same planar rigid fit
as a marker's lights (:func:`vass.markers.pose.rigid_pose`: weighted Procrustes with propagated
sigmas); each corner's sigma is :data:`vass.tags.detect.CORNER_SIGMA_PX` times the metres per
pixel on its plane there.

Before a tag counts, its corners must give the file's size on that plane: the mean of its four
edges within :data:`SIZE_TOLERANCE`.  A tag misread as another id of another size, a tag
higher or lower than the file says (0.3 m off is 11 % from 3 m), or a floor tag taken for a
robot's fails this.  (The mean edge, not each: one edge of a 25 px tag scatters ~1 % with the
corners' 0.2 px; the mean half that, so 5 % is eight of its sigmas.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from calib.calibration import Calibration
from vass.markers.pose import RobotPose, rigid_pose
from vass.tags.detect import CORNER_SIGMA_PX, Detection
from vass_base.tag_file import Tag

#: Largest relative error of a tag's mean edge on its plane (see the module).
SIZE_TOLERANCE = 0.05


@dataclass(frozen=True)
class TagOnPlane:
    """One detected tag met with its plane.

    Attributes
    ----------
    tag
        Its entry in ``tags.json``.
    detection
        What the detector saw.
    points : (4, 2) array
        Its corners on the plane ``tag.z`` (floor frame, m).
    sigma : (4,) array
        Each point's standard deviation per axis (m).
    edge_error
        Relative error of its mean edge against ``tag.size``.
    """

    tag: Tag
    detection: Detection
    points: np.ndarray
    sigma: np.ndarray
    edge_error: float

    @property
    def plausible(self) -> bool:
        return bool(np.isfinite(self.edge_error) and self.edge_error <= SIZE_TOLERANCE)


def metres_per_pixel(calibration: Calibration, uv: np.ndarray, height: float) -> np.ndarray:
    """Size (m) of one pixel on the plane ``height`` at pixels ``uv`` (N, 2): the mean of the
    plane's displacement for a pixel step in u and in v."""
    return _points_and_pixel_size(calibration, uv, height)[1]


def _points_and_pixel_size(calibration: Calibration, uv: np.ndarray,
                           height: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pixels ``uv`` (N, 2) on the plane(s) ``height`` (scalar or (N,)) and the size of a
    pixel there (one pass through the lens for the points and their steps in u and v)."""
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    n = len(uv)
    heights = np.broadcast_to(np.asarray(height, dtype=float), (n,))
    plane = calibration.to_floor(np.concatenate([uv, uv + [1.0, 0.0], uv + [0.0, 1.0]]),
                                 np.tile(heights, 3))
    base, du, dv = plane[:n], plane[n:2 * n] - plane[:n], plane[2 * n:] - plane[:n]
    return base, 0.5 * (np.linalg.norm(du, axis=1) + np.linalg.norm(dv, axis=1))


def on_plane(calibration: Calibration, tag: Tag, detection: Detection,
             corner_sigma_px: float = CORNER_SIGMA_PX) -> TagOnPlane:
    """The detection's corners on the tag's plane, their sigmas and the size check."""
    return on_planes(calibration, [(tag, detection)], corner_sigma_px)[0]


def on_planes(calibration: Calibration, pairs: list[tuple[Tag, Detection]],
              corner_sigma_px: float = CORNER_SIGMA_PX) -> list[TagOnPlane]:
    """:func:`on_plane` of several ``(tag, detection)`` at once (one pass through the lens)."""
    if not pairs:
        return []
    uv = np.concatenate([det.corners for _, det in pairs])
    heights = np.repeat([tag.z for tag, _ in pairs], 4)
    points, pixel = _points_and_pixel_size(calibration, uv, heights)
    out = []
    for k, (tag, det) in enumerate(pairs):
        p = points[4 * k:4 * k + 4]
        edges = np.linalg.norm(p - np.roll(p, -1, axis=0), axis=1)
        error = float(abs(np.mean(edges) / tag.size - 1.0)) if np.all(np.isfinite(edges)) \
            else float("nan")
        out.append(TagOnPlane(tag, det, p, corner_sigma_px * pixel[4 * k:4 * k + 4], error))
    return out


def robot_pose(seen: list[TagOnPlane]) -> RobotPose:
    """A robot's pose from all its tags seen in one frame (one weighted rigid fit of their
    corners; the tags must be the same robot's)."""
    body = np.concatenate([np.array(t.tag.corners_in_parent()) for t in seen])
    measured = np.concatenate([t.points for t in seen])
    sigma = np.concatenate([t.sigma for t in seen])
    return rigid_pose(body, measured, sigma)
