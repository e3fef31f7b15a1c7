"""Controllers and the differentiator."""

from __future__ import annotations

import numpy as np
import pytest

from sim.control import make_controller
from sim.control.host import HostController, formula_betas, host_terms, weights
from sim.differentiator import LevantDifferentiator, differentiate
from vass_base.errors import InputError


def test_host_with_r_1_is_super_twisting():
    # r = 1: v0 = -l1 ceil(s)^(1/2), d1V1 = (b0 + 1)^(b0/(b0 + 1)) sign(s): ST with
    # k1 = kP l1, k2 = kI (b0 + 1)^(b0/(b0 + 1)); exact up to rounding
    s = np.linspace(-2, 2, 41)
    for b0 in (0.5, 2 / 3, 2.0):
        v0, dv = host_terms((s,), (0.8,), (b0,))
        np.testing.assert_allclose(v0, -0.8 * np.sign(s) * np.sqrt(np.abs(s)), atol=1e-12)
        expected = np.sign(s) * (b0 + 1) ** (b0 / (b0 + 1))
        np.testing.assert_allclose(dv[s != 0], expected[s != 0], rtol=1e-12)


def test_formula_betas_make_v0_homogeneous_and_paper_betas_do_not():
    # with weights p1 = 1 (s), p2 = 2/3 (s'), V0(l^p1 s, l^p2 s') = l^(b0+1) V0(s, s') exactly
    # when (b_(i-1) + 1) p_i = b0 + 1, which is the paper's beta formula
    p = weights(2)
    s, ds = np.array([0.3, -0.1]), np.array([-0.2, 0.4])

    def lyap(s, ds, beta):
        b0, b1 = beta
        u1 = -1.0 * np.sign(s) * np.abs(s) ** (p[1] / p[0])
        w1 = np.abs(s) ** (b0 + 1) / (b0 + 1)
        w2 = (np.abs(ds) ** (b1 + 1) + b1 * np.abs(u1) ** (b1 + 1)) / (b1 + 1) \
            - ds * np.sign(u1) * np.abs(u1) ** b1
        return w1 + w2

    lam = 1.7
    fb = formula_betas(2)
    np.testing.assert_allclose(fb, [2 / 3, 1.5])
    ratio = lyap(lam ** p[0] * s, lam ** p[1] * ds, fb) / lyap(s, ds, fb)
    np.testing.assert_allclose(ratio, lam ** (fb[0] + 1), rtol=1e-12)
    ratio = lyap(lam ** p[0] * s, lam ** p[1] * ds, (0.5, 4.0)) / lyap(s, ds, (0.5, 4.0))
    assert np.all(np.abs(ratio / lam ** 1.5 - 1) > 0.05)


def test_host_order_two_drives_a_double_integrator_to_zero():
    # s'' = u + 0.05 sin(t) with the paper's gains but kI = 1 (a perturbation HOST's integral
    # must cancel); 40 s at 1 ms.  Finite-time convergence -> |s| < 1e-3 at the end.
    ctrl = HostController(kp=2.0, ki=1.0, beta=formula_betas(2))
    s, ds, z, h = np.array([0.5]), np.array([0.0]), np.zeros((1, 1)), 1e-3
    for k in range(40000):
        nu, rate = ctrl.output_and_integrand(z[None], s, ds)
        z = z + h * rate[0]
        dds = nu + 0.05 * np.sin(k * h)
        s, ds = s + h * ds, ds + h * dds
    assert abs(s[0]) < 1e-3


@pytest.mark.parametrize("name,gains", [("host", {"kp": -0.5}), ("host", {"l": (0.8, -1.0)}),
                                        ("st", {"k1": -1.0}), ("st", {"lam": 0.0}),
                                        ("pid", {"kd": -3.0})])
def test_wrong_sign_gains_are_refused(name, gains):
    with pytest.raises(InputError):
        make_controller(name, **gains)


def test_unknown_controller_is_refused():
    with pytest.raises(InputError, match="unknown controller"):
        make_controller("mpc")


def test_differentiator_accuracy_on_a_sine():
    # f = 0.2 sin(0.5 t) sampled at 10 ms, L = 0.1 >= |f''| = 0.05.  Euler-sampled Levant
    # differentiator: z1 moves by lambda0 L T = 1.1e-3 m/s per sample and settles into a limit
    # cycle a few samples long (accuracy ~ L T, Levant 2003); measured 2.1 lambda0 L T, bound
    # 3 lambda0 L T.
    T = 0.01
    t = np.arange(0, 60, T)
    f = 0.2 * np.sin(0.5 * t)
    diff = LevantDifferentiator(0.1)
    z1 = differentiate(f, T, diff)
    err = np.abs(z1 - 0.1 * np.cos(0.5 * t))[t > 20]
    # (3.3 mm/s: a real differentiator, 30 times better than its initial error of 0.1 m/s)
    assert err.max() <= 3 * 1.1 * 0.1 * T


def test_differentiate_is_the_array_step_to_the_bit():
    # differentiate() runs the Euler step on Python floats (speed); it must be the same
    # arithmetic as LevantDifferentiator.step on arrays, so exact equality, not a tolerance
    rng = np.random.default_rng(3)
    f = np.cumsum(rng.normal(0, 0.01, (400, 2, 3)), axis=0)
    diff = LevantDifferentiator(0.7)
    z0, z1 = f[0].copy(), np.full(f[0].shape, 0.2)
    expected = np.empty_like(f)
    for k in range(len(f)):
        z0, z1 = diff.step(z0, z1, f[k], 0.01)
        expected[k] = z1
    np.testing.assert_array_equal(differentiate(f, 0.01, diff, 0.2), expected)


@pytest.mark.parametrize("name", ["host", "st", "pid"])
def test_deferred_integrand_is_the_integrand(name):
    # the loop calls step() and computes the integrand only when an integrator is not held;
    # both routes are the same arithmetic, so exact equality
    ctrl = make_controller(name)
    rng = np.random.default_rng(4)
    e, de, z = rng.normal(0, 0.05, (2, 5)), rng.normal(0, 0.05, (2, 5)), rng.normal(0, 1, (1, 2, 5))
    nu, rate = ctrl.output_and_integrand(z, e, de)
    nu2, integrand = ctrl.step(z, e, de, np.stack((e, de)))
    np.testing.assert_array_equal(nu, nu2)
    np.testing.assert_array_equal(rate, integrand())
    np.testing.assert_array_equal(nu, ctrl.output(z, e, de))
    np.testing.assert_array_equal(rate, ctrl.integrand(z, e, de))
