"""Checks that turn a raw table into a log the alignment can trust, or say what is wrong.

Each check raises :class:`vass_base.errors.InputError` with one line naming the cause and the fix,
or, for what can be repaired without guessing (a few NaN rows), returns a warning.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from vass.logs.model import REQUIRED_COLUMNS
from vass_base.errors import InputError

#: Fewer rows than this cannot support a time search and a rigid fit.
MIN_ROWS = 10
#: Share of NaN rows above which a log is refused rather than repaired.
MAX_NAN_SHARE = 0.5
#: A median time step above this (s) means the times are not in seconds.
MAX_MEDIAN_STEP_S = 1.0
#: A median time step below this (s), a pose logged at more than 10 kHz, means the same: robot
#: controllers and odometry run at 10 Hz to 1 kHz.
MIN_MEDIAN_STEP_S = 1e-4
#: Columns only a camera track has: a "log" holding them is a track.csv given as the log.
_TRACK_ONLY_COLUMNS = ("flag", "sigma_x", "sigma_y", "u", "v")


def validate_log_table(table: pd.DataFrame, source: str, *, sort: bool = False
                       ) -> tuple[pd.DataFrame, list[str]]:
    """Validate a log table; return the cleaned table and the warnings.

    Parameters
    ----------
    table
        Raw table with at least the columns ``t, x, y`` (contract names).
    source
        Name of the log for messages.
    sort
        Sort by time and drop exact duplicate stamps (with a warning) instead of refusing them.
        Bags are recorded in arrival order, so their header stamps may be slightly out of
        order; a CSV or MAT file that is out of order is more likely corrupted or concatenated.

    Raises
    ------
    InputError
        Empty, header only, missing columns, non-numeric values, mostly NaN, unsorted or
        duplicate times (when ``sort`` is false), or times that are not in seconds.
    """
    warnings: list[str] = []
    track_like = [c for c in _TRACK_ONLY_COLUMNS if c in table.columns]
    if len(track_like) >= 2 and "theta" not in table.columns:
        raise InputError(f"log {source} looks like a camera track (it has "
                         f"{', '.join(track_like)}), not a robot log; the order is "
                         "'vass align TRACK LOG'")
    if len(table.columns) == 0 or len(table) == 0:
        what = "has a header but no rows" if len(table.columns) else "is empty"
        raise InputError(f"log {source} {what}; give a log with at least {MIN_ROWS} rows")
    missing = [c for c in REQUIRED_COLUMNS if c not in table.columns]
    if missing:
        have = ", ".join(map(str, table.columns[:12]))
        raise InputError(f"log {source} has no column {', '.join(missing)} (it has: {have}); "
                         "map your names with a column map, t=NAME,x=NAME,y=NAME,theta=NAME")
    table = table.copy()
    for name in table.columns:
        if table[name].dtype.kind in "biuf":
            continue
        converted = pd.to_numeric(table[name], errors="coerce")
        bad = converted.isna() & table[name].notna()
        if name in REQUIRED_COLUMNS or name == "theta":
            if bad.any():
                row = int(np.flatnonzero(bad.to_numpy())[0])
                raise InputError(f"log {source}: column {name!r} is not numeric (row {row + 1}: "
                                 f"{table[name].iloc[row]!r}); give numbers in s, m and rad")
            table[name] = converted
        elif bad.all():
            table = table.drop(columns=name)  # a text column we do not use
        else:
            table[name] = converted

    pose_cols = [c for c in ("t", "x", "y", "theta") if c in table.columns]
    finite = np.isfinite(table[pose_cols].to_numpy(dtype=float)).all(axis=1)
    n_bad = int((~finite).sum())
    if n_bad:
        if n_bad > MAX_NAN_SHARE * len(table) or finite.sum() < MIN_ROWS:
            raise InputError(f"log {source}: {n_bad} of {len(table)} rows have NaN or infinite "
                             f"{'/'.join(pose_cols)}; fix the log's export")
        rows = np.flatnonzero(~finite)[:5] + 1
        warnings.append(f"log {source}: dropped {n_bad} rows with NaN or infinite "
                        f"{'/'.join(pose_cols)} (rows {', '.join(map(str, rows))}"
                        f"{', ...' if n_bad > 5 else ''})")
        table = table.loc[finite].reset_index(drop=True)
    if len(table) < MIN_ROWS:
        raise InputError(f"log {source} has only {len(table)} usable rows; at least {MIN_ROWS} "
                         "are needed")

    t = table["t"].to_numpy(dtype=float)
    step = np.diff(t)
    if sort:
        if (step < 0).any():
            table = table.sort_values("t", kind="stable").reset_index(drop=True)
            warnings.append(f"log {source}: stamps were out of order; sorted them by time")
        dup = table["t"].duplicated(keep="first").to_numpy()
        if dup.any():
            warnings.append(f"log {source}: dropped {int(dup.sum())} messages with a repeated "
                            "stamp")
            table = table.loc[~dup].reset_index(drop=True)
        t = table["t"].to_numpy(dtype=float)
        step = np.diff(t)
    else:
        back = np.flatnonzero(step < 0)
        if back.size:
            i = int(back[0])
            raise InputError(f"log {source}: times are not sorted (row {i + 2}: t = {t[i + 1]:.6f} "
                             f"s after t = {t[i]:.6f} s, {back.size} such rows); sort the log by "
                             "time")
        same = np.flatnonzero(step == 0)
        if same.size:
            i = int(same[0])
            raise InputError(f"log {source}: {same.size} duplicate times (first at row {i + 2}, "
                             f"t = {t[i]:.6f} s); remove the repeated rows")
    if len(t) < MIN_ROWS:
        raise InputError(f"log {source} has only {len(t)} distinct times; at least {MIN_ROWS} "
                         "are needed")
    median_step = float(np.median(step))
    if median_step > MAX_MEDIAN_STEP_S:
        raise InputError(f"log {source}: the median time step is {median_step:g}, which is not a "
                         "robot log in seconds (milliseconds or nanoseconds?); convert t to s")
    if median_step < MIN_MEDIAN_STEP_S:
        raise InputError(f"log {source}: the median time step is {median_step:.3g} s, a pose "
                         f"{1 / median_step:.3g} times a second, and the log spans only "
                         f"{t[-1] - t[0]:.3g} s: its times are not in seconds (divided by 1000 "
                         "once too often?); convert t to s")
    return table, warnings
