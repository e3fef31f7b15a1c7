"""``track.csv`` (docs/design.md, "Files"), both ways: :func:`write_track_csv` and its description
``track.json`` (:func:`write_track_sidecar`) as ``vass track`` writes them, and
:func:`read_track` as ``vass align`` reads them (checked: columns, times, partial results,
a robot log given in its place)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from vass_base.atomic import atomic_path
from vass_base.errors import InputError

#: The contract's columns of every track, in order.
TRACK_COLUMNS = ("frame", "t", "u", "v", "x", "y", "flag", "sigma_x", "sigma_y")
#: What a single-LED track adds after them: the frame's own time and exposure, the centre's
#: pixel sigmas and the spot's photometry (see docs/tracking.md).
EXTRA_COLUMNS = ("frame_time", "exposure", "sigma_u", "sigma_v", "flux", "peak", "area",
                 "saturated", "radius", "background", "threshold")
#: A marker track's columns (one row per frame per robot).
MARKER_TRACK_COLUMNS = (*TRACK_COLUMNS, "robot", "theta", "sigma_theta", "heading_flag")
#: ``lights.csv``: one row per frame per light of a marker track.
LIGHT_COLUMNS = ("frame", "t", "robot", "light", "u", "v", "x", "y", "flag", "sigma_x",
                 "sigma_y", "colour", "cb", "cr", "flux")
#: Rows with these flags are measurements; ``interpolated`` rows are not, and are not used.
MEASURED_FLAGS = ("ok",)
#: Heading flags (marker tracks) of a measured heading; ``predicted`` (one light hidden: the
#: heading carried over from earlier frames) and ``missing`` are not measurements.
MEASURED_HEADING_FLAGS = ("ok", "swap_repaired")
MIN_TRACK_ROWS = 10


def read_track(track: str | os.PathLike[str] | pd.DataFrame,
               robot: str | None = None) -> pd.DataFrame:
    """Read and check a camera track.

    Parameters
    ----------
    track
        Path of a ``track.csv`` or a DataFrame with its columns (at least ``t, x, y``; ``flag``
        defaults to ``ok``, ``sigma_x, sigma_y`` to NaN, ``frame`` to the row number).
    robot
        For a track of several robots (a ``robot`` column, from a marker file): the robot whose
        rows to take; None when the track holds one robot.

    Returns
    -------
    DataFrame
        All rows, sorted as given, with a boolean column ``usable`` (flag ``ok`` and finite x, y).

    Raises
    ------
    InputError
        Missing file or columns, unsorted or repeated times, too few usable rows.
    """
    source = "the camera track"
    if not isinstance(track, pd.DataFrame):
        path = Path(track)
        source = f"track {str(path)!r}"
        _check_not_partial(path, source)
        track = _read_csv(path, source)
    table = track.copy()
    table.columns = [str(c).strip() for c in table.columns]
    _check_not_a_log(table, source)
    table = _one_robot(table, robot, source)
    missing = [c for c in ("t", "x", "y") if c not in table.columns]
    if missing:
        raise InputError(f"{source} has no column {', '.join(missing)}; expected the columns "
                         f"of track.csv ({', '.join(TRACK_COLUMNS)})")
    if "flag" not in table.columns:
        table["flag"] = "ok"
    if "frame" not in table.columns:
        table["frame"] = np.arange(len(table))
    for name in ("sigma_x", "sigma_y"):
        if name not in table.columns:
            table[name] = np.nan
    for name in ("t", "x", "y", "sigma_x", "sigma_y"):
        table[name] = _numeric(table[name], name, source)
    for name in ("theta", "sigma_theta"):
        if name in table.columns:
            table[name] = _numeric(table[name], name, source)
    table["flag"] = table["flag"].astype(str).str.strip()
    t = table["t"].to_numpy(dtype=float)
    if len(t) == 0:
        raise InputError(f"{source} has no rows; make it with 'vass track'")
    if not np.isfinite(t).all():
        raise InputError(f"{source} has rows without a time t; make it with 'vass track'")
    step = np.diff(t)
    if (step == 0).any():
        i = int(np.flatnonzero(step == 0)[0])
        raise InputError(f"{source}: rows {i + 2} and {i + 3} have the same time t = "
                         f"{t[i]:.6f} s; each row is one frame at its own time (remove the "
                         "repeated rows)")
    if (step < 0).any():
        i = int(np.flatnonzero(step < 0)[0])
        raise InputError(f"{source}: times are not increasing (row {i + 3}: t = "
                         f"{t[i + 1]:.6f} s after {t[i]:.6f} s); sort it by time")
    xy = table[["x", "y"]].to_numpy(dtype=float)
    table["usable"] = table["flag"].isin(MEASURED_FLAGS).to_numpy() & np.isfinite(xy).all(axis=1)
    n_usable = int(table["usable"].sum())
    if n_usable < MIN_TRACK_ROWS:
        raise InputError(f"{source} has only {n_usable} rows with flag ok and a position; at "
                         f"least {MIN_TRACK_ROWS} are needed (is the LED visible in the video?)")
    return table


def has_heading(table: pd.DataFrame) -> bool:
    """Whether a track measures the robot's heading (a marker track: ``theta`` with at least one
    finite value).

    Parameters
    ----------
    table
        A track table (as :func:`read_track` returns it).
    """
    return "theta" in table.columns and bool(np.isfinite(
        pd.to_numeric(table["theta"], errors="coerce").to_numpy(dtype=float)).any())


def measured_heading_rows(table: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """The heading a marker track measured in each row and its sigma (rad, floor frame), NaN
    where it measured none: rows that are not usable, and rows whose ``heading_flag`` is not one
    of :data:`MEASURED_HEADING_FLAGS` (a heading ``predicted`` from earlier frames is not a
    measurement).  A track without ``heading_flag`` counts every finite ``theta``; without
    ``sigma_theta`` the sigma is NaN.

    Parameters
    ----------
    table
        A track table (as :func:`read_track` returns it, with ``usable``).

    Returns
    -------
    theta, sigma
        (N,) arrays (rad).
    """
    n = len(table)
    if "theta" not in table.columns:
        return np.full(n, np.nan), np.full(n, np.nan)
    theta = table["theta"].to_numpy(dtype=float).copy()
    sigma = table["sigma_theta"].to_numpy(dtype=float).copy() if "sigma_theta" in table.columns \
        else np.full(n, np.nan)
    measured = table["usable"].to_numpy(dtype=bool).copy() if "usable" in table.columns \
        else np.ones(n, dtype=bool)
    if "heading_flag" in table.columns:
        flags = table["heading_flag"].astype(str).str.strip()
        measured &= flags.isin(MEASURED_HEADING_FLAGS).to_numpy()
    theta[~measured] = np.nan
    sigma[~measured] = np.nan
    return theta, sigma


#: Columns of a robot log that a track never has: a file holding them was given as the track.
_LOG_ONLY_COLUMNS = ("theta", "v_r", "omega_r", "x_r", "y_r", "omega")


def robots_in_track(track: pd.DataFrame) -> list[str]:
    """The robots a track holds, in order of first appearance (empty: a single-LED track).

    Parameters
    ----------
    track
        A track table.
    """
    if "robot" not in track.columns:
        return []
    return [str(name) for name in pd.unique(track["robot"].astype(str))]


def _one_robot(table: pd.DataFrame, robot: str | None, source: str) -> pd.DataFrame:
    names = robots_in_track(table)
    if robot is None:
        if len(names) > 1:
            raise InputError(f"{source} holds several robots ({', '.join(names)}); choose one "
                             "(robot=NAME), or match each to its log (vass.alignment.identity."
                             "assign_logs)")
        return table
    if robot not in names:
        raise InputError(f"{source} has no robot {robot!r} (it has: "
                         f"{', '.join(names) or 'one unnamed LED'})")
    return table[table["robot"].astype(str) == robot].reset_index(drop=True)


def _read_csv(path: Path, source: str) -> pd.DataFrame:
    if path.is_dir():
        raise InputError(f"{source} is a folder; give the track.csv that 'vass track' wrote")
    try:
        return pd.read_csv(path, skipinitialspace=True)
    except FileNotFoundError:
        raise InputError(f"{source} does not exist; make it with 'vass track'") from None
    except PermissionError:
        raise InputError(f"{source} cannot be read (permission denied); check its "
                         "permissions") from None
    except pd.errors.EmptyDataError:
        raise InputError(f"{source} is empty; make it with 'vass track'") from None
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise InputError(f"{source} is not a readable CSV ({exc.__class__.__name__}); make "
                         "it with 'vass track'") from None


def _check_not_partial(path: Path, source: str) -> None:
    """Refuse the rows of an interrupted run: by name (``track.partial.csv``) or by the
    description beside the file."""
    import json

    from vass_base.atomic import is_partial_path

    status = None
    sidecar = path.with_suffix(".json")
    if sidecar.is_file():
        try:
            status = json.loads(sidecar.read_text(encoding="utf-8")).get("status")
        except (OSError, ValueError, AttributeError):
            status = None
    if is_partial_path(path) or status == "partial":
        raise InputError(f"{source} is the partial result of an interrupted 'vass track'; "
                         "track the whole video again")


def _check_not_a_log(table: pd.DataFrame, source: str) -> None:
    own = [c for c in _LOG_ONLY_COLUMNS if c in table.columns]
    if own and "flag" not in table.columns:
        raise InputError(f"{source} looks like a robot log (it has {', '.join(own)}), not a "
                         "track.csv of 'vass track'; the order is 'vass align TRACK LOG'")


def _numeric(column: pd.Series, name: str, source: str) -> pd.Series:
    """The column as numbers; a text value (not an empty field) is an error naming it."""
    values = pd.to_numeric(column, errors="coerce")
    bad = values.isna() & column.notna() & (column.astype(str).str.strip() != "")
    if bad.any():
        i = int(np.flatnonzero(bad.to_numpy())[0])
        raise InputError(f"{source}: column {name} holds text ({str(column.iloc[i])!r} in row "
                         f"{i + 2}), not numbers; give the track.csv that 'vass track' wrote")
    return values


#: Decimals kept per column: 0.1 us for times, 0.1 um for positions, 1e-4 px for centres.
DECIMALS = {"t": 7, "frame_time": 7, "exposure": 8, "u": 4, "v": 4, "x": 7, "y": 7, "sigma_x": 8,
            "sigma_y": 8, "sigma_u": 5, "sigma_v": 5, "flux": 1, "peak": 1, "radius": 3,
            "background": 2, "threshold": 2, "theta": 8, "sigma_theta": 9, "cb": 3, "cr": 3}


def write_track_csv(table: pd.DataFrame, path: str | os.PathLike[str]) -> Path:
    """Write a :func:`vass.tracking.track_video.track` table as ``track.csv`` (atomically).

    Missing values (frames without the LED) are written as empty fields.

    Parameters
    ----------
    table
        The track (the contract's columns first, then the extra ones it has).
    path
        The CSV to write.
    """
    if "robot" in table.columns:  # a marker file's track: one row per frame per robot
        columns = [*MARKER_TRACK_COLUMNS, "lights_seen"]
    else:
        columns = [*TRACK_COLUMNS, *EXTRA_COLUMNS]
    columns = [c for c in columns if c in table.columns]
    out = table[columns].round({k: v for k, v in DECIMALS.items() if k in columns})
    for name in ("area", "saturated"):
        if name in out.columns:
            out[name] = out[name].astype("Int64")
    with atomic_path(path) as tmp:
        out.to_csv(tmp, index=False, na_rep="")
    return Path(path)


def lights_path(track_path: str | os.PathLike[str]) -> Path:
    """Where a marker track's per-light detections go: ``track.csv`` -> ``lights.csv`` beside
    it (docs/design.md, "Files"), any other ``NAME.csv`` -> ``NAME.lights.csv`` (two tracks in one
    folder keep their own).

    Parameters
    ----------
    track_path
        The track's CSV.
    """
    path = Path(track_path)
    if path.name == "track.csv":
        return path.with_name("lights.csv")
    return path.with_name(f"{path.stem}.lights.csv")


def write_lights_csv(lights: pd.DataFrame, path: str | os.PathLike[str]) -> Path:
    """Write a marker track's per-light detections (``TrackResult.lights``) as CSV,
    atomically: ``frame, t, robot, light, u, v, x, y, flag`` and ``sigma_x, sigma_y, colour,
    cb, cr, flux, height``.

    Parameters
    ----------
    lights
        The detections.
    path
        The CSV to write.
    """
    columns = [c for c in (*LIGHT_COLUMNS, "height") if c in lights.columns]
    out = lights[columns].round({k: v for k, v in DECIMALS.items() if k in columns})
    with atomic_path(path) as tmp:
        out.to_csv(tmp, index=False, na_rep="")
    return Path(path)


def sidecar_path(track_path: str | os.PathLike[str]) -> Path:
    """Where a track's description goes: ``track.csv`` -> ``track.json``.

    Parameters
    ----------
    track_path
        The track's CSV.
    """
    return Path(track_path).with_suffix(".json")


def write_track_sidecar(summary: dict, track_path: str | os.PathLike[str], *,
                        partial: bool = False) -> Path:
    """Write ``track.json`` beside ``track.csv``: what was tracked and how, and whether the
    track is whole (``"complete"``), was interrupted (``"partial"``) or lost frames of a damaged
    video (``"frames_lost"``, also counted).  Written atomically, after the CSV.

    Parameters
    ----------
    summary
        The track's ``attrs["summary"]`` (video, counts, settings, ``frames_lost``).
    track_path
        The track's CSV; the description goes beside it (:func:`sidecar_path`).
    partial
        The track is the partial result of an interrupted run.
    """
    from vass_base.atomic import write_json_atomic

    lost = summary.get("frames_lost") or 0
    status = "partial" if partial else ("frames_lost" if lost else "complete")
    data = {"schema": "vass-track", "schema_version": 1, "status": status,
            "track": Path(track_path).name, **summary}
    return write_json_atomic(data, sidecar_path(track_path))
