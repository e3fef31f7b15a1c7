"""A marker track's heading in the alignment's outputs: the RPE in rotation, the orientation in
camera.tum and the ROS bag, evo's full-pose APE on the exported files, only measured headings in
the fit, a zero lever arm, and the choice of one robot of several."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from helpers.sim_tracks import CLOCK_OFFSET_S, marker_track_from_truth

from vass.alignment import AlignOptions, align, align_files
from vass.metrics import wrap_angle

#: Each light of the marker measured to 0.4 mm per axis: 2.3 mrad of heading noise per frame.
LIGHT_NOISE_M = 0.4e-3


@pytest.fixture(scope="module")
def marker_track(sim_odometry_run):
    return marker_track_from_truth(sim_odometry_run.truth, CLOCK_OFFSET_S,
                                   light_noise_m=LIGHT_NOISE_M, seed=7)


@pytest.fixture(scope="module")
def marker_report(tmp_path_factory, odometry_folder, marker_track):
    """The report folder of the odometry run aligned with a marker track."""
    folder = tmp_path_factory.mktemp("marker_report")
    marker_track.to_csv(folder / "track.csv", index=False)
    out = folder / "report"
    # the exports do not depend on the knots of the fit that uses the heading: coarse ones
    # (the positions-only fit's) keep this fixture at a few seconds (test_heading.py and
    # benchmarks/bench_heading.py measure the default's accuracy)
    result = align_files(folder / "track.csv", odometry_folder / "log.csv", out,
                         meta=odometry_folder / "meta.json",
                         options=AlignOptions(measured_heading_knot_s=5.0, distance_knot_s=0.0))
    return out, result


def _tum(path):
    return np.loadtxt(path, comments="#")


def test_evo_full_pose_ape_on_the_exported_files_equals_the_report(marker_report):
    # evo is a test dependency (pyproject [test]): its absence is a failure, not a skip
    from evo.core import metrics, sync
    from evo.tools import file_interface

    out, result = marker_report
    pose_ape = json.loads((out / "alignment.json").read_text())["pose_ape"]
    ref = file_interface.read_tum_trajectory_file(str(out / "camera.tum"))
    est = file_interface.read_tum_trajectory_file(str(out / "log_aligned.tum"))
    ref, est = sync.associate_trajectories(ref, est)
    assert ref.num_poses == pose_ape["rows"] == len(result.aligned)

    def evo_rmse(relation):
        ape = metrics.APE(relation)
        ape.process_data((ref, est))
        return ape.get_statistic(metrics.StatisticsType.rmse)

    relation = metrics.PoseRelation
    # the files hold 9 decimals (1 nm, 1e-9 of a quaternion): equality to 1e-7 is exact up to
    # the text
    assert evo_rmse(relation.translation_part) == pytest.approx(result.ate_rmse_m, abs=1e-7)
    assert evo_rmse(relation.full_transformation) == pytest.approx(pose_ape["full_rmse"],
                                                                   abs=1e-7)
    assert evo_rmse(relation.rotation_angle_rad) == pytest.approx(pose_ape["angle_rmse_rad"],
                                                                  abs=1e-7)
    assert evo_rmse(relation.rotation_part) == pytest.approx(pose_ape["rotation_part_rmse"],
                                                             abs=1e-7)
    # the rotation really is there: the odometry's heading drifts by ~0.2 rad over the run
    assert pose_ape["angle_rmse_rad"] > 0.01


def test_both_tum_files_carry_the_heading_in_the_same_frame(marker_report, marker_track):
    out, result = marker_report
    camera, log = _tum(out / "camera.tum"), _tum(out / "log_aligned.tum")
    yaw_camera = 2.0 * np.arctan2(camera[:, 6], camera[:, 7])
    yaw_log = 2.0 * np.arctan2(log[:, 6], log[:, 7])
    frames = result.aligned["frame"].to_numpy()
    truth_theta = marker_track.set_index("frame").loc[frames, "theta"].to_numpy()
    np.testing.assert_allclose(wrap_angle(yaw_camera - truth_theta), 0.0, atol=1e-8)
    # the log's heading in the best-fit (ATE) frame, as its positions are
    report = result.report
    log_theta = np.interp(result.aligned["t_log"], result.log.table["t"],
                          result.log.table["theta"])
    # (the pipeline interpolates the 100 Hz log with a spline, the test with straight lines:
    # they differ by tens of urad where the robot turns hardest)
    np.testing.assert_allclose(wrap_angle(yaw_log - log_theta - report["rotation_rad"]), 0.0,
                               atol=1e-4)
    # taken back to the frame the odometry started in, it meets the camera's over the first
    # second, where the odometry has drifted by a few mrad at most (two headings in different
    # frames or conventions would differ by the frames' angle instead: ~0.1 rad here)
    first = result.aligned["t_log"].to_numpy() < result.aligned["t_log"].iloc[0] + 1.0
    start_frame = yaw_log - report["rotation_rad"] + report["odometry_frame"]["rotation_rad"]
    assert abs(report["rotation_rad"] - report["odometry_frame"]["rotation_rad"]) > 0.05
    assert np.sqrt(np.mean(wrap_angle(start_frame - yaw_camera)[first] ** 2)) < 0.01
    np.testing.assert_allclose(camera[:, 3:6], 0.0)  # planar: z, qx, qy


def test_the_ground_truth_bag_carries_the_orientation(marker_report):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    out, result = marker_report
    yaw, variance = [], []
    with AnyReader([out / "camera_ground_truth"],
                   default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        for connection, _, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            q = msg.pose.pose.orientation
            assert q.x == 0.0 and q.y == 0.0
            yaw.append(2.0 * np.arctan2(q.z, q.w))
            variance.append(msg.pose.covariance[35])
    aligned = result.aligned
    np.testing.assert_allclose(wrap_angle(np.array(yaw) - aligned["camera_theta"]), 0.0,
                               atol=1e-12)
    np.testing.assert_allclose(variance, aligned["camera_sigma_theta"] ** 2, rtol=1e-12)


def test_the_heading_figure_comes_with_a_measured_heading(marker_report, odometry_report):
    assert (marker_report[0] / "heading.png").stat().st_size > 10_000
    assert not (odometry_report[0] / "heading.png").exists()


def test_a_single_led_track_exports_the_identity_orientation(odometry_report):
    out, _ = odometry_report
    camera = _tum(out / "camera.tum")
    np.testing.assert_array_equal(camera[:, 6:8], np.tile([0.0, 1.0], (len(camera), 1)))
    report = json.loads((out / "alignment.json").read_text())
    assert "rpe_rotation" not in report and "pose_ape" not in report


def test_the_rotation_rpe_against_the_simulator(marker_report, sim_odometry_run):
    _, result = marker_report
    rpe = result.report["rpe_rotation"]
    log, truth = sim_odometry_run.log, sim_odometry_run.truth
    aligned = result.aligned
    t_log = aligned["t_log"].to_numpy()
    true_error = (np.interp(t_log, log["t"], log["theta"])
                  - np.interp(t_log, truth["t"], np.unwrap(truth["theta"])))
    video_t = aligned["t"].to_numpy()
    for window in rpe["time_s"]:
        # the odometry's true heading-error growth over the window, from the simulator
        j = np.searchsorted(video_t, video_t + window["window"])
        keep = j < len(video_t)
        growth = true_error[j[keep]] - true_error[np.flatnonzero(keep)]
        true_rmse = float(np.sqrt(np.mean(growth ** 2)))
        # what the camera adds: two rows' heading noise, sqrt(2) x 2.3 mrad per pair,
        # in quadrature with the true growth
        noise = np.sqrt(2.0) * marker_report[1].aligned["camera_sigma_theta"].iloc[0]
        assert window["rmse_rad"] == pytest.approx(np.hypot(true_rmse, noise), rel=0.1)
        assert window["rmse_deg"] == pytest.approx(np.degrees(window["rmse_rad"]))
        assert window["pairs"] == int(keep.sum())
    assert [w["window"] for w in rpe["distance_m"]] == [0.25, 0.5, 1.0, 2.0]


def test_a_marker_track_has_no_lever_arm_to_estimate(marker_report, marker_track,
                                                     sim_odometry_run):
    _, result = marker_report
    assert result.lever_arm_m == (0.0, 0.0)
    assert not result.report["lever_arm_fitted"]
    assert "lever_x_m" not in result.report["uncertainty"] or \
        result.report["uncertainty"]["lever_arm_m"] == [0.0, 0.0]
    given = align(marker_track, sim_odometry_run, lever_arm=(0.01, 0.0),
                  odometry_model="rigid")
    assert given.lever_arm_m == (0.01, 0.0)


def test_only_measured_headings_enter_the_fit(marker_track, sim_odometry_run):
    predicted = marker_track.copy()
    block = (predicted["t"] > 20.0) & (predicted["t"] < 30.0)
    predicted.loc[block, "heading_flag"] = "predicted"
    predicted.loc[block, "theta"] += 0.3  # a prediction gone wrong: must not be used
    without = marker_track.copy()
    without.loc[block, "theta"] = np.nan
    # the rigid model (fast): its fit takes the measured headings as the skid model's does
    a = align(predicted, sim_odometry_run, odometry_model="rigid")
    b = align(without, sim_odometry_run, odometry_model="rigid")
    assert a.report["heading_rows"]["not_measured"] == int(block.sum())
    assert a.report["odometry_frame"]["rotation_rad"] == pytest.approx(
        b.report["odometry_frame"]["rotation_rad"], abs=1e-9)
    assert a.odometry_drift_end_m == pytest.approx(b.odometry_drift_end_m, abs=1e-9)
    assert np.isnan(a.aligned.loc[a.aligned["t"].between(20.5, 29.5),
                                  "odometry_heading_error"]).all()
    # the export keeps what the track says there (its prediction), flagged as not measured
    rows = a.aligned["t"].between(20.5, 29.5)
    assert not a.aligned.loc[rows, "heading_measured"].any()


def test_several_robots_need_one_named(tmp_path, odometry_folder, marker_track, capsys):
    from vass.cli.main import main

    beta = marker_track.copy()
    beta["robot"] = "beta"
    beta["x"] += 1.0
    two = pd.concat([marker_track, beta]).sort_values(["t", "robot"], kind="stable")
    two.to_csv(tmp_path / "track.csv", index=False)
    log = odometry_folder / "log.csv"
    out = tmp_path / "report"
    assert main(["align", str(tmp_path / "track.csv"), str(log), "-o", str(out), "--quiet",
                 "--no-figures", "--bag", "none"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vass: error: "), lines
    assert "alpha, beta" in lines[0] and "--robot NAME" in lines[0] and "NAME=LOG" in lines[0]
    assert not out.exists()
    assert main(["align", str(tmp_path / "track.csv"), str(log), "-o", str(out), "--quiet",
                 "--no-figures", "--bag", "none", "--robot", "alpha",
                 "--odometry-model", "rigid"]) == 0
    report = json.loads((out / "alignment.json").read_text())
    assert report["heading_rows"]["measured"] > 2000


def test_several_robots_error_names_them_and_the_way_out(marker_track, sim_odometry_run):
    from vass_base.errors import InputError

    beta = marker_track.assign(robot="beta")
    two = pd.concat([marker_track, beta]).sort_values(["t", "robot"], kind="stable")
    with pytest.raises(InputError) as info:
        align(two, sim_odometry_run)
    message = str(info.value)  # the library names its parameter, not the command's flag
    assert "alpha, beta" in message and "robot=NAME" in message and "assign_logs" in message
    assert "--" not in message and "\n" not in message


def test_the_command_line_summary_says_the_heading_error(marker_report, odometry_report):
    from vass.cli.align import summary

    _, result = marker_report
    he = result.report["odometry_heading_error"]
    line = next(line for line in summary(result.report, "out").splitlines()
                if line.startswith("heading"))
    assert f"{1000 * he['end_rad']:.2f}" in line and "RPE" in line
    assert not any(line.startswith("heading")
                   for line in summary(odometry_report[1].report, "out").splitlines())
