"""Run folders: ``log.csv``, ``truth.csv`` and ``meta.json``, written atomically."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from sim.result import LOG_COLUMNS, TRUTH_COLUMNS, SimulationResult
from vass_base.atomic import atomic_path, ensure_writable_dir, write_json_atomic
from vass_base.errors import InputError


def write_csv_atomic(frame: pd.DataFrame, path: str | Path) -> Path:
    """Write a DataFrame as CSV (header row, no index, 10 significant digits) atomically."""
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False, float_format="%.10g")
    return Path(path)


def write_run(result: SimulationResult, directory: str | Path) -> Path:
    """Write ``log.csv``, ``truth.csv`` and ``meta.json`` into ``directory`` (created if needed).

    Each file is written to a temporary name and renamed, so a reader never sees half a file;
    ``meta.json`` is written last, so its presence means the run folder is complete.

    Parameters
    ----------
    result
        What :func:`sim.simulate` returned.
    directory
        The run folder.
    """
    folder = ensure_writable_dir(directory)
    write_csv_atomic(result.log, folder / "log.csv")
    write_csv_atomic(result.truth, folder / "truth.csv")
    write_json_atomic(result.meta, folder / "meta.json")
    return folder


def read_run(directory: str | Path) -> SimulationResult:
    """Read a run folder written by :func:`write_run`.

    Parameters
    ----------
    directory
        The run folder (``log.csv``, ``truth.csv``, ``meta.json``).
    """
    folder = Path(directory)
    try:
        log = pd.read_csv(folder / "log.csv")
        truth = pd.read_csv(folder / "truth.csv")
        meta = json.loads((folder / "meta.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read run folder {str(folder)!r} ({exc}); it needs log.csv, "
                         "truth.csv and meta.json as written by 'vass simulate'") from None
    for name, frame, cols in (("log.csv", log, LOG_COLUMNS), ("truth.csv", truth, TRUTH_COLUMNS)):
        missing = [c for c in cols if c not in frame.columns]
        if missing:
            raise InputError(f"{folder / name} lacks columns {missing}; was it written by "
                             "'vass simulate'?")
    return SimulationResult(log, truth, meta)
