"""A campaign whose calibration column is a lit grid image: calibrated once per distinct file
(and starting camera), its failure recorded against every run that needs it."""

from __future__ import annotations

import pytest
from helpers.render_cache import CLI_RENDER, cached_folder

import vass
from vass.cli.main import main


def _grid_campaign(path, clip, names):
    rows = [f"{n},{clip}/footage/video.mp4,{clip}/run/log.csv,{clip}/footage/grid.png,"
            f"{clip}/footage/camera.json,host" for n in names]
    path.write_text("name,video,log,calibration,camera,controller\n" + "\n".join(rows) + "\n")
    return path


def test_a_grid_that_cannot_be_calibrated_fails_its_runs_only(footage, tmp_path):
    # at a quarter of 2.7K the 19 mm tape is 2 px wide: too thin to find (vass calibrate says so)
    campaign = _grid_campaign(tmp_path / "campaign.csv", footage.clips["host"], ["a", "b"])
    summary = vass.batch(campaign, tmp_path / "out", workers=1, report=False).summary
    assert list(summary["status"]) == ["failed", "failed"]
    reasons = set(summary["reason"])
    assert len(reasons) == 1
    (reason,) = reasons
    assert reason.startswith("calibration of 'grid.png' failed: no floor grid found")
    assert not list((tmp_path / "out" / "calibrations").rglob("calib.json"))


def _film(clip):
    """A 4 s HOST run (``run/``) filmed at half size (``footage/``, with its grid.png)."""
    assert main(["simulate", "--controller", "host", "--duration", "4", "-o",
                 str(clip / "run"), "--quiet"]) == 0
    assert main(["render", str(clip / "run"), "--scale", "2", "-o",
                 str(clip / "footage" / "video.mp4"), "--quiet"]) == 0


@pytest.mark.slow
def test_two_runs_share_one_calibration_of_their_grid(tmp_path, render_cache):
    clip = cached_folder(render_cache, "batch-grid-clip", _film, tmp_path / "clip",
                         files=CLI_RENDER)
    campaign = _grid_campaign(tmp_path / "campaign.csv", clip, ["a", "b"])
    summary = vass.batch(campaign, tmp_path / "out", workers=2, report=False).summary
    assert list(summary["status"]) == ["ok", "ok"], summary["reason"].tolist()
    calibrations = list((tmp_path / "out" / "calibrations").rglob("calib.json"))
    assert len(calibrations) == 1
    # the same video through the same calibration: the same numbers
    assert summary["ate_rmse_m"].iloc[0] == summary["ate_rmse_m"].iloc[1]
    # positions through the fitted camera, not the true one: ATE of the odometry stays at the
    # millimetres the true camera gives (a few mm of drift over 4 s)
    assert summary["ate_rmse_m"].iloc[0] < 0.01
