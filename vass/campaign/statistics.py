"""Cross-run statistics: every numeric summary field, grouped by each label column.

``OUT/statistics.csv`` is long-format, one row per (grouping, group, metric): ``group_by`` (a
label column, or several joined by ``+`` for their combination), ``group`` (its value, joined
the same way), ``metric``, ``count`` (runs with a finite value), ``mean``, ``sd`` (sample
standard deviation, ddof = 1), ``median``, ``ci95_low``, ``ci95_high`` (the 95 % confidence
interval of the mean, Student's t with count - 1 degrees of freedom, as a researcher would
quote a repeated measurement), ``min`` and ``max``.  Units are the metric's (m, s, rad).  Only
runs whose status is ``ok`` count.  With one run in a group the spread and interval are empty.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats

#: Columns of the summary that are bookkeeping, not measurements.
NOT_METRICS = ("frames", "frames_ok", "seconds", "cpu_seconds", "peak_rss_mb", "rows_used")
STAT_COLUMNS = ("count", "mean", "sd", "median", "ci95_low", "ci95_high", "min", "max")
CONFIDENCE = 0.95


def metric_columns(summary: pd.DataFrame, label_columns: Sequence[str]) -> list[str]:
    """The numeric measurement columns of a summary table, in table order."""
    skip = {"name", "status", "reason", *label_columns, *NOT_METRICS}
    return [c for c in summary.columns if c not in skip
            and pd.api.types.is_numeric_dtype(summary[c]) and not
            pd.api.types.is_bool_dtype(summary[c])]


def describe(values: np.ndarray) -> dict[str, float]:
    """Count, mean, sd, median, 95 % confidence interval of the mean, min and max of the finite
    values (NaN where undefined)."""
    finite = values[np.isfinite(values)]
    n = len(finite)
    out = dict.fromkeys(STAT_COLUMNS, math.nan)
    out["count"] = n
    if n == 0:
        return out
    mean = float(np.mean(finite))
    out.update(mean=mean, median=float(np.median(finite)), min=float(finite.min()),
               max=float(finite.max()))
    if n >= 2:
        sd = float(np.std(finite, ddof=1))
        half = float(stats.t.ppf(0.5 + CONFIDENCE / 2, n - 1)) * sd / math.sqrt(n)
        out.update(sd=sd, ci95_low=mean - half, ci95_high=mean + half)
    return out


def groupings(label_columns: Sequence[str]) -> list[tuple[str, ...]]:
    """Each label column alone, then all of them together when there are several."""
    out = [(c,) for c in label_columns]
    if len(label_columns) > 1:
        out.append(tuple(label_columns))
    return out


def grouped_statistics(summary: pd.DataFrame, label_columns: Sequence[str]) -> pd.DataFrame:
    """The statistics table (see module docs); empty when the campaign has no label column or
    no run succeeded."""
    columns = ["group_by", "group", "metric", *STAT_COLUMNS]
    ok = summary[summary["status"] == "ok"]
    if ok.empty or not label_columns:
        return pd.DataFrame(columns=columns)
    metrics = metric_columns(summary, label_columns)
    rows = []
    for keys in groupings(label_columns):
        for group, part in ok.groupby(list(keys), sort=True):
            group = group if isinstance(group, tuple) else (group,)
            for metric in metrics:
                values = pd.to_numeric(part[metric], errors="coerce").to_numpy(dtype=float)
                rows.append({"group_by": "+".join(keys), "group": "+".join(map(str, group)),
                             "metric": metric, **describe(values)})
    table = pd.DataFrame(rows, columns=columns)
    table["count"] = table["count"].astype(int)
    return table


def cycle_table(summary: pd.DataFrame, by: str) -> pd.DataFrame:
    """Mean true (camera) and logged tracking-error RMS per group and cycle (m).

    One row per group of ``by`` (e.g. the controller) and cycle: ``by``, ``cycle``, ``runs``,
    ``true_rmse_m``, ``true_sd_m``, ``logged_rmse_m``, ``logged_sd_m``.
    """
    ok = summary[summary["status"] == "ok"]
    cycles = sorted({int(c[5:c.index("_")]) for c in ok.columns
                     if c.startswith("cycle") and c.endswith("_true_rmse_m")})
    rows = []
    for group, part in ok.groupby(by, sort=True):
        for cycle in cycles:
            true = describe(part[f"cycle{cycle}_true_rmse_m"].to_numpy(dtype=float))
            logged_column = f"cycle{cycle}_logged_rmse_m"
            logged = describe(part[logged_column].to_numpy(dtype=float)) \
                if logged_column in part else describe(np.array([]))
            if true["count"] == 0:
                continue
            rows.append({by: group, "cycle": cycle, "runs": true["count"],
                         "true_rmse_m": true["mean"], "true_sd_m": true["sd"],
                         "logged_rmse_m": logged["mean"], "logged_sd_m": logged["sd"]})
    return pd.DataFrame(rows, columns=[by, "cycle", "runs", "true_rmse_m", "true_sd_m",
                                       "logged_rmse_m", "logged_sd_m"])


def primary_label(label_columns: Sequence[str]) -> str | None:
    """The label the figures group by: ``controller`` when there is one, else the first."""
    if "controller" in label_columns:
        return "controller"
    return label_columns[0] if label_columns else None
