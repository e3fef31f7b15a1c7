"""``vass demo --scene tags`` end to end, short: 2 s of motion at half size, after 0.3 s of
the robots standing (the video starts before they move).  Too short for the alignment's
time-offset search, which the report says; the rest of the chain runs as in the full demo."""

from __future__ import annotations

import json

import pandas as pd

from vass.demo.tag_scene import run_tag_scene_demo


def test_the_tag_scene_chain(tmp_path):
    outcome = run_tag_scene_demo(tmp_path / "demo", duration=2.0, scale=2, clock_offset=0.3)
    folder = outcome.folder
    for name in ("footage/video.mp4", "footage/tags.json", "calib/calib.json", "track.csv",
                 "tags.csv", "track.json", "scene_report.md", "scene.json"):
        assert (folder / name).is_file(), name
    track = pd.read_csv(folder / "track.csv")
    assert set(track["robot"]) == {"alpha", "beta"}
    numbers = json.loads((folder / "scene.json").read_text())
    assert len(numbers["calibration"]["floor_tags"]) >= 5  # calibrated from floor tags alone
    assert numbers["alignment_not_run"]  # too short to align: said, not a crash
    assert (track["flag"] == "ok").mean() > 0.99
    for robot, row in numbers["pose_vs_truth"].items():
        # a calibration from floor tags at half size: a few mm (the focal length and height
        # trade off; the camera height measured to 4 mm pins them)
        assert row["position_rms_m"] < 0.01, (robot, row)
