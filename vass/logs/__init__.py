"""Robot log readers: the contract's ``log.csv`` (``--columns`` maps other names), MATLAB
``.mat``, ROS 1 ``.bag`` and ROS 2 bags (``nav_msgs/Odometry``, ``geometry_msgs/PoseStamped``),
all returning a validated :class:`RobotLog`; and the camera track reader.

Log times may be on any clock (epoch seconds from a bag, zero at power-on from a CSV); the
alignment finds the offset to the video's clock.
"""

from __future__ import annotations

import json
import os
import warnings as warnings_
from pathlib import Path
from typing import Any, Literal

import pandas as pd

from vass.logs.model import KNOWN_COLUMNS, REQUIRED_COLUMNS, Phase, RobotLog
from vass.logs.rosbag import is_bag, read_bag_table, yaw_from_quaternion
from vass.logs.tables import parse_column_map, read_csv_table, read_mat_table
from vass.logs.track import read_track
from vass.logs.validate import validate_log_table
from vass_base.errors import InputError, SidecarFileWarning

__all__ = ["KNOWN_COLUMNS", "REQUIRED_COLUMNS", "Phase", "RobotLog", "UNITS", "as_robot_log",
           "is_bag", "parse_column_map", "phases_from_meta", "read_log", "read_track",
           "validate_log_table", "yaw_from_quaternion"]

#: A run's metadata: a meta.json path, its dict, None (the one beside the log, if any) or False.
MetaSource = str | os.PathLike[str] | dict[str, Any] | Literal[False] | None
#: Length units a log's positions may be given in, as metres per unit.
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
_LENGTH_COLUMNS = ("x", "y", "x_r", "y_r", "v", "v_r")


def read_log(path: str | os.PathLike[str], *, topic: str | None = None,
             columns: dict[str, str] | str | None = None, units: str = "m",
             meta: MetaSource = None) -> RobotLog:
    """Read a robot log of any supported kind.

    Parameters
    ----------
    path
        ``.csv`` (or any other text table), ``.mat``, ``.bag``, ``.db3``, ``.mcap`` or a ROS 2
        bag folder.
    topic
        Bag topic to read (default: the bag's only pose topic).
    columns
        For tables: contract name -> file column, as a dict or ``--columns`` text.
    units
        Length unit of the log's positions and speeds: ``m`` (default), ``cm`` or ``mm``.
    meta
        The simulator's meta.json (path or dict) for the run's phases; ``None`` (default) reads
        the ``meta.json`` beside the log when there is one, and says so with a
        :class:`~vass_base.errors.SidecarFileWarning`; ``False`` reads none.

    Raises
    ------
    InputError
        If the log cannot be read or fails the checks of :func:`validate_log_table`.
    """
    path = Path(path)
    if units not in UNITS:
        raise InputError(f"unknown length unit {units!r}; use one of {', '.join(UNITS)}")
    if isinstance(columns, str):
        columns = parse_column_map(columns)
    warnings: list[str] = []
    if is_bag(path):
        if columns:
            raise InputError("a column map applies to CSV and MAT logs; for a bag choose the topic")
        table, topic, warnings = read_bag_table(path, topic)
        source = f"{str(path)!r} topic {topic}"
        sort = True
    else:
        if topic:
            raise InputError(f"a topic applies to ROS bags, and {str(path)!r} is not one "
                             f"(bags end in {', '.join(('.bag', '.db3', '.mcap'))})")
        if path.is_dir():
            raise InputError(f"{str(path)!r} is a folder without metadata.yaml, not a ROS 2 bag; "
                             "give the log file itself")
        reader = read_mat_table if path.suffix.lower() == ".mat" else read_csv_table
        table = reader(path, columns)
        source = repr(str(path))
        sort = False
    table, more = validate_log_table(table, source, sort=sort)
    warnings += more
    table = _scale_lengths(table, UNITS[units])
    if meta is None and (path.parent / "meta.json").is_file() and not path.is_dir():
        meta = path.parent / "meta.json"
        warnings_.warn(f"{str(meta)!r} beside the log is read for the run's phases and model",
                       SidecarFileWarning, stacklevel=2)
    meta_dict = _load_meta(meta)
    return RobotLog(table=table, source=source, phases=phases_from_meta(meta_dict),
                    meta=meta_dict, warnings=tuple(warnings))


def as_robot_log(log: Any, *, topic: str | None = None,
                 columns: dict[str, str] | str | None = None, units: str = "m",
                 meta: MetaSource = None) -> RobotLog:
    """A :class:`RobotLog` from a path, a DataFrame, a simulator result (``.log``, ``.meta``)
    or a RobotLog (returned as is).

    Parameters
    ----------
    log
        The log, in any of those forms.
    topic, columns, units, meta
        As for :func:`read_log` (a simulator result brings its own ``meta``).
    """
    if isinstance(log, RobotLog):
        return log
    if isinstance(log, (str, os.PathLike)):
        return read_log(log, topic=topic, columns=columns, units=units, meta=meta)
    if hasattr(log, "log") and isinstance(log.log, pd.DataFrame):  # sim.simulate's result
        if meta is None:
            meta = getattr(log, "meta", None)
        log = log.log
    if not isinstance(log, pd.DataFrame):
        raise InputError(f"cannot use a {type(log).__name__} as a robot log; give a path, a "
                         "DataFrame with columns t, x, y, theta, or a simulator result")
    if isinstance(columns, str):
        columns = parse_column_map(columns)
    from vass.logs.tables import rename_columns

    table = rename_columns(log, columns or {}, "DataFrame")
    table, warnings = validate_log_table(table, "DataFrame")
    if units not in UNITS:
        raise InputError(f"unknown length unit {units!r}; use one of {', '.join(UNITS)}")
    table = _scale_lengths(table, UNITS[units])
    meta_dict = _load_meta(meta)
    return RobotLog(table=table, source="DataFrame", phases=phases_from_meta(meta_dict),
                    meta=meta_dict, warnings=tuple(warnings))


def phases_from_meta(meta: dict[str, Any]) -> tuple[Phase, ...]:
    """The run's phases from a meta.json dict (``"phases": [{"name", "start_s", "end_s"}]``).

    Parameters
    ----------
    meta
        The run's meta.json, as a dict.
    """
    phases = []
    for i, item in enumerate(meta.get("phases") or []):
        try:
            phases.append(Phase(str(item.get("name", f"phase {i + 1}")), float(item["start_s"]),
                                float(item["end_s"])))
        except (KeyError, TypeError, ValueError):
            raise InputError(f"meta.json: phase {i + 1} lacks start_s or end_s; fix or remove "
                             "the phases list") from None
    return tuple(phases)


def _load_meta(meta: MetaSource) -> dict[str, Any]:
    if meta is None or meta is False:
        return {}
    if isinstance(meta, dict):
        return meta
    path = Path(meta)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"meta file {str(path)!r} does not exist") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"meta file {str(path)!r} is not valid JSON ({exc}); fix or remove "
                         "it") from None
    if not isinstance(data, dict):
        raise InputError(f"meta file {str(path)!r} is not a JSON object")
    return data


def _scale_lengths(table: pd.DataFrame, factor: float) -> pd.DataFrame:
    if factor == 1.0:
        return table
    table = table.copy()
    for name in _LENGTH_COLUMNS:
        if name in table.columns:
            table[name] = table[name] * factor
    return table
