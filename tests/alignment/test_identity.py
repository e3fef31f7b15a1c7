"""Robots with look-alike markers told apart by their logs (the joint fit's residuals)."""

from __future__ import annotations

import pandas as pd
import pytest
from helpers.sim_tracks import CLOCK_OFFSET_S, LED_OFFSET, track_from_truth

from vass.alignment.identity import MIN_MARGIN, assign_logs
from vass.cli.main import main
from vass.formats.track_csv import read_track
from vass_base.errors import InputError


@pytest.fixture(scope="module")
def two_runs(sim_odometry_run):
    import sim

    return {"alpha": sim_odometry_run,
            "beta": sim.simulate("pid", led_offset=LED_OFFSET, seed=0)}


@pytest.fixture(scope="module")
def two_robot_track(two_runs):
    """One track of both robots, named as a tracker would name identical markers."""
    parts = []
    for robot, run in (("robot 1", two_runs["alpha"]), ("robot 2", two_runs["beta"])):
        part = track_from_truth(run.truth, CLOCK_OFFSET_S)
        part.insert(2, "robot", robot)
        parts.append(part)
    return pd.concat(parts).sort_values(["frame", "robot"], kind="stable").reset_index(drop=True)


def test_each_robot_is_matched_to_its_own_log_with_a_wide_margin(two_robot_track, two_runs):
    logs = {"beta": two_runs["beta"], "alpha": two_runs["alpha"]}  # order does not matter
    result = assign_logs(two_robot_track, logs)
    assert result.pairs == {"robot 1": "alpha", "robot 2": "beta"}
    # the right log leaves ~1x the camera noise, the other run of the same path ~20x
    assert result.margin > 5 * MIN_MARGIN
    assert result.cost.loc["robot 1", "alpha"] < 2 < result.cost.loc["robot 1", "beta"]


def test_two_copies_of_one_log_are_refused_as_ambiguous(two_robot_track, two_runs):
    one_robot = two_robot_track[two_robot_track["robot"] == "robot 1"]
    with pytest.raises(InputError, match="cannot be told apart"):
        assign_logs(one_robot, {"a": two_runs["alpha"], "b": two_runs["alpha"]})


def test_a_track_of_several_robots_needs_a_robot_or_named_logs(two_robot_track):
    with pytest.raises(InputError, match="holds several robots"):
        read_track(two_robot_track)
    assert set(read_track(two_robot_track, robot="robot 2")["robot"]) == {"robot 2"}
    with pytest.raises(InputError, match="has no robot 'gamma'"):
        read_track(two_robot_track, robot="gamma")


def test_the_command_writes_a_report_per_log_and_the_assignment(tmp_path, two_robot_track,
                                                                two_runs, capsys):
    import json

    import sim

    two_robot_track.to_csv(tmp_path / "track.csv", index=False)
    for name, run in two_runs.items():
        sim.write_run(run, tmp_path / name)
    status = main(["align", str(tmp_path / "track.csv"),
                   f"alpha={tmp_path / 'alpha' / 'log.csv'}",
                   f"beta={tmp_path / 'beta' / 'log.csv'}",
                   "-o", str(tmp_path / "rep"), "--no-figures", "--bag", "none"])
    assert status == 0
    out = capsys.readouterr().out
    assert "robot 1 -> alpha" in out and "robot 2 -> beta" in out
    assignment = json.loads((tmp_path / "rep" / "assignment.json").read_text())
    assert assignment["pairs"] == {"robot 1": "alpha", "robot 2": "beta"}
    for name in ("alpha", "beta"):
        report = json.loads((tmp_path / "rep" / name / "alignment.json").read_text())
        assert report["reliable"] is True
