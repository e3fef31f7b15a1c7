"""Tracking robots by their two-light markers, on small synthetic colour clips with known truth.

The clips (:mod:`helpers.marker_clips`) are 640 x 360 through a pinhole camera 3 m up (222 px
per metre on the lights' plane), lights 0.25 m apart (55 px).  A centre measured to ~0.025 px
is 0.11 mm on the floor, so a heading from two such lights is good to about
sqrt(2) 0.11 / 250 = 0.6 mrad per frame; the tests hold the tracker to its own reported sigmas
(the errors' RMS within a factor 2 of the median sigma: honest, not flattering) and to the
physical figures above with that margin.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from helpers import synthetic
from helpers.marker_clips import (
    MarkerClip,
    circle_pose,
    line_pose,
    render_clip,
    size_marker,
    two_robot_marker,
)

import vass
from vass.detection.chroma import HaloChroma, colour_of
from vass.geometry import wrap_angle
from vass.markers import marker_set_from_dict
from vass_base.marker_file import marker_set_to_dict


def _wrap(angle):
    return wrap_angle(angle)


def _calibration():
    return synthetic.camera(640, 360, focal=600.0)


@pytest.fixture(scope="module")
def two_robots(tmp_path_factory):
    """Two robots with distinct markers on circles; alpha's rear light hidden for a while."""
    folder = tmp_path_factory.mktemp("two_robots")
    calib = _calibration()
    marker = two_robot_marker()
    clip = MarkerClip(calib, marker, {"alpha": circle_pose((-0.7, 0.0), 0.4, 0.3, 0.0, 1.0),
                                       "beta": circle_pose((0.7, 0.0), 0.4, 0.3, np.pi, -1.0)},
                      frames=70, hidden={("alpha", 1): (30, 42)})
    lights_truth, poses_truth = render_clip(clip, folder / "clip.mp4")
    result = vass.track(folder / "clip.mp4", calib, marker=marker)
    return result.table, result.lights, lights_truth, poses_truth


def _merged(track, poses_truth):
    return track.merge(poses_truth, on=["frame", "robot"], suffixes=("", "_true"))


def test_track_has_the_contract_columns_one_row_per_frame_per_robot(two_robots):
    track, lights, _, _ = two_robots
    for column in ("frame", "t", "u", "v", "x", "y", "flag", "sigma_x", "sigma_y", "robot",
                   "theta", "sigma_theta", "heading_flag"):
        assert column in track.columns
    assert len(track) == 70 * 2
    assert list(track["robot"].iloc[:2]) == ["alpha", "beta"]
    for column in ("frame", "t", "robot", "light", "u", "v", "x", "y", "flag"):
        assert column in lights.columns
    assert len(lights) == 70 * 4


def test_every_light_is_named_by_its_halo_colour(two_robots):
    _, lights, _, _ = two_robots
    expected = {("alpha", 0): "red", ("alpha", 1): "blue", ("beta", 0): "green",
                ("beta", 1): "white"}
    # the colour is measured where it decides something (acquisition, contested gates)
    seen = lights[(lights["flag"] == "ok") & lights["colour"].fillna("").astype(bool)]
    assert len(seen.groupby(["robot", "light"])) == 4
    for (robot, light), rows in seen.groupby(["robot", "light"]):
        assert (rows["colour"] == expected[(robot, light)]).all(), (robot, light)


def test_acquisition_fills_the_frames_it_needed_to_confirm(two_robots):
    track, _, _, _ = two_robots
    first = track[track["frame"] == 0]
    assert (first["flag"] == "ok").all()


def test_pose_matches_the_truth_within_its_own_sigmas(two_robots):
    track, _, _, poses_truth = two_robots
    rows = _merged(track, poses_truth)
    measured = rows[rows["heading_flag"] == "ok"]
    for robot, mine in measured.groupby("robot"):
        position = np.hypot(mine["x"] - mine["x_true"], mine["y"] - mine["y_true"])
        heading = _wrap(mine["theta"] - mine["theta_true"])
        rms_position = float(np.sqrt(np.mean(position ** 2)))
        rms_heading = float(np.sqrt(np.mean(heading ** 2)))
        sigma_position = float(np.median(np.hypot(mine["sigma_x"], mine["sigma_y"])))
        sigma_heading = float(np.median(mine["sigma_theta"]))
        assert rms_position < 0.3e-3, robot
        assert rms_heading < 1.2e-3, robot
        assert 0.5 < rms_heading / sigma_heading < 2.0, (robot, rms_heading, sigma_heading)
        assert rms_position < 2.0 * sigma_position, (robot, rms_position, sigma_position)
        # the rows' times are the lights' mean capture time, which the truth is taken at
        assert np.max(np.abs(mine["t"] - mine["t_true"])) < 1e-5


def test_a_hidden_light_keeps_the_position_with_a_predicted_heading(two_robots):
    track, _, _, poses_truth = two_robots
    rows = _merged(track, poses_truth)
    alpha = rows[rows["robot"] == "alpha"].set_index("frame")
    hidden = alpha.loc[31:41]
    assert (hidden["heading_flag"] == "predicted").all()
    assert (hidden["flag"] == "ok").all()
    error = np.hypot(hidden["x"] - hidden["x_true"], hidden["y"] - hidden["y_true"])
    # the front light's position with a heading extrapolated over 0.4 s of a steady turn
    assert error.max() < 2e-3
    assert (hidden["sigma_theta"] > alpha.loc[20:28, "sigma_theta"].max()).all()
    after = alpha.loc[45:]
    assert (after["heading_flag"] == "ok").all()
    step = np.abs(np.diff(alpha["theta"].to_numpy()))
    assert step.max() < 0.05  # no jump: 0.3 m/s on a 0.4 m circle turns 0.025 rad per frame


@pytest.fixture(scope="module")
def twins_passing(tmp_path_factory):
    """Identical markers, two robots passing each other 0.3 m apart in opposite directions."""
    folder = tmp_path_factory.mktemp("twins")
    calib = _calibration()
    marker = two_robot_marker(alpha=("red", "blue"), beta=("red", "blue"))
    clip = MarkerClip(calib, marker, {"alpha": line_pose((-0.9, -0.15), 0.0, 0.6),
                                       "beta": line_pose((0.9, 0.15), np.pi, 0.6)},
                      frames=90)
    lights_truth, poses_truth = render_clip(clip, folder / "clip.mp4")
    track = vass.track(folder / "clip.mp4", calib, marker=marker).table
    return track, poses_truth


def test_identical_markers_keep_their_identities_through_a_pass(twins_passing):
    track, poses_truth = twins_passing
    truth = poses_truth.pivot(index="frame", columns="robot", values=["x", "y"])
    names = sorted(track["robot"].unique())
    first = track[track["frame"] == 0].set_index("robot")
    # which truth each track started on (the names of identical markers are arbitrary) ...
    start = {name: min(names, key=lambda other: np.hypot(
        first.loc[name, "x"] - truth[("x", other)].iloc[0],
        first.loc[name, "y"] - truth[("y", other)].iloc[0])) for name in names}
    assert sorted(start.values()) == names
    # ... it stays on, frame after frame, through the pass (no swap)
    for name, rows in track[track["flag"] == "ok"].groupby("robot"):
        own = truth.loc[rows["frame"], [("x", start[name]), ("y", start[name])]].to_numpy()
        error = np.hypot(*(rows[["x", "y"]].to_numpy() - own).T)
        assert error.max() < 2e-3, name
    assert (track["flag"] == "ok").mean() > 0.95


def test_lights_told_apart_by_size_give_the_heading_without_a_swap(tmp_path):
    calib = _calibration()
    marker = size_marker()
    clip = MarkerClip(calib, marker, {"solo": circle_pose((0.0, 0.0), 0.4, 0.3, 0.0, 1.0)},
                      frames=40)
    _, poses_truth = render_clip(clip, tmp_path / "clip.mp4")
    track = vass.track(tmp_path / "clip.mp4", calib, marker=marker).table
    rows = _merged(track, poses_truth)
    ok = rows[rows["heading_flag"].isin(("ok", "swap_repaired"))]
    assert len(ok) >= 38
    assert np.abs(_wrap(ok["theta"] - ok["theta_true"])).max() < 5e-3


def test_colour_of_a_halo():
    colours = ("red", "green", "blue", "white")
    assert colour_of(HaloChroma(cb=-4.0, cr=12.0, excess=30.0, samples=40), colours) == "red"
    assert colour_of(HaloChroma(cb=14.0, cr=-2.0, excess=30.0, samples=40), colours) == "blue"
    assert colour_of(HaloChroma(cb=-8.0, cr=-9.0, excess=30.0, samples=40), colours) == "green"
    assert colour_of(HaloChroma(cb=0.5, cr=0.4, excess=30.0, samples=40), colours) == "white"
    # a grey halo where no white light is expected, and no halo at all: undecided
    assert colour_of(HaloChroma(cb=0.5, cr=0.4, excess=30.0, samples=40), ("red",)) is None
    assert colour_of(None, colours) is None
    # a green halo is green to a file of red and blue lights: another robot's, not unknown
    assert colour_of(HaloChroma(cb=-8.0, cr=-9.0, excess=30.0, samples=40),
                     ("red", "blue")) == "green"


def test_a_one_robot_file_never_takes_another_robots_lights(tmp_path):
    """Only alpha in the marker file, and only beta (green and white lights, spaced as alpha's)
    in view for the first 20 frames: beta's green light is no light of alpha's, so nothing is
    acquired until alpha comes into view (a green light named 'unknown' for want of green in
    the file once let beta be acquired as alpha, and tracked as alpha to the end)."""
    calib = _calibration()
    marker = two_robot_marker()
    clip = MarkerClip(calib, marker, {"alpha": circle_pose((-0.7, 0.0), 0.4, 0.3, 0.0, 1.0),
                                       "beta": circle_pose((0.7, 0.0), 0.4, 0.3, np.pi, -1.0)},
                      frames=45, hidden={("alpha", 0): (0, 20), ("alpha", 1): (0, 20)})
    _, poses_truth = render_clip(clip, tmp_path / "clip.mp4")
    alpha_only = marker_set_from_dict({"robots": [r for r in marker_set_to_dict(marker)["robots"]
                                                  if r["name"] == "alpha"]})
    track = vass.track(tmp_path / "clip.mp4", calib, marker=alpha_only).table
    assert set(track["robot"]) == {"alpha"}
    rows = _merged(track, poses_truth)
    ok = rows[rows["flag"] == "ok"]
    assert len(ok) >= 20 and ok["frame"].min() >= 20
    # alpha's own lights: within a millimetre of its truth (beta is 1.4 m away)
    assert np.hypot(ok["x"] - ok["x_true"], ok["y"] - ok["y_true"]).max() < 1e-3


def test_the_cli_writes_track_and_lights_and_refuses_a_height(tmp_path, capsys):
    from vass.cli.main import main

    calib = _calibration()
    calib.save(tmp_path / "calib.json")
    marker = two_robot_marker()
    clip = MarkerClip(calib, marker, {"alpha": circle_pose((-0.7, 0.0), 0.4, 0.3, 0.0, 1.0),
                                       "beta": circle_pose((0.7, 0.0), 0.4, 0.3, np.pi, -1.0)},
                      frames=20)
    render_clip(clip, tmp_path / "clip.mp4")
    (tmp_path / "marker.json").write_text(
        '{"robots": [{"name": "alpha", "lights": [{"colour": "red", "x": 0.125, "y": 0, '
        '"z": 0.3}, {"colour": "blue", "x": -0.125, "y": 0, "z": 0.3}]}, {"name": "beta", '
        '"lights": [{"colour": "green", "x": 0.125, "y": 0, "z": 0.3}, {"colour": "white", '
        '"x": -0.125, "y": 0, "z": 0.3}]}]}')
    args = [str(tmp_path / "clip.mp4"), "--calib", str(tmp_path / "calib.json"), "--marker",
            str(tmp_path / "marker.json"), "-o", str(tmp_path / "track.csv")]
    assert main(["track", *args, "--marker-height", "0.3"]) == 2
    assert "does not apply with --marker" in capsys.readouterr().err
    assert not (tmp_path / "track.csv").exists()
    assert main(["track", *args, "--quiet", "--tum", str(tmp_path / "t.tum"), "--action-shot",
                 str(tmp_path / "shot.png"), "--strobe", str(tmp_path / "strobe.png")]) == 0
    for picture in ("shot.png", "strobe.png"):
        assert (tmp_path / picture).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    track = pd.read_csv(tmp_path / "track.csv")
    lights = pd.read_csv(tmp_path / "lights.csv")
    assert set(track["robot"]) == {"alpha", "beta"} and len(lights) == 2 * len(track)
    assert (tmp_path / "t.alpha.tum").is_file() and (tmp_path / "t.beta.tum").is_file()
    tum = np.loadtxt(tmp_path / "t.alpha.tum")
    alpha = track[(track["robot"] == "alpha") & (track["flag"] == "ok")]
    # the TUM orientation is the heading about z
    np.testing.assert_allclose(2 * np.arctan2(tum[:, 6], tum[:, 7]),
                               _wrap(alpha["theta"].to_numpy()), atol=1e-6)
