"""Scenarios and references."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.scenario import make_scenario, with_duration
from vass_base.errors import InputError


def test_paper_scenario_is_the_papers():
    sc = make_scenario("paper")
    assert sc.start_pose == (0.2, 0.0, 0.0)
    assert math.isclose(sc.duration, 24 * math.pi)
    assert [p.start_s for p in sc.phases] == pytest.approx([0, 8 * math.pi, 16 * math.pi])
    pos, vel, acc = sc.reference_at(np.array([0.0, 8 * math.pi + 1, 16 * math.pi + 1]))
    np.testing.assert_allclose(pos[0], [1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(pos[1], [math.cos(0.25 * (8 * math.pi + 1)),
                                        math.sin(0.25 * (8 * math.pi + 1))], atol=1e-12)
    np.testing.assert_allclose(pos[2], [math.cos(0.25 * (16 * math.pi + 1)) - 0.2,
                                        math.sin(0.25 * (16 * math.pi + 1)) - 0.2], atol=1e-12)
    np.testing.assert_allclose(sc.phases[1].parameter_factors, [0.8, 0.8, 1.2, 1.2, 1.2, 1.2])
    assert sc.phases[0].parameter_factors == (1.0,) * 6


def test_random_perturbation_is_seeded_and_inside_the_box():
    a = make_scenario("paper", "random", seed=3).phases[1].parameter_factors
    b = make_scenario("paper", "random", seed=3).phases[1].parameter_factors
    c = make_scenario("paper", "random", seed=4).phases[1].parameter_factors
    assert a == b and a != c
    assert all(0.8 <= f <= 1.2 for f in a)


@pytest.mark.parametrize("name", ["paper", "figure-eight", "rounded-square"])
def test_references_are_c2_smooth_and_consistent(name):
    # velocity and acceleration agree with central differences of the position (step 1e-3 s:
    # truncation h^2 |x'''| / 6 < 1e-6 for these rates); acceleration continuous (C^2)
    sc = make_scenario(name)
    ref = sc.reference
    t = np.linspace(0, ref.period, 2001)
    h = 1e-3
    p, v, a = ref.evaluate(t)
    pp, _, _ = ref.evaluate(t + h)
    pm, _, _ = ref.evaluate(t - h)
    np.testing.assert_allclose(v, (pp - pm) / (2 * h), atol=1e-5)
    np.testing.assert_allclose(a, (pp - 2 * p + pm) / h**2, atol=1e-3)
    assert np.max(np.abs(np.diff(a, axis=0))) < 0.01  # no jumps at this sampling
    assert np.max(np.hypot(v[:, 0], v[:, 1])) < 0.7  # within the robot's speed limit


def test_bad_scenario_input():
    with pytest.raises(InputError):
        make_scenario("spiral")
    with pytest.raises(InputError):
        with_duration(make_scenario("paper"), -1.0)
    assert math.isclose(with_duration(make_scenario("paper"), 10.0).duration, 10.0)
