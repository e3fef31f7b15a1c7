"""Grouped statistics against values worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from vass.campaign.statistics import cycle_table, describe, grouped_statistics


def test_describe_matches_a_hand_computation():
    # 1, 2, 3, 4: mean 2.5, sample sd sqrt(5/3); t(0.975, 3 dof) = 3.182446 (t tables)
    out = describe(np.array([1.0, 2.0, 3.0, 4.0, np.nan]))
    assert out["count"] == 4 and out["mean"] == 2.5 and out["median"] == 2.5
    assert out["sd"] == pytest.approx(math.sqrt(5.0 / 3.0), rel=1e-12)
    half = 3.182446 * math.sqrt(5.0 / 3.0) / 2.0
    assert out["ci95_low"] == pytest.approx(2.5 - half, rel=1e-6)
    assert out["ci95_high"] == pytest.approx(2.5 + half, rel=1e-6)
    assert (out["min"], out["max"]) == (1.0, 4.0)


def test_one_value_has_no_spread_and_none_has_nothing():
    one = describe(np.array([7.0]))
    assert one["count"] == 1 and one["mean"] == 7.0 and math.isnan(one["sd"])
    assert math.isnan(one["ci95_low"])
    none = describe(np.array([np.nan]))
    assert none["count"] == 0 and math.isnan(none["mean"])


def test_groups_leave_out_failed_runs_and_combine_labels():
    summary = pd.DataFrame({"name": list("abcde"), "controller": ["h", "h", "s", "s", "s"],
                            "surface": ["x", "y", "x", "y", "y"],
                            "status": ["ok", "ok", "ok", "ok", "failed"],
                            "ate_rmse_m": [1.0, 3.0, 2.0, 4.0, np.nan],
                            "cycle1_true_rmse_m": [1.0, 1.0, 2.0, 2.0, np.nan],
                            "frames": [10, 10, 10, 10, 0]})
    stats = grouped_statistics(summary, ["controller", "surface"])
    assert set(stats["metric"]) == {"ate_rmse_m", "cycle1_true_rmse_m"}  # frames is no metric
    s = stats[(stats.group_by == "controller") & (stats.group == "s")
              & (stats.metric == "ate_rmse_m")].iloc[0]
    assert s["count"] == 2 and s["mean"] == 3.0
    both = stats[stats.group_by == "controller+surface"]
    assert set(both["group"]) == {"h+x", "h+y", "s+x", "s+y"}
    cycles = cycle_table(summary, "controller")
    assert list(cycles["true_rmse_m"]) == [1.0, 2.0] and list(cycles["cycle"]) == [1, 1]
