"""A robot's pose from its lights: exact without noise, the stated sigma against the scatter,
one hidden light, exchanged lights."""

from __future__ import annotations

import numpy as np
import pytest

from vass.markers import pose_track, rigid_pose
from vass.markers.pose import HEADING_OK, HEADING_PREDICTED, HEADING_SWAP_REPAIRED

#: The contract's example marker: red 0.12 m ahead, blue 0.13 m behind the log's point.
TWO = np.array([[0.12, 0.0], [-0.13, 0.0]])
THREE = np.array([[0.12, 0.0], [-0.13, 0.0], [-0.05, 0.09]])


def _rot(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def _place(body, x, y, theta):
    return body @ _rot(theta).T + np.array([x, y])


@pytest.mark.parametrize("body", [TWO, THREE], ids=["two lights", "three lights"])
def test_noise_free_lights_give_the_pose_exactly(body):
    rng = np.random.default_rng(1)
    for _ in range(50):
        x, y, theta = rng.uniform(-2, 2), rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi)
        pose = rigid_pose(body, _place(body, x, y, theta), np.full(len(body), 5e-4))
        assert abs(pose.x - x) < 1e-12 and abs(pose.y - y) < 1e-12
        assert abs(np.angle(np.exp(1j * (pose.theta - theta)))) < 1e-12


def test_two_equal_lights_follow_the_textbook_heading_sigma():
    pose = rigid_pose(TWO, _place(TWO, 0.3, 0.1, 0.7), np.array([4e-4, 4e-4]))
    assert pose.sigma_theta == pytest.approx(np.sqrt(2 * 4e-4 ** 2) / 0.25, rel=1e-12)


@pytest.mark.parametrize("body, sigma", [(TWO, [3e-4, 6e-4]), (THREE, [3e-4, 6e-4, 4e-4])],
                         ids=["two lights", "three lights"])
def test_stated_sigmas_match_the_scatter(body, sigma):
    # 4000 draws: a sample standard deviation is within 3 x sqrt(1 / (2 n)) = 3.4 % of the true
    # one with 99.7 % probability; the linear propagation itself is exact to ~(sigma / L)^2
    rng = np.random.default_rng(7)
    sigma = np.array(sigma)
    truth = (0.4, -0.2, 1.1)
    clean = _place(body, *truth)
    poses = [rigid_pose(body, clean + rng.normal(0, sigma[:, None], clean.shape), sigma)
             for _ in range(4000)]
    errors = np.array([[p.x - truth[0], p.y - truth[1], p.theta - truth[2]] for p in poses])
    stated = np.array([poses[0].sigma_x, poses[0].sigma_y, poses[0].sigma_theta])
    np.testing.assert_allclose(errors.std(axis=0), stated, rtol=0.034)


def _circle_run(frames=120, fps=30000 / 1001, noise=4e-4, seed=3):
    """The robot on a 1 m circle at 0.25 m/s, its lights measured with noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(frames) / fps
    phase = 0.25 * t
    x, y, theta = np.cos(phase), np.sin(phase), phase + np.pi / 2
    measured = np.stack([_place(TWO, *pose) for pose in zip(x, y, theta, strict=True)])
    measured += rng.normal(0, noise, measured.shape)
    return t, np.stack([x, y, theta], axis=1), measured, np.full((frames, 2), noise)


def test_a_hidden_light_keeps_position_and_predicts_the_heading_without_a_jump():
    t, truth, measured, sigma = _circle_run()
    measured[40:55, 0] = np.nan  # the front light hidden for half a second
    out = pose_track(t, TWO, measured, sigma)
    assert (out["heading_flag"].iloc[40:55] == HEADING_PREDICTED).all()
    assert (out["heading_flag"].drop(index=range(40, 55)) == HEADING_OK).all()
    position_error = np.hypot(out["x"] - truth[:, 0], out["y"] - truth[:, 1])
    heading_error = np.abs(out["theta"] - truth[:, 2])
    # a line through the last second's headings (2.3 mrad each: 0.4 mm over 0.25 m) is off by
    # ~0.9 mrad at its end and ~1.5 mrad/s in rate: over the 0.5 s gap ~1.2 mrad, 5 mrad is
    # 4 sigma; the position then moves by the visible light's lever (0.13 m) times it, plus
    # that light's own 0.4 mm noise
    assert heading_error.iloc[40:55].max() < 5e-3
    assert position_error.iloc[40:55].max() < 0.13 * 5e-3 + 3 * 4e-4
    step = np.hypot(np.diff(out["x"]), np.diff(out["y"]))
    assert step.max() < 0.25 / 29.97 + 3e-3  # a frame's travel plus noise: no jump
    # the stated sigma grows while the light is hidden
    assert out["sigma_theta"].iloc[54] > out["sigma_theta"].iloc[39]


def test_exchanged_lights_are_detected_and_repaired():
    t, truth, measured, sigma = _circle_run()
    measured[60:63] = measured[60:63, ::-1]  # front and back exchanged for three frames
    out = pose_track(t, TWO, measured, sigma)
    assert (out["heading_flag"].iloc[60:63] == HEADING_SWAP_REPAIRED).all()
    assert np.abs(out["theta"] - truth[:, 2]).max() < 0.02
    assert np.hypot(out["x"] - truth[:, 0], out["y"] - truth[:, 1]).max() < 3e-3


def test_the_heading_is_unwrapped_over_several_turns():
    t, truth, measured, sigma = _circle_run(frames=2000)  # 67 s: 2.7 turns of the heading
    out = pose_track(t, TWO, measured, sigma)
    assert np.abs(out["theta"] - truth[:, 2]).max() < 0.02
