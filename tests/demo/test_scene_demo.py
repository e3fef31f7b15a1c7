"""``vass demo --scene``: the whole several-robot chain on a short rendered scene."""

import json

import pytest

from vass.demo.scene import run_scene_demo


@pytest.mark.slow
@pytest.mark.timeout(900)  # 6 s of 2.7K two-robot footage, the whole chain
def test_the_two_robot_scene_demo_measures_pose_identity_and_heading(tmp_path):
    outcome = run_scene_demo(tmp_path / "demo", "two-robots", duration=6.0)
    numbers = json.loads((tmp_path / "demo" / "scene.json").read_text())
    assert (tmp_path / "demo" / "scene_report.md").is_file()
    assert (tmp_path / "demo" / "strobe.png").is_file()
    assert (tmp_path / "demo" / "lights.csv").is_file()
    # against the truth, with a calibration fitted from the scene's own grid image
    for robot in ("alpha", "beta"):
        pose = numbers["pose_vs_truth"][robot]
        assert pose["position_rms_m"] < 0.2e-3, pose
        assert pose["heading_rms_rad"] < 0.5e-3, pose
    assert numbers["identity_vs_truth"]["swap_events"] == 0
    assert numbers["identity"]["pairs"] == {"alpha": "alpha", "beta": "beta"}
    for log in ("alpha", "beta"):
        row = numbers["alignment"][log]
        assert abs(row["time_offset_error_ms"]) < 2.0, row
        assert row["drift_end_mm"]["error"] < 2.0, row
    assert outcome.seconds["total"] > 0
