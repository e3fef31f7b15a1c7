"""Metrics on arrays, against values known in closed form."""

from __future__ import annotations

import numpy as np
import pytest

from vass.metrics import (
    chattering,
    compare_tracking,
    end_value,
    error_statistics,
    high_frequency_share,
    relative_errors,
    total_variation_rate,
    travelled_distance,
    window_pairs,
)


def test_error_statistics_of_known_norms():
    e = np.array([[3.0, 4.0], [0.0, 1.0], [0.0, 0.0], [-6.0, 8.0]])  # norms 5, 1, 0, 10
    s = error_statistics(e)
    assert s["rmse_m"] == pytest.approx(np.sqrt((25 + 1 + 0 + 100) / 4))
    assert s["mean_m"] == pytest.approx(4.0)
    assert s["median_m"] == pytest.approx(3.0)
    assert s["max_m"] == 10.0 and s["n"] == 4
    assert np.isnan(error_statistics(np.zeros((0, 2)))["rmse_m"])


def test_rpe_is_blind_to_a_constant_offset_and_sees_a_growing_one():
    t = np.linspace(0, 10, 1001)
    c = np.stack([0.3 * t, np.zeros_like(t)], axis=1)     # 0.3 m/s along x
    shifted = c + [0.05, -0.02]                            # constant error: no relative error
    assert np.abs(relative_errors(c, shifted, t, 1.0)).max() < 1e-12
    scaled = c * 1.01                                      # 1 % scale: 3 mm per metre
    err = relative_errors(c, scaled, travelled_distance(c), 1.0)
    # the window is the first row at least 1 m on: 1.0 to 1.003 m, so 1 % of that
    assert np.hypot(*err.T) == pytest.approx(0.01, abs=0.01 * 0.003 + 1e-12)


def test_window_pairs_by_distance():
    axis = np.array([0.0, 0.4, 0.9, 1.0, 2.5])
    i, j = window_pairs(axis, 1.0)
    assert i.tolist() == [0, 1, 2, 3] and j.tolist() == [3, 4, 4, 4]


def test_total_variation_of_a_sine():
    # TV of A sin(2 pi f t) over whole periods is 4 A per period: 4 A f per second
    t = np.arange(0, 10, 0.001)
    u = 0.2 * np.sin(2 * np.pi * 3.0 * t)
    assert total_variation_rate(t, u) == pytest.approx(4 * 0.2 * 3.0, rel=1e-3)


def test_high_frequency_share_of_two_sines():
    # powers A^2/2: 1.0^2/2 at 0.5 Hz and 0.5^2/2 at 12 Hz -> share 0.25 / 1.25 = 0.2; over a
    # 60 s Hann window the lines are 270 and 420 bins from 5 Hz, where the Hann window's
    # sidelobes (falling as 1/f^3) leak far below 1 %
    t = np.arange(0, 60, 0.01)
    u = 0.3 + np.sin(2 * np.pi * 0.5 * t) + 0.5 * np.sin(2 * np.pi * 12.0 * t)
    assert high_frequency_share(t, u, 5.0) == pytest.approx(0.2, abs=0.01)
    c = chattering(t, u)
    assert c["cutoff_hz"] == 5.0 and c["power_share_above_cutoff"] == pytest.approx(0.2, abs=0.01)
    assert np.isnan(high_frequency_share(t[::20], u[::20], 5.0))  # 5 Hz sampling: undefined


def test_end_value_of_a_noisy_ramp():
    rng = np.random.default_rng(0)
    t = np.arange(0, 20, 1 / 30)
    truth = 0.002 * t
    noisy = truth + rng.normal(0, 5e-4, len(t))
    # 30 rows over 1 s: the intercept's sigma is ~ 2 sigma / sqrt(N) = 0.18 mm; 4 sigma
    assert end_value(t, noisy, 1.0) == pytest.approx(truth[-1], abs=7e-4)


def test_compare_tracking():
    true = np.array([[0.01, 0.0], [0.02, 0.0]])
    logged = np.array([[0.0, 0.0], [0.0, 0.0]])
    out = compare_tracking(true, logged)
    assert out["camera"]["rmse_m"] == pytest.approx(np.sqrt((1e-4 + 4e-4) / 2))
    assert out["logged"]["rmse_m"] == 0.0 and np.isnan(out["rms_ratio"])
    assert out["difference"]["max_m"] == pytest.approx(0.02)


def test_high_frequency_share_ignores_a_ramp_and_irregular_stamps():
    # a speed change within the window (a ramp) is motion, not chattering: detrended away
    t = np.arange(0, 12.6, 0.01)
    ramp = 0.1 + 0.02 * t
    assert high_frequency_share(t, ramp) == 0.0
    u = ramp + 0.01 * np.sin(2 * np.pi * 20.0 * t)
    share = high_frequency_share(t, u)
    # irregular stamps (a real log's) are resampled onto the median step: the same share to the
    # interpolation error of a 20 Hz line sampled at 100 Hz (a few per cent of its power)
    jitter = t + np.random.default_rng(0).uniform(-1e-3, 1e-3, len(t))
    jitter[0], jitter[-1] = t[0], t[-1]
    assert high_frequency_share(np.sort(jitter), np.interp(np.sort(jitter), t, u)) == \
        pytest.approx(share, rel=0.05)


def test_the_simulator_measures_chattering_with_the_same_definition():
    import sim.metrics
    import sim.montecarlo

    assert sim.metrics.high_frequency_share is high_frequency_share
    assert sim.metrics.total_variation_rate is total_variation_rate
    assert sim.montecarlo.total_variation_rate is total_variation_rate
    # the Monte Carlo table's columns (one per robot) are the one-robot number, column by column
    t = np.arange(0, 5, 0.01)
    u = np.stack([np.sin(t), np.cos(3 * t), 0.1 * t], axis=1)
    # (summed in another order: equal to rounding)
    np.testing.assert_allclose(total_variation_rate(t, u),
                               [total_variation_rate(t, column) for column in u.T], rtol=1e-14)


def test_rotation_rpe_of_a_steady_heading_drift_and_across_the_wrap():
    from vass.metrics import relative_rotation_errors, rotation_rpe_statistics

    t = 0.125 * np.arange(160)  # exact in binary: each window is exactly 16 rows
    camera = np.pi - 0.01 + 0.5 * t  # crosses +-pi again and again
    log = camera + 1e-3 * t + 0.3  # a constant offset cancels; 1 mrad/s of drift does not
    e = relative_rotation_errors(camera, log, t, 2.0)
    np.testing.assert_allclose(e, 2e-3, atol=1e-9)
    stats = rotation_rpe_statistics(camera, log, t, (2.0,))[0]
    assert stats["rmse_rad"] == pytest.approx(2e-3, abs=1e-9)
    assert stats["rmse_deg"] == pytest.approx(np.degrees(2e-3))
    assert stats["pairs"] == len(e)
    with_gap = camera.copy()
    with_gap[50] = np.nan  # a row without a measured heading drops the pairs that use it
    assert len(relative_rotation_errors(with_gap, log, t, 2.0)) == len(e) - 2
