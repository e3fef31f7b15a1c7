"""A ready-made tag arena: two robots driving known curves among six floor tags.

What the tests, the benchmark and ``vass demo --scene tags`` (for its floor tags) film: the
floor tags sit at the corners and edge middles of the paper's floor rectangle (x in
[-1.2, 1.0], y in [-1.2, 1.0], the default camera's framing), 15 cm tags; each robot carries a
10 cm tag 0.30 m up at its reference point, its x axis along the heading.

The robots' paths here are kinematic (no controller): ``alpha`` a circle of 0.6 m radius at
``speed`` about (-0.1, -0.1) starting at its leftmost point, ``beta`` a weaving line along +x
at y = 0.45 m, both starting at robot time 0.  Their centres stay 0.59 m or more apart (for
20 s at 0.2 m/s), so neither robot's plate ever covers the other's tag.  (The first version
started alpha at its rightmost point: the two met at (-0.1, 0.5) after 3.5 s and alpha's
plate hid beta's tag for 1.7 s; the full-size figures in ``docs/tags.md`` were measured on
that version and say so.)
"""

from __future__ import annotations

import numpy as np

from sim.render.tag_scene import RobotPath
from sim.render.truth import LedPath
from vass_base.tag_file import Tag, TagSet

#: Where the floor tags lie: (id, x, y, yaw) (m, m, rad).
FLOOR_TAGS = ((20, -1.05, -1.05, 0.0), (21, 0.85, -1.05, 0.3), (22, 0.85, 0.85, 1.2),
              (23, -1.05, 0.85, -0.5), (24, -0.1, -1.1, 2.0), (25, -0.1, 0.9, 3.0))
FLOOR_TAG_SIZE_M = 0.15
ROBOT_TAG_SIZE_M = 0.10
ROBOT_TAG_HEIGHT_M = 0.30


def arena_tags(robots: tuple[str, ...] = ("alpha", "beta"), *, floor: bool = True,
               size: float = ROBOT_TAG_SIZE_M, floor_size: float = FLOOR_TAG_SIZE_M) -> TagSet:
    """Robot ``k`` carries tag id ``3 + k``; the six floor tags of :data:`FLOOR_TAGS`."""
    tags = [Tag(3 + k, size, name, 0.0, 0.0, ROBOT_TAG_HEIGHT_M, 0.0)
            for k, name in enumerate(robots)]
    if floor:
        tags += [Tag(i, floor_size, None, x, y, 0.0, yaw) for i, x, y, yaw in FLOOR_TAGS]
    return TagSet("tag36h11", tuple(tags))


def circle_path(duration: float, speed: float = 0.2, radius: float = 0.6,
                centre: tuple[float, float] = (-0.1, -0.1), phase: float = 0.0,
                rate_hz: float = 100.0) -> LedPath:
    """Counter-clockwise circle at ``speed`` (m/s), the heading along the tangent."""
    t = np.arange(0.0, duration + 1.0, 1.0 / rate_hz)
    angle = phase + speed / radius * t
    x = centre[0] + radius * np.cos(angle)
    y = centre[1] + radius * np.sin(angle)
    theta = angle + np.pi / 2
    pose = np.column_stack([x, y, theta])
    return LedPath(t=t, led=np.column_stack([x, y, np.full(len(t), ROBOT_TAG_HEIGHT_M)]),
                   pose=pose)


def line_path(duration: float, speed: float = 0.2, start: tuple[float, float] = (-0.9, 0.45),
              heading: float = 0.0, rate_hz: float = 100.0) -> LedPath:
    """Straight line at ``speed`` (m/s) along ``heading``, a gentle weave of 0.1 rad on it."""
    t = np.arange(0.0, duration + 1.0, 1.0 / rate_hz)
    theta = heading + 0.1 * np.sin(0.5 * t)
    step = speed / rate_hz
    x = start[0] + np.concatenate([[0.0], np.cumsum(step * np.cos(theta[:-1]))])
    y = start[1] + np.concatenate([[0.0], np.cumsum(step * np.sin(theta[:-1]))])
    pose = np.column_stack([x, y, theta])
    return LedPath(t=t, led=np.column_stack([x, y, np.full(len(t), ROBOT_TAG_HEIGHT_M)]),
                   pose=pose)


def arena_robots(duration: float, speed: float = 0.2) -> list[RobotPath]:
    """``alpha`` on the circle, ``beta`` on the line (see the module)."""
    return [RobotPath("alpha", circle_path(duration, speed, phase=np.pi)),
            RobotPath("beta", line_path(duration, speed))]
