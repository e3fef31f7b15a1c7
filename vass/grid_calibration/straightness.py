"""Where the tape is not straight: each grid line's intersections against a straight line.

A straight line on the floor is a straight line in the undistorted (pinhole) image, whatever
the camera's pose.  So, with the fitted lens undone (each intersection's ray, ``x/z, y/z``),
the intersections of one tape line lie on a straight line up to their measurement noise;
what is more is the tape itself, laid off the chalk line or wiggling (or a lens the profile
does not describe, which bends every line alike, outwards more).  Per line: the total least
squares line through its points, each point's perpendicular distance from it in px (times the
focal length) and in mm on the floor (the line's cells are ``spacing`` long).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from calib.camera import Intrinsics


@dataclass(frozen=True)
class LineStraightness:
    """One tape line's departure from straight.

    Attributes
    ----------
    family
        ``"x"`` for a line of constant floor x (running along y), ``"y"`` for constant y.
    coordinate
        Its floor coordinate (m).
    uv
        (K, 2) its intersections (distorted px), in order along it.
    residual_px
        (K,) each one's signed distance from the straight line (undistorted px).
    residual_mm
        (K,) the same on the floor (mm).
    ends
        (2, 2) the straight line's ends in undistorted normalised coordinates (x/z, y/z).
    """

    family: str
    coordinate: float
    uv: np.ndarray
    residual_px: np.ndarray
    residual_mm: np.ndarray
    ends: np.ndarray

    @property
    def rms_mm(self) -> float:
        return float(np.sqrt(np.mean(self.residual_mm ** 2)))

    @property
    def max_mm(self) -> float:
        return float(np.max(np.abs(self.residual_mm)))


def tape_straightness(intrinsics: Intrinsics, uv: np.ndarray, floor: np.ndarray,
                      spacing: float, min_points: int = 4) -> list[LineStraightness]:
    """Every grid line's intersections against a straight line (see module docs).

    Parameters
    ----------
    intrinsics
        The fitted camera (its distortion undone).
    uv
        (N, 2) the intersections used (distorted px).
    floor
        (N, 2 or 3) their floor positions (m): lines share an x or a y.
    spacing
        The grid's spacing (m).
    min_points
        Lines with fewer intersections are left out (a line through three points has one
        degree of freedom left: too few to tell a bend).

    Returns
    -------
    list of LineStraightness
        Lines of constant x first, then of constant y, each by its coordinate.
    """
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    floor = np.asarray(floor, dtype=float)[:, :2]
    if not len(uv):
        return []
    normalised = intrinsics.pixels_to_rays(uv)[:, :2]
    focal = 0.5 * (intrinsics.fx + intrinsics.fy)
    lines = []
    for axis, family in ((0, "x"), (1, "y")):
        keys = np.round(floor[:, axis] / spacing).astype(int)
        for key in np.unique(keys):
            mine = np.flatnonzero(keys == key)
            if len(mine) < min_points:
                continue
            along = floor[mine, 1 - axis]
            mine = mine[np.argsort(along)]
            points = normalised[mine]
            centre = points.mean(axis=0)
            _, _, vt = np.linalg.svd(points - centre)
            direction, normal = vt[0], vt[1]
            offset = (points - centre) @ normal
            extent = (points - centre) @ direction
            # metres of floor per normalised unit along the line (the cells are spacing long)
            run = float(np.ptp(floor[mine, 1 - axis]))
            per_unit = run / float(np.ptp(extent)) if np.ptp(extent) > 0 else 0.0
            lines.append(LineStraightness(
                family=family, coordinate=float(key * spacing), uv=uv[mine],
                residual_px=offset * focal, residual_mm=1e3 * offset * per_unit,
                ends=np.stack([centre + extent.min() * direction,
                               centre + extent.max() * direction])))
    return lines
