"""The robot's footprint: a Pioneer P3-AT seen from above, and where it stands under a logged pose.

A P3-AT is about 0.508 m long, 0.497 m wide and 0.277 m high, wheels included.  Its four wheels
sit symmetrically about the middle of the wheelbase, which is also where a skid-steered base
turns about (the no-slip point C of the model, eq. 1); the log and the truth give the
controlled point P = C + d (cos theta, sin theta), d ahead of it (``meta.json``'s model ``d``).
So the body's centre is P - d (cos theta, sin theta).  (The lit grid image of a single run still
centres its box on P, as it always has; a scene, where two bodies must not touch, uses C.)
"""

from __future__ import annotations

import numpy as np

#: Length, width and height of a Pioneer P3-AT (m), wheels included.
P3AT_LENGTH_M = 0.508
P3AT_WIDTH_M = 0.497
P3AT_HEIGHT_M = 0.28


def body_centre(x: np.ndarray, y: np.ndarray, theta: np.ndarray,
                d: float) -> tuple[np.ndarray, np.ndarray]:
    """The body's centre (the no-slip point C, m) under logged poses of the controlled point.

    Parameters
    ----------
    x, y, theta
        Poses of the controlled point P (m, m, rad), any matching shapes.
    d
        Distance from C to P (m).
    """
    theta = np.asarray(theta, dtype=float)
    return (np.asarray(x, float) - d * np.cos(theta), np.asarray(y, float) - d * np.sin(theta))


def footprint_corners(x: np.ndarray, y: np.ndarray, theta: np.ndarray, d: float,
                      length: float = P3AT_LENGTH_M,
                      width: float = P3AT_WIDTH_M) -> np.ndarray:
    """Corners (..., 4, 2) of the body's rectangle on the floor (m), counter-clockwise.

    Parameters
    ----------
    x, y, theta
        Poses of the controlled point (m, m, rad), shape (...).
    d
        Distance from the body's centre to the controlled point (m).
    length, width
        Size of the rectangle along and across the heading (m).
    """
    cx, cy = body_centre(x, y, theta, d)
    c, s = np.cos(theta), np.sin(theta)
    out = []
    for lx, ly in ((0.5, 0.5), (-0.5, 0.5), (-0.5, -0.5), (0.5, -0.5)):
        px, py = lx * length, ly * width
        out.append(np.stack([cx + c * px - s * py, cy + s * px + c * py], axis=-1))
    return np.stack(out, axis=-2)


def _point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def rectangles_overlap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether rectangles (..., 4, 2) overlap (separating-axis test on their four edge normals)."""
    separated = np.zeros(a.shape[:-2], bool)
    for rect in (a, b):
        for k in range(2):
            edge = rect[..., k + 1, :] - rect[..., k, :]
            normal = np.stack([-edge[..., 1], edge[..., 0]], axis=-1)
            pa = np.sum(a * normal[..., None, :], axis=-1)
            pb = np.sum(b * normal[..., None, :], axis=-1)
            separated |= (pa.max(axis=-1) < pb.min(axis=-1)) | (pb.max(axis=-1) < pa.min(axis=-1))
    return ~separated


def rectangle_gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Least distance (m) between two rectangles (..., 4, 2); 0 where they overlap.

    Two convex polygons that do not overlap are closest at a vertex of one and an edge of the
    other, so the gap is the least of the 32 vertex-edge distances.
    """
    gap = np.full(a.shape[:-2], np.inf)
    for p, q in ((a, b), (b, a)):
        for i in range(4):
            for j in range(4):
                gap = np.minimum(gap, _point_segment_distance(p[..., i, :], q[..., j, :],
                                                              q[..., (j + 1) % 4, :]))
    return np.where(rectangles_overlap(a, b), 0.0, gap)
