"""``aligned.csv``: the camera's and the log's paths on the camera's times, with the errors."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

from vass_base.atomic import atomic_path, check_target


def write_aligned_csv(aligned: pd.DataFrame, path: str | os.PathLike[str]) -> Path:
    """Write the aligned table atomically (metres, radians, seconds; 9 significant decimals).

    Parameters
    ----------
    aligned
        The aligned table (:attr:`vass.alignment.AlignmentResult.aligned`).
    path
        The CSV to write.
    """
    check_target(path, "write_aligned_csv")
    with atomic_path(path) as tmp:
        aligned.to_csv(tmp, index=False, float_format="%.9g")
    return Path(path)
