"""``vass demo --repeats K``: the demo's chain as a campaign through vass batch."""

from __future__ import annotations

import pandas as pd
import pytest

from vass.cli.main import main


@pytest.mark.slow
@pytest.mark.timeout(1200)  # two 2.7K demo renders and tracks, a campaign, twice
def test_demo_repeats_runs_seeds_as_a_campaign(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--quick", "--repeats", "2", "--controllers", "st", "--workers", "2",
                 "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "st         cycle1_true_rmse_m        2" in printed
    summary = pd.read_csv(out / "campaign" / "summary.csv", dtype={"seed": str})
    assert list(summary["name"]) == ["st-1", "st-2"]
    assert list(summary["status"]) == ["ok", "ok"]
    assert list(summary["seed"]) == ["0", "1"]
    # the seeds change the sensor and image noise, hence every estimate a little
    assert summary["time_offset_s"].iloc[0] != summary["time_offset_s"].iloc[1]
    # both recover the default demo's ST clock offset (1.4826 s) within the 2 ms target
    assert (summary["time_offset_s"] - 1.4826).abs().max() < 0.002
    assert (out / "campaign" / "report.html").is_file()
    assert len(list((out / "calib").glob("calib.json"))) == 1
    # a second invocation films nothing and tracks nothing
    assert main(["demo", "--quick", "--repeats", "2", "--controllers", "st", "--workers", "2",
                 "-o", str(out), "--quiet"]) == 0
