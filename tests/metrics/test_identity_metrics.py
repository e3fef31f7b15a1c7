"""Pose errors and identity swaps of a several-robot track against the truth."""

import numpy as np
import pandas as pd

from vass.metrics.identity import identity_swaps, robot_pose_errors


def _truth(frames=20):
    rows = []
    for k in range(frames):
        rows.append((k, "alpha", k * 0.1, 0.01 * k, 0.0, 0.0))
        rows.append((k, "beta", k * 0.1, 1.0 - 0.01 * k, 0.5, np.pi))
    return pd.DataFrame(rows, columns=["frame", "robot", "t", "x", "y", "theta"])


def _track(truth, swap=()):
    track = truth.copy()
    track["flag"] = "ok"
    track["heading_flag"] = "ok"
    track["sigma_theta"] = 1e-3
    for k in swap:  # the two robots' rows exchanged in frame k
        rows = track.index[track["frame"] == k]
        track.loc[rows, ["x", "y", "theta"]] = track.loc[rows[::-1], ["x", "y", "theta"]
                                                          ].to_numpy()
    return track


def test_a_faithful_track_has_no_error_and_no_swap():
    truth = _truth()
    track = _track(truth)
    track.loc[track["robot"] == "alpha", "x"] += 0.001
    errors = robot_pose_errors(track, truth)
    assert abs(errors["alpha"]["position_rms_m"] - 0.001) < 1e-12
    assert errors["beta"]["position_rms_m"] == 0.0
    assert identity_swaps(track, truth) == {"swap_events": 0, "swapped_frames": 0,
                                            "compared_frames": 40}


def test_swapped_frames_are_counted_as_one_event_per_robot():
    truth = _truth()
    swaps = identity_swaps(_track(truth, swap=(5, 6, 7)), truth)
    assert swaps["swap_events"] == 2  # each robot entered the swapped state once
    assert swaps["swapped_frames"] == 6


def test_names_map_identical_markers_to_their_robots():
    truth = _truth()
    track = _track(truth)
    track["robot"] = track["robot"].map({"alpha": "beta", "beta": "alpha"})
    assert identity_swaps(track, truth)["swapped_frames"] == 40
    named = identity_swaps(track, truth, names={"alpha": "beta", "beta": "alpha"})
    assert named["swapped_frames"] == 0
