"""Joint, robust fit of the time mapping, the planar transform, the LED's lever arm and the log
model's parameters.

Model, for a camera row seen at video time ``t`` at floor position ``c`` (m)::

    tau = (t - t_start) / (1 + kappa)          # the log's clock, relative to its first row
    c   = T + R(phi) (s p(tau) + R(theta(tau)) l) + noise

with ``t_start`` the video time of the log's first row (``time_offset = t_start - t0``),
``kappa`` the clock drift (ppm x 1e-6), ``phi, T`` the rotation and translation of the log's
frame in the camera's, ``s`` the scale (1 unless Sim(2) is asked for), ``l`` the LED's offset
from the log's reference point in the robot frame (m), and ``p, theta`` the log as its model
(:mod:`vass.alignment.odometry_model`) corrects it.  Solved by ``scipy.optimize.least_squares``
(Levenberg-Marquardt) with an analytic Jacobian: an ordinary least-squares pass, then a Huber
M-estimate by iterative reweighting, whose threshold is 1.345 robust standard deviations of the
first pass's residuals (Huber's constant: 95 % efficiency on Gaussian noise, bounded influence of
outliers such as reflections).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from vass.alignment.geometry import Similarity2D, fit_linear, fit_rigid_known_lever, rotate
from vass.alignment.interpolation import LogTrajectory
from vass.alignment.odometry_model import LogState, RigidLog, SkidSteerOdometry
from vass.geometry import wrap_angle

#: Huber's tuning constant (95 % asymptotic efficiency under Gaussian noise).
HUBER_K = 1.345
#: Normal-consistency factor of the median absolute deviation.
MAD_TO_SIGMA = 1.4826
#: Reweighting passes of the Huber fit (the weights settle in two or three).
ROBUST_ITERATIONS = 5


@dataclass(frozen=True)
class JointFitOptions:
    """What the joint fit estimates.

    Parameters
    ----------
    fit_drift
        Estimate the clock drift (ppm) as well as the offset.
    fit_scale
        Sim(2) instead of SE(2): estimate the scale of the log's lengths.
    fit_lever
        Estimate the LED's lever arm (needs the log's heading and some turning).
    lever_arm
        The lever arm (m, robot frame) used when it is not estimated.
    fit_time
        Estimate the time mapping at all (False when the user fixes the offset).
    robust
        Run the Huber pass after the least-squares pass.
    """

    fit_drift: bool = False
    fit_scale: bool = False
    fit_lever: bool = True
    lever_arm: tuple[float, float] = (0.0, 0.0)
    fit_time: bool = True
    robust: bool = True


@dataclass(frozen=True)
class JointFit:
    """Result of :func:`fit_joint`.

    Parameters
    ----------
    log_start_video_s
        Video time of the log's first row (s).
    drift_ppm
        Clock drift (ppm; 0 when not estimated).
    transform
        Log frame -> camera floor frame.
    lever_arm
        LED offset from the log's reference point, robot frame (m).
    residuals
        (N, 2) camera minus model for the rows fitted (m).
    robust_weights
        (N,) Huber weight of each row (1 = inlier; the smaller of its two components).
    sigma
        One-standard-deviation uncertainties by parameter name (see ``parameter_names``), from
        the Gauss-Newton covariance inflated by the residuals' autocorrelation time.
    parameter_names
        Names of the estimated parameters, in the order of ``covariance``.
    covariance
        Their covariance matrix (units of each parameter).
    autocorrelation_time
        Integrated autocorrelation time of the residuals (rows); 1 for white noise.
    huber_threshold_m
        Threshold of the Huber pass (m; NaN without it).
    n_function_evaluations
        Residual evaluations of both passes.
    odometry_parameters
        The log model's parameters (empty for the rigid model).
    model
        The :class:`JointModel` fitted (for propagating the covariance to derived quantities).
    x
        Its parameter vector at the solution, in the order of ``parameter_names``.
    """

    log_start_video_s: float
    drift_ppm: float
    transform: Similarity2D
    lever_arm: np.ndarray
    residuals: np.ndarray
    robust_weights: np.ndarray
    sigma: dict[str, float]
    parameter_names: tuple[str, ...]
    covariance: np.ndarray
    autocorrelation_time: float
    huber_threshold_m: float
    n_function_evaluations: int = 0
    odometry_parameters: dict[str, float] = field(default_factory=dict)
    model: JointModel | None = field(default=None, repr=False, compare=False)
    x: np.ndarray | None = field(default=None, repr=False, compare=False)


def log_times(video_t: np.ndarray, log_start_video_s: float, drift_ppm: float) -> np.ndarray:
    """The log's relative clock (s since its first row) at video times ``video_t`` (s)."""
    return (np.asarray(video_t, dtype=float) - log_start_video_s) / (1.0 + 1e-6 * drift_ppm)


def linear_fit_at(video_t: np.ndarray, camera_xy: np.ndarray, weights: np.ndarray,
                  trajectory: LogTrajectory, log_start_video_s: float, options: JointFitOptions,
                  drift_ppm: float = 0.0) -> tuple[Similarity2D, np.ndarray, np.ndarray]:
    """Closed-form transform and lever arm for a fixed time mapping (see
    :func:`vass.alignment.geometry.fit_linear`); the rows must be covered by the log."""
    tau = log_times(video_t, log_start_video_s, drift_ppm)
    xy, theta = trajectory.at(tau)
    with_lever = options.fit_lever and theta is not None
    if not with_lever and np.any(options.lever_arm) and theta is not None:
        # a known lever arm: a first transform without it gives the scale, then a Procrustes
        # fit of the log's LED positions (scale and arm applied) onto the camera's
        rough, _, _ = fit_linear(camera_xy, xy, theta, weights, with_scale=options.fit_scale,
                                 with_lever=False)
        arm = np.asarray(options.lever_arm, dtype=float)
        led = rough.scale * xy + rotate(theta, np.broadcast_to(arm, xy.shape))
        rigid = fit_rigid_known_lever(camera_xy, led, weights)
        transform = Similarity2D(rigid.rotation, rigid.translation, rough.scale)
        return transform, arm, camera_xy - rigid.apply(led)
    transform, lever, residuals = fit_linear(camera_xy, xy, theta, weights,
                                             with_scale=options.fit_scale, with_lever=with_lever)
    if not with_lever:
        lever = np.zeros(2)
    return transform, lever, residuals


@dataclass(frozen=True)
class JointParameters:
    """The joint fit's parameters, by meaning rather than by position in the vector.

    Parameters
    ----------
    log_start_video_s
        Video time of the log's first row (s).
    drift_ppm
        Clock drift (ppm).
    rotation_rad
        Rotation of the log's frame in the camera's (rad).
    translation_m
        (2,) translation of the log's frame in the camera's (m).
    scale
        Log units to metres (1 for SE(2)).
    lever_arm_m
        (2,) LED offset from the log's reference point, robot frame (m).
    odometry
        (K,) the log model's parameters (see its ``names``).
    """

    log_start_video_s: float
    drift_ppm: float
    rotation_rad: float
    translation_m: np.ndarray
    scale: float
    lever_arm_m: np.ndarray
    odometry: np.ndarray


@dataclass(frozen=True)
class _Evaluation:
    """What the model computed at one parameter vector (shared by residual and Jacobian)."""

    params: JointParameters
    tau: np.ndarray
    state: LogState
    body: np.ndarray           # s p + R(theta) l, log frame (N, 2)
    arm_world: np.ndarray | None  # R(theta) l (N, 2), None without headings
    prediction: np.ndarray     # T + R(phi) body (N, 2)


def _perp(xy: np.ndarray) -> np.ndarray:
    """``J xy`` with ``J = [[0, -1], [1, 0]]``: the derivative of ``R(a) xy`` in ``a``."""
    return np.stack([-xy[:, 1], xy[:, 0]], axis=1)


class JointModel:
    """The joint fit's model: parameter vector, weighted residuals, analytic Jacobian, prior.

    The parameter vector holds, in this order and only when fitted: ``log_start_video_s``,
    ``clock_drift_ppm`` (both with ``fit_time``, the drift with ``fit_drift``), ``rotation_rad``,
    ``tx_m``, ``ty_m``, ``log_scale`` (the scale's natural log, with ``fit_scale``), ``lever_x_m``,
    ``lever_y_m`` (with ``fit_lever`` and a log with headings), then the log model's parameters.
    Terms not fitted keep the values given here.

    Parameters
    ----------
    video_t
        (N,) camera row times (s, video clock).
    camera_xy
        (N, 2) camera positions (m).
    weights
        (N,) relative weights of the rows.
    log_model
        The log and how it may be wrong (:mod:`vass.alignment.odometry_model`).
    options
        What to estimate.
    log_start_video_s
        Fixed value of the log's first row's video time when the time is not fitted (s).
    drift_ppm
        Fixed clock drift when it is not fitted (ppm).
    noise_scale_m
        The camera's noise per axis (m), which puts the log model's prior in the data's units.
    camera_theta, theta_sigma
        (N,) the camera's measured heading of each row (rad, floor frame; NaN where none) and
        its standard deviation (rad), from a two-light marker; None without.  Each finite one
        adds a row ``(theta_cam - rotation - theta_model) * noise_scale_m / theta_sigma`` (in
        the data's units, as the prior's rows are): the heading the marker measures pins the
        frame the odometry started in and the log model's heading, which positions alone leave
        uncertain by a few mrad.  The marker file's body frame is trusted to be the robot's.
    """

    def __init__(self, video_t: np.ndarray, camera_xy: np.ndarray, weights: np.ndarray,
                 log_model: RigidLog | SkidSteerOdometry, options: JointFitOptions, *,
                 log_start_video_s: float, drift_ppm: float = 0.0,
                 noise_scale_m: float = 5e-4, camera_theta: np.ndarray | None = None,
                 theta_sigma: np.ndarray | None = None) -> None:
        self.video_t = np.asarray(video_t, dtype=float)
        self.camera_xy = np.asarray(camera_xy, dtype=float)
        self.weights = np.asarray(weights, dtype=float)
        self.sqrt_weights = np.sqrt(self.weights)
        self.log_model = log_model
        self.options = options
        self.noise_scale_m = noise_scale_m
        self.log_start_video_s = log_start_video_s
        self.drift_ppm = drift_ppm
        has_heading = log_model.trajectory.heading is not None
        self.fit_lever = options.fit_lever and has_heading
        self.fit_drift = options.fit_time and options.fit_drift
        self.fixed_arm = np.zeros(2) if self.fit_lever or not has_heading else \
            np.asarray(options.lever_arm, dtype=float)
        self.names = self._names()
        self.index = {name: i for i, name in enumerate(self.names)}
        n_k = len(log_model.names)
        self.odometry_slice = slice(len(self.names) - n_k, len(self.names))
        prior = getattr(log_model, "prior", None)
        self._prior = prior
        self.n_prior = 0 if prior is None else len(prior(np.zeros(n_k))[0])
        self._cache: dict[bytes, tuple[_Evaluation, bool]] = {}
        self.heading_rows = np.zeros(len(self.video_t), dtype=bool)
        if camera_theta is not None and has_heading:
            camera_theta = np.asarray(camera_theta, dtype=float)
            sigma = np.broadcast_to(np.asarray(theta_sigma, dtype=float), camera_theta.shape)
            self.heading_rows = np.isfinite(camera_theta) & np.isfinite(sigma) & (sigma > 0)
            self.camera_theta = camera_theta
            self.heading_scale = np.where(self.heading_rows, noise_scale_m / np.where(
                self.heading_rows, sigma, 1.0), 0.0)
        self.n_heading = int(self.heading_rows.sum())

    def _names(self) -> tuple[str, ...]:
        names: list[str] = []
        if self.options.fit_time:
            names.append("log_start_video_s")
            if self.fit_drift:
                names.append("clock_drift_ppm")
        names += ["rotation_rad", "tx_m", "ty_m"]
        if self.options.fit_scale:
            names.append("log_scale")
        if self.fit_lever:
            names += ["lever_x_m", "lever_y_m"]
        return tuple(names) + tuple(self.log_model.names)

    @property
    def n_rows(self) -> int:
        """Number of camera rows (each gives two residuals, x then y blocks)."""
        return len(self.camera_xy)

    @property
    def x_scale(self) -> np.ndarray:
        """Typical size of each parameter, for the solver's scaling."""
        return np.array([_typical_scale(name) for name in self.names])

    def pack(self, params: JointParameters) -> np.ndarray:
        """The parameter vector of ``params`` (terms not fitted are left out)."""
        x: list[float] = []
        if self.options.fit_time:
            x.append(params.log_start_video_s)
            if self.fit_drift:
                x.append(params.drift_ppm)
        x += [params.rotation_rad, *params.translation_m]
        if self.options.fit_scale:
            x.append(np.log(params.scale))
        if self.fit_lever:
            x += list(params.lever_arm_m)
        x += list(params.odometry)
        return np.asarray(x, dtype=float)

    def unpack(self, x: np.ndarray) -> JointParameters:
        """The parameters of vector ``x``, with the fixed values for the terms not fitted."""
        index = self.index
        start = x[index["log_start_video_s"]] if self.options.fit_time \
            else self.log_start_video_s
        kappa = x[index["clock_drift_ppm"]] if self.fit_drift else self.drift_ppm
        translation = np.array([x[index["tx_m"]], x[index["ty_m"]]])
        scale = float(np.exp(x[index["log_scale"]])) if self.options.fit_scale else 1.0
        arm = np.array([x[index["lever_x_m"]], x[index["lever_y_m"]]]) if self.fit_lever \
            else self.fixed_arm
        return JointParameters(start, kappa, x[index["rotation_rad"]], translation, scale, arm,
                               x[self.odometry_slice])

    def initial(self, log_start_video_s: float, drift_ppm: float = 0.0) -> np.ndarray:
        """Starting vector: the closed-form transform and lever arm at the given time mapping
        (see :func:`linear_fit_at`) and a log model without correction."""
        transform, lever, _ = linear_fit_at(self.video_t, self.camera_xy, self.weights,
                                            self.log_model.trajectory, log_start_video_s,
                                            self.options, drift_ppm)
        params = JointParameters(log_start_video_s, drift_ppm, transform.rotation,
                                 transform.translation, transform.scale, lever,
                                 np.zeros(len(self.log_model.names)))
        return self.pack(params)

    def evaluate(self, x: np.ndarray, derivatives: bool = True) -> _Evaluation:
        """The model at ``x`` (the last evaluation is cached: the solver asks for the residual
        and the Jacobian at the same point); without ``derivatives`` the log model's parameter
        derivatives may be left out (the residual needs none, and for a skid model with many
        knots they are most of the work)."""
        key = np.asarray(x).tobytes()
        cached = self._cache.get(key)
        if cached is not None and (cached[1] or not derivatives):
            return cached[0]
        params = self.unpack(x)
        tau = log_times(self.video_t, params.log_start_video_s, params.drift_ppm)
        state = self.log_model.evaluate(tau, params.odometry, derivatives=derivatives)
        body = params.scale * state.p
        arm_world = None
        if state.theta is not None:
            arm_world = rotate(state.theta, np.broadcast_to(params.lever_arm_m, body.shape))
            body = body + arm_world
        prediction = params.translation_m + rotate(params.rotation_rad, body)
        evaluation = _Evaluation(params, tau, state, body, arm_world, prediction)
        self._cache.clear()
        self._cache[key] = (evaluation, derivatives)
        return evaluation

    def residual(self, x: np.ndarray) -> np.ndarray:
        """(2N,) weighted camera minus model (m x sqrt(weight)): all x components, then all y."""
        pred = self.evaluate(x, derivatives=False).prediction
        return ((self.camera_xy - pred) * self.sqrt_weights[:, None]).ravel(order="F")

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """(2N, P) derivative of :meth:`residual` with respect to ``x``."""
        ev = self.evaluate(x)
        phi, scale, state, aw = ev.params.rotation_rad, ev.params.scale, ev.state, ev.arm_world
        n = self.n_rows
        cols: list[np.ndarray] = []
        if self.options.fit_time:
            dm_dtau = rotate(phi, self._body_rate(scale, state.dp, state.dtheta, aw))
            one_k = 1.0 + 1e-6 * ev.params.drift_ppm
            cols.append(dm_dtau * (-1.0 / one_k))
            if self.fit_drift:
                dtau_dk = -1e-6 * (self.video_t - ev.params.log_start_video_s) / one_k ** 2
                cols.append(dm_dtau * dtau_dk[:, None])
        cols.append(rotate(phi, _perp(ev.body)))
        cols.append(np.tile([1.0, 0.0], (n, 1)))
        cols.append(np.tile([0.0, 1.0], (n, 1)))
        if self.options.fit_scale:
            cols.append(rotate(phi, scale * state.p))
        if self.fit_lever:
            cols.append(rotate(phi + state.theta, np.tile([1.0, 0.0], (n, 1))))
            cols.append(rotate(phi + state.theta, np.tile([0.0, 1.0], (n, 1))))
        for j in range(len(self.log_model.names)):
            dtheta = None if aw is None else state.dtheta_dk[:, j]
            cols.append(rotate(phi, self._body_rate(scale, state.dp_dk[:, :, j], dtheta, aw)))
        sw = self.sqrt_weights[:, None]
        return np.stack([-(col * sw).ravel(order="F") for col in cols], axis=1)

    @staticmethod
    def _body_rate(scale: float, dp: np.ndarray, dtheta: np.ndarray | None,
                   arm_world: np.ndarray | None) -> np.ndarray:
        """Derivative of ``s p + R(theta) l`` given those of ``p`` and ``theta``:
        ``s dp + dtheta J R(theta) l``."""
        rate = scale * dp
        if arm_world is not None:
            rate = rate + dtheta[:, None] * _perp(arm_world)
        return rate

    def prior(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The log model's prior rows in the data's units (each a standard deviation times the
        camera's noise, as each data row is) and their (n_prior, P) Jacobian."""
        jac = np.zeros((self.n_prior, len(x)))
        if not self.n_prior:
            return np.zeros(0), jac
        r, j_k = self._prior(x[self.odometry_slice])
        jac[:, self.odometry_slice] = self.noise_scale_m * j_k
        return self.noise_scale_m * r, jac

    def heading_residual(self, x: np.ndarray) -> np.ndarray:
        """The measured-heading rows (see the class's parameters), in the data's units."""
        if not self.n_heading:
            return np.zeros(0)
        ev = self.evaluate(x, derivatives=False)
        rows = self.heading_rows
        diff = self.camera_theta[rows] - (ev.params.rotation_rad + ev.state.theta[rows])
        return self.heading_scale[rows] * wrap_angle(diff)

    def heading(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The measured-heading rows (see the class's parameters), in the data's units, and
        their (n_heading, P) Jacobian."""
        jac = np.zeros((self.n_heading, len(x)))
        if not self.n_heading:
            return np.zeros(0), jac
        ev = self.evaluate(x)
        rows = self.heading_rows
        c = self.heading_scale[rows]
        r = self.heading_residual(x)
        jac[:, self.index["rotation_rad"]] = -c
        if self.options.fit_time:
            one_k = 1.0 + 1e-6 * ev.params.drift_ppm
            dtheta = ev.state.dtheta[rows]
            jac[:, self.index["log_start_video_s"]] = -c * dtheta * (-1.0 / one_k)
            if self.fit_drift:
                dtau_dk = -1e-6 * (self.video_t[rows] - ev.params.log_start_video_s) / one_k ** 2
                jac[:, self.index["clock_drift_ppm"]] = -c * dtheta * dtau_dk
        for j in range(len(self.log_model.names)):
            jac[:, self.odometry_slice.start + j] = -c * ev.state.dtheta_dk[rows, j]
        return r, jac

    def stacked_residual(self, x: np.ndarray, row_weights: np.ndarray) -> np.ndarray:
        """Data residuals times ``sqrt(row_weights)`` (the IRLS weights), then the measured
        heading's rows and the prior's."""
        r = self.residual(x) * np.sqrt(row_weights)
        if self.n_heading:
            r = np.concatenate([r, self.heading_residual(x)])
        if self.n_prior:
            r = np.concatenate([r, self.prior(x)[0]])
        return r

    def stacked_jacobian(self, x: np.ndarray, row_weights: np.ndarray) -> np.ndarray:
        """Jacobian of :meth:`stacked_residual`."""
        jac = self.jacobian(x) * np.sqrt(row_weights)[:, None]
        if self.n_heading:
            jac = np.concatenate([jac, self.heading(x)[1]])
        if self.n_prior:
            jac = np.concatenate([jac, self.prior(x)[1]])
        return jac


@dataclass(frozen=True)
class RobustSolution:
    """Result of :func:`solve_robust`.

    Parameters
    ----------
    x
        The parameter vector.
    row_weights
        (2N,) Huber weight of each residual (ones without the robust pass).
    huber_threshold_m
        Threshold of the Huber pass (m; NaN without it).
    n_function_evaluations
        Residual evaluations of all passes.
    """

    x: np.ndarray
    row_weights: np.ndarray
    huber_threshold_m: float
    n_function_evaluations: int


def solve_robust(model: JointModel, x0: np.ndarray, *, robust: bool = True,
                 max_evaluations: int = 300) -> RobustSolution:
    """Levenberg-Marquardt from ``x0``, then (with ``robust``) a Huber M-estimate by iteratively
    reweighted least squares whose threshold is fixed from the first pass's residuals' median
    absolute deviation.

    Parameters
    ----------
    model
        The model to fit.
    x0
        Starting vector.
    robust
        Run the Huber passes.
    max_evaluations
        Cap on the residual evaluations of each pass.
    """
    def solve(x_start: np.ndarray, rw: np.ndarray) -> object:
        return least_squares(model.stacked_residual, x_start, jac=model.stacked_jacobian,
                             method="lm", x_scale=model.x_scale, xtol=1e-10, ftol=1e-12,
                             gtol=1e-12, max_nfev=max_evaluations, args=(rw,))

    rw = np.ones(2 * model.n_rows)
    solution = solve(np.asarray(x0, dtype=float), rw)
    evaluations = solution.nfev
    threshold = float("nan")
    if robust:
        r = model.residual(solution.x)
        sigma_r = MAD_TO_SIGMA * float(np.median(np.abs(r - np.median(r))))
        threshold = max(HUBER_K * sigma_r, 1e-6)
        for _ in range(ROBUST_ITERATIONS):
            new_rw = huber_weights(model.residual(solution.x), threshold)
            if np.max(np.abs(new_rw - rw)) < 1e-3:
                break
            rw = new_rw
            solution = solve(solution.x, rw)
            evaluations += solution.nfev
    return RobustSolution(solution.x, rw, threshold, int(evaluations))


def huber_weights(residuals: np.ndarray, threshold: float) -> np.ndarray:
    """Huber's IRLS weights ``min(1, threshold / |r|)`` (same units for both)."""
    return np.minimum(1.0, threshold / np.maximum(np.abs(residuals), 1e-300))


def parameter_covariance(model: JointModel, x: np.ndarray, row_weights: np.ndarray
                         ) -> tuple[np.ndarray, float]:
    """Gauss-Newton covariance of the parameters at ``x`` and the residuals' integrated
    autocorrelation time (rows) that inflates it.

    The noise variance is the weighted residual sum of squares per degree of freedom; correlated
    residuals carry fewer independent rows than they have, by the autocorrelation time.  A
    singular normal matrix gives a covariance of NaN.
    """
    r = model.residual(x)
    jac = model.stacked_jacobian(x, row_weights)
    dof = max(2 * model.n_rows - len(x), 1)
    noise_var = float(np.sum(row_weights * r * r) / dof)
    resid = model_residuals_xy(model, x)
    tau_int = 0.5 * (autocorrelation_time(resid[:, 0]) + autocorrelation_time(resid[:, 1]))
    try:
        inverse = np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        return np.full((len(x), len(x)), np.nan), tau_int
    walk = odometry_walk_covariance(model, x, row_weights, jac[:2 * model.n_rows])
    if walk is None:
        return noise_var * inverse * tau_int, tau_int
    spread, walk_trace = walk
    walk_rss = max(walk_trace - float(np.trace(inverse @ spread)), 0.0)
    # the residuals hold what the knots leave of the walk too: counted in the sandwich, it is
    # taken out of the noise estimate (its expected share of the residual sum, trace(Sigma) -
    # trace(H Sigma)), down to the residuals' frame-to-frame (white) part at least
    weighted = np.sqrt(row_weights) * r
    white = _differenced_variance(weighted, model.n_rows)
    noise_var = max((noise_var * dof - walk_rss) / dof, white)
    # and so is its slow part out of the residuals' correlation: the camera's own noise is
    # correlated over a few frames at most, so its autocorrelation time is measured on the
    # residuals less their running mean over half a second (the walk's leftovers are slower)
    fast = _fast_part(resid, HIGH_PASS_ROWS)
    tau_noise = 0.5 * (autocorrelation_time(fast[:, 0]) + autocorrelation_time(fast[:, 1]))
    tau_noise = min(tau_noise, tau_int)
    return noise_var * inverse * tau_noise + inverse @ spread @ inverse, tau_noise


#: Rows of the running mean taken out of the residuals before their autocorrelation time is
#: measured for the camera's noise once the odometry's walk is modelled (0.5 s at 29.97 fps).
HIGH_PASS_ROWS = 15


def _fast_part(resid: np.ndarray, rows: int) -> np.ndarray:
    """(N, 2) residuals less their centred running mean over ``rows`` rows."""
    kernel = np.ones(rows) / rows
    out = np.empty_like(resid)
    for axis in range(resid.shape[1]):
        smooth = np.convolve(resid[:, axis], kernel, mode="same")
        out[:, axis] = resid[:, axis] - smooth
    return out


def _differenced_variance(weighted: np.ndarray, n: int) -> float:
    """Per-residual variance of the white part of the (2N,) weighted residuals, from their
    first differences row to row (a smooth misfit hardly moves between neighbours; white noise
    doubles its variance in a difference)."""
    parts = [np.diff(weighted[:n]), np.diff(weighted[n:])]
    values = np.concatenate(parts)
    return float(np.mean(values ** 2) / 2.0) if len(values) else 0.0


def odometry_walk_covariance(model: JointModel, x: np.ndarray, row_weights: np.ndarray,
                             data_jacobian: np.ndarray) -> tuple[np.ndarray, float] | None:
    """``J' Cov(e) J`` (P, P) of the odometry's random walks -- the part of the data's error the
    log model's knots do not describe, for the sandwich ``inv(J'J) J' Cov(e) J inv(J'J)`` --
    and ``trace(Cov(e))`` (the walk's share of the weighted residuals' expected sum of squares
    before the fit absorbs ``trace(inv(J'J) J' Cov(e) J)`` of it); None when the log model
    declares no walk.

    An increment ``eta`` of the heading walk at log time ``s`` turns the rest of the log's path
    about its point there, ``delta p(t) = eta J (p(t) - p(s))`` for ``t > s``; one ``zeta`` of
    the distance walk moves the rest along the direction of motion there, ``zeta u(s)``.  The
    increments are independent (variance ``q^2 ds``, one per camera row's interval), so with
    ``A_i = J_i' S_i s R`` (the weighted data rows of row ``i``, the frame's scale and
    rotation) the heading's column for increment ``k`` is ``sum_{i>=k} A_i J (p_i - p_k)``:
    suffix sums, O(N P).  The knots still absorb what they can of the walk -- the sandwich
    says how much of it is left in the parameters, which a noise-only covariance (white
    residuals, inflated by their autocorrelation) cannot.

    Parameters
    ----------
    model
        The joint model.
    x
        The fitted parameters.
    row_weights
        (2N,) the robust weights of the data residuals.
    data_jacobian
        (2N, P) the data rows of the stacked Jacobian (weights included).
    """
    log_model = model.log_model
    q_heading = float(getattr(log_model, "odometry_heading_walk_rad_per_sqrt_s", 0.0))
    q_distance = float(getattr(log_model, "odometry_distance_walk_m_per_sqrt_s", 0.0))
    if q_heading <= 0 and q_distance <= 0:
        return None
    n = model.n_rows
    evaluation = model.evaluate(x, derivatives=False)
    params = evaluation.params
    tau = evaluation.tau
    p = params.scale * evaluation.state.p  # (N, 2) log frame, m
    c, s = np.cos(params.rotation_rad), np.sin(params.rotation_rad)
    rot = np.array([[c, -s], [s, c]])
    weight = model.sqrt_weights * np.sqrt(np.minimum(row_weights[:n], row_weights[n:]))
    # A_i (N, P, 2): d(data residual)/dx transposed, times the residual's weight, times R
    rows = np.stack([data_jacobian[:n], data_jacobian[n:]], axis=2) * weight[:, None, None]
    a = rows @ rot
    interval = np.diff(np.concatenate([[0.0], tau]))
    interval = np.clip(interval, 0.0, None)
    total = np.zeros((len(x), len(x)))
    trace = 0.0  # trace(Cov(e)): sum over increments of q^2 ds sum_{i>=k} |w_i delta p_i|^2
    w2 = weight ** 2

    def suffix(values: np.ndarray) -> np.ndarray:
        return np.cumsum(values[::-1], axis=0)[::-1]

    suffix_a = suffix(a)  # sum_{i>=k} A_i   (N, P, 2)
    if q_heading > 0:
        sw2, sw2p = suffix(w2), suffix(w2[:, None] * p)
        sw2pp = suffix(w2 * np.sum(p ** 2, axis=1))
        spread = sw2pp - 2.0 * np.sum(p * sw2p, axis=1) + np.sum(p ** 2, axis=1) * sw2
        trace += float(np.sum(q_heading ** 2 * interval * spread))
        perp = np.stack([-p[:, 1], p[:, 0]], axis=1)  # J p_i
        suffix_ap = np.cumsum(np.einsum("ipj,ij->ip", a, perp)[::-1], axis=0)[::-1]
        perp_k = perp  # J p_k
        columns = suffix_ap - np.einsum("kpj,kj->kp", suffix_a, perp_k)  # (N, P)
        scaled = columns * (q_heading * np.sqrt(interval))[:, None]
        total += scaled.T @ scaled
    if q_distance > 0:
        step = np.gradient(p, axis=0)
        length = np.hypot(step[:, 0], step[:, 1])
        direction = np.where(length[:, None] > 0, step / np.where(length > 0, length, 1.0)[:, None],
                             0.0)
        columns = np.einsum("kpj,kj->kp", suffix_a, direction)
        # the distance walk accrues with travel: no slip of a standing robot's wheels
        moving = (length > 0).astype(float)
        scaled = columns * (q_distance * np.sqrt(interval) * moving)[:, None]
        total += scaled.T @ scaled
        trace += float(np.sum(q_distance ** 2 * interval * moving * suffix(w2)))
    return total, trace


def model_residuals_xy(model: JointModel, x: np.ndarray) -> np.ndarray:
    """(N, 2) camera minus model at ``x`` (m, unweighted)."""
    r = model.residual(x)
    n = model.n_rows
    return np.stack([r[:n], r[n:]], axis=1) / model.sqrt_weights[:, None]


def fit_joint(video_t: np.ndarray, camera_xy: np.ndarray, weights: np.ndarray,
              log_model: RigidLog | SkidSteerOdometry, log_start_video_s: float,
              options: JointFitOptions, *, drift_ppm: float = 0.0,
              max_evaluations: int = 300, noise_scale_m: float = 5e-4,
              camera_theta: np.ndarray | None = None,
              theta_sigma: np.ndarray | None = None) -> JointFit:
    """Fit time mapping, transform, lever arm and the log model's parameters to the camera rows.

    Parameters
    ----------
    video_t
        (N,) camera row times (s, video clock); all must map inside the log near the start value.
    camera_xy
        (N, 2) camera positions (m).
    weights
        (N,) relative weights of the rows (e.g. median(sigma) / sigma).
    log_model
        The log and how it may be wrong (:mod:`vass.alignment.odometry_model`).
    log_start_video_s
        Starting value (or, with ``fit_time`` false, the fixed value) of the log's first row's
        video time (s).
    options
        What to estimate.
    drift_ppm
        Starting (or fixed) clock drift (ppm).
    max_evaluations
        Cap on the residual evaluations of each pass.
    noise_scale_m
        The camera's noise per axis (m), which puts the log model's prior in the data's units.
    camera_theta, theta_sigma
        The camera's measured heading per row and its sigma (rad), or None (see
        :class:`JointModel`).
    """
    model = JointModel(video_t, camera_xy, weights, log_model, options,
                       log_start_video_s=log_start_video_s, drift_ppm=drift_ppm,
                       noise_scale_m=noise_scale_m, camera_theta=camera_theta,
                       theta_sigma=theta_sigma)
    solution = solve_robust(model, model.initial(log_start_video_s, drift_ppm),
                            robust=options.robust, max_evaluations=max_evaluations)
    x, rw = solution.x, solution.row_weights
    params = model.unpack(x)
    cov, tau_int = parameter_covariance(model, x, rw)
    names = model.names
    sigma = {name: float(np.sqrt(max(cov[i, i], 0.0))) for i, name in enumerate(names)}
    if options.fit_scale:  # report the scale's sigma, not its log's
        sigma["scale"] = sigma.pop("log_scale") * params.scale
    n = model.n_rows
    return JointFit(log_start_video_s=float(params.log_start_video_s),
                    drift_ppm=float(params.drift_ppm),
                    transform=Similarity2D(float(params.rotation_rad), params.translation_m,
                                           float(params.scale)),
                    lever_arm=np.asarray(params.lever_arm_m, dtype=float),
                    residuals=model_residuals_xy(model, x),
                    robust_weights=np.minimum(rw[:n], rw[n:]), sigma=sigma,
                    parameter_names=names, covariance=cov, autocorrelation_time=float(tau_int),
                    huber_threshold_m=solution.huber_threshold_m,
                    n_function_evaluations=solution.n_function_evaluations,
                    odometry_parameters={name: float(v) for name, v in
                                         zip(log_model.names, params.odometry, strict=True)},
                    model=model, x=x)


def autocorrelation_time(series: np.ndarray, max_lag: int | None = None) -> float:
    """Integrated autocorrelation time ``1 + 2 sum_k rho_k`` of a series (in samples).

    The sum runs until the autocorrelation first drops to zero (initial-positive-sequence rule),
    so white noise gives about 1 and a slowly drifting residual gives its correlation length:
    the factor by which correlated residuals inflate a least-squares variance.
    """
    x = np.asarray(series, dtype=float)
    x = x - x.mean()
    n = len(x)
    if n < 4 or not np.any(x):
        return 1.0
    size = 1 << int(np.ceil(np.log2(2 * n)))
    spectrum = np.fft.rfft(x, size)
    acf = np.fft.irfft(spectrum * np.conj(spectrum), size)[:n]
    acf = acf / acf[0]
    limit = n // 2 if max_lag is None else min(max_lag, n - 1)
    rho = acf[1:limit + 1]
    stop = np.flatnonzero(rho <= 0)
    rho = rho[: stop[0]] if stop.size else rho
    return float(max(1.0, 1.0 + 2.0 * rho.sum()))


def _typical_scale(name: str) -> float:
    if name.startswith(("heading_knot_", "distance_knot_")):
        return 1e-3
    return {"log_start_video_s": 1e-3, "clock_drift_ppm": 10.0, "rotation_rad": 1e-3,
            "tx_m": 1e-3, "ty_m": 1e-3, "log_scale": 1e-3, "lever_x_m": 1e-3,
            "lever_y_m": 1e-3, "distance_scale_error": 1e-3, "yaw_rate_scale_error": 1e-3,
            "lateral_slip_s2_per_m": 1e-2}[name]
