"""``vass demo --quick``: the whole chain runs and its report holds the issue's accuracy figures.

The quick duration (tests/demo/conftest.py's ``quick_demo``, HOST and ST): simulate, render 2.7K
footage, calibrate from its grid.png, track, align, report.  HOST's figures are held to the
project's accuracy targets (docs/design.md: position RMS <= 1 mm, clock offset within 2 ms), not
figures tuned to this run.
"""

import json

import pandas as pd
import pytest

from vass.cli.main import main

# the first test makes the quick demo (two 8 s controllers of 2.7K footage, the whole chain)
pytestmark = [pytest.mark.slow, pytest.mark.timeout(900)]


def test_report_files_are_written(quick_demo):
    folder = quick_demo.folder
    for name in ("report.md", "demo.json", "accuracy.csv", "summary.png", "calib/calib.json",
                 "host/track.csv", "host/align/alignment.json", "host/action_shot.png"):
        assert (folder / name).is_file(), name
    report = (folder / "report.md").read_text()
    assert "| HOST |" in report and "![summary](summary.png)" in report


def test_chain_meets_the_accuracy_targets(quick_demo):
    rows = pd.read_csv(quick_demo.folder / "accuracy.csv")
    row = rows[rows["controller"].str.lower() == "host"].iloc[0]
    assert row["detected"] == row["led_visible"] and row["false_detections"] == 0
    assert row["camera_vs_truth_rms_mm"] <= 1.0
    assert abs(row["clock_offset_error_ms"]) <= 2.0
    # the lever arm is found to the camera's accuracy plus the odometry's early drift
    assert row["lever_arm_error_mm"] <= 2.0


def test_demo_json_records_the_synthetic_lab(quick_demo):
    data = json.loads((quick_demo.folder / "demo.json").read_text())
    assert data["config"]["duration_s"] == 8.0
    assert data["config"]["controllers"] == ["host", "st"]
    assert [c["failed"] for c in data["controllers"]] == [None, None]
    assert data["calibration"]["n_points"] > 100


def test_unknown_controller_is_a_one_line_error(capsys, tmp_path):
    assert main(["demo", "--controllers", "host,mpc", "-o", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "mpc" in err[0]
    assert not (tmp_path / "x").exists()
