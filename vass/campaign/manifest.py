"""``CAMPAIGN.csv``: one row per run, checked whole before any work starts.

Columns (docs/design.md, "Files"): ``name, video, log, calibration`` and optional ``marker, topic,
camera, marker_height, time_offset, tags`` (``tags``: a ``tags.json`` naming the run's robot,
tracked by its AprilTags, docs/tags.md); every other column is a label (controller, repetition,
surface, ...).  Relative paths are taken from the folder of the campaign file, so a campaign
folder can be moved (or mounted elsewhere on a cluster) as a whole.

:func:`read_campaign` checks every row (files exist, names unique and keeping the rule of
names that become paths, options valid, each video readable and of its calibration's size)
and raises one
:class:`~vass_base.errors.InputError` that names the line of every row at fault.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vass_base.errors import InputError

REQUIRED = ("name", "video", "log", "calibration")
OPTIONAL = ("marker", "topic", "camera", "marker_height", "time_offset", "tags")
#: Suffixes of a calibration given as a ready calib.json (anything else is a grid image/video).
CALIBRATION_JSON = (".json",)
GRID_IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp")
#: Errors listed in the one-line message before "and N more".
MAX_LISTED = 5
DEFAULT_MARKER_HEIGHT = 0.30


@dataclass(frozen=True)
class RunSpec:
    """One row of the campaign, with absolute paths (what a task carries to a worker).

    Parameters
    ----------
    name
        The run's name, also its folder ``OUT/runs/<name>/``.
    line
        Line of the row in the campaign file (the header is line 1).
    video, log, calibration
        Absolute paths.
    calibration_is_grid
        True when ``calibration`` is a lit grid image or video to calibrate (once per distinct
        file and camera), False for a ready ``calib.json``.
    camera
        Starting lens profile for a grid calibration (None: the default GoPro profile).
    marker_height
        Height of the LED above the floor (m).
    marker
        A marker file with the run's robot and its lights (absolute path), tracked by
        :func:`vass.track` (pose and heading); None: the single LED at ``marker_height``.
    topic
        Bag topic of the log (None: the bag's only pose topic).
    time_offset
        Fixed clock offset, video time = log time + S (s); None to search it.
    tags
        A tags file naming the run's robot (absolute path), tracked by its tags with
        :func:`vass.tags.track_tags` (pose, heading and identity); None: the LED route.
    labels
        The row's label columns, as written.
    frames
        Frames of the video according to its container (None if it does not say).
    fps
        Its frame rate according to the container (1/s; None if it does not say).
    """

    name: str
    line: int
    video: str
    log: str
    calibration: str
    calibration_is_grid: bool = False
    camera: str | None = None
    marker_height: float = DEFAULT_MARKER_HEIGHT
    marker: str | None = None
    topic: str | None = None
    time_offset: float | None = None
    tags: str | None = None
    labels: dict[str, str] = field(default_factory=dict)
    frames: int | None = None
    fps: float | None = None


@dataclass(frozen=True)
class Campaign:
    """A checked campaign.

    Attributes
    ----------
    path
        The ``CAMPAIGN.csv`` read.
    label_columns
        Its label columns, in file order (every column the contract does not name).
    runs
        Its runs, each checked (:class:`RunSpec`), in file order.
    """

    path: Path
    label_columns: tuple[str, ...]
    runs: tuple[RunSpec, ...]


def read_campaign(path: str | os.PathLike[str], *, probe_videos: bool = True) -> Campaign:
    """Read and check a campaign file.

    Parameters
    ----------
    path
        The ``CAMPAIGN.csv``.
    probe_videos
        Open each video's header: check that it is a video, of its calibration's image size,
        and read its frame count (for the progress bar and to start the longest runs first).

    Raises
    ------
    InputError
        One line naming the file and, for each row at fault, its line and what is wrong.
    """
    path = Path(path)
    header, rows = _read_rows(path)
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise InputError(f"campaign {str(path)!r} lacks the column(s) {', '.join(missing)}; its "
                         f"header must name at least {', '.join(REQUIRED)}")
    if not rows:
        raise InputError(f"campaign {str(path)!r} has no run; add one row per run below the "
                         "header")
    labels = tuple(c for c in header if c not in REQUIRED and c not in OPTIONAL)
    clashing = [c for c in labels if _is_summary_column(c)]
    if clashing:
        raise InputError(f"campaign {str(path)!r}: label column(s) {', '.join(clashing)} have "
                         "the name of a summary column; rename them (e.g. add a prefix)")
    base = path.resolve().parent
    errors: list[str] = []
    runs: list[RunSpec] = []
    seen: dict[str, int] = {}
    files = _FileChecks()
    for line, row in rows:
        problems: list[str] = []
        spec = _row_spec(row, line, base, labels, problems, files)
        if spec is not None:
            if spec.name in seen:
                problems.append(f"name {spec.name!r} is already used on line {seen[spec.name]}")
            else:
                seen[spec.name] = line
            if probe_videos and not problems:
                spec = _probe(spec, problems, files)
        label = f"line {line}" + (f" ({_label_name(row.get('name', ''))})"
                                  if row.get("name", "").strip() else "")
        errors.extend(f"{label}: {p}" for p in problems)
        if spec is not None and not problems:
            runs.append(spec)
    if errors:
        listed = "; ".join(errors[:MAX_LISTED])
        more = f"; and {len(errors) - MAX_LISTED} more" if len(errors) > MAX_LISTED else ""
        raise InputError(f"campaign {str(path)!r}: {listed}{more}; fix these rows and run "
                         "again (nothing was started)")
    return Campaign(path=path, label_columns=labels, runs=tuple(runs))


def _label_name(name: str) -> str:
    """A row's name for its messages: as written, or quoted with control characters escaped
    and shortened when it holds any or is long (one line, whatever the CSV field holds)."""
    from vass_base.paths import shown_name

    name = name.strip()
    return name if name.isprintable() and len(name) <= 40 else shown_name(name)


def _read_rows(path: Path) -> tuple[list[str], list[tuple[int, dict[str, str]]]]:
    """Header and rows (with their line numbers) of a CSV file; blank lines are skipped."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(f"campaign file {str(path)!r} not found; give the CAMPAIGN.csv "
                         "with one row per run") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"campaign file {str(path)!r} cannot be read ({exc}); give a UTF-8 "
                         "CSV file") from None
    # newline="" keeps a quoted field's line break in the field (a name "a\nb" is refused as
    # such, not read as "ab")
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise InputError(f"campaign file {str(path)!r} is empty; give a header row "
                         f"({', '.join(REQUIRED)}, ...) and one row per run") from None
    except csv.Error as exc:
        raise InputError(f"campaign file {str(path)!r} is not a CSV file ({exc})") from None
    duplicated = sorted({h for h in header if header.count(h) > 1})
    if duplicated or "" in header:
        what = f"repeats the column(s) {', '.join(duplicated)}" if duplicated else \
            "has a column without a name"
        raise InputError(f"campaign {str(path)!r} {what}; give each column one name")
    rows = []
    try:
        last = reader.line_num  # the header's last line
        for values in reader:
            number, last = last + 1, reader.line_num  # a record's first line
            if not any(v.strip() for v in values):
                continue
            if len(values) != len(header):
                raise InputError(f"campaign {str(path)!r} line {number} has {len(values)} "
                                 f"fields but the header has {len(header)}; quote fields that "
                                 "hold commas")
            rows.append((number, dict(zip(header, (v.strip() for v in values), strict=True))))
    except csv.Error as exc:
        raise InputError(f"campaign file {str(path)!r} is not a CSV file ({exc})") from None
    return header, rows


def _is_summary_column(column: str) -> bool:
    """True for the names summary.csv gives its own columns."""
    import re

    from vass.campaign.summary import RESERVED_COLUMNS

    return column in RESERVED_COLUMNS or re.fullmatch(r"cycle\d+_.*", column) is not None


class _FileChecks:
    """What the checks learnt of each file, so that a campaign of many rows on the same few
    files reads each once: where a path given leads (and whether it exists), a video's header,
    a calibration's image size, a marker file's robots, a camera profile (each kept as its
    value or its problem)."""

    def __init__(self) -> None:
        self._known: dict[tuple[str, str], tuple[Any, str | None]] = {}
        self._paths: dict[tuple[str, str, bool], tuple[str | None, list[str]]] = {}

    def get(self, kind: str, key: str, compute: Any) -> tuple[Any, str | None]:
        """``(value, None)`` or ``(None, problem)`` of ``compute(key)``, computed once per
        (kind, key); ``compute`` raises InputError for a problem."""
        if (kind, key) not in self._known:
            try:
                self._known[kind, key] = (compute(key), None)
            except InputError as exc:
                self._known[kind, key] = (None, str(exc))
        return self._known[kind, key]

    def existing(self, value: str, base: Path, what: str, problems: list[str], *,
                 folder_ok: bool) -> str | None:
        """:func:`_existing`, looked up once per value."""
        key = (value, what, folder_ok)
        if key not in self._paths:
            found: list[str] = []
            self._paths[key] = (_existing(value, base, what, found, folder_ok=folder_ok),
                                found)
        path, found = self._paths[key]
        problems.extend(found)
        return path


def _row_spec(row: dict[str, str], line: int, base: Path, labels: tuple[str, ...],
              problems: list[str], files: _FileChecks | None = None) -> RunSpec | None:
    """The row as a :class:`RunSpec`, appending what is wrong with it to ``problems``."""
    files = files or _FileChecks()
    name = row["name"]
    _check_name(name, problems)
    video = files.existing(row["video"], base, "video", problems, folder_ok=False)
    log = files.existing(row["log"], base, "log", problems, folder_ok=True)
    calibration = files.existing(row["calibration"], base, "calibration", problems,
                                 folder_ok=False)
    is_grid = calibration is not None and Path(calibration).suffix.lower() not in CALIBRATION_JSON
    camera = row.get("camera") or None
    if camera is not None:
        if not is_grid:
            problems.append(f"camera {camera!r} is for calibrating a grid image or video, but "
                            "the calibration is a calib.json; leave camera empty")
        else:
            camera = _camera(camera, base, problems, files)
    marker = None
    if row.get("marker"):
        marker = files.existing(row["marker"], base, "marker", problems, folder_ok=False)
        if marker is not None:
            _check_one_robot("marker", marker, problems, files)
        if row.get("marker_height"):
            problems.append("marker_height does not apply with a marker file (each light's "
                            "height is its z there); leave one of them empty")
    tags = None
    if row.get("tags"):
        tags = files.existing(row["tags"], base, "tags", problems, folder_ok=False)
        if tags is not None:
            _check_one_robot("tags", tags, problems, files)
        for other in ("marker", "marker_height"):
            if row.get(other):
                problems.append(f"{other} does not apply with a tags file (each tag's place "
                                "and height are in it); leave one of them empty")
    height = _number(row.get("marker_height", ""), "marker_height", problems,
                     DEFAULT_MARKER_HEIGHT)
    if height is not None and not 0.0 <= height < 100.0:
        problems.append(f"marker_height {height} must be >= 0 m (the LED's height above the "
                        "floor)")
    offset = _number(row.get("time_offset", ""), "time_offset", problems, None)
    if problems:
        return None
    return RunSpec(name=name, line=line, video=video, log=log, calibration=calibration,
                   calibration_is_grid=is_grid, camera=camera,
                   marker_height=float(height), marker=marker,
                   topic=row.get("topic") or None,
                   time_offset=offset, tags=tags, labels={c: row[c] for c in labels})


def _marker_robots(path: str) -> list[str]:
    """The robots a marker file names (InputError if it is not one)."""
    from vass.markers import read_marker_file

    return [robot.name for robot in read_marker_file(path).robots]


def _tag_robots(path: str) -> list[str]:
    """The robots a tags file names (InputError if it is not one)."""
    from vass.tags.tag_file import read_tag_file

    return list(read_tag_file(path).robots)


#: Per file kind of a row: what reads its robots' names, what the message calls the file, and
#: how to give each row one robot.
_ONE_ROBOT = {
    "marker": (_marker_robots, "marker file",
               "give each robot its own row with a marker file of that robot only (or align "
               "them together with vass align TRACK NAME=LOG ...)"),
    "tags": (_tag_robots, "tags file",
             "give each robot's row a tags file of that robot's tags (floor tags may stay)"),
}


def _check_one_robot(kind: str, path: str, problems: list[str], files: _FileChecks) -> None:
    """A campaign row aligns one log: its marker or tags file (``kind``) must name one robot."""
    read, called, remedy = _ONE_ROBOT[kind]
    names, problem = files.get(kind, path, read)
    if problem is not None:
        problems.append(f"{kind}: {problem}")
        return
    if len(names) != 1:
        problems.append(f"{called} {Path(path).name!r} names {len(names)} robots "
                        f"({', '.join(names) or 'none'}) but a row aligns one log: {remedy}")


def _check_name(name: str, problems: list[str]) -> None:
    """The run's name keeps the one rule of names that become paths
    (:func:`vass_base.paths.check_name`): it becomes the folder ``OUT/runs/NAME/``."""
    from vass_base.paths import NAME_RULE, name_problem, shown_name

    if not name:
        problems.append("the name is empty; give every run a name (it becomes its folder)")
        return
    problem = name_problem(name)
    if problem is not None:
        problems.append(f"name {shown_name(name)} cannot be a folder name: it {problem}; a "
                        f"run's name must be {NAME_RULE}")


def _existing(value: str, base: Path, what: str, problems: list[str], *,
              folder_ok: bool) -> str | None:
    """The absolute path of an existing input, or None after noting the problem."""
    if not value:
        problems.append(f"no {what} given")
        return None
    path = Path(os.path.expanduser(value))
    if not path.is_absolute():
        path = base / path
    if not path.exists():
        problems.append(f"{what} {value!r} not found (relative paths are from the campaign "
                        "file's folder)")
        return None
    if path.is_dir() and not folder_ok:
        problems.append(f"{what} {value!r} is a folder; give a file")
        return None
    if not os.access(path, os.R_OK):
        problems.append(f"{what} {value!r} is not readable")
        return None
    return str(path.resolve())


def _camera(value: str, base: Path, problems: list[str], files: _FileChecks) -> str | None:
    from calib.profiles import load_intrinsics

    candidate = Path(value) if Path(value).is_absolute() else base / value
    spec = str(candidate.resolve()) if candidate.exists() else value
    _, problem = files.get("camera", spec, load_intrinsics)
    if problem is not None:
        problems.append(f"camera: {problem}")
        return None
    return spec


def _number(value: str, what: str, problems: list[str], default: float | None) -> float | None:
    if value == "":
        return default
    try:
        number = float(value)
    except ValueError:
        problems.append(f"{what} {value!r} is not a number")
        return None
    if not math.isfinite(number):
        problems.append(f"{what} {value!r} must be finite")
        return None
    return number


def _probe(spec: RunSpec, problems: list[str], files: _FileChecks) -> RunSpec:
    """Open the video's header: a video stream, its size against the calibration, frames."""
    import dataclasses

    info, problem = files.get("video", spec.video, _video_info)
    if problem is not None:
        problems.append(f"video: {problem}")
        return spec
    if not spec.calibration_is_grid:
        size, problem = files.get("calibration", spec.calibration, _calibration_size)
        if problem is not None:
            problems.append(f"calibration: {problem}")
        elif size != (info.width, info.height):
            problems.append(f"calibration {Path(spec.calibration).name!r} is for "
                            f"{size[0]}x{size[1]} images but the video is "
                            f"{info.width}x{info.height}; give the calibration of this camera "
                            "mode")
    return dataclasses.replace(spec, frames=info.frame_count, fps=info.fps or None)


def _video_info(path: str) -> Any:
    from vass.video import VideoSource

    with VideoSource(path, threads=False) as source:
        return source.info


def _calibration_size(path: str) -> tuple[int, int]:
    from calib.calibration import Calibration

    return Calibration.load(path).image_size


def describe(spec: RunSpec) -> dict[str, Any]:
    """The row's options as plain values (for hashing and the run's record)."""
    return {"camera": spec.camera, "marker_height": spec.marker_height, "topic": spec.topic,
            "time_offset": spec.time_offset, "calibration_is_grid": spec.calibration_is_grid,
            "marker": spec.marker is not None}
