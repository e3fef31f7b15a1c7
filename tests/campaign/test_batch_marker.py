"""A campaign row with a marker file: the robot's pose tracked from its lights, aligned with its
heading, the heading figures in the summary."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from helpers.render_cache import CLI_RENDER, cached_folder

import vass
from vass.cli.main import main


def _film(folder):
    """The two-robot scene (``scene/``) and its footage at half of 2.7K (``footage/``).

    What is checked is the campaign's handling of a marker row (one robot's lights out of two
    robots in view, its heading aligned, the heading columns in the summary), not accuracy:
    half size keeps every light a clipped core with a coloured halo (the colours are told
    apart there as at 2.7K) at a quarter of the pixels to render and decode.  It is also where
    a one-robot marker file once took the other robot's lights for its own (their colours,
    measured right, were called unknown for want of green and white in the file).
    """
    assert main(["simulate", "--scene", "two-robots", "--duration", "6", "-o",
                 str(folder / "scene"), "--quiet"]) == 0
    assert main(["render", str(folder / "scene"), "--scale", "2", "-o",
                 str(folder / "footage" / "video.mp4"), "--quiet"]) == 0


@pytest.mark.slow
@pytest.mark.timeout(900)  # 6 s of two-robot footage at half of 2.7K rendered and tracked
def test_a_marker_run_is_tracked_with_its_lights_and_aligned_with_its_heading(tmp_path,
                                                                            render_cache):
    cached_folder(render_cache, "batch-marker-scene", _film, tmp_path / "filmed",
                  files=CLI_RENDER)
    scene, video = tmp_path / "filmed" / "scene", tmp_path / "filmed" / "footage" / "video.mp4"
    markers = json.loads((scene / "marker.json").read_text())
    alpha = {"robots": [r for r in markers["robots"] if r["name"] == "alpha"]}
    (tmp_path / "alpha.json").write_text(json.dumps(alpha))
    campaign = tmp_path / "campaign.csv"
    campaign.write_text("name,video,log,calibration,marker,robot\n"
                        f"alpha,{video},{scene / 'alpha' / 'log.csv'},"
                        f"{video.parent / 'camera.json'},{tmp_path / 'alpha.json'},alpha\n")
    summary = vass.batch(campaign, tmp_path / "out", workers=1, figures=False, bag_format=None,
                         report=False).summary
    row = summary.iloc[0]
    assert row["status"] == "ok", row.get("reason")
    run = tmp_path / "out" / "runs" / "alpha"
    track = pd.read_csv(run / "track.csv")
    assert set(track["robot"]) == {"alpha"}  # beta's green and white lights are not alpha's
    assert (track["heading_flag"] == "ok").mean() > 0.95
    assert (run / "lights.csv").is_file()
    report = json.loads((run / "alignment.json").read_text())
    assert report["reliable"] is True, report["reliability_notes"]
    assert "odometry_heading_error" in report
    assert any("heading" in column for column in summary.columns)
