"""A run longer than ``split_minutes`` is tracked as chunk tasks on the workers and stitched:
its track.csv and headline are those of the run tracked in one pass (issue 14, item 3)."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
from helpers.campaign_compare import assert_same_headline

import vass
from vass.formats.track_csv import write_track_csv

#: 2.4 s: the clips (4 s of run, 6.3 s of video) become three chunks.
SPLIT_MINUTES = 0.04
FPS = 30000 / 1001
RUNS = {"st-1": "st"}


def _campaign(path, clips):
    lines = ["name,video,log,calibration,controller,repetition"]
    for name, clip in RUNS.items():
        base = clips[clip]
        lines.append(f"{name},{base}/footage/video.mp4,{base}/run/log.csv,"
                     f"{base}/footage/camera.json,{clip},1")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_a_long_run_is_split_over_workers_and_equals_one_pass(footage, one_by_one, tmp_path):
    campaign = _campaign(tmp_path / "campaign.csv", footage.clips)
    summary = vass.batch(campaign, tmp_path / "out", workers=2, split_minutes=SPLIT_MINUTES,
                         figures=False, bag_format=None, report=False).summary
    assert list(summary["status"]) == ["ok"]
    assert_same_headline(summary, one_by_one.loc[list(RUNS)])
    for name, clip in RUNS.items():
        record = json.loads((tmp_path / "out" / "runs" / name / "run.json").read_text())
        assert record["chunks"] == math.ceil(record["frames"] / (SPLIT_MINUTES * 60 * FPS)) > 1
        video = footage.clips[clip] / "footage" / "video.mp4"
        one = vass.track(video, footage.clips[clip] / "footage" / "camera.json",
                         threads=False).table
        write_track_csv(one, tmp_path / f"{name}-one-pass.csv")
        expected = pd.read_csv(tmp_path / f"{name}-one-pass.csv")
        stitched = pd.read_csv(tmp_path / "out" / "runs" / name / "track.csv")
        assert list(stitched.columns) == list(expected.columns)
        assert (stitched["flag"] == expected["flag"]).all()
        for column in ("frame", "t", "u", "v", "x", "y", "sigma_x", "sigma_y"):
            np.testing.assert_allclose(stitched[column], expected[column], rtol=0, atol=1e-9,
                                       err_msg=f"{name} {column}")
