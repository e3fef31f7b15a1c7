"""The joint fit's analytic derivatives against central finite differences, for every combination
of fitted terms (time, clock drift, scale, lever arm, the skid model), and the drift's gradients
(which carry the fit's covariance to the reported drift sigma) likewise.

Tolerance.  A central difference with step ``h`` errs by about ``eps |r| / h`` (rounding) plus
``h^2 |r'''| / 6`` (truncation).  With the steps below (1e-4 of each parameter's typical size:
1e-7 s, rad, m or log-units, 1e-3 ppm) and residuals of order 1 m, that is ~1e-8 of each
column's size; the check allows 1e-6.  The smallest term a wrong Jacobian could drop is larger:
the clock-rate factor 1 / (1 + kappa) is 1.5e-4 at the 150 ppm used here, and every other term
(the lever arm's turn with the heading, the scale, the skid model's columns) is of order one.
The camera times sit half-way between log rows, so that no step crosses a row of the skid
model's piecewise-linear interpolation.

Last, the covariance those Jacobians give is checked against the scatter of the estimates over
noise draws (a chi-square statistic, see its test).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from vass.alignment.drift import drift_at, drift_jacobian
from vass.alignment.fit import JointFitOptions, JointModel, JointParameters
from vass.alignment.interpolation import LogTrajectory
from vass.alignment.odometry_model import RigidLog, SkidSteerOdometry

LOG_RATE_HZ = 100.0
START_S = 3.2          # video time of the log's first row
DRIFT_PPM = 150.0
RELATIVE_TOLERANCE = 1e-6
STEP_FRACTION = 1e-4   # finite-difference step, as a fraction of each parameter's typical size
DRAWS = 60             # noise draws of the covariance check


def _trajectory(duration: float = 20.0) -> LogTrajectory:
    """A log that turns both ways and changes speed: every parameter is observable."""
    t = np.arange(0.0, duration + 1e-9, 1.0 / LOG_RATE_HZ)
    theta = 0.4 * np.sin(0.3 * t) + 0.15 * t
    speed = 0.25 + 0.05 * np.sin(0.5 * t)
    dt = np.diff(t, prepend=0.0)
    xy = np.cumsum(np.stack([speed * np.cos(theta), speed * np.sin(theta)], axis=1)
                   * dt[:, None], axis=0)
    return LogTrajectory.from_arrays(t + 100.0, xy, theta)


def _camera_rows(trajectory: LogTrajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Camera times half-way between log rows, positions near the log, uneven weights."""
    rng = np.random.default_rng(5)
    tau = (np.arange(100, 1900, 7) + 0.5) / LOG_RATE_HZ
    video_t = START_S + (1.0 + 1e-6 * DRIFT_PPM) * tau
    xy, _ = trajectory.at(tau)
    camera = xy + np.array([0.4, -0.3]) + rng.normal(0.0, 0.01, xy.shape)
    weights = rng.uniform(0.5, 1.5, len(tau))
    return video_t, camera, weights


def _log_model(kind: str, trajectory: LogTrajectory) -> RigidLog | SkidSteerOdometry:
    if kind == "rigid":
        return RigidLog(trajectory)
    if kind == "skid-distance":  # with the distance random walk's knots too
        return SkidSteerOdometry(trajectory, point_offset_m=0.12, heading_knot_s=5.0,
                                 distance_knot_s=4.0)
    return SkidSteerOdometry(trajectory, point_offset_m=0.12, heading_knot_s=5.0)


def _point(model: JointModel) -> np.ndarray:
    """A generic parameter vector (not a solution: every term is away from zero)."""
    n_k = len(model.log_model.names)
    # the skid constants and heading knots (rad), then any distance knots (m)
    odometry = np.concatenate([[0.01, -0.02, 0.05, 0.003, -0.002, 0.004, 0.001],
                               0.002 * np.cos(np.arange(n_k))])[:n_k]
    params = JointParameters(START_S + 0.002, DRIFT_PPM, 0.3, np.array([0.4, -0.3]), 1.02,
                             np.array([0.06, -0.03]), odometry)
    return model.pack(params)


def _numeric_jacobian(f, x: np.ndarray, steps: np.ndarray) -> np.ndarray:
    cols = []
    for j, h in enumerate(steps):
        dx = np.zeros_like(x)
        dx[j] = h
        cols.append((f(x + dx) - f(x - dx)) / (2.0 * h))
    return np.stack(cols, axis=-1)


def _assert_columns_match(analytic: np.ndarray, numeric: np.ndarray, names: tuple[str, ...]
                          ) -> None:
    for j, name in enumerate(names):
        a, n = analytic[..., j], numeric[..., j]
        size = max(float(np.max(np.abs(a))), float(np.max(np.abs(n))))
        error = float(np.max(np.abs(a - n)))
        assert error <= RELATIVE_TOLERANCE * size + 1e-12, \
            f"d/d{name}: analytic and numeric differ by {error:.3g} (column size {size:.3g})"


COMBINATIONS = [
    (kind, fit_time, fit_drift, fit_scale, fit_lever)
    for kind, fit_time, fit_drift, fit_scale, fit_lever
    in itertools.product(("rigid", "skid", "skid-distance"), (True, False), (True, False),
                         (True, False), (True, False))
    if fit_time or not fit_drift
]


def _model(kind: str, fit_time: bool, fit_drift: bool, fit_scale: bool, fit_lever: bool
           ) -> JointModel:
    trajectory = _trajectory()
    video_t, camera, weights = _camera_rows(trajectory)
    # a known, non-zero lever arm when it is not fitted, so that its terms are exercised too
    options = JointFitOptions(fit_drift=fit_drift, fit_scale=fit_scale, fit_lever=fit_lever,
                         lever_arm=(0.05, 0.02), fit_time=fit_time)
    return JointModel(video_t, camera, weights, _log_model(kind, trajectory), options,
                      log_start_video_s=START_S + 0.001, drift_ppm=DRIFT_PPM - 20.0)


def _ids(combo: tuple) -> str:
    kind, *flags = combo
    terms = [name for name, on in zip(("time", "drift", "scale", "lever"), flags, strict=True)
             if on]
    return "-".join([kind, *terms]) or kind


@pytest.mark.parametrize("combo", COMBINATIONS, ids=_ids)
def test_residual_jacobian_matches_finite_differences(combo):
    model = _model(*combo)
    x = _point(model)
    steps = STEP_FRACTION * model.x_scale
    numeric = _numeric_jacobian(model.residual, x, steps)
    _assert_columns_match(model.jacobian(x), numeric, model.names)


@pytest.mark.parametrize("combo", COMBINATIONS, ids=_ids)
def test_stacked_jacobian_with_prior_and_weights_matches_finite_differences(combo):
    model = _model(*combo)
    x = _point(model)
    row_weights = np.random.default_rng(2).uniform(0.2, 1.0, 2 * model.n_rows)
    steps = STEP_FRACTION * model.x_scale
    numeric = _numeric_jacobian(lambda v: model.stacked_residual(v, row_weights), x, steps)
    analytic = model.stacked_jacobian(x, row_weights)
    assert analytic.shape == (2 * model.n_rows + model.n_prior, len(x))
    _assert_columns_match(analytic, numeric, model.names)


@pytest.mark.parametrize("combo", COMBINATIONS, ids=_ids)
def test_drift_gradient_matches_finite_differences(combo):
    model = _model(*combo)
    x = _point(model)
    video_t, camera = model.video_t[-3], model.camera_xy[-3]
    steps = STEP_FRACTION * model.x_scale
    numeric = _numeric_jacobian(lambda v: drift_at(model, v, video_t, camera), x, steps)
    _assert_columns_match(drift_jacobian(model, x, video_t, camera), numeric, model.names)


@pytest.mark.parametrize("combo", COMBINATIONS, ids=_ids)
def test_pack_and_unpack_are_inverse(combo):
    model = _model(*combo)
    x = _point(model)
    np.testing.assert_allclose(model.pack(model.unpack(x)), x, rtol=1e-15, atol=0)
    assert len(x) == len(model.names)


def test_terms_not_fitted_keep_their_fixed_values():
    model = _model("rigid", False, False, False, False)
    params = model.unpack(_point(model))
    assert params.log_start_video_s == START_S + 0.001
    assert params.drift_ppm == DRIFT_PPM - 20.0
    assert params.scale == 1.0
    np.testing.assert_array_equal(params.lever_arm_m, [0.05, 0.02])
    assert model.names == ("rotation_rad", "tx_m", "ty_m")


def test_the_skid_prior_is_a_random_walk_in_the_data_units():
    """The prior rows are the knots' steps in standard deviations of the walk, times the camera
    noise: a step of one standard deviation costs as much as one row off by the noise."""
    model = _model("skid", True, False, False, True)
    log_model = model.log_model
    x = np.zeros(len(model.names))
    first_knot = model.index["heading_knot_1"]
    sd = log_model.heading_walk_rad_per_sqrt_s * np.sqrt(log_model.knots[1] - log_model.knots[0])
    x[first_knot] = sd
    r, _ = model.prior(x)
    np.testing.assert_allclose(r[:2], [model.noise_scale_m, -model.noise_scale_m * sd
                                       / (log_model.heading_walk_rad_per_sqrt_s
                                          * np.sqrt(np.diff(log_model.knots)[1]))], rtol=1e-12)


@pytest.mark.parametrize("fit_drift, fit_scale", [(False, False), (True, True)],
                         ids=["offset-lever", "offset-drift-scale-lever"])
def test_reported_covariance_matches_the_scatter_over_noise_draws(fit_drift, fit_scale):
    """The fit's covariance against 60 noise draws of the same rows: with white noise of the
    assumed size, ``e^T C^-1 e`` (e the estimate minus the truth) is chi-square with P degrees of
    freedom, so its mean over 60 draws is P within 4 of its standard deviations, 4 sqrt(2 P / 60).
    A covariance that is wrong anywhere -- a wrong Jacobian column, a missing correlation, a
    wrong noise scale -- moves that mean by a factor, not by a few per cent."""
    from vass.alignment.fit import fit_joint

    trajectory = _trajectory()
    video_t, _, _ = _camera_rows(trajectory)
    options = JointFitOptions(fit_drift=fit_drift, fit_scale=fit_scale, fit_lever=True,
                         robust=False)
    truth_model = JointModel(video_t, np.zeros((len(video_t), 2)), np.ones(len(video_t)),
                             RigidLog(trajectory), options, log_start_video_s=START_S,
                             drift_ppm=DRIFT_PPM)
    x_true = truth_model.pack(JointParameters(START_S, DRIFT_PPM, 0.3, np.array([0.4, -0.3]),
                                              1.02 if fit_scale else 1.0,
                                              np.array([0.06, -0.03]), np.zeros(0)))
    clean = truth_model.evaluate(x_true).prediction
    rng = np.random.default_rng(11)
    statistics = []
    for _ in range(DRAWS):
        camera = clean + rng.normal(0.0, 5e-4, clean.shape)
        fit = fit_joint(video_t, camera, np.ones(len(video_t)), RigidLog(trajectory),
                        START_S + 0.003, options, drift_ppm=DRIFT_PPM if not fit_drift else 0.0)
        error = fit.x - x_true
        # the covariance is inflated by the residuals' autocorrelation time, which for white
        # noise is 1 in expectation but, summed until the first non-positive lag, comes out at
        # ~1.06 on these 258 rows (a slightly conservative sigma); the Gauss-Newton part is
        # what is tested
        gauss_newton = fit.covariance / fit.autocorrelation_time
        statistics.append(float(error @ np.linalg.solve(gauss_newton, error)))
    p = len(x_true)
    assert abs(np.mean(statistics) - p) < 4 * np.sqrt(2 * p / DRAWS), (p, np.mean(statistics))


@pytest.mark.parametrize("combo", COMBINATIONS, ids=_ids)
def test_measured_heading_rows_jacobian_matches_finite_differences(combo):
    kind, fit_time, fit_drift, fit_scale, fit_lever = combo
    trajectory = _trajectory()
    video_t, camera, weights = _camera_rows(trajectory)
    options = JointFitOptions(fit_drift=fit_drift, fit_scale=fit_scale, fit_lever=fit_lever,
                              lever_arm=(0.05, 0.02), fit_time=fit_time)
    rng = np.random.default_rng(4)
    camera_theta = rng.uniform(-np.pi, np.pi, len(video_t))
    camera_theta[::7] = np.nan  # rows without a measured heading add no row
    model = JointModel(video_t, camera, weights, _log_model(kind, trajectory), options,
                       log_start_video_s=START_S + 0.001, drift_ppm=DRIFT_PPM - 20.0,
                       camera_theta=camera_theta, theta_sigma=2e-3)
    x = _point(model)
    steps = STEP_FRACTION * model.x_scale
    rows, analytic = model.heading(x)
    assert len(rows) == int(np.isfinite(camera_theta).sum())
    numeric = _numeric_jacobian(lambda v: model.heading(v)[0], x, steps)
    _assert_columns_match(analytic, numeric, model.names)
    stacked = model.stacked_jacobian(x, np.ones(2 * model.n_rows))
    assert stacked.shape == (2 * model.n_rows + len(rows) + model.n_prior, len(x))
