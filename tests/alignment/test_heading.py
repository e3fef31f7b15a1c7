"""The odometry's heading error measured directly, when the track carries the robot's heading
(a two-light marker's ``theta``): against the simulator's own heading error."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.sim_tracks import CLOCK_OFFSET_S, marker_track_from_truth, track_from_truth

from vass.alignment import align
from vass.metrics import wrap_angle

#: The camera's heading noise (rad): two lights 0.25 m apart, 0.4 mm each, sqrt(2) 0.4 / 250.
HEADING_NOISE_RAD = 2.3e-3


def _track_with_heading(truth, seed=5):
    return marker_track_from_truth(truth, CLOCK_OFFSET_S, light_noise_m=0.5e-3,
                                   heading_noise_rad=HEADING_NOISE_RAD, seed=seed)


@pytest.fixture(scope="module")
def with_heading(sim_odometry_run):
    """The odometry run aligned with a marker track (2.3 mrad per frame)."""
    return align(_track_with_heading(sim_odometry_run.truth), sim_odometry_run)


def test_the_odometry_heading_error_is_measured_within_its_sigma(sim_odometry_run,
                                                                 with_heading):
    truth, log = sim_odometry_run.truth, sim_odometry_run.log
    result = with_heading
    report = result.report
    measured = report["odometry_heading_error"]
    # the truth: the log's heading minus the true one at the log's last row
    true_end = float(wrap_angle(log["theta"].iloc[-1]
                                - np.interp(log["t"].iloc[-1], truth["t"],
                                            np.unwrap(truth["theta"]))))
    assert abs(measured["end_rad"] - true_end) < 3 * measured["end_sigma_rad"]
    # over the run: the error series against the true one, up to the odometry frame's own
    # rotation uncertainty (the same for every row) and the camera's per-row noise
    aligned = result.aligned
    true_series = wrap_angle(np.interp(aligned["t_log"], log["t"], log["theta"])
                             - np.interp(aligned["t_log"], truth["t"], np.unwrap(truth["theta"])))
    difference = aligned["odometry_heading_error"].to_numpy() - true_series
    assert abs(np.mean(difference)) < 3 * result.report["uncertainty"]["rotation_rad"] + 1e-4
    assert np.std(difference) == pytest.approx(HEADING_NOISE_RAD, rel=0.15)
    # the simulated marker is mounted straight: no angle between the headings at the start
    assert abs(report["heading_offset_rad"]) < 3 * report["heading_offset_sigma_rad"]
    for cycle in report["cycles"]:
        assert np.isfinite(cycle["odometry_heading_error"]["rmse_rad"])


def test_a_track_without_heading_reports_none(sim_odometry_run):
    track = track_from_truth(sim_odometry_run.truth, CLOCK_OFFSET_S)
    report = align(track, sim_odometry_run).report
    assert "odometry_heading_error" not in report and "heading_offset_rad" not in report



def test_a_marker_mounted_at_an_angle_shows_as_the_heading_offset(sim_odometry_run):
    track = _track_with_heading(sim_odometry_run.truth)
    track["theta"] += 0.05  # the marker's front-back line 50 mrad off the robot's axis
    report = align(track, sim_odometry_run).report
    assert report["heading_offset_rad"] == pytest.approx(-0.05,
                                                         abs=3 * report["heading_offset_sigma_rad"])


def test_the_measured_heading_pins_the_odometry_frame_and_the_drift(sim_odometry_run,
                                                                    with_heading):
    from vass.alignment.validation import against_truth

    truth = sim_odometry_run.truth
    without = align(track_from_truth(truth, CLOCK_OFFSET_S), sim_odometry_run)
    checked = against_truth(with_heading, truth, clock_offset_s=CLOCK_OFFSET_S)
    sigma_with = with_heading.report["odometry_drift_end_sigma_m"]
    sigma_without = without.report["odometry_drift_end_sigma_m"]
    # positions alone leave the starting frame uncertain by a few mrad: a heading measured to
    # 2.3 mrad per frame at 30 fps pins it, and the drift's sigma shrinks (3.0 -> 1.4 mm here)
    assert sigma_with < 0.7 * sigma_without
    assert checked["drift_end_mm"]["error"] < 3 * 1000 * sigma_with
