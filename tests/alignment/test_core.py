"""The numerical core: closed-form fit, time-offset search, odometry model derivatives,
autocorrelation time."""

from __future__ import annotations

import numpy as np
import pytest

from vass.alignment.fit import autocorrelation_time
from vass.alignment.geometry import Similarity2D, fit_linear, rotate
from vass.alignment.interpolation import LogTrajectory
from vass.alignment.odometry_model import SkidSteerOdometry
from vass.alignment.time_offset import search_offset, speed_profile


def wiggly_path(n=3000, dt=0.01):
    t = dt * np.arange(n)
    theta = 0.3 * t + 0.5 * np.sin(0.4 * t)
    speed = 0.25 + 0.1 * np.sin(0.9 * t) ** 2
    xy = np.cumsum(np.stack([speed * np.cos(theta), speed * np.sin(theta)], axis=1) * dt, axis=0)
    return t, xy, theta


@pytest.mark.parametrize("with_scale", [False, True])
def test_closed_form_fit_recovers_transform_and_lever_arm(with_scale):
    _, p, theta = wiggly_path()
    true = Similarity2D(0.8, np.array([1.2, -0.4]), 1.02 if with_scale else 1.0)
    lever = np.array([0.06, -0.03])
    c = true.apply(p) + rotate(theta + true.rotation, np.broadcast_to(lever, p.shape))
    fitted, arm, resid = fit_linear(c, p, theta, with_scale=with_scale)
    # noiseless data: exact up to rounding (the rigid case alternates twice, ~1e-9 m)
    assert fitted.rotation == pytest.approx(0.8, abs=1e-9)
    assert fitted.scale == pytest.approx(true.scale, abs=1e-9)
    np.testing.assert_allclose(fitted.translation, true.translation, atol=1e-8)
    np.testing.assert_allclose(arm, lever, atol=1e-8)
    assert np.abs(resid).max() < 1e-8


def test_speed_correlation_finds_a_shift_within_a_step():
    t, xy, _ = wiggly_path(6000)
    shift = 7.237
    cam_t = np.arange(5.0, 50.0, 1 / 29.97)
    cam_xy = np.stack([np.interp(cam_t - shift, t, xy[:, i]) for i in range(2)], axis=1)
    cam_xy = rotate(1.1, cam_xy)  # the camera's frame is rotated: speed does not care
    step = 0.01
    cam = speed_profile(cam_t, cam_xy, step=step, smoothing_s=0.15, max_gap_s=0.25)
    log = speed_profile(t, xy, step=step, smoothing_s=0.15, max_gap_s=0.05)
    result = search_offset(cam, log, min_overlap_s=10.0)
    best, r = result.candidates[0]
    assert r > 0.99
    assert best == pytest.approx(shift, abs=step)  # the parabolic peak is within a grid step


def test_no_admissible_overlap_gives_no_candidate():
    t, xy, _ = wiggly_path(1000)
    prof = speed_profile(t, xy, step=0.01, smoothing_s=0.15, max_gap_s=0.05)
    assert search_offset(prof, prof, min_overlap_s=60.0).candidates == ()


def test_skid_model_derivatives_match_finite_differences():
    t, xy, theta = wiggly_path()
    model = SkidSteerOdometry(LogTrajectory.from_arrays(t, xy, theta), point_offset_m=0.15,
                              heading_knot_s=5.0)
    rng = np.random.default_rng(1)
    k = rng.normal(0, 0.01, len(model.names))
    tau = np.sort(rng.uniform(0, t[-1], 300))
    state = model.evaluate(tau, k)
    for j in range(len(model.names)):
        e = np.zeros_like(k)
        e[j] = 1e-6
        hi, lo = model.evaluate(tau, k + e), model.evaluate(tau, k - e)
        # central differences on a model smooth in k: error ~ h^2 * third derivative
        np.testing.assert_allclose((hi.p - lo.p) / 2e-6, state.dp_dk[:, :, j], atol=1e-6)
        np.testing.assert_allclose((hi.theta - lo.theta) / 2e-6, state.dtheta_dk[:, j],
                                   atol=1e-6)


def test_skid_model_with_zero_parameters_is_the_log():
    t, xy, theta = wiggly_path()
    model = SkidSteerOdometry(LogTrajectory.from_arrays(t, xy, theta), point_offset_m=0.15)
    p, th = model.corrected_rows(np.zeros(len(model.names)))
    np.testing.assert_allclose(p, xy, atol=1e-12)
    np.testing.assert_allclose(th, theta, atol=1e-12)


def test_skid_model_undoes_a_yaw_rate_scale():
    # a path integrated along its mid-step headings, and odometry that under-reads the yaw rate
    # by 1 %: re-integrating with k_theta = 1/0.99 - 1 gives the path back to rounding error
    t = 0.01 * np.arange(3000)
    theta = 0.3 * t + 0.5 * np.sin(0.4 * t)
    dist = 0.01 * (0.25 + 0.1 * np.sin(0.9 * t[1:]) ** 2)

    def integrate(heading):
        mid = 0.5 * (heading[1:] + heading[:-1])
        steps = np.stack([dist * np.cos(mid), dist * np.sin(mid)], axis=1)
        return np.concatenate([np.zeros((1, 2)), np.cumsum(steps, axis=0)])

    truth = integrate(theta)
    th_odo = theta[0] + 0.99 * (theta - theta[0])
    odo = integrate(th_odo)
    model = SkidSteerOdometry(LogTrajectory.from_arrays(t, odo, th_odo), heading_knot_s=0.0)
    p, th = model.corrected_rows(np.array([0.0, 1 / 0.99 - 1, 0.0]))
    np.testing.assert_allclose(th, theta, atol=1e-12)
    assert np.abs(odo - truth).max() > 0.05  # the drift was real
    np.testing.assert_allclose(p, truth, atol=1e-12)


def test_autocorrelation_time_of_white_and_ar1_noise():
    rng = np.random.default_rng(2)
    white = rng.normal(size=20000)
    assert autocorrelation_time(white) == pytest.approx(1.0, abs=0.1)
    rho = 0.9
    ar = np.zeros(20000)
    for i in range(1, len(ar)):
        ar[i] = rho * ar[i - 1] + rng.normal()
    # (1 + rho) / (1 - rho) = 19 for AR(1); the estimate's spread is ~10 % at this length
    assert autocorrelation_time(ar) == pytest.approx(19.0, rel=0.2)


def test_skid_model_undoes_a_distance_random_walk():
    # odometry whose distance, step by step, misses a random walk D(t) that is piecewise linear
    # between the knots (so the model can hold it exactly): re-integrating with D at the knots
    # gives the true path back to rounding error, and a model without distance knots cannot
    t = 0.01 * np.arange(2001)
    theta = 0.3 * t + 0.5 * np.sin(0.4 * t)
    dist = 0.01 * (0.25 + 0.1 * np.sin(0.9 * t[1:]) ** 2)
    knots = np.linspace(0.0, t[-1], 5)
    walk = np.concatenate([[0.0], np.cumsum(np.random.default_rng(3).normal(0, 1e-3, 4))])
    extra = np.diff(np.interp(t, knots, walk))  # D's increment over each step (m)

    def integrate(step):
        mid = 0.5 * (theta[1:] + theta[:-1])
        steps = np.stack([step * np.cos(mid), step * np.sin(mid)], axis=1)
        return np.concatenate([np.zeros((1, 2)), np.cumsum(steps, axis=0)])

    truth, odo = integrate(dist + extra), integrate(dist)
    trajectory = LogTrajectory.from_arrays(t, odo, theta)
    model = SkidSteerOdometry(trajectory, heading_knot_s=0.0, distance_knot_s=5.0)
    assert model.n_distance_knots == 4
    k = np.zeros(len(model.names))
    k[[model.names.index(f"distance_knot_{i}") for i in range(1, 5)]] = walk[1:]
    p, th = model.corrected_rows(k)
    np.testing.assert_allclose(p, truth, atol=1e-9)
    np.testing.assert_allclose(th, theta, atol=1e-12)
    assert np.max(np.hypot(*(odo - truth).T)) > 1e-3  # the walk is millimetres
