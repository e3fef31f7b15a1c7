"""``marker.json`` (docs/design.md, "Files"): each robot and its lights in the robot's body frame.

    {"robots": [{"name": "alpha",
                 "lights": [{"colour": "red", "x": 0.12, "y": 0.0, "z": 0.30},
                            {"colour": "blue", "x": -0.13, "y": 0.0, "z": 0.30}]}]}

Body frame: x forward, y left, z up (m), from the point the robot's log refers to.  A light is
told apart by ``colour`` (red, green, blue, white) or, for monochrome or infrared set-ups, by
``size`` (large, small).  :func:`read_marker_file` checks everything a tracker relies on and
says what is wrong in one line; :func:`marker_set_to_dict` writes one.

The reader is standard library only and lives in the shared base package because both the
tracker (``vass.markers`` re-exports these names) and the renderer (``sim.render``, which may not
import ``vass``) read marker files.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vass_base.errors import InputError
from vass_base.json_input import is_number, parse_json
from vass_base.paths import check_name

COLOURS = ("red", "green", "blue", "white")
SIZES = ("large", "small")
#: Least distance between two lights of one robot (m): closer, an overhead camera 3 m up
#: (~2 mm per pixel) sees their halos merge and the heading's noise grows as 1 / spacing.
MIN_LIGHT_SPACING_M = 0.05
#: Highest a light may sit above the floor (m): a robot's mast, not a camera's height.
MAX_LIGHT_HEIGHT_M = 2.0
#: Farthest a light may sit from its robot's reference point, along x or y (m): a lab robot
#: is under a metre long; beyond 2 m a length was typed in cm or mm.
MAX_LIGHT_OFFSET_M = 2.0
#: Most robots one marker file may name.  A 3 m x 2 m view holds about 24 robots of 0.5 m, and
#: tracking, the look-alike search and ``vass align NAME=LOG`` (every robot against every log)
#: grow with the count; a file of thousands is a generated mistake, refused before any work.
MAX_ROBOTS = 64
#: Most declared companions (status lights) of one robot: a few indicators, not a light bar.
MAX_COMPANIONS = 8


@dataclass(frozen=True)
class Light:
    """One light of a marker.

    Parameters
    ----------
    x, y, z
        Position in the robot's body frame (m; x forward, y left, z up from the floor plane
        under the log's point).
    colour
        ``red``, ``green``, ``blue`` or ``white``; None when told apart by size.
    size
        ``large`` or ``small``; None when told apart by colour.
    """

    x: float
    y: float
    z: float
    colour: str | None = None
    size: str | None = None

    @property
    def kind(self) -> str:
        """What tells this light apart: its colour or its size class."""
        return self.colour if self.colour is not None else f"{self.size} light"


@dataclass(frozen=True)
class RobotMarker:
    """A robot's name and its lights (two or more for a heading, one for a point).

    Parameters
    ----------
    name
        The robot's name (``track.csv``'s ``robot`` column).
    lights
        Its lights.
    companions
        Its other lights that are not marker lights (status LEDs), ``(x, y, z)`` in the body
        frame (m): never taken for a marker light, no reason to doubt one (optional
        ``companions`` list of ``marker.json``; the tracker also learns them).
    """

    name: str
    lights: tuple[Light, ...]
    companions: tuple[tuple[float, float, float], ...] = ()

    @property
    def has_heading(self) -> bool:
        """Whether the lights give a heading (at least two)."""
        return len(self.lights) >= 2


@dataclass(frozen=True)
class MarkerSet:
    """Every robot of ``marker.json``.

    Parameters
    ----------
    robots
        The robots, in the file's order.
    """

    robots: tuple[RobotMarker, ...]

    @property
    def identical_markers(self) -> bool:
        """Whether two robots carry lights no image can tell apart (same kinds in the same
        places): then only their logs tell them apart."""
        signatures = [tuple(sorted((light.kind, light.x, light.y, light.z)
                                   for light in robot.lights)) for robot in self.robots]
        return len(set(signatures)) < len(signatures)


def read_marker_file(path: str | os.PathLike[str]) -> MarkerSet:
    """Read and check ``marker.json``.

    Parameters
    ----------
    path
        The marker file.

    Raises
    ------
    InputError
        Unreadable, not JSON, or a robot or light that a tracker could not use (see
        :func:`marker_set_from_dict`).
    """
    path = Path(path)
    source = f"marker file {str(path)!r}"
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{source} does not exist") from None
    except IsADirectoryError:
        raise InputError(f"{source} is a folder; give the marker.json") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read {source}: {exc}") from None
    return marker_set_from_dict(parse_json(text, source), source)


def marker_set_from_dict(data: Any, source: str = "the marker file") -> MarkerSet:
    """A :class:`MarkerSet` from ``marker.json``'s content, checked.

    Parameters
    ----------
    data
        The parsed JSON.
    source
        Name of the file, for messages.

    Raises
    ------
    InputError
        No robots, or more than :data:`MAX_ROBOTS`; a robot without a name, with a name that
        cannot be a file name (:func:`vass_base.paths.check_name`: its TUM export is named by
        it), with a repeated name or without lights; a light without a colour or size (or with
        both, or an unknown one), with a position that is not three JSON numbers, beyond
        :data:`MAX_LIGHT_OFFSET_M` or off the heights 0 to :data:`MAX_LIGHT_HEIGHT_M`; two
        lights of one robot of the same kind (they could not be told apart) or closer than
        :data:`MIN_LIGHT_SPACING_M`; a robot of one light away from its reference point (see
        :func:`_check_one_light`).
    """
    robots = data.get("robots") if isinstance(data, dict) else None
    if not isinstance(robots, list) or not robots:
        raise InputError(f"{source} has no 'robots' list; write "
                         '{"robots": [{"name": ..., "lights": [...]}]}')
    if len(robots) > MAX_ROBOTS:
        raise InputError(f"{source} names {len(robots)} robots; vass tracks at most "
                         f"{MAX_ROBOTS} in one video: split the file (one per group of robots "
                         "in view)")
    out = []
    names: set[str] = set()
    for i, robot in enumerate(robots):
        where = f"{source}: robot {i + 1}"
        if not isinstance(robot, dict) or robot.get("name") in (None, ""):
            raise InputError(f"{where} has no name")
        name = check_name(robot["name"], f"{where}: the name")
        if name in names:
            raise InputError(f"{source}: two robots are named {name!r}; give each its own name")
        names.add(name)
        lights = robot.get("lights")
        if not isinstance(lights, list) or not lights:
            raise InputError(f"{where} ({name}) has no lights")
        if len(lights) > len(COLOURS) + len(SIZES):
            raise InputError(f"{where} ({name}) has {len(lights)} lights, more than there are "
                             f"kinds to tell them apart ({', '.join(COLOURS)}, "
                             f"{', '.join(SIZES)})")
        parsed = tuple(_light(item, f"{where} ({name}) light {j + 1}")
                       for j, item in enumerate(lights))
        _check_lights_apart(parsed, f"{where} ({name})")
        _check_one_light(parsed, f"{where} ({name})")
        out.append(RobotMarker(name, parsed, _companions(robot.get("companions"),
                                                         f"{where} ({name})")))
    return MarkerSet(tuple(out))


def _companions(items: Any, where: str) -> tuple[tuple[float, float, float], ...]:
    """A robot's optional ``companions``: a list of ``{"x", "y", "z"}`` (m, body frame; a
    ``colour`` may be given, as a note)."""
    if items is None:
        return ()
    if not isinstance(items, list) or len(items) > MAX_COMPANIONS:
        raise InputError(f"{where}: companions must be a list of at most {MAX_COMPANIONS} "
                         'objects {"x": ..., "y": ..., "z": ...} (m, robot frame)')
    out = []
    for j, item in enumerate(items):
        here = f"{where} companion {j + 1}"
        if not isinstance(item, dict):
            raise InputError(f"{here} is not an object with x, y, z")
        colour = item.get("colour")
        if colour is not None and colour not in COLOURS:
            raise InputError(f"{here}: colour {colour!r} is not one of {', '.join(COLOURS)}")
        out.append(_position(item, here))
    return tuple(out)


def _light(item: Any, where: str) -> Light:
    if not isinstance(item, dict):
        raise InputError(f"{where} is not an object with colour or size and x, y, z")
    colour, size = item.get("colour"), item.get("size")
    if (colour is None) == (size is None):
        raise InputError(f"{where} needs exactly one of colour ({', '.join(COLOURS)}) or size "
                         f"({', '.join(SIZES)})")
    if colour is not None and colour not in COLOURS:
        raise InputError(f"{where}: colour {colour!r} is not one of {', '.join(COLOURS)}")
    if size is not None and size not in SIZES:
        raise InputError(f"{where}: size {size!r} is not one of {', '.join(SIZES)}")
    x, y, z = _position(item, where)
    return Light(x, y, z, colour, size)


def _position(item: dict[str, Any], where: str) -> tuple[float, float, float]:
    """``item``'s x, y, z: finite numbers within a robot's reach (m)."""
    values = [item.get(k) for k in ("x", "y", "z")]
    if not all(is_number(v) for v in values):
        shown = ", ".join(f"{k} = {json_value(v)}" for k, v in zip("xyz", values, strict=True))
        raise InputError(f"{where} needs numbers x, y, z (m, robot frame), got {shown}")
    try:
        x, y, z = (float(v) for v in values)
    except OverflowError:
        raise InputError(f"{where}: x, y, z must be finite (m)") from None
    if not all(math.isfinite(v) for v in (x, y, z)):
        raise InputError(f"{where}: x, y, z must be finite (m)")
    if max(abs(x), abs(y)) > MAX_LIGHT_OFFSET_M:
        raise InputError(f"{where}: x = {x:g}, y = {y:g} m is more than "
                         f"{MAX_LIGHT_OFFSET_M:g} m from the robot's point; lengths are in "
                         "metres (12.5 cm is 0.125)")
    if not 0.0 <= z <= MAX_LIGHT_HEIGHT_M:
        raise InputError(f"{where}: z = {z:g} m is not a height above the floor (0 to "
                         f"{MAX_LIGHT_HEIGHT_M:g} m; 30 cm is 0.30)")
    return x, y, z


def json_value(value: Any) -> str:
    """A JSON value as the file spells it, short (for messages)."""
    import json

    text = json.dumps(value) if value is not None else "missing"
    return text if len(text) <= 20 else text[:17] + "..."


def _check_one_light(lights: tuple[Light, ...], where: str) -> None:
    """A robot of one light: the camera sees a point and no heading, so an offset of the light
    from the robot's reference point cannot be turned into the robot's position.  Refused
    unless the light is at the point (x = y = 0), where its path is the robot's; a light
    elsewhere is tracked as a single LED instead, whose offset ``vass align`` fits from the
    log as the lever arm."""
    if len(lights) != 1 or (lights[0].x == 0.0 and lights[0].y == 0.0):
        return
    light = lights[0]
    raise InputError(f"{where} has one light, at x = {light.x:g}, y = {light.y:g} m from its "
                     "reference point: one light gives no heading, so that offset cannot be "
                     "applied; give it a second light, or put x = y = 0 (the track is then the "
                     "light's path, and vass align fits its offset from the log as the lever "
                     "arm)")


def _check_lights_apart(lights: tuple[Light, ...], where: str) -> None:
    kinds = [light.kind for light in lights]
    repeated = sorted({k for k in kinds if kinds.count(k) > 1})
    if repeated:
        raise InputError(f"{where} has two {repeated[0]} lights: lights of one robot must "
                         "differ in colour or size to be told apart")
    for i, a in enumerate(lights):
        for b in lights[i + 1:]:
            if math.hypot(a.x - b.x, a.y - b.y) < MIN_LIGHT_SPACING_M:
                raise InputError(f"{where}: lights {a.kind} and {b.kind} are "
                                 f"{100 * math.hypot(a.x - b.x, a.y - b.y):.1f} cm apart, less "
                                 f"than {100 * MIN_LIGHT_SPACING_M:.0f} cm: an overhead camera "
                                 "cannot separate them")


def marker_set_to_dict(markers: MarkerSet) -> dict[str, Any]:
    """``marker.json``'s content of a :class:`MarkerSet` (the inverse of
    :func:`marker_set_from_dict`).

    Parameters
    ----------
    markers
        The robots and their lights (m, body frame).
    """
    def light(item: Light) -> dict[str, Any]:
        kind = {"colour": item.colour} if item.colour is not None else {"size": item.size}
        return {**kind, "x": item.x, "y": item.y, "z": item.z}

    def robot_dict(robot: RobotMarker) -> dict[str, Any]:
        out: dict[str, Any] = {"name": robot.name,
                               "lights": [light(item) for item in robot.lights]}
        if robot.companions:
            out["companions"] = [{"x": x, "y": y, "z": z} for x, y, z in robot.companions]
        return out

    return {"robots": [robot_dict(robot) for robot in markers.robots]}
