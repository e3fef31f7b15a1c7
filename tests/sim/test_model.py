"""Plant, parameters, linearisation and limits."""

from __future__ import annotations

import numpy as np
import pytest

from sim.control.linearisation import error_acceleration, linearising_inputs
from sim.limits import CommandLimits, apply_limits
from sim.model.parameters import NOMINAL, ModelParameters, worst_case_corner
from sim.model.plant import PlantState, input_matrix, integrate_interval, plant_coefficients
from vass_base.errors import InputError


def test_input_matrix_determinant_is_d_over_c1_c2():
    theta = np.linspace(-3, 3, 7)
    g = input_matrix(theta, NOMINAL.c1, NOMINAL.c2, NOMINAL.d)
    det = g[0, 0] * g[1, 1] - g[0, 1] * g[1, 0]
    np.testing.assert_allclose(det, NOMINAL.d / (NOMINAL.c1 * NOMINAL.c2), rtol=1e-12)


def test_d_zero_is_refused():
    with pytest.raises(InputError, match="singular"):
        ModelParameters(d=0.0)


def test_linearisation_inverts_the_forward_model():
    # the complex-form inverse and the 2x2 forward model of eq. (20) are written independently;
    # composing them must give nu back to rounding (1e-12 m/s^2)
    rng = np.random.default_rng(1)
    n = 50
    theta, v, w = rng.uniform(-3, 3, n), rng.uniform(-0.7, 0.7, n), rng.uniform(-3, 3, n)
    nu = rng.normal(0, 0.5, (2, n))
    acc = np.array([[0.03], [-0.05]])
    u = linearising_inputs(nu, acc, theta, v, w, NOMINAL)
    back = error_acceleration(u, theta, v, w, acc, NOMINAL)
    np.testing.assert_allclose(back, nu, atol=1e-12)


def _rk4_reference(state, params, d, u_old, u_new, switch, T, n_fine=2000):
    """Eq. (1)-(2) integrated by RK4 with 5 us steps, couplings NOT frozen."""
    c1, c2, c3, c4, c5, c6 = params
    y = np.array([state.xy[0, 0], state.xy[1, 0], state.theta[0], state.vw[0, 0], state.vw[1, 0]])
    h = T / n_fine

    def f(t, y):
        u = u_old if t < switch - 1e-12 else u_new
        x, yy, th, v, w = y
        return np.array([v * np.cos(th) - d * w * np.sin(th), v * np.sin(th) + d * w * np.cos(th),
                         w, (c3 * w * w - c4 * v + u[0]) / c1,
                         (-c5 * v * w - c6 * w + u[1]) / c2])

    t = 0.0
    for _ in range(n_fine):
        k1 = f(t, y)
        k2 = f(t + h / 2, y + h / 2 * k1)
        k3 = f(t + h / 2, y + h / 2 * k2)
        k4 = f(t + h, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += h
    return y


def test_closed_form_interval_matches_rk4():
    # One 10 ms interval with a switch at 5 ms, at a brisk state (v 0.5 m/s, w 2 rad/s).  The
    # closed form freezes c5 v w (and c3 w^2) at the start; c5 v w moves at c5 (v' w + v w')
    # ~ 0.0036 * (0.5 * 2 + 0.5 * 1.5) = 6e-3 rad/s^2 per s, so omega errs by about
    # 0.5 * 6e-3 * T^2 / c2 = 1.5e-6 rad/s (bound 1e-5; v's c3 term is 10x smaller).  Positions:
    # trapezoid on the 1 ms grid, h^2 T |d2/dt2 velocity| / 12 < 1e-9 m, bound 1e-7 m.
    params = NOMINAL.scaled((0.8, 0.8, 1.2, 1.2, 1.2, 1.2)).vector()
    state = PlantState.initial(1, (0.3, -0.2, 0.7))
    state.vw[:] = [[0.5], [2.0]]
    u_old, u_new = np.array([[0.6], [2.5]]), np.array([[0.4], [1.5]])
    k = plant_coefficients(params[:, None], 0.001, 10, 0.005)
    new, travel, fine = integrate_interval(state, k, 0.15, u_old, u_new, 0.0)
    ref = _rk4_reference(state, params, 0.15, u_old[:, 0], u_new[:, 0], 0.005, 0.01)
    got = np.array([new.xy[0, 0], new.xy[1, 0], new.theta[0], new.vw[0, 0], new.vw[1, 0]])
    np.testing.assert_allclose(got[:3], ref[:3], atol=1e-7)
    np.testing.assert_allclose(got[3:], ref[3:], atol=1e-5)
    assert fine[0].shape == (2, 1, 10)


def test_worst_corner_is_the_documented_one():
    np.testing.assert_array_equal(worst_case_corner(0.2), [0.8, 0.8, 1.2, 1.2, 1.2, 1.2])


def test_limits_rate_then_magnitude():
    lim = CommandLimits()
    u_prev = np.array([[0.69], [0.0]])
    u, limited = apply_limits(np.array([[5.0], [-5.0]]), u_prev, 0.01, lim)
    np.testing.assert_allclose(u[:, 0], [0.692, -lim.alpha_max * 0.01])
    assert limited[0]
    u, limited = apply_limits(np.array([[0.691], [0.01]]), u_prev, 0.01, lim)
    assert not limited[0]
    u, limited = apply_limits(np.array([[0.9], [0.0]]), np.array([[0.699], [0.0]]), 0.01, lim)
    np.testing.assert_allclose(u[:, 0], [0.7, 0.0])
