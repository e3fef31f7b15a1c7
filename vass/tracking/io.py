"""Writing ``track.csv``: the contract's columns first, then the extra ones, atomically."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

from vass_base.atomic import atomic_path

#: Decimals kept per column: 0.1 us for times, 0.1 um for positions, 1e-4 px for centres.
DECIMALS = {"t": 7, "frame_time": 7, "u": 4, "v": 4, "x": 7, "y": 7, "sigma_x": 8,
            "sigma_y": 8, "sigma_u": 5, "sigma_v": 5, "flux": 1, "peak": 1, "radius": 3,
            "background": 2, "threshold": 2}


def write_track_csv(table: pd.DataFrame, path: str | os.PathLike[str]) -> Path:
    """Write a :func:`vass.tracking.pipeline.track` table as ``track.csv`` (atomically).

    Missing values (frames without the LED) are written as empty fields.
    """
    from vass.tracking.pipeline import EXTRA_COLUMNS, TRACK_COLUMNS

    columns = [c for c in (*TRACK_COLUMNS, *EXTRA_COLUMNS) if c in table.columns]
    out = table[columns].round({k: v for k, v in DECIMALS.items() if k in columns})
    for name in ("area", "saturated"):
        if name in out.columns:
            out[name] = out[name].astype("Int64")
    with atomic_path(path) as tmp:
        out.to_csv(tmp, index=False, na_rep="")
    return Path(path)


def sidecar_path(track_path: str | os.PathLike[str]) -> Path:
    """Where a track's description goes: ``track.csv`` -> ``track.json``."""
    return Path(track_path).with_suffix(".json")


def write_track_sidecar(summary: dict, track_path: str | os.PathLike[str], *,
                        partial: bool = False) -> Path:
    """Write ``track.json`` beside ``track.csv``: what was tracked and how, and whether the
    track is whole (``"complete"``), was interrupted (``"partial"``) or lost frames of a damaged
    video (``"frames_lost"``, also counted).  Written atomically, after the CSV."""
    from vass_base.atomic import write_json_atomic

    lost = summary.get("frames_lost") or 0
    status = "partial" if partial else ("frames_lost" if lost else "complete")
    data = {"schema": "vass-track", "schema_version": 1, "status": status,
            "track": Path(track_path).name, **summary}
    return write_json_atomic(data, sidecar_path(track_path))
