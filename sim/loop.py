"""The simulation core: N robots stepped together, one set of numpy operations per control step.

Per control period T (10 ms): measure (odometry or truth) -> tracking error -> differentiator ->
controller -> feedback linearisation (nominal parameters) -> command limits -> anti-windup ->
serial link (the command acts ``delay_s`` later) -> plant over the fine grid -> encoders and
odometry.  A single run is N = 1; the Monte Carlo uses the same code with N robots.

Speed: with one robot a step costs what its ~90 numpy calls cost (about half a microsecond
each, whatever the arrays' size), so the loop allocates every array and takes every view before
the first step, computes into them (``out`` arguments), keeps scalars as 0-d arrays, records a
step with one copy, and skips work that cannot change the result (the integrand while every
integrator is held).  The arithmetic is that of the plain formulas, operation for operation:
the results are the same to the last bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sim.control.linearisation import Linearisation
from sim.differentiator import LevantDifferentiator, differentiate
from sim.limits import CommandLimits, apply_limits, limit_bounds
from sim.model.frame import HeadingAxes
from sim.model.parameters import NOMINAL, ModelParameters
from sim.model.plant import PlantState, PlantStepper, plant_coefficients
from sim.scenario import Scenario
from sim.sensors import DeadReckoning, Odometry, SensorModel
from vass_base.errors import InputError

FEEDBACKS = ("odometry", "truth")
ERROR_DERIVATIVES = ("measured", "differentiator")

# The signals recorded at every control step, as rows of one (F, N) array: the loop computes
# each signal into its rows, and recording a step is a single copy of that array.  The first
# four are those a Monte Carlo batch keeps (``full_record=False``); e and de are adjacent.
SIGNALS = (("xy", 2), ("true_xy", 2), ("u", 2), ("e", 2), ("de", 2), ("theta", 1), ("vw", 2),
           ("u_raw", 2), ("z", 2), ("true_theta", 1))
BATCH_SIGNALS = ("xy", "true_xy", "u", "e")
SIGNAL_ROWS = {name: slice(start - size, start) for (name, size), start in
               zip(SIGNALS, np.cumsum([size for _, size in SIGNALS]).tolist(), strict=True)}


def signal_views(rows: np.ndarray) -> dict[str, np.ndarray]:
    """Views of the :data:`SIGNALS` held in ``rows`` (..., F, N) (all of them, or the first F
    rows' worth): (..., 2, N) or (..., N) each."""
    return {name: rows[..., SIGNAL_ROWS[name].start, :] if size == 1 else
            rows[..., SIGNAL_ROWS[name], :] for name, size in SIGNALS
            if SIGNAL_ROWS[name].stop <= rows.shape[-2]}


@dataclass(frozen=True)
class LoopConfig:
    """How the loop runs.

    Attributes
    ----------
    sample_time_s : float
        Control period (0.01 s, paper section V-A).
    substeps : int
        Plant steps per control period (10: a 1 ms grid, also the truth's sampling).
    feedback : {"odometry", "truth"}
        What the controller sees: the firmware's odometry (default) or the true pose.
    sensors : SensorModel
        Encoders, odometry and serial link.
    limits : CommandLimits
        The robot's command limits.
    nominal : ModelParameters
        The parameters the controller believes (and the plant has outside phase 2).
    error_derivative : {"measured", "differentiator"}
        How every controller gets de/dt.  ``measured`` (default): eq. (19) from the measured
        pose and velocities (the paper: "q and eta are measured") minus the reference's velocity
        estimated by the differentiator from the sampled reference (section III-B: "to estimate
        the derivative of the reference trajectory").  ``differentiator``: the differentiator
        applied to the measured error e itself.
    differentiator : LevantDifferentiator
        Its gains; L = None takes 1.5 x the reference's largest acceleration (``measured``) or
        1 m/s^2, a bound of |d^2e/dt^2| in the transients (``differentiator``).
    slip_gradient : float
        Lateral slip angle per lateral acceleration, rad/(m/s^2) (plant, see sim.model.plant).
    anti_windup : bool
        Hold the integrators while a command limit is active (conditional integration).
    """

    sample_time_s: float = 0.01
    substeps: int = 10
    feedback: str = "odometry"
    sensors: SensorModel = field(default_factory=SensorModel)
    limits: CommandLimits = field(default_factory=CommandLimits)
    nominal: ModelParameters = NOMINAL
    error_derivative: str = "measured"
    differentiator: LevantDifferentiator = field(default_factory=LevantDifferentiator)
    slip_gradient: float = 0.05
    anti_windup: bool = True

    def __post_init__(self) -> None:
        if self.error_derivative not in ERROR_DERIVATIVES:
            raise InputError(f"unknown error derivative {self.error_derivative!r}; choose "
                             "measured or differentiator")
        if self.feedback not in FEEDBACKS:
            raise InputError(f"unknown feedback {self.feedback!r}; choose odometry or truth")
        if not (math.isfinite(self.sample_time_s) and self.sample_time_s > 0):
            raise InputError(f"sample time must be > 0 s (got {self.sample_time_s})")
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise InputError(f"substeps must be a positive integer (got {self.substeps})")
        h = self.sample_time_s / self.substeps
        ratio = self.sensors.delay_s / h
        if abs(ratio - round(ratio)) > 1e-6:
            raise InputError(f"serial delay {self.sensors.delay_s} s must be a multiple of the "
                             f"plant step {h} s")

    @property
    def plant_step_s(self) -> float:
        return self.sample_time_s / self.substeps


@dataclass
class RawRun:
    """Arrays recorded by :func:`run_batch` (time first, robots last).

    ``record`` holds, per control step: ``xy`` (K, 2, N) position of P as the controller saw it,
    ``theta``, ``v``, ``omega`` (K, N) as seen, ``e``, ``de`` (K, 2, N) the error and its
    differentiator estimate, ``u`` (K, 2, N) the commands sent, ``u_raw`` the commands asked
    for, ``limited`` (K, N) whether a limit acted, ``z`` (K, 2, N) the integrator state,
    ``true_xy`` (K, 2, N) and ``true_theta`` (K, N) the true state at the control instants;
    with ``full_record=False`` only ``xy``, ``true_xy``, ``u``, ``e`` and ``limited``.
    ``truth`` holds the 1 kHz true state: ``xy`` (K m + 1, 2, N), ``theta`` (K m + 1, N),
    ``vw`` (K m + 1, 2, N).

    Attributes
    ----------
    t
        Control instants (K,) s.
    record
        The per-step arrays above, by name.
    truth_t
        Times of the 1 kHz truth (K m + 1,) s; None when the truth was not recorded.
    truth
        The 1 kHz true state above, by name; None when not recorded.
    phase
        The scenario's phase index at each control instant (K,).
    """

    t: np.ndarray
    record: dict[str, np.ndarray]
    truth_t: np.ndarray | None
    truth: dict[str, np.ndarray] | None
    phase: np.ndarray


def resolve_differentiator(config: LoopConfig, ref_acc: np.ndarray) -> LevantDifferentiator:
    """The differentiator with its L filled in (see :class:`LoopConfig`)."""
    diff = config.differentiator
    if diff.lipschitz is not None:
        return diff
    if config.error_derivative == "measured":
        bound = 1.5 * float(np.max(np.hypot(ref_acc[:, 0], ref_acc[:, 1])))
        lipschitz = max(bound, 1e-3)
    else:
        lipschitz = 1.0
    return LevantDifferentiator(lipschitz, diff.lambda1, diff.lambda0)


def run_batch(controller, scenario: Scenario, config: LoopConfig, n: int = 1,
              phase_factors: np.ndarray | None = None, seed: int | None = 0,
              record_truth: bool = True, dtype: type = np.float64,
              progress: bool = False, full_record: bool = True) -> RawRun:
    """Simulate ``n`` robots under ``controller`` on ``scenario``.

    Parameters
    ----------
    controller
        A controller from :mod:`sim.control` (gains; the loop owns its integrator state).
    phase_factors : (P, 6, N) array, optional
        True parameter factors per phase and robot (default: the scenario's, for every robot).
    seed : int or None
        Seed of the measurement noise.
    record_truth : bool
        Keep the 1 kHz true state (a single run) or only its values at the control instants
        (a large Monte Carlo batch).
    dtype
        Precision of the per-step record (float32 halves a large batch's memory).
    full_record : bool
        Keep every signal (default), or only :data:`BATCH_SIGNALS` (what the Monte Carlo's
        per-run metrics use; two fifths of a large batch's memory).
    progress : bool
        Show a progress bar (tqdm, stderr).
    """
    T = config.sample_time_s
    m = int(config.substeps)
    h = T / m
    steps = int(math.ceil(scenario.duration / T - 1e-9))
    t = np.arange(steps) * T
    ref_pos, _, ref_acc = scenario.reference_at(t)
    diff = resolve_differentiator(config, ref_acc)
    measured_derivative = config.error_derivative == "measured"
    # the reference and its estimated velocity do not depend on the robots: computed before the
    # loop, as lists of per-step (2, 1) arrays (indexing a list is cheaper than an array)
    if measured_derivative:
        ref_vel_est = list(np.ascontiguousarray(differentiate(ref_pos, T, diff)[:, :, None]))
    ref_pos = list(np.ascontiguousarray(ref_pos[:, :, None]))
    ref_acc = list(np.ascontiguousarray(ref_acc[:, :, None]))
    phase = scenario.phase_index(t)
    phase_list = phase.tolist()
    nominal = config.nominal
    if phase_factors is None:
        phase_factors = np.repeat(scenario.factors()[:, :, None], n, axis=2)
    true_params = phase_factors * nominal.vector()[None, :, None]  # (P, 6, N)
    d = nominal.d
    sensors = config.sensors
    rng = np.random.default_rng(seed)
    delay_steps = int(round(sensors.delay_s / h))
    lag_periods, switch_sub = divmod(delay_steps, m)
    coeffs = [plant_coefficients(p, h, m, switch_sub * h) for p in true_params]
    use_truth = config.feedback == "truth"
    jitter_sigma = sensors.wheel_jitter_m
    linearisation = Linearisation(nominal, n)
    limits = config.limits
    bounds = limit_bounds(limits, T)
    anti_windup = config.anti_windup
    step_fn = controller.step
    # constants as arrays: numpy converts a Python float on every use
    period, inv_period, arm = np.array(T), np.array(1.0 / T), np.array(d)
    speed_and_arm = np.repeat([[1.0], [d]], n, axis=1)  # [v, w] * this = [v, d w]

    # this step's signals, as rows of one array (recording a step is one copy of it)
    now = np.zeros((SIGNAL_ROWS[SIGNALS[-1][0]].stop, n))
    signals = signal_views(now)
    seen_xy, seen_theta, seen_vw, e, de, u_rec, u_raw, z_rec, true_xy, true_theta = (
        signals[name] for name in ("xy", "theta", "vw", "e", "de", "u", "u_raw", "z", "true_xy",
                                   "true_theta"))
    seen_v, seen_w = seen_vw
    # e and de are adjacent rows: one (2, 2, N) view of both (one np.abs for both in HOST)
    e_and_de = now[SIGNAL_ROWS["e"].start:SIGNAL_ROWS["de"].stop].reshape(2, 2, n)

    # state (the loop owns all of it) and work arrays, allocated once; every view used in the
    # loop is taken here (indexing an array costs as much as a small numpy operation)
    start = PlantState.initial(n, scenario.start_pose)
    true_xy[...], true_theta[...] = start.xy, start.theta
    # the plant's position and heading are kept in the rows they are recorded from
    plant = PlantState(true_xy, true_theta, start.vw)
    stepper = PlantStepper(plant, m, d, config.slip_gradient)
    odo = Odometry.start(n, scenario.start_pose, d)
    # odometry's heading is kept in the row it is recorded from (with odometry feedback)
    seen_theta[...] = odo.theta
    if not use_truth:
        odo.theta = seen_theta
    dead_reckoning = DeadReckoning(sensors, n)
    measured = dead_reckoning.measured  # odometry's [distance, heading change], last period
    z = np.zeros((controller.n_integrators, 2, n))
    z_first = z[0]
    dz0 = plant.xy - ref_pos[0]
    dz1 = np.zeros((2, n))
    # commands sent, newest last; over a period the link delivers sent[0] until the switch,
    # then sent[1] (the command of lag_periods periods ago)
    sent = np.zeros((lag_periods + 2, 2, n))
    older, newer = sent[:-1], sent[1:]
    delivered, u_prev, u_new = sent[:2], sent[-2], sent[-1]
    seen_axes = HeadingAxes((n,))  # of the heading the controller sees
    axes = seen_axes.axes
    heading = axes[0]
    body_velocity = np.empty((2, n))  # [v, d w] (eq. 19)
    body_by_axis = body_velocity[:, None]
    parts = np.empty((2, 2, n))
    part0, part1 = parts

    kept = now if full_record else now[:SIGNAL_ROWS[BATCH_SIGNALS[-1]].stop]
    record = np.empty((steps,) + kept.shape, dtype=dtype)
    limited_record = np.empty((steps, n), dtype=bool)
    truth = None
    if record_truth:
        truth = {"xy": np.empty((steps * m + 1, 2, n)), "theta": np.empty((steps * m + 1, n)),
                 "vw": np.empty((steps * m + 1, 2, n))}
        truth["xy"][0], truth["theta"][0], truth["vw"][0] = plant.xy, plant.theta, plant.vw
        # the rows after the start, one block of m per control step (views)
        truth_xy, truth_theta, truth_vw = (truth[key][1:].reshape((steps, m) + truth[key].shape[1:])
                                           for key in ("xy", "theta", "vw"))
        fine_xy = stepper.xy.transpose(1, 0, 2)
        fine_theta = stepper.theta[1:]
        fine_vw = stepper.vw[:, 1:].transpose(1, 0, 2)
    block = 512  # noise drawn in blocks: one generator call per block, same stream per seed
    noise = None

    bar = None
    if progress:
        from vass_base.progress import progress_bar

        bar = progress_bar(steps, f"simulating {n} robot(s)", "step", leave=False,
                           mininterval=0.5)
    for k in range(steps):
        if bar is not None and k % 200 == 0:
            bar.update(min(200, steps - k))
        # what the controller sees: P, the heading (and its axes), v and omega
        if use_truth:
            seen_xy[...] = plant.xy
            seen_theta[...] = plant.theta
            seen_vw[...] = plant.vw
            seen_axes.update(seen_theta)
        else:  # seen_theta is odo.theta
            seen_axes.update(seen_theta)
            # P = C + d (cos, sin), as Odometry.position_p
            np.add(np.multiply(heading, arm, seen_xy), odo.xy, seen_xy)
            np.multiply(measured, inv_period, seen_vw)
        np.subtract(seen_xy, ref_pos[k], e)
        if measured_derivative:
            # eq. (19): dP/dt = v (cos, sin) + d w (-sin, cos) (body to world, see
            # sim.model.frame), minus the estimated velocity of the reference
            np.multiply(seen_vw, speed_and_arm, body_velocity)
            np.multiply(axes, body_by_axis, parts)
            np.add(part0, part1, de)
            np.subtract(de, ref_vel_est[k], de)
        else:
            dz0, dz1 = diff.step(dz0, dz1, e, T)
            de[...] = dz1
        nu, integrand = step_fn(z, e, de, e_and_de)
        linearisation.inputs(nu, ref_acc[k], axes, seen_v, seen_w, u_raw)
        older[...] = newer
        u, limited = apply_limits(u_raw, u_prev, T, limits, bounds, out=u_new)
        # conditional integration: a robot's integrators hold while a limit acts; when all are
        # held (most steps for HOST and ST) the integrand is not computed at all (z + 0 = z),
        # when none is the hold mask is not applied (x * 1 = x)
        held = np.count_nonzero(limited) if anti_windup else 0
        if held < n:
            increment = np.multiply(integrand(), period)
            if held:
                np.multiply(increment, ~limited, increment)
            np.add(z, increment, z)
            z_rec[...] = z_first  # (the row keeps its value while z holds)
        u_rec[...] = u
        record[k] = kept
        limited_record[k] = limited
        stepper.advance(coeffs[phase_list[k]], delivered)
        if truth is not None:
            truth_xy[k] = fine_xy
            truth_theta[k] = fine_theta
            truth_vw[k] = fine_vw
        if not use_truth:
            jitter = None
            if jitter_sigma > 0:
                if k % block == 0:
                    noise = rng.normal(0.0, jitter_sigma, (block, 2, n))
                jitter = noise[k % block]
            dead_reckoning.update(odo, stepper.travel, jitter)
    if bar is not None:
        bar.close()
    rec = signal_views(record)
    if full_record:
        vw = rec.pop("vw")
        rec["v"], rec["omega"] = vw[:, 0], vw[:, 1]
    rec["limited"] = limited_record
    truth_t = np.arange(steps * m + 1) * h if record_truth else None
    return RawRun(t, rec, truth_t, truth, phase)
