"""The session folder: what ``vass live`` leaves behind.

``video.ts`` (or ``.mp4``: the stream as received, :mod:`.recorder`), ``live.mcap`` (the poses,
:mod:`.mcap_out`), ``latency.csv`` (per frame: ``frame, arrival, decoding, decoded, processed,
published``, host clock, s: the packet's arrival, its decode's start and end, the tracking's
end, the publication's end, empty for a frame skipped; and ``poses``, how many poses the frame
published: a robot's ``ok`` rows when it was tracked), ``track.csv`` and ``track.json`` (the
schema of ``vass track``; ``track.json`` gains a ``live`` section).  Every file is written
under a hidden name and renamed when complete; ``track.json`` comes last.  A session that did
not end as asked (the stream stopped, or a signal) has ``"status": "partial"`` in
``track.json``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vass_base.atomic import atomic_path, ensure_writable_dir
from vass_base.errors import InputError

LATENCY_COLUMNS = ("frame", "arrival", "decoding", "decoded", "processed", "published",
                   "poses")


def prepare_folder(folder: str | Path, source: str) -> Path:
    """Check that ``folder`` can hold a new session (a new or empty folder, not the source's).

    Raises
    ------
    InputError
        ``folder`` is a file, holds files already, or is where the source file lies.
    """
    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise InputError(f"-o {str(path)!r} is a file; give a folder for the session")
    if path.is_dir() and any(path.iterdir()):
        raise InputError(f"session folder {str(path)!r} is not empty; give a new folder (a "
                         "session never writes over another)")
    source_path = Path(source)
    if source_path.exists() and source_path.resolve().parent == path.resolve():
        raise InputError(f"the source {source!r} lies in the session folder; choose another -o")
    return path


def create_folder(folder: Path) -> Path:
    """Create the session folder (checked by :func:`prepare_folder`)."""
    return ensure_writable_dir(folder)


class LatencyLog:
    """Per-frame times of the session (host clock, s)."""

    def __init__(self) -> None:
        self.rows: list[tuple[int, float, float, float, float, float, int]] = []

    def add(self, frame: int, arrival: float, processed: float | None = None,
            published: float | None = None, poses: int = 0,
            decode: tuple[float, float] | None = None) -> None:
        """One frame: tracked (``processed``, ``published`` and ``decode``, its decoder call's
        start and end) or skipped (only ``arrival``)."""
        nan = float("nan")
        decoding, decoded = decode if decode is not None else (nan, nan)
        self.rows.append((frame, arrival, decoding, decoded,
                          nan if processed is None else processed,
                          nan if published is None else published, poses))

    def table(self):
        """The rows as a DataFrame (the columns of ``latency.csv``)."""
        import pandas as pd

        table = pd.DataFrame(self.rows, columns=list(LATENCY_COLUMNS))
        table["frame"] = table["frame"].astype(np.int64)
        return table

    def write(self, path: Path) -> Path:
        """Write ``latency.csv`` atomically (times to the microsecond)."""
        with atomic_path(path) as tmp:
            self.table().to_csv(tmp, index=False, na_rep="", float_format="%.6f")
        return path

    def latencies(self, from_frame: int = 0) -> np.ndarray:
        """Arrival-to-publication latencies of the frames tracked from ``from_frame`` on (s)."""
        rows = [r for r in self.rows if r[0] >= from_frame]
        if not rows:
            return np.zeros(0)
        times = np.array([(r[1], r[5]) for r in rows], dtype=float)
        done = np.isfinite(times[:, 1])
        return times[done, 1] - times[done, 0]


def latency_summary(latencies: np.ndarray) -> dict:
    """Median, 99th percentile and maximum (ms) of arrival-to-publication latencies (s)."""
    if not len(latencies):
        return {"median_ms": None, "p99_ms": None, "max_ms": None}
    ms = latencies * 1e3
    return {"median_ms": float(np.median(ms)), "p99_ms": float(np.percentile(ms, 99)),
            "max_ms": float(ms.max())}
