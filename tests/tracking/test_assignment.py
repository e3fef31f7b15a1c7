"""The frame's least-cost assignment of lights to spots: the same pairs as SciPy's
``linear_sum_assignment``, found without it when the answer is plain."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from vass.tracking.assignment import _plain_assignment, least_cost_assignment

FORBIDDEN = 1e12


def _allowed_pairs(cost, rows, cols):
    return [(int(r), int(c)) for r, c in zip(rows, cols, strict=True) if cost[r, c] < FORBIDDEN]


def test_the_pairs_are_scipy_s_on_random_gated_matrices():
    rng = np.random.default_rng(5)
    plain = 0
    for trial in range(3000):
        shape = (int(rng.integers(1, 7)), int(rng.integers(1, 9)))
        cost = rng.exponential(5.0, size=shape)
        if trial % 3 == 0:
            cost = np.round(cost)  # exact ties between matchings
        cost[rng.random(shape) < rng.uniform(0.2, 0.9)] = FORBIDDEN
        expected = _allowed_pairs(cost, *linear_sum_assignment(cost))
        got = _allowed_pairs(cost, *least_cost_assignment(cost, FORBIDDEN))
        assert set(got) == set(expected)
        assert got == sorted(got)  # rows in increasing order, as SciPy's
        plain += _plain_assignment(cost, FORBIDDEN) is not None
    assert plain > 2000  # most are answered by listing the matchings


def test_four_lights_each_with_its_spot_need_no_scipy():
    cost = np.full((4, 5), FORBIDDEN)
    for light, spot, d2 in ((0, 1, 0.4), (1, 0, 1.3), (2, 3, 0.2), (3, 4, 2.2), (3, 2, 7.5)):
        cost[light, spot] = d2
    rows, cols = _plain_assignment(cost, FORBIDDEN)
    assert list(zip(rows.tolist(), cols.tolist(), strict=True)) == [(0, 1), (1, 0), (2, 3),
                                                                    (3, 4)]


def test_a_near_tie_is_left_to_scipy():
    cost = np.array([[1.0, 2.0], [2.0, 3.0 + 1e-6]])  # the two matchings 1e-6 apart
    assert _plain_assignment(cost, FORBIDDEN) is None
    rows, cols = least_cost_assignment(cost, FORBIDDEN)
    expected = linear_sum_assignment(cost)
    assert rows.tolist() == expected[0].tolist() and cols.tolist() == expected[1].tolist()
