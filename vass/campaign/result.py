"""What :func:`vass.batch` returns: the campaign's summary and the account of what was done."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd


@dataclass(frozen=True)
class CampaignResult:
    """A finished campaign (:func:`vass.batch`).

    The campaign writes its files as it goes (each run's folder when the run ends, so that the
    same command resumes), and ``summary.csv``, ``statistics.csv`` and ``report.html`` when
    the last run is done: this object is the account of them, not a writer.

    Parameters
    ----------
    summary
        One row per run of the campaign, as ``OUT/summary.csv`` (docs/design.md, "Files"):
        ``name``, ``status`` (``ok`` or why not), the run's labels and its figures (m, s).
    folder
        The campaign's output folder (``OUT``).
    done
        Runs tracked and aligned by this call.
    skipped
        Runs whose inputs and settings were unchanged since an earlier call: kept as they were.
    failed
        Runs that failed in this call (:attr:`failures` lists every run not ``ok``, earlier
        calls' recorded failures included).
    seconds
        Wall time of this call (s).
    skipped_names
        The names of the skipped runs.
    report
        ``OUT/report.html``, or None when the report was not asked for.
    """

    summary: pd.DataFrame
    folder: Path
    done: int
    skipped: int
    failed: int
    seconds: float
    skipped_names: tuple[str, ...]
    report: Path | None

    @property
    def failures(self) -> pd.DataFrame:
        """The summary's rows of the runs that did not finish ``ok``."""
        return self.summary[self.summary["status"] != "ok"]
