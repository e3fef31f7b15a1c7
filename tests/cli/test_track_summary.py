"""The line `vass track` prints when it is done: figures a reader can use, never "nan"."""

from __future__ import annotations

import numpy as np
import pandas as pd

from vass.cli.track import _summary_line


def _marker_track(robot: str, sigma_theta: float, heading_flag: str) -> pd.DataFrame:
    return pd.DataFrame({"frame": range(5), "robot": robot, "flag": "ok",
                         "sigma_x": 1e-4, "sigma_y": 1e-4, "sigma_theta": sigma_theta,
                         "heading_flag": heading_flag})


def test_a_one_light_robot_says_it_has_no_heading():
    table = pd.concat([_marker_track("alpha", 2e-4, "ok"),
                       _marker_track("solo", np.nan, "missing")], ignore_index=True)
    line = _summary_line(table, "t.csv")
    assert "alpha 5 ok, heading measured in 5 (median sigma 0.20 mrad)" in line
    assert "solo 5 ok, no heading measured" in line
    assert "nan" not in line


def test_a_track_without_a_finite_sigma_prints_none():
    table = pd.DataFrame({"frame": range(3), "flag": ["ok", "missing", "ok"],
                          "sigma_x": [np.nan] * 3, "sigma_y": [np.nan] * 3})
    table.attrs["summary"] = {"flags": {"ok": 2, "missing": 1}}
    line = _summary_line(table, "t.csv")
    assert line == "vass track: 3 frames -> t.csv: 2 ok, 1 missing"
