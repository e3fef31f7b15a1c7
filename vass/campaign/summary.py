"""``OUT/summary.csv`` and ``OUT/summary.parquet``: one row per run.

Columns: ``name``, the campaign's labels, ``status`` (``ok`` or ``failed``), ``reason`` (the
one-line cause of a failure), ``frames``, ``frames_ok``, ``seconds`` (the run's processing time
when it was done), ``cpu_seconds`` (the CPU time its worker spent meanwhile), ``peak_rss_mb``
(its worker's largest resident memory meanwhile, MiB) and the headline fields of its
``alignment.json`` (:func:`headline`), all in SI units as in alignment.json (m, s, rad, ppm),
with ``reliability_notes`` (its notes joined by `` | ``; empty when reliable) beside
``reliable``.
Cycle fields are numbered from 1 in the run's phase order (``cycle2_true_rmse_m`` is the
camera-measured tracking error RMS of cycle 2).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import pandas as pd

from vass_base.atomic import atomic_path

#: Top-level scalar fields of alignment.json copied as they are.
SCALAR_FIELDS = ("time_offset_s", "time_offset_sigma_s", "clock_drift_ppm", "rotation_rad",
                 "scale", "ate_rmse_m", "ate_median_m", "ate_max_m", "rpe_rmse_m",
                 "odometry_drift_end_m", "odometry_drift_end_sigma_m", "reliable",
                 "heading_offset_rad")
#: Whole-run chattering signals reported.
CHATTER_SIGNALS = ("v_r", "omega_r")
#: Columns before the labels and after them, in the order written.
LEAD_COLUMNS = ("name",)
STATUS_COLUMNS = ("status", "reason", "frames", "frames_ok", "seconds", "cpu_seconds",
                  "peak_rss_mb")
#: Names a label column may not take (the summary's own columns; cycle<k>_* too).
RESERVED_COLUMNS = (*LEAD_COLUMNS, *STATUS_COLUMNS, *SCALAR_FIELDS, "translation_x_m",
                    "translation_y_m", "lever_arm_x_m", "lever_arm_y_m", "odometry_model",
                    "rows_used", "overlap_s", "reliability_notes", "v_r_tv_per_s", "v_r_hf_share",
                    "omega_r_tv_per_s", "omega_r_hf_share")


def headline(report: dict[str, Any]) -> dict[str, Any]:
    """The summary fields of one ``alignment.json`` (a flat dict of numbers and strings).

    Parameters
    ----------
    report
        The alignment report (``AlignmentResult.report``).

    Returns
    -------
    dict
        Offsets (s), transform (rad, m), ATE/RPE and drift (m), odometry model, rows used and
        overlap (s), chattering of the commands (total variation per s, share of power above
        the cut-off), per cycle ATE, true (camera) and logged tracking error RMS, drift at the
        cycle's end (m), and heading figures where the report has them (rad).
    """
    out: dict[str, Any] = {key: _number(report.get(key)) for key in SCALAR_FIELDS
                           if key in report}
    if "reliable" in out:
        out["reliable"] = bool(report["reliable"])
        # the reasons travel with the verdict: a summary row that says "not reliable" says why
        out["reliability_notes"] = " | ".join(str(n) for n in
                                              report.get("reliability_notes") or [])
    translation = report.get("translation_m") or [math.nan, math.nan]
    out["translation_x_m"], out["translation_y_m"] = map(_number, translation[:2])
    lever = report.get("lever_arm_m") or [math.nan, math.nan]
    out["lever_arm_x_m"], out["lever_arm_y_m"] = map(_number, lever[:2])
    out["odometry_model"] = (report.get("odometry_model") or {}).get("name")
    out["rows_used"] = (report.get("rows") or {}).get("used")
    out["overlap_s"] = _number((report.get("overlap") or {}).get("duration_s"))
    for signal in CHATTER_SIGNALS:
        chatter = (report.get("chattering") or {}).get(signal)
        if chatter:
            out[f"{signal}_tv_per_s"] = _number(chatter.get("total_variation_per_s"))
            out[f"{signal}_hf_share"] = _number(chatter.get("power_share_above_cutoff"))
    for index, cycle in enumerate(report.get("cycles") or [], start=1):
        out.update(_cycle_fields(index, cycle))
    for key, value in report.items():  # heading figures (runs with a heading marker)
        if key.startswith("heading") and key not in out and isinstance(value, int | float):
            out[key] = _number(value)
    return out


def _cycle_fields(index: int, cycle: dict[str, Any]) -> dict[str, Any]:
    prefix = f"cycle{index}_"
    out = {prefix + "ate_rmse_m": _number(cycle.get("ate_rmse_m")),
           prefix + "drift_end_m": _number(cycle.get("odometry_drift_end_m"))}
    error = cycle.get("tracking_error") or {}
    for source, name in (("camera", "true"), ("logged", "logged")):
        if source in error:
            out[f"{prefix}{name}_rmse_m"] = _number(error[source].get("rmse_m"))
    chatter = (cycle.get("chattering") or {}).get("v_r")
    if chatter:
        out[prefix + "v_r_hf_share"] = _number(chatter.get("power_share_above_cutoff"))
    return out


def _number(value: Any) -> float:
    """A JSON number (None where it could not be computed) as a float, NaN for None."""
    if value is None:
        return math.nan
    if isinstance(value, bool):
        return float(value)
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def summary_table(records: list[dict[str, Any]], labels: dict[str, dict[str, str]],
                  label_columns: tuple[str, ...]) -> pd.DataFrame:
    """One row per run, in campaign order.

    Parameters
    ----------
    records
        The runs' records (:func:`vass.campaign.tasks.process_run`), in campaign order.
    labels
        Run name -> its label values.
    label_columns
        The campaign's label columns, in file order.
    """
    rows = []
    for record in records:
        row: dict[str, Any] = {"name": record["name"]}
        row.update({c: labels[record["name"]].get(c, "") for c in label_columns})
        row.update({"status": record["status"], "reason": record.get("reason", ""),
                    "frames": record.get("frames"), "frames_ok": record.get("frames_ok"),
                    "seconds": record.get("seconds"), "cpu_seconds": record.get("cpu_seconds"),
                    "peak_rss_mb": record.get("peak_rss_mb")})
        row.update(record.get("headline") or {})
        rows.append(row)
    table = pd.DataFrame(rows)
    for column in ("frames", "frames_ok", "rows_used"):
        if column in table:
            table[column] = table[column].astype("Int64")
    for column in label_columns:
        table[column] = table[column].astype(str)
    return table


def write_summary(table: pd.DataFrame, out: str | os.PathLike[str], stem: str = "summary"
                  ) -> tuple[Path, Path]:
    """Write ``<stem>.csv`` and ``<stem>.parquet`` in ``out``, atomically.

    Floats are written with 17 significant digits in the CSV, so that it reads back to the
    same numbers as the Parquet file.
    """
    out = Path(out)
    csv_path, parquet_path = out / f"{stem}.csv", out / f"{stem}.parquet"
    with atomic_path(csv_path) as tmp:
        table.to_csv(tmp, index=False, float_format="%.17g")
    with atomic_path(parquet_path) as tmp:
        table.to_parquet(tmp, index=False, engine="pyarrow")
    return csv_path, parquet_path
