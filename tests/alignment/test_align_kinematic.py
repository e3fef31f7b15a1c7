"""The alignment end to end on a kinematic run of our own (tests/helpers/kinematic.py): a log
shifted in time by seconds and moved by an arbitrary SE(2), a camera track with 0.5 mm noise.

Tolerances: the issue's targets (offset 2 ms, lever arm and ATE 2 mm), and where the estimate
carries an uncertainty, also a bound in units of it.  With 0.5 mm of noise on ~1200 rows the
fit's own sigma is ~0.3 ms and ~0.1 mm, so the targets are met with a wide margin and a failure
means a bias, not bad luck.
"""

from __future__ import annotations

import numpy as np
import pytest

from vass.alignment import AlignmentWarning, align
from vass_base.errors import InputError

OFFSET = 3.217                  # video time = robot time + OFFSET
LOG_SHIFT = 12.5                # the log's clock starts 12.5 s "late": offset seen = OFFSET - 12.5
FRAME = (0.7, (1.5, -2.0))      # the log's frame: rotated 0.7 rad and moved


@pytest.fixture(scope="module")
def run(kinematic):
    return kinematic.kinematic_run(duration=40.0, clock_offset_s=OFFSET, log_frame=FRAME,
                                   log_time_origin=LOG_SHIFT)


@pytest.fixture(scope="module")
def result(run):
    return align(run.track, run.log)


def test_offset_transform_and_lever_arm(run, result):
    expected_offset = OFFSET - LOG_SHIFT
    sigma = result.report["time_offset_sigma_s"]
    assert 0 < sigma < 1e-3
    assert abs(result.time_offset_s - expected_offset) < min(2e-3, 5 * sigma)
    # camera = T + R(phi) log: the inverse of the frame the log was moved by
    assert result.rotation_rad == pytest.approx(-FRAME[0], abs=1e-3)
    expected_t = -np.array([np.cos(-0.7) * 1.5 - np.sin(-0.7) * -2.0,
                            np.sin(-0.7) * 1.5 + np.cos(-0.7) * -2.0])
    np.testing.assert_allclose(result.translation_m, expected_t, atol=1e-3)
    np.testing.assert_allclose(result.lever_arm_m, run.lever_arm, atol=2e-3)
    # ATE of a perfect log = the camera's noise: 0.5 mm per axis -> 0.71 mm RMS norm
    assert result.ate_rmse_m == pytest.approx(0.5e-3 * np.sqrt(2), rel=0.1)
    assert result.report["odometry_model"]["name"] == "rigid"  # BIC: nothing to model


def test_epoch_clock_gives_the_same_alignment(kinematic, result):
    epoch = 1_700_000_000.0
    run = kinematic.kinematic_run(duration=40.0, clock_offset_s=OFFSET, log_frame=FRAME,
                                  log_time_origin=LOG_SHIFT + epoch)
    other = align(run.track, run.log)
    # epoch seconds in float64 resolve 0.24 us; everything else is relative to the log's start
    assert other.time_offset_s - result.time_offset_s == pytest.approx(-epoch, abs=2e-6)
    assert other.rotation_rad == pytest.approx(result.rotation_rad, abs=1e-6)
    assert other.ate_rmse_m == pytest.approx(result.ate_rmse_m, rel=1e-4)


def test_outliers_do_not_move_the_robust_fit(kinematic, run):
    rng = np.random.default_rng(7)
    track = run.track.copy()
    ok = np.flatnonzero(track["flag"] == "ok")
    bad = rng.choice(ok, size=len(ok) // 30, replace=False)  # 3 % reflections, 5-20 cm off
    angle = rng.uniform(0, 2 * np.pi, len(bad))
    dist = rng.uniform(0.05, 0.20, len(bad))
    track.loc[bad, "x"] += dist * np.cos(angle)
    track.loc[bad, "y"] += dist * np.sin(angle)
    robust = align(track, run.log, odometry_model="rigid")
    plain = align(track, run.log, odometry_model="rigid", robust=False)
    err = lambda r: np.hypot(*(np.array(r.lever_arm_m) - run.lever_arm))  # noqa: E731
    assert abs(robust.time_offset_s - (OFFSET - LOG_SHIFT)) < 2e-3
    assert err(robust) < 2e-3
    assert err(plain) > err(robust)  # least squares alone is pulled by the reflections
    assert robust.report["rows"]["outliers"] >= len(bad)


def test_fixed_offset_is_kept_and_checked(run, result):
    given = OFFSET - LOG_SHIFT
    fixed = align(run.track, run.log, time_offset_s=given)
    assert fixed.time_offset_s == given and fixed.report["time_offset_fixed"]
    assert fixed.search is None
    assert fixed.ate_rmse_m == pytest.approx(result.ate_rmse_m, rel=0.05)
    # the refinement curve still shows where the data would put the offset
    assert abs(fixed.report["offset_search"]["spatial_minimum_minus_estimate_s"]) < 2e-3
    with pytest.raises(InputError, match="does not overlap the track"):
        align(run.track, run.log, time_offset_s=given + 1000.0)


def test_log_of_another_part_of_the_run_is_refused(kinematic):
    run = kinematic.kinematic_run(duration=60.0, clock_offset_s=OFFSET)
    log = run.log[run.log["t"] < 22.0]                       # robot time 0-22 s
    track = run.track[(run.track["t"] - OFFSET) > 35.0]      # robot time 35-60 s
    with pytest.raises(InputError, match="does not match|matches the video's nowhere"):
        align(track, log)


def test_millimetres_are_detected_and_units_fix_them(run):
    log = run.log.copy()
    for col in ("x", "y", "x_r", "y_r"):
        log[col] *= 1000.0
    with pytest.raises(InputError, match="look like mm.*their unit \\(mm\\)"):
        align(run.track, log)
    fixed = align(run.track, log, units="mm")
    assert fixed.ate_rmse_m < 1e-3


def test_a_log_without_heading_aligns_without_lever_arm(run):
    with pytest.warns(AlignmentWarning, match="no heading"):  # the one warning channel
        res = align(run.track, run.log.drop(columns="theta"))
    assert res.lever_arm_m == (0.0, 0.0)
    assert any("no heading" in w for w in res.warnings)  # and the report keeps it
    # the unmodelled 65 mm lever arm now shows in the ATE, up to its size
    assert 5e-3 < res.ate_rmse_m < np.hypot(*run.lever_arm)


def test_clock_drift_is_estimated_when_asked(kinematic):
    run = kinematic.kinematic_run(duration=75.0, clock_offset_s=OFFSET, clock_drift_ppm=40.0,
                                  log_frame=FRAME)
    res = align(run.track, run.log, fit_drift=True, odometry_model="rigid")
    sigma = res.report["uncertainty"]["clock_drift_ppm"]
    assert res.report["clock_drift_fitted"] and 0 < sigma < 10
    assert res.clock_drift_ppm == pytest.approx(40.0, abs=max(5 * sigma, 5.0))
    assert abs(res.time_offset_s - OFFSET) < 2e-3


def test_reported_offset_uncertainty_matches_the_scatter(kinematic):
    # eight noise draws of one run: the scatter of the offset error against the fit's sigma.
    # With 8 draws the sample std is within a factor ~1.6 of the truth 90 % of the time
    errors, sigmas = [], []
    for seed in range(8):
        run = kinematic.kinematic_run(duration=30.0, clock_offset_s=OFFSET, seed=100 + seed)
        res = align(run.track, run.log, odometry_model="rigid")
        errors.append(res.time_offset_s - OFFSET)
        sigmas.append(res.report["time_offset_sigma_s"])
    ratio = np.sqrt(np.mean(np.square(errors))) / np.mean(sigmas)
    assert 0.4 < ratio < 2.0, (errors, sigmas)


def test_scale_is_fitted_with_sim2_and_warned_about_without(kinematic):
    run = kinematic.kinematic_run(duration=40.0, clock_offset_s=OFFSET)
    log = run.log.copy()
    log[["x", "y", "x_r", "y_r"]] *= 1.08  # a wheel radius 8 % too large (warned above 5 %)
    rigid = align(run.track, log, odometry_model="rigid")
    assert any("1.080 times the camera's" in w for w in rigid.warnings), rigid.warnings
    sim2 = align(run.track, log, odometry_model="rigid", fit_scale=True)
    assert sim2.report["transform"] == "Sim(2)"
    # camera = s R log: s = 1 / 1.08; its sigma on 1200 rows of 0.5 mm is ~1e-5
    assert sim2.scale == pytest.approx(1 / 1.08, abs=2e-4)
    assert sim2.ate_rmse_m < 1e-3 < rigid.ate_rmse_m


@pytest.mark.parametrize("fmt, name", [("ros1", "gt.bag"), ("ros2", "gt")])
def test_ground_truth_bag_reads_back(tmp_path, result, fmt, name):
    from vass.formats import write_ground_truth_bag
    from vass.logs import read_log

    path = write_ground_truth_bag(result.aligned, tmp_path / name, fmt=fmt,
                                  time_offset_s=result.time_offset_s,
                                  log_t0=float(result.log.table["t"].iloc[0]))
    back = read_log(path)
    np.testing.assert_allclose(back.table[["x", "y"]],
                               result.aligned[["camera_x", "camera_y"]], atol=1e-12)
    np.testing.assert_allclose(back.table["t"], result.aligned["t_log"], atol=1e-6)
    # writing again replaces the bag whole (rosbags itself refuses existing paths)
    write_ground_truth_bag(result.aligned.iloc[:100], tmp_path / name, fmt=fmt)
    assert len(read_log(path).table) == 100
