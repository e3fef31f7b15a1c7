"""The plant, eq. (1)-(2), stepped over one control interval for a batch of robots.

State per robot: the controlled point P = (x, y) (m), the heading ``theta`` (rad), the speed
``v`` of the no-slip point C = P - d (cos theta, sin theta) (m/s) and the yaw rate ``omega``
(rad/s).  Eq. (2) is a pair of first-order velocity loops,

    dv/dt = (-c4 v + c3 omega^2 + v_r) / c1,   domega/dt = (-c6 omega - c5 v omega + omega_r) / c2.

With the inputs held over the interval (zero-order hold, switching once, at the serial link's
delay) and the small couplings c3 omega^2 and c5 v omega frozen at the interval's start (they
change the accelerations by < 1e-4 of their size over 10 ms), v and omega have a closed form, and
so has theta = theta0 + integral of omega.  Eq. (1), with the lateral slip term (``g``, below),

    dx/dt = v cos theta - (d - g v^2) omega sin theta,
    dy/dt = v sin theta + (d - g v^2) omega cos theta,

is integrated on the fine grid (1 ms) with the trapezoidal rule.
All coefficients that depend only on the parameters are computed once per phase
(:func:`plant_coefficients`), and :class:`PlantStepper` advances the state in place with work
arrays allocated once per run, so a control interval costs about 25 numpy operations whatever the
number of robots N and of fine steps m.  Arrays keep the robots on the last axis (grid points
before robots), so that with many robots every operation runs along contiguous memory.

Lateral slip: a skid-steered base turning at lateral acceleration a = v omega slides sideways at
C by an angle ``g * a`` (``slip_gradient``, rad per m/s^2); eq. (1) has no such term (for the
controller it is an unmodelled disturbance) and wheel odometry cannot see it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.model.frame import HeadingAxes


@dataclass
class PlantState:
    """Plant states of N robots.

    Attributes
    ----------
    xy
        (2, N) position of P (m).
    theta
        (N,) heading (rad).
    vw
        (2, N) speed of C (m/s) and yaw rate (rad/s).
    """

    xy: np.ndarray
    theta: np.ndarray
    vw: np.ndarray

    @classmethod
    def initial(cls, n: int, pose: tuple[float, float, float]) -> PlantState:
        xy = np.empty((2, n))
        xy[0], xy[1] = pose[0], pose[1]
        return cls(xy, np.full(n, float(pose[2])), np.zeros((2, n)))


@dataclass(frozen=True)
class PlantCoefficients:
    """Per-phase constants of the closed-form step (see :func:`plant_coefficients`).

    ``weights`` (3, 2, 2(m+1), N): for v (``[:, 0]``) and omega (``[:, 1]``), the weights of
    their start value, of the old and of the new input's steady state (axis 0, in that order) at
    the m+1 grid points of the interval (first half of axis 2) and in their integrals from the
    interval's start (second half).

    Attributes
    ----------
    weights
        (3, 2, 2(m+1), N), as above.
    inv_gain
        (2, 2, N): 1/c4, 1/c6, for the old and for the new input.
    coupling
        (2, N): -c5, c3 (the weights of v and omega in c3 w^2, -c5 v w).
    trapezoid
        (m, m+1): cumulative trapezoid weights of the grid's rates (s).
    """

    weights: np.ndarray
    inv_gain: np.ndarray
    coupling: np.ndarray
    trapezoid: np.ndarray


def input_matrix(theta: np.ndarray, c1: np.ndarray | float, c2: np.ndarray | float,
                 d: float) -> np.ndarray:
    """The 2x2 input matrix of eq. (20): d^2[x, y]/dt^2 = F + G(theta) [v_r, omega_r].

    Returns an array (2, 2, ...) with G[0] = [cos/c1, -d sin/c2], G[1] = [sin/c1, d cos/c2];
    its determinant is d / (c1 c2).
    """
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c / c1, -d * s / c2], [s / c1, d * c / c2]])


def plant_coefficients(params: np.ndarray, step_s: float, substeps: int,
                       switch_s: float) -> PlantCoefficients:
    """Constants of the closed-form interval step for true parameters ``params`` (6, N).

    For y' = -alpha (y - y_ss) with y_ss switching from ``old`` to ``new`` at ``switch_s``:
    y(tau) = y0 E + old (1 - E - L) + new L and its integral
    Y(tau) = y0 (1 - E)/alpha + old (tau - (1 - E)/alpha - M) + new M, where E = exp(-alpha tau),
    L = 1 - exp(-alpha (tau - switch)+), M = (tau - switch)+ - L / alpha.
    """
    c1, c2, c3, c4, c5, c6 = params
    alpha = np.stack((c4 / c1, c6 / c2))[:, :, None]
    tau = (step_s * np.arange(substeps + 1))[None, None, :]
    late = np.maximum(tau - switch_s, 0.0)
    e = np.exp(-alpha * tau)
    lag = 1.0 - np.exp(-alpha * late)
    m_term = late - lag / alpha
    a_start = np.concatenate((e, (1.0 - e) / alpha), axis=2)
    a_old = np.concatenate((1.0 - e - lag, tau - (1.0 - e) / alpha - m_term), axis=2)
    a_new = np.concatenate((lag, m_term), axis=2)
    weights = np.ascontiguousarray(np.stack((a_start, a_old, a_new)).transpose(0, 1, 3, 2))
    w = np.zeros((substeps + 1, substeps))
    for j in range(substeps):
        w[: j + 2, j] = step_s
        w[0, j] = w[j + 1, j] = 0.5 * step_s
    w = w.T  # position j after the start = sum over grid points i of w[j, i] * rate_i
    inv_gain = np.stack((1.0 / c4, 1.0 / c6))
    return PlantCoefficients(weights, np.stack((inv_gain, inv_gain)),
                             np.stack((-c5, c3)).astype(float), w)


class PlantStepper:
    """Advances the state of N robots over one control interval, in place, with work arrays (and
    views of them) allocated once.

    After :meth:`advance`, the fine grid of the interval is in ``xy`` (2, m, N) (positions after
    the start; the last row is the interval's end), ``theta`` (m+1, N) and ``vw`` (2, m+1, N)
    (from the start, row 0, to the end), and ``travel`` (2, N) holds the integral of v (m) and
    of omega (rad) over the interval (what the wheels turned through).  These arrays are
    overwritten by the next call.

    Parameters
    ----------
    state : PlantState
        The robots' state, advanced in place by :meth:`advance`.  Its ``vw`` is moved into the
        stepper's input array (the values are kept; ``state.vw`` then is a view of it).
    substeps : int
        Fine steps m per control interval.
    d : float
        Distance C -> P, m.
    slip_gradient : float
        Lateral slip angle per unit lateral acceleration at C, rad / (m/s^2).
    """

    def __init__(self, state: PlantState, substeps: int, d: float,
                 slip_gradient: float = 0.0) -> None:
        n = state.theta.shape[0]
        m1 = substeps + 1
        self.state = state
        # scalars as 0-d arrays: numpy converts a Python float on every use
        self._d = np.array(float(d))
        self._slip = np.array(float(slip_gradient)) if slip_gradient else None
        # [v, omega] at the start, the old and the new input's steady states: one product with
        # the weights gives all three terms of the closed form
        self._inputs = np.zeros((3, 2, 1, n))
        self._inputs[0, :, 0] = state.vw
        state.vw = self._inputs[0, :, 0]
        self._w0 = state.vw[1]
        self._steady = self._inputs[1:, :, 0]
        self._weighted = np.empty((2, n))  # [-c5 v, c3 w]
        # the couplings [c3 w^2, -c5 v w] frozen at the start, the same for the old and the new
        # input (two rows, so that the steady states are one same-shape operation)
        self._bias = np.empty((2, 2, n))
        self._bias_v, self._bias_w = self._bias[0]
        self._terms = np.empty((3, 2, 2 * m1, n))
        self._term = tuple(self._terms)
        # [v, omega] on the grid, then their integrals; a third row holds the lateral term
        # (d - g v^2) omega on the grid, so that [v, lateral] is a view (the body-frame rates)
        self._rows = np.empty((3, 2 * m1, n))
        self._solution = self._rows[:2]
        self._lateral = self._rows[2, :m1]
        self._body_by_axis = self._rows[::2, None, :m1]
        self.vw = self._solution[:, :m1]
        self._v, self._w = self.vw
        self._vw_end = self.vw[:, -1]
        self.travel = self._solution[:, -1]
        self._turned = self._solution[1, m1:]
        self.theta = np.empty((m1, n))
        self._theta_end = self.theta[-1]
        self._axes = HeadingAxes((m1, n))  # on the grid
        self._parts = np.empty((2, 2, m1, n))
        self._part = tuple(self._parts)
        self._rates = np.empty((2, m1, n))  # dP/dt on the grid
        self.xy = np.empty((2, substeps, n))
        self._xy_end = self.xy[:, -1]
        self._xy_start = state.xy[:, None]

    def advance(self, k: PlantCoefficients, commands: np.ndarray) -> None:
        """Move the state to the interval's end.

        Parameters
        ----------
        k : PlantCoefficients of the current phase.
        commands : (2, 2, N) array
            [v_r, omega_r] in effect before (``[0]``) and after (``[1]``) the switch time
            (m/s, rad/s).
        """
        state = self.state
        # steady states (u + [c3 w^2, -c5 v w]) [1/c4, 1/c6] of the old and the new input
        weighted = np.multiply(k.coupling, state.vw, self._weighted)
        np.multiply(weighted[1], self._w0, self._bias_v)
        np.multiply(weighted[0], self._w0, self._bias_w)
        self._bias[1] = self._bias[0]
        steady = np.add(commands, self._bias, self._steady)
        np.multiply(steady, k.inv_gain, steady)
        # the closed form on the grid: start value, old and new steady state, times their weights
        term = self._term
        np.multiply(self._inputs, k.weights, self._terms)
        sol = np.add(term[0], term[1], self._solution)
        np.add(sol, term[2], sol)
        theta = np.add(self._turned, state.theta, self.theta)
        v, w = self._v, self._w
        lateral = self._lateral  # (d - g v^2) omega
        if self._slip is not None:
            np.multiply(v, self._slip, lateral)
            np.multiply(lateral, v, lateral)
            np.subtract(self._d, lateral, lateral)
            np.multiply(lateral, w, lateral)
        else:
            np.multiply(w, self._d, lateral)
        # eq. (1): dP/dt = v (cos, sin) + (d - g v^2) omega (-sin, cos) (body to world, see
        # sim.model.frame)
        axes = self._axes.update(theta)
        part = self._part
        np.multiply(axes, self._body_by_axis, self._parts)
        np.add(part[0], part[1], self._rates)
        xy = np.matmul(k.trapezoid, self._rates, self.xy)
        np.add(xy, self._xy_start, xy)
        state.xy[...] = self._xy_end
        state.theta[...] = self._theta_end
        state.vw[...] = self._vw_end


def integrate_interval(state: PlantState, k: PlantCoefficients, d: float, u_old: np.ndarray,
                       u_new: np.ndarray, slip_gradient: float = 0.0
                       ) -> tuple[PlantState, np.ndarray, tuple[np.ndarray, ...]]:
    """Advance N robots over one control interval (a new state; ``state`` is left as it is).

    The functional form of :class:`PlantStepper` (which a loop uses, to avoid allocating).

    Parameters
    ----------
    state : PlantState at the interval's start.
    k : PlantCoefficients of the current phase.
    d : float
        Distance C -> P, m.
    u_old, u_new : (2, N) arrays
        [v_r, omega_r] in effect before and after the switch time (m/s, rad/s).
    slip_gradient : float
        Lateral slip angle per unit lateral acceleration at C, rad / (m/s^2).

    Returns
    -------
    new_state : PlantState at the interval's end.
    travel : (2, N) array
        Integral of v (m) and of omega (rad) over the interval (what the wheels turned through).
    fine : (xy (2, N, m), theta (m, N), vw (2, m, N))
        The state on the fine grid after the start (the last point is the interval's end).
    """
    new = PlantState(state.xy.copy(), state.theta.copy(), state.vw.copy())
    stepper = PlantStepper(new, k.trapezoid.shape[0], d, slip_gradient)
    stepper.advance(k, np.stack((u_old, u_new)))
    return new, stepper.travel, (stepper.xy.transpose(0, 2, 1), stepper.theta[1:],
                                 stepper.vw[:, 1:])
