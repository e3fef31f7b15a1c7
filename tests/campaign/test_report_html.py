"""report.html as a reader sees it: mm and ms with three significant digits, the campaign named
by its file, and each run's path and error figures in its line (no Dask: the page alone)."""

from __future__ import annotations

import re

import pandas as pd

from vass.campaign.report_html import write_report_html
from vass.campaign.statistics import grouped_statistics


def _summary() -> pd.DataFrame:
    return pd.DataFrame({
        "name": ["host-1", "host-2", "broken"],
        "controller": ["host", "host", "st"],
        "status": ["ok", "ok", "failed"],
        "ate_rmse_m": [0.000339201, 0.000412345, float("nan")],
        "rpe_rmse_m": [0.00012, 0.00013, float("nan")],
        "odometry_drift_end_m": [0.0231, 0.0198, float("nan")],
        "time_offset_s": [2.31741, 2.31743, float("nan")],
        "time_offset_sigma_s": [0.000213, 0.000222, float("nan")],
        "reliable": [True, False, None],
        "reason": ["", "", "the video does not exist"],
    })


def test_figures_in_mm_and_ms_with_three_digits(tmp_path):
    summary = _summary()
    statistics = grouped_statistics(summary, ["controller"])
    page = write_report_html(tmp_path / "report.html", title="vass campaign: trials.csv",
                             summary=summary, label_columns=["controller"],
                             statistics=statistics, cycles=None, figure=None,
                             runs_folder=tmp_path / "runs").read_text(encoding="utf-8")
    assert "<title>vass campaign: trials.csv</title>" in page
    # the grouped statistics: the mean ATE of host 0.000375773 m is shown as 0.376 mm
    assert "ate_rmse (mm)" in page and ">0.376<" in page
    assert "time_offset (s)" in page and ">2.32<" in page
    assert "time_offset_sigma (ms)" in page and ">0.213<" in page  # the campaign table
    # no long SI numbers anywhere on the page
    assert not re.search(r">0\.000\d+<", page), re.findall(r">0\.000\d+<", page)
    # each run's line: its folder and its figures
    assert "host-1: ATE 0.339 mm, RPE 0.12 mm, odometry drift at the end 23.1 mm" in page
    assert "runs/host-1/" in page
    assert "host-2: ATE 0.412 mm" in page and "unreliable" in page
    assert "broken: failed" in page and "the video does not exist" in page
