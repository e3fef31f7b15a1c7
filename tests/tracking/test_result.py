"""TrackResult: what vass.track returns, and its writer (the files of vass track)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from vass.formats.track_csv import write_lights_csv, write_track_csv, write_track_sidecar
from vass.tracking.result import TrackResult


def _marker_result() -> TrackResult:
    n = 4
    table = pd.DataFrame({"frame": np.arange(n), "t": np.arange(n) / 30.0, "u": 10.0, "v": 20.0,
                          "x": 0.1, "y": 0.2, "flag": "ok", "sigma_x": 1e-4, "sigma_y": 1e-4,
                          "robot": "alpha", "theta": 0.5, "sigma_theta": 1e-3,
                          "heading_flag": "ok", "lights_seen": 2})
    table.attrs["summary"] = {"frames": n, "frames_lost": 0}
    lights = pd.DataFrame({"frame": np.repeat(np.arange(n), 2), "t": 0.0, "robot": "alpha",
                           "light": np.tile([0, 1], n), "u": 1.0, "v": 2.0, "x": 0.0,
                           "y": 0.0, "flag": "ok"})
    return TrackResult(table, lights)


def test_info_is_the_tables_summary_and_camera_motion_is_null_until_checked():
    result = _marker_result()
    assert result.info is result.table.attrs["summary"]
    assert result.camera_motion is None
    result.info = {**result.info, "camera_motion": [{"frame": 2}]}
    assert result.table.attrs["summary"]["camera_motion"] == [{"frame": 2}]
    assert result.camera_motion == [{"frame": 2}]


def test_write_gives_the_files_of_the_format_writers_byte_for_byte(tmp_path):
    result = _marker_result()
    (tmp_path / "mine").mkdir()
    (tmp_path / "theirs").mkdir()
    written = result.write(tmp_path / "mine" / "track.csv")
    write_track_csv(result.table, tmp_path / "theirs" / "track.csv")
    write_lights_csv(result.lights, tmp_path / "theirs" / "lights.csv")
    write_track_sidecar(result.info, tmp_path / "theirs" / "track.csv")
    assert written == tmp_path / "mine" / "track.csv"
    for name in ("track.csv", "lights.csv", "track.json"):
        assert (tmp_path / "mine" / name).read_bytes() == (tmp_path / "theirs" / name).read_bytes()
    assert json.loads((tmp_path / "mine" / "track.json").read_text())["status"] == "complete"


def test_a_partial_write_uses_the_partial_names_and_leaves_the_complete_ones(tmp_path):
    result = _marker_result()
    target = tmp_path / "run.csv"
    target.write_text("an earlier complete track\n")
    written = result.write(target, partial=True)
    assert written == tmp_path / "run.partial.csv"
    assert target.read_text() == "an earlier complete track\n"
    assert (tmp_path / "run.lights.partial.csv").is_file()
    assert json.loads((tmp_path / "run.partial.json").read_text())["status"] == "partial"
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "run.csv", "run.lights.partial.csv", "run.partial.csv", "run.partial.json"]


def test_a_single_led_result_writes_no_lights(tmp_path):
    result = _marker_result()
    single = TrackResult(result.table.drop(columns=["robot", "theta", "sigma_theta",
                                                    "heading_flag", "lights_seen"]))
    single.write(tmp_path / "track.csv")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["track.csv", "track.json"]
