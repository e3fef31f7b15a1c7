"""The commands with ``--tags`` on the session's arena."""

from __future__ import annotations

import json

import pandas as pd

from vass.cli.main import main


def test_track_writes_the_track_tags_csv_and_track_json(tag_clip, tmp_path, capsys):
    out = tmp_path / "track.csv"
    assert main(["track", str(tag_clip / "video.mp4"), "--calib", str(tag_clip / "camera.json"),
                 "--tags", str(tag_clip / "tags.json"), "-o", str(out)]) == 0
    track = pd.read_csv(out)
    assert list(track.columns) == ["frame", "t", "u", "v", "x", "y", "flag", "sigma_x",
                                   "sigma_y", "robot", "theta", "sigma_theta", "heading_flag"]
    assert len(track) == 2 * 30
    tags = pd.read_csv(tmp_path / "tags.csv")
    assert {"frame", "t", "tag", "u0", "v3", "hamming", "margin", "flag"} <= set(tags.columns)
    info = json.loads((tmp_path / "track.json").read_text())
    assert info["status"] == "complete" and info["method"] == "tags"
    assert "alpha 30 ok" in capsys.readouterr().out


def test_info_says_which_tags_the_first_frame_shows(tag_clip, capsys):
    assert main(["info", str(tag_clip / "video.mp4"), "--tags",
                 str(tag_clip / "tags.json")]) == 0
    text = capsys.readouterr().out
    assert "3 robot alpha" in text and "4 robot beta" in text and "20 floor" in text


def test_calibrate_says_what_the_tags_determined(tag_clip, tmp_path, capsys):
    out = tmp_path / "calib.json"
    assert main(["calibrate", str(tag_clip / "video.mp4"), "--tags",
                 str(tag_clip / "tags.json"), "-o", str(out), "--no-plot"]) == 0
    text = capsys.readouterr().out
    assert "floor tags: the pose and the intrinsics" in text
    assert json.loads(out.read_text())["fit"]["method"].startswith("floor tags")
