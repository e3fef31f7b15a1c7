"""Reading a robot log of any kind into a validated :class:`~vass.logs.model.RobotLog`: the
contract's ``log.csv`` (``--columns`` maps other names), MATLAB ``.mat``, ROS bags; its units
(lengths, heading in radians or degrees) and the run's ``meta.json``."""

from __future__ import annotations

import json
import os
import warnings as warnings_
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd

from vass.formats.rosbag import is_bag, read_bag_table
from vass.logs.model import Phase, RobotLog
from vass.logs.tables import parse_column_map, read_csv_table, read_mat_table
from vass.logs.validate import validate_log_table
from vass_base.errors import InputError, SidecarFileWarning

#: A run's metadata: a meta.json path, its dict, None (the one beside the log, if any) or False.
MetaSource = str | os.PathLike[str] | dict[str, Any] | Literal[False] | None
#: Length units a log's positions may be given in, as metres per unit.
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
_LENGTH_COLUMNS = ("x", "y", "x_r", "y_r", "v", "v_r")


def read_log(path: str | os.PathLike[str], *, topic: str | None = None,
             columns: dict[str, str] | str | None = None, units: str = "m",
             meta: MetaSource = None, angle_units: str = "auto") -> RobotLog:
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
        :class:`~vass_base.errors.SidecarFileWarning` (one that is not a run's is ignored, with
        a warning saying why); ``False`` reads none.
    angle_units
        Unit of the log's heading ``theta``: ``rad`` (the contract), ``deg``, or ``auto``
        (default): radians, unless the heading agrees with the direction of motion only when
        read as degrees (then converted, with a warning).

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
    table = _heading_in_radians(table, angle_units, source, warnings)
    beside = path.parent / "meta.json"
    if meta is None and not path.is_dir() and beside.is_file():
        meta_dict, phases, note = _meta_beside(beside)
        if note:
            warnings.append(note)
        else:
            warnings_.warn(f"{str(beside)!r} beside the log is read for the run's phases and "
                           "model", SidecarFileWarning, stacklevel=2)
    else:
        meta_dict = _load_meta(meta or None)
        phases = phases_from_meta(meta_dict)
    return RobotLog(table=table, source=source, phases=phases, meta=meta_dict,
                    warnings=tuple(warnings))


def as_robot_log(log: Any, *, topic: str | None = None,
                 columns: dict[str, str] | str | None = None, units: str = "m",
                 meta: MetaSource = None, angle_units: str = "auto") -> RobotLog:
    """A :class:`RobotLog` from a path, a DataFrame, a simulator result (``.log``, ``.meta``)
    or a RobotLog (returned as is).

    Parameters
    ----------
    log
        The log, in any of those forms.
    topic, columns, units, meta, angle_units
        As for :func:`read_log` (a simulator result brings its own ``meta``).
    """
    if isinstance(log, RobotLog):
        return log
    if isinstance(log, (str, os.PathLike)):
        return read_log(log, topic=topic, columns=columns, units=units, meta=meta,
                        angle_units=angle_units)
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
    table = _heading_in_radians(table, angle_units, "DataFrame", warnings)
    meta_dict = _load_meta(meta or None)
    return RobotLog(table=table, source="DataFrame", phases=phases_from_meta(meta_dict),
                    meta=meta_dict, warnings=tuple(warnings))


#: Units the heading may be given in.
ANGLE_UNITS = ("auto", "rad", "deg")


def _heading_in_radians(table: pd.DataFrame, angle_units: str, source: str,
                        warnings: list[str]) -> pd.DataFrame:
    """``theta`` in radians: converted when given (or found) in degrees."""
    from vass.logs.heading_units import detect_angle_unit, rate_in_degrees

    if angle_units not in ANGLE_UNITS:
        raise InputError(f"unknown angle unit {angle_units!r}; use one of "
                         f"{', '.join(ANGLE_UNITS)}")
    if "theta" not in table.columns or angle_units == "rad":
        return table
    if angle_units == "auto":
        found = detect_angle_unit(table["t"].to_numpy(float), table[["x", "y"]].to_numpy(float),
                                  table["theta"].to_numpy(float))
        if found != "deg":
            return table
        warnings.append(f"log {source}: the heading theta is in degrees (it follows the "
                        "direction of motion only when read so); converted to radians "
                        "(angle units 'rad' keep it as it is)")
    table = table.copy()
    table["theta"] = np.radians(table["theta"].to_numpy(float))
    for rate in ("omega", "omega_r"):  # converted only where they too are in degrees
        if rate in table.columns and rate_in_degrees(table["t"].to_numpy(float),
                                                     table["theta"].to_numpy(float),
                                                     table[rate].to_numpy(float)):
            table[rate] = np.radians(table[rate].to_numpy(float))
            warnings.append(f"log {source}: {rate} is in deg/s as well; converted to rad/s")
    return table


def _meta_beside(path: Path) -> tuple[dict[str, Any], tuple[Phase, ...], str | None]:
    """The run's meta.json found beside the log (the user did not name it): used when it is
    one of ours, else ignored with a note saying why."""
    try:
        meta = _load_meta(path)
        phases = phases_from_meta(meta)
    except InputError as exc:
        return {}, (), (f"ignored {str(path)!r} beside the log ({exc}); name a run's "
                        "meta.json explicitly to use its phases")
    return meta, phases, None


def phases_from_meta(meta: dict[str, Any]) -> tuple[Phase, ...]:
    """The run's phases from a meta.json dict (``"phases": [{"name", "start_s", "end_s"}]``).

    Parameters
    ----------
    meta
        The run's meta.json, as a dict.
    """
    phases = []
    items = meta.get("phases") or []
    if not isinstance(items, list):
        raise InputError("meta.json: 'phases' is not a list of {name, start_s, end_s}; fix or "
                         "remove it")
    for i, item in enumerate(items):
        try:
            phase = Phase(str(item.get("name", f"phase {i + 1}")), float(item["start_s"]),
                          float(item["end_s"]))
        except (KeyError, TypeError, ValueError, AttributeError):
            raise InputError(f"meta.json: phase {i + 1} lacks start_s or end_s; fix or remove "
                             "the phases list") from None
        if not (np.isfinite(phase.start_s) and np.isfinite(phase.end_s)
                and phase.end_s > phase.start_s):
            raise InputError(f"meta.json: phase {i + 1} ({phase.name}) does not end after it "
                             "starts; fix or remove the phases list")
        phases.append(phase)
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
    except IsADirectoryError:
        raise InputError(f"meta file {str(path)!r} is a folder; give the meta.json") from None
    except PermissionError:
        raise InputError(f"meta file {str(path)!r} cannot be read (permission denied)") from None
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
