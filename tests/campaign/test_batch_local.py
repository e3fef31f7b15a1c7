"""A campaign on the embedded local cluster: the same numbers as the runs done one by one, a
failed run recorded with its reason while the others go on, and a resume that does nothing."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
from helpers.campaign_compare import assert_same_headline

import vass


def test_campaign_equals_runs_one_by_one(local_campaign, one_by_one):
    summary, out, _, _ = local_campaign
    assert list(summary["name"]) == ["host-1", "host-2", "st-1", "st-2", "broken"]
    ok = summary[summary["status"] == "ok"]
    assert list(ok["name"]) == ["host-1", "host-2", "st-1", "st-2"]
    assert_same_headline(summary, one_by_one)
    for name in ok["name"]:
        folder = out / "runs" / name
        for file in ("track.csv", "alignment.json", "aligned.csv", "camera.tum",
                     "log_aligned.tum", "xy.png", "run.json"):
            assert (folder / file).is_file(), f"{name}/{file}"
    assert not list((out / "runs").glob(".*"))  # no staging folder left behind


def test_a_failed_run_is_recorded_with_its_reason(local_campaign):
    summary, out, _, _ = local_campaign
    broken = summary.set_index("name").loc["broken"]
    assert broken["status"] == "failed"
    assert broken["reason"] and "\n" not in broken["reason"]
    assert "column" in broken["reason"]  # the log reader says which columns it lacks
    assert not (out / "runs" / "broken").exists()
    assert json.loads((out / "failed" / "broken.json").read_text())["reason"] == broken["reason"]


def test_summary_files_agree(local_campaign):
    summary, out, _, _ = local_campaign
    csv = pd.read_csv(out / "summary.csv", keep_default_na=False, na_values=[""],
                      dtype={"controller": str, "repetition": str})
    parquet = pd.read_parquet(out / "summary.parquet")
    assert list(csv.columns) == list(parquet.columns) == list(summary.columns)
    for column in ("ate_rmse_m", "time_offset_s", "cycle1_true_rmse_m"):
        np.testing.assert_array_equal(csv[column].to_numpy(float),
                                      parquet[column].to_numpy(float))
    assert list(parquet["repetition"]) == ["1", "2", "1", "2", "1"]


def test_statistics_group_by_each_label(local_campaign):
    summary, out, _, _ = local_campaign
    stats = pd.read_csv(out / "statistics.csv", keep_default_na=False, na_values=[""])
    assert set(stats["group_by"]) == {"controller", "repetition", "controller+repetition"}
    row = stats[(stats["group_by"] == "controller") & (stats["group"] == "host")
                & (stats["metric"] == "ate_rmse_m")].iloc[0]
    host = summary[(summary["controller"] == "host") & (summary["status"] == "ok")]
    assert row["count"] == 2
    np.testing.assert_allclose(row["mean"], host["ate_rmse_m"].mean(), rtol=1e-8)
    # controller "st" holds st-1, st-2 and not the failed run
    st = stats[(stats["group"] == "st") & (stats["metric"] == "ate_rmse_m")].iloc[0]
    assert st["count"] == 2
    cycles = pd.read_csv(out / "controller_cycle.csv")
    assert list(cycles["controller"]) == ["host", "st"] and list(cycles["runs"]) == [2, 2]


def test_report_is_self_contained(local_campaign):
    _, out, _, _ = local_campaign
    page = (out / "report.html").read_text(encoding="utf-8")
    sources = re.findall(r'(?:src|href)="([^"]*)"', page)
    assert sources and all(s.startswith("data:image/png;base64,") for s in sources)
    # the campaign figure and four figures per ok run
    assert len(sources) == 1 + 4 * 4
    assert "http://" not in page and "https://" not in page
    assert "broken: failed" in page


def test_a_second_invocation_does_nothing(local_campaign, monkeypatch):
    summary, out, first_seconds, campaign = local_campaign
    stamps = {p: p.stat().st_mtime_ns for p in (out / "runs").rglob("*") if p.is_file()}
    import distributed

    def no_cluster(*args, **kwargs):
        raise AssertionError("a cluster was started for a campaign with nothing to do")

    # no cluster is started: hashing and the report only (what a wall-clock bound stood for)
    monkeypatch.setattr(distributed, "LocalCluster", no_cluster)
    monkeypatch.setattr(distributed, "Client", no_cluster)
    again = vass.batch(campaign, out, workers=2)
    # the broken run keeps its recorded failure: same inputs, same failure
    assert (again.skipped, again.done, again.failed) == (5, 0, 0)
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    pd.testing.assert_frame_equal(again.summary.drop(columns="seconds"),
                                  summary.drop(columns="seconds"))


def test_a_changed_option_or_input_reruns_only_what_changed(local_campaign, tmp_path):
    _, out, _, campaign = local_campaign
    record = json.loads((out / "runs" / "st-1" / "run.json").read_text())
    from vass.campaign.engine import plan
    from vass.campaign.manifest import read_campaign
    from vass.campaign.tasks import RunOptions

    checked = read_campaign(campaign)
    hashes, done = plan(checked, out, RunOptions())
    assert hashes["st-1"] == record["hash"]
    assert set(done) == {"host-1", "host-2", "st-1", "st-2", "broken"}
    assert done["broken"]["status"] == "failed"
    _, retry = plan(checked, out, RunOptions(), retry_failed=True)
    assert "broken" not in retry
    _, done_other = plan(checked, out, RunOptions(align={"odometry_model": "rigid"}))
    assert done_other == {}
