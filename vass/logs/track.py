"""Reader of the camera track (``track.csv`` from ``vass track``, DESIGN section 4)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from vass_base.errors import InputError

TRACK_COLUMNS = ("frame", "t", "u", "v", "x", "y", "flag", "sigma_x", "sigma_y")
#: Rows with these flags are measurements; ``interpolated`` rows are not, and are not used.
MEASURED_FLAGS = ("ok",)
MIN_TRACK_ROWS = 10


def read_track(track: str | os.PathLike[str] | pd.DataFrame) -> pd.DataFrame:
    """Read and check a camera track.

    Parameters
    ----------
    track
        Path of a ``track.csv`` or a DataFrame with its columns (at least ``t, x, y``; ``flag``
        defaults to ``ok``, ``sigma_x, sigma_y`` to NaN, ``frame`` to the row number).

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
        try:
            track = pd.read_csv(path, skipinitialspace=True)
        except FileNotFoundError:
            raise InputError(f"{source} does not exist; make it with 'vass track'") from None
        except pd.errors.EmptyDataError:
            raise InputError(f"{source} is empty; make it with 'vass track'") from None
        except (pd.errors.ParserError, UnicodeDecodeError) as exc:
            raise InputError(f"{source} is not a readable CSV ({exc.__class__.__name__}); make "
                             "it with 'vass track'") from None
    table = track.copy()
    table.columns = [str(c).strip() for c in table.columns]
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
        table[name] = pd.to_numeric(table[name], errors="coerce")
    table["flag"] = table["flag"].astype(str).str.strip()
    t = table["t"].to_numpy(dtype=float)
    if len(t) == 0:
        raise InputError(f"{source} has no rows; make it with 'vass track'")
    if not np.isfinite(t).all():
        raise InputError(f"{source} has rows without a time t; make it with 'vass track'")
    step = np.diff(t)
    if (step <= 0).any():
        i = int(np.flatnonzero(step <= 0)[0])
        raise InputError(f"{source}: times are not strictly increasing (row {i + 2}: t = "
                         f"{t[i + 1]:.6f} s after {t[i]:.6f} s); sort it by time")
    xy = table[["x", "y"]].to_numpy(dtype=float)
    table["usable"] = table["flag"].isin(MEASURED_FLAGS).to_numpy() & np.isfinite(xy).all(axis=1)
    n_usable = int(table["usable"].sum())
    if n_usable < MIN_TRACK_ROWS:
        raise InputError(f"{source} has only {n_usable} rows with flag ok and a position; at "
                         f"least {MIN_TRACK_ROWS} are needed (is the LED visible in the video?)")
    return table
