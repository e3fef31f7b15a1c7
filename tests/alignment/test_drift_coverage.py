"""The odometry drift's stated sigma is a promise: over many runs its error sits within it as
often as a Gaussian says (a coverage test).

Nine demo-like runs (``vass demo --quick``: 8 s, one LED 10 cm behind and 4 cm left of the
controlled point, odometry fed back; HOST, ST and PID x three seeds, each seed its own wheel
jitter), camera tracks from the truth with 0.1 mm of noise (the fast route of
``helpers.sim_tracks``; the demo's rendered tracks are good to ~0.05-0.1 mm).  The reported
sigma is the RMS length of the 2-D error, so a right one has 63 % of the errors within 1 sigma
and 98 % within 2 (``1 - exp(-k^2)``).  Before the odometry's random walk entered the
covariance, 0 of 6 such runs were within 1 sigma and 2 of 6 within 2 (sigma 0.9-1.2 mm, errors
1.5-4.9 mm); ``python benchmarks/bench_drift_coverage.py`` prints the figures.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))


@pytest.fixture(scope="module")
def runs() -> list[dict]:
    from bench_drift_coverage import CONTROLLERS, QUICK_S, one_run

    return [one_run(controller, seed, QUICK_S, 1e-4)
            for seed in range(3) for controller in CONTROLLERS]


def test_the_drift_sigma_covers_its_error_as_often_as_it_says(runs):
    ratio = np.array([r["error_m"] / r["sigma_m"] for r in runs])
    within_1 = int(np.sum(ratio <= 1.0))
    within_2 = int(np.sum(ratio <= 2.0))
    # With p = 0.63 per run, 9 runs put 3..8 within 1 sigma with probability 0.97 (binomial);
    # with p = 0.98, 7 or more within 2 sigma with probability 0.999.  An understated sigma
    # (the old 0/6 and 2/6) fails the lower bounds, one inflated to say nothing (all nine
    # within 1 sigma: probability 0.016 for a right one) the upper.
    assert 3 <= within_1 <= 8, ratio
    assert within_2 >= 7, ratio


def test_the_drift_is_still_measured_to_millimetres(runs):
    """The wider sigma is the model's, not a loss of accuracy: the estimate is unchanged (errors
    1.5-4.9 mm on these runs before and after), and neither it nor its sigma exceeds what the
    odometry's walk can do in 8 s: 1.2 mrad/sqrt(s) x sqrt(8 s) = 3.4 mrad over the ~2 m the
    robot covers, 7 mm, plus its distance walk, 1 mm: 8 mm."""
    errors = np.array([r["error_m"] for r in runs])
    sigmas = np.array([r["sigma_m"] for r in runs])
    assert np.max(errors) < 8e-3, errors
    assert np.max(sigmas) < 8e-3, sigmas
