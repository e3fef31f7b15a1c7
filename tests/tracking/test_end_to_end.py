"""The whole chain on the renderer's full-size footage: simulate, render, calibrate, track.

One session-scoped render (slow): the HOST paper run's first 7 s of video at 2704x1520, default
noise, blur, rolling shutter and tilted camera, LED at 0.3 m, with the static reflection, the
second light, and an occlusion; calibrated by ``vass calibrate`` from the render's grid.png.
The video starts 2.3 s before the robot does, so the LED first stands still (acquisition must
wait for it to move), then accelerates away from its start.  The whole run's figures come from
``benchmarks/bench_track.py`` and are in ``docs/tracking.md``.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from helpers.render_cache import CLI_RENDER, cached_folder

from vass.cli.main import main

OCCLUSION = (2.0, 2.5)  # robot time (s)
# the first test makes the footage (7 s of 2.7K rendered, calibrated and tracked)
pytestmark = pytest.mark.timeout(600)


def _render(folder):
    """The simulated run (``run/``) and its footage (``render/``)."""
    assert main(["simulate", "--controller", "host", "-o", str(folder / "run"), "--quiet"]) == 0
    assert main(["render", str(folder / "run"), "--duration", "7", "--reflection",
                 "--second-light", "--occlude", f"{OCCLUSION[0]}:{OCCLUSION[1]}", "-o",
                 str(folder / "render" / "video.mp4"), "--quiet"]) == 0


@pytest.fixture(scope="session")
def footage(tmp_path_factory, render_cache):
    folder = cached_folder(render_cache, "tracking-e2e", _render,
                           tmp_path_factory.mktemp("e2e") / "e2e", files=CLI_RENDER)
    run, video = folder / "run", folder / "render" / "video.mp4"
    calib = folder / "calib.json"
    assert main(["calibrate", str(video.parent / "grid.png"), "-o", str(calib), "--quiet",
                 "--no-plot"]) == 0
    track = folder / "track.csv"
    shot = folder / "shot.png"
    assert main(["track", str(video), "--calib", str(calib), "-o", str(track), "--quiet",
                 "--action-shot", str(shot), "--log", str(run / "log.csv"),
                 "--clock-offset", str(json.loads((video.parent / "render.json").read_text())
                                       ["clock_offset_s"])]) == 0
    table = pd.read_csv(track)
    truth_px = pd.read_csv(video.parent / "truth_px.csv")
    merged = table.merge(truth_px, on="frame", suffixes=("", "_true"))
    return {"folder": folder, "run": run, "video": video, "calib": calib, "track": merged,
            "render": json.loads((video.parent / "render.json").read_text()), "shot": shot}


def _lattice_aligned(xy, truth_xy, spacing=0.2):
    """The calibration's floor frame may differ from the world's by a multiple of 90 degrees
    and a lattice translation (its origin is a grid intersection of its choice): remove only
    that."""
    best, best_rms = None, np.inf
    for k in range(4):
        c, s = np.cos(k * np.pi / 2), np.sin(k * np.pi / 2)
        rotated = xy @ np.array([[c, s], [-s, c]])
        moved = rotated + np.round(np.nanmedian(truth_xy - rotated, axis=0) / spacing) * spacing
        rms = np.sqrt(np.nanmean(np.sum((moved - truth_xy) ** 2, axis=1)))
        if rms < best_rms:
            best, best_rms = moved, rms
    return best


def _fully_hidden(m):
    """Rows whose whole exposure fell inside the occlusion (no light of the LED at all)."""
    half = 0.5 * 1001 / 30000
    return (m.robot_t - half >= OCCLUSION[0]) & (m.robot_t + half <= OCCLUSION[1])


@pytest.mark.slow
def test_every_visible_frame_is_found_and_the_occlusion_is_missing(footage):
    m = footage["track"]
    visible = m.visible == 1
    assert len(m) == footage["render"]["frames"]
    assert (m.flag[visible] != "missing").all()
    assert (m.flag[_fully_hidden(m)] == "missing").all()
    # A row hidden at mid-exposure but lit for part of it shows a dimmed spot: flagged, not ok.
    assert (m.flag[~visible] != "ok").all()
    assert 12 <= _fully_hidden(m).sum() <= (~visible).sum() <= 17
    # Besides the occlusion's two edge rows, nothing is in doubt.
    assert (m.flag == "ambiguous").sum() <= 2


@pytest.mark.slow
def test_never_on_the_reflection_or_the_second_light(footage):
    m = footage["track"]
    found = m[m.flag != "missing"]
    # The distractors are > 0.5 m (250 px) from the LED's path, and an edge row's centre is
    # off by at most half the blur streak (~2.3 px): any row on a distractor would be far off.
    assert np.hypot(found.u - found.u_true, found.v - found.v_true).max() < 5.0


@pytest.mark.slow
def test_pixel_error_against_truth_px_is_under_a_tenth_of_a_pixel(footage):
    m = footage["track"]
    ok = m[m.flag == "ok"]
    error = np.hypot(ok.u - ok.u_true, ok.v - ok.v_true)
    # Issue 5: <= 0.1 px RMS.  Measured on this clip and on the whole run: ~0.04 px.
    assert np.sqrt(np.mean(error ** 2)) <= 0.1
    # The whole run's worst is 0.14 px; an occlusion edge row whose cut is too short to show
    # in its light can be off by up to ~0.3 px (docs/tracking.md).
    assert error.max() < 0.35


@pytest.mark.slow
def test_capture_times_are_right_to_a_tenth_of_a_millisecond(footage):
    ok = footage["track"][footage["track"].flag == "ok"]
    # The bar; the row error (< 0.3 px of 1520 rows over 15 ms) allows ~3 us.
    assert np.abs(ok.t - ok.t_true).max() < 1e-4


@pytest.mark.slow
def test_positions_against_truth_csv_after_calibration(footage):
    m = footage["track"]
    ok = m.flag == "ok"
    truth = pd.read_csv(footage["run"] / "truth.csv")
    robot_t = (m.t - footage["render"]["clock_offset_s"]) / (
        1 + 1e-6 * footage["render"]["clock_drift_ppm"])
    truth_xy = np.stack([np.interp(robot_t, truth.t, truth.led_x),
                         np.interp(robot_t, truth.t, truth.led_y)], axis=1)
    xy = _lattice_aligned(m[["x", "y"]].to_numpy(), truth_xy)
    error = np.hypot(*(xy - truth_xy).T)[ok]
    # Issue 5: <= 1 mm RMS and <= 5 mm max against the truth, through vass calibrate's fit
    # (whose focal length / height trade-off dominates: ~0.5 mm measured over the whole run).
    assert np.sqrt(np.mean(error ** 2)) <= 1e-3
    assert error.max() <= 5e-3
    # The stated sigma covers the error: calib.json's own predicted error on the LED plane
    # is in it, so the normalised error is below 1, not far above it.
    d = (xy - truth_xy)[ok]
    z = np.concatenate([d[:, 0] / m.sigma_x[ok], d[:, 1] / m.sigma_y[ok]])
    assert np.sqrt(np.mean(z ** 2)) < 1.5


@pytest.mark.slow
def test_action_shot_is_written(footage):
    import cv2

    image = cv2.imread(str(footage["shot"]))
    assert image is not None and min(image.shape[:2]) > 800
