"""Writing ``track.csv``: the contract's columns first, then the extra ones, atomically."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

from vass_base.atomic import atomic_path

#: Decimals kept per column: 0.1 us for times, 0.1 um for positions, 1e-4 px for centres.
DECIMALS = {"t": 7, "frame_time": 7, "exposure": 8, "u": 4, "v": 4, "x": 7, "y": 7, "sigma_x": 8,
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


def sidecar_path(path: str | os.PathLike[str]) -> Path:
    """``track.csv`` -> ``track.json``: the sidecar holding how the track was made."""
    path = Path(path)
    side = path.with_suffix(".json")
    return side if side != path else path.with_name(path.name + ".json")


def write_track_sidecar(table: pd.DataFrame, path: str | os.PathLike[str]) -> Path:
    """Write the track's summary (``attrs["summary"]``) beside it: video, chapters, flag
    counts and, under ``timing``, which source the read-out and the exposures came from."""
    import json
    import math

    def clean(value):
        if isinstance(value, float) and not math.isfinite(value):
            return None
        if isinstance(value, dict):
            return {k: clean(v) for k, v in value.items()}
        if isinstance(value, list | tuple):
            return [clean(v) for v in value]
        return value

    from vass_base.atomic import write_text_atomic

    summary = clean(dict(table.attrs.get("summary", {})))
    side = sidecar_path(path)
    write_text_atomic(side, json.dumps({"track": Path(path).name, **summary}, indent=1,
                                       default=str) + "\n")
    return side
