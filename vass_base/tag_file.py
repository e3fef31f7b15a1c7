"""``tags.json`` (docs/design.md, "Files"): AprilTag robots and floor tags.

    {"family": "tag36h11",
     "tags": [{"id": 3, "robot": "alpha", "size": 0.10, "x": 0.0, "y": 0.0, "z": 0.30, "yaw": 0.0},
              {"id": 20, "floor": [1.0, 0.5, 0.0], "size": 0.15}]}

``size`` is the edge of the tag's black square (m).  A robot tag gives its pose on the robot
(body frame x forward, y left, z up, m, as ``marker.json``; ``yaw`` rad, 0: the tag's x axis
along the robot's heading); a floor tag its place in the floor frame ``[x, y, yaw]`` (m, m,
rad), lying face up with its x axis at ``yaw`` from the floor's x axis.  A tag's own frame is
OpenCV's ArUco marker frame: x to the right of the printed tag, y towards its top, z out of its
face; its corners top-left, top-right, bottom-right, bottom-left are at (-s/2, s/2),
(s/2, s/2), (s/2, -s/2), (-s/2, -s/2).

Standard library only, in the shared base package, because the tracker (``vass.tags``) and the
renderer (``sim.render``, which may not import ``vass``) both read it.
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vass_base.errors import InputError

#: The families vass detects (OpenCV's ``DICT_APRILTAG_36h11``: 587 ids, 0..586).
FAMILIES = {"tag36h11": 587}
#: Smallest and largest tag edge (m): below 2 cm a tag 3 m under a 2.7K GoPro is under 10 px
#: (its 8 cells under 1.3 px each, not decodable); above 1 m it is not a tag on a robot.  A
#: value of 2 or more is a size in centimetres (10 for 0.10 m) and is refused as such.
MIN_TAG_SIZE_M = 0.02
MAX_TAG_SIZE_M = 1.0
#: Highest a robot tag may sit above the floor (m), as a marker light.
MAX_TAG_HEIGHT_M = 2.0
_NAME = re.compile(r"^[A-Za-z0-9_-][A-Za-z0-9._-]*$")


@dataclass(frozen=True)
class Tag:
    """One tag of ``tags.json``.

    Parameters
    ----------
    id
        The tag's id in its family.
    size
        Edge of its black square (m).
    robot
        The robot carrying it, or None for a floor tag.
    x, y, z, yaw
        A robot tag: its centre in the robot's body frame (m) and the angle of its x axis from
        the body x axis (rad).  A floor tag: its centre in the floor frame (m, z = 0) and the
        angle of its x axis from the floor's x axis (rad).
    """

    id: int
    size: float
    robot: str | None
    x: float
    y: float
    z: float
    yaw: float

    @property
    def on_floor(self) -> bool:
        """Whether this is a fixed floor tag."""
        return self.robot is None

    def corners_local(self) -> list[tuple[float, float]]:
        """Corners top-left, top-right, bottom-right, bottom-left in the tag's frame (m)."""
        h = self.size / 2.0
        return [(-h, h), (h, h), (h, -h), (-h, -h)]

    def corners_in_parent(self) -> list[tuple[float, float]]:
        """The four corners (m) in the body frame (robot tag) or floor frame (floor tag), in
        the order of :meth:`corners_local`."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return [(self.x + c * u - s * v, self.y + s * u + c * v)
                for u, v in self.corners_local()]


@dataclass(frozen=True)
class TagSet:
    """Every tag of ``tags.json``.

    Parameters
    ----------
    family
        The tag family (``tag36h11``).
    tags
        The tags, in the file's order.
    """

    family: str
    tags: tuple[Tag, ...]

    @property
    def robots(self) -> tuple[str, ...]:
        """The robots' names, in the order they first appear."""
        return tuple(dict.fromkeys(t.robot for t in self.tags if t.robot is not None))

    @property
    def floor_tags(self) -> tuple[Tag, ...]:
        return tuple(t for t in self.tags if t.on_floor)

    def robot_tags(self, robot: str) -> tuple[Tag, ...]:
        return tuple(t for t in self.tags if t.robot == robot)

    def by_id(self) -> dict[int, Tag]:
        return {t.id: t for t in self.tags}


def read_tag_file(path: str | os.PathLike[str]) -> TagSet:
    """Read and check ``tags.json``.

    Raises
    ------
    InputError
        Unreadable, not JSON, or anything :func:`tag_set_from_dict` refuses.
    """
    path = Path(path)
    source = f"tags file {str(path)!r}"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{source} does not exist") from None
    except IsADirectoryError:
        raise InputError(f"{source} is a folder; give the tags.json") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read {source}: {exc}") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{source} is not valid JSON (line {exc.lineno}: {exc.msg})") from None
    return tag_set_from_dict(data, source)


def tag_set_from_dict(data: Any, source: str = "the tags file") -> TagSet:
    """A :class:`TagSet` from ``tags.json``'s content, checked.

    Raises
    ------
    InputError
        No tags list; an unknown family; an id twice or out of the family; a size outside
        [:data:`MIN_TAG_SIZE_M`, :data:`MAX_TAG_SIZE_M`] (a size in cm); a tag that is neither
        a robot's (``robot`` and x, y, z) nor a floor tag (``floor: [x, y, yaw]``), or both; a
        robot name that is not letters, digits, ``-``, ``_``, ``.``.
    """
    if not isinstance(data, dict) or not isinstance(data.get("tags"), list) or not data["tags"]:
        raise InputError(f"{source} has no 'tags' list; write "
                         '{"family": "tag36h11", "tags": [{"id": 3, "robot": "alpha", ...}]}')
    family = data.get("family", "tag36h11")
    if family not in FAMILIES:
        raise InputError(f"{source}: family {family!r} is not one vass detects; use "
                         f"{', '.join(FAMILIES)}")
    tags, seen = [], set()
    for i, item in enumerate(data["tags"]):
        tag = _tag(item, f"{source}: tag {i + 1}", FAMILIES[family])
        if tag.id in seen:
            raise InputError(f"{source} names tag id {tag.id} twice; each printed tag is one "
                             "entry (several tags on a robot have different ids)")
        seen.add(tag.id)
        tags.append(tag)
    return TagSet(family, tuple(tags))


def tag_set_to_dict(tags: TagSet) -> dict[str, Any]:
    """``tags.json``'s content for a :class:`TagSet` (the inverse of :func:`tag_set_from_dict`)."""
    out = []
    for t in tags.tags:
        if t.on_floor:
            out.append({"id": t.id, "floor": [t.x, t.y, t.yaw], "size": t.size})
        else:
            out.append({"id": t.id, "robot": t.robot, "size": t.size, "x": t.x, "y": t.y,
                        "z": t.z, "yaw": t.yaw})
    return {"family": tags.family, "tags": out}


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(float(value)):
        raise InputError(f"{what} must be a finite number")
    return float(value)


def _tag(item: Any, where: str, family_size: int) -> Tag:
    if not isinstance(item, dict):
        raise InputError(f"{where} is not an object with id, size and robot or floor")
    tag_id = item.get("id")
    if isinstance(tag_id, bool) or not isinstance(tag_id, int) or not 0 <= tag_id < family_size:
        raise InputError(f"{where}: id {tag_id!r} is not a whole number 0 to {family_size - 1}")
    where = f"{where} (id {tag_id})"
    if "size" not in item:
        raise InputError(f"{where} has no size (the black square's edge, m)")
    size = _number(item["size"], f"{where}: size")
    if size >= 2.0:
        raise InputError(f"{where}: size {size:g} looks like centimetres; give metres "
                         f"({size / 100:g} for {size:g} cm)")
    if not MIN_TAG_SIZE_M <= size <= MAX_TAG_SIZE_M:
        raise InputError(f"{where}: size {size:g} m is not a printable tag's edge "
                         f"({MIN_TAG_SIZE_M:g} to {MAX_TAG_SIZE_M:g} m)")
    robot, floor = item.get("robot"), item.get("floor")
    if (robot is None) == ("floor" not in item):
        raise InputError(f"{where} needs exactly one of robot (a robot's tag, with x, y, z, yaw "
                         "on it) or floor ([x, y, yaw] in the floor frame)")
    if robot is not None:
        if not isinstance(robot, str) or not _NAME.match(robot):
            raise InputError(f"{where}: robot name {robot!r} must be letters, digits, -, _ "
                             "and . (not first)")
        try:
            x, y, z = (_number(item[k], f"{where}: {k}") for k in ("x", "y", "z"))
        except KeyError:
            raise InputError(f"{where} needs x, y, z (m, its centre in the robot's frame)"
                             ) from None
        yaw = _number(item.get("yaw", 0.0), f"{where}: yaw")
        if not 0.0 <= z <= MAX_TAG_HEIGHT_M:
            raise InputError(f"{where}: z = {z:g} m is not a height above the floor (0 to "
                             f"{MAX_TAG_HEIGHT_M:g} m; 30 cm is 0.30)")
        return Tag(tag_id, size, robot, x, y, z, yaw)
    if not isinstance(floor, list) or len(floor) != 3:
        raise InputError(f"{where}: floor must be [x, y, yaw] (m, m, rad in the floor frame), "
                         f"got {floor!r}")
    x, y, yaw = (_number(v, f"{where}: floor {k}") for k, v in zip("x y yaw".split(), floor,
                                                                   strict=True))
    return Tag(tag_id, size, None, x, y, 0.0, yaw)
