"""Numbers that describe a run: settling, tracking error, chattering, limits, odometry drift.

Functions on arrays (time in s, errors in m, commands in m/s or rad/s); :func:`run_metrics`
gathers them for a :class:`sim.result.SimulationResult`.

Definitions
-----------
settling time
    From a phase's start, the first instant after which the error norm stays below ``tol``
    (1 cm) for ``hold`` (2 s); NaN if it never does within the phase.
settled window
    The second half of a phase (12.6 s of the paper's 25.1 s cycles), used for chattering.
total variation per second, high-frequency share
    Over the settled window, by the one definition of both in :mod:`vass_base.chattering`
    (the alignment report's too): sum |u[k+1] - u[k]| per second, and the share of the linearly
    detrended, Hann-windowed command's power above 5 Hz (motion at the circle's 0.04 Hz has none;
    sampling, delay and switching put it there).
"""

from __future__ import annotations

import math

import numpy as np

from vass_base.chattering import (
    CHATTERING_CUTOFF_HZ,
    high_frequency_share,
    total_variation_rate,
)

SETTLE_TOL_M = 0.01
SETTLE_HOLD_S = 2.0
HF_CUTOFF_HZ = CHATTERING_CUTOFF_HZ


def settling_time(t: np.ndarray, err: np.ndarray, start: float, end: float,
                  tol: float = SETTLE_TOL_M, hold: float = SETTLE_HOLD_S) -> float:
    """Seconds from ``start`` until ``err`` (norm, m) stays below ``tol`` for ``hold`` seconds."""
    sel = (t >= start - 1e-9) & (t < end - 1e-9)
    ts, es = t[sel], err[sel]
    if len(ts) == 0:
        return math.nan
    bad = np.flatnonzero(es >= tol)
    # candidate starts: the sample after each violation (or the phase start), each below tol
    # until the next violation (or the phase's end); the first that lasts ``hold`` wins
    n = len(ts)
    candidates = np.concatenate(([0], bad + 1))
    next_bad = np.concatenate((bad, [n]))
    inside = candidates < n
    candidates, next_bad = candidates[inside], next_bad[inside]
    stop = np.where(next_bad < n, ts[np.minimum(next_bad, n - 1)], end)
    held = np.flatnonzero(stop - ts[candidates] >= hold - 1e-9)
    return float(ts[candidates[held[0]]] - start) if len(held) else math.nan


def rms(t: np.ndarray, err: np.ndarray, start: float, end: float) -> float:
    """RMS of ``err`` (norm) over [start, end)."""
    sel = (t >= start - 1e-9) & (t < end - 1e-9)
    return float(np.sqrt(np.mean(err[sel] ** 2))) if sel.any() else math.nan


def _window(t: np.ndarray, u: np.ndarray, start: float, end: float
            ) -> tuple[np.ndarray, np.ndarray]:
    """The samples of ``u`` over [start, end) (s)."""
    sel = (t >= start - 1e-9) & (t < end - 1e-9)
    return t[sel], u[sel]


def phase_windows(phases: list[dict]) -> list[tuple[float, float]]:
    return [(float(p["start_s"]), float(p["end_s"])) for p in phases]


def run_metrics(result) -> dict:
    """Metrics of one run (see the module's definitions).

    Keys: per phase i = 1, 2, 3 ``settle_log_s_i`` (the controller's view) and ``settle_true_s_i``
    (the truth against the reference); ``rms_cycle2_log_m``, ``rms_cycle2_true_m`` (cycle 2
    after its first 5 s); per command (v_r, omega_r) and phase 1, 3: ``tv_<cmd>_<i>``,
    ``hf_<cmd>_<i>``; the largest |v_r|, |omega_r| and their rates; odometry drift at the end and
    its maximum.
    """
    log = result.log
    t = log["t"].to_numpy()
    e_log = np.hypot(log["e1"].to_numpy(), log["e2"].to_numpy())
    tr = result.truth_at_log_times()
    e_true = np.hypot(tr["x"].to_numpy() - log["x_r"].to_numpy(),
                      tr["y"].to_numpy() - log["y_r"].to_numpy())
    windows = phase_windows(result.meta["phases"])
    out: dict = {"controller": result.controller}
    for i, (a, b) in enumerate(windows, start=1):
        out[f"settle_log_s_{i}"] = settling_time(t, e_log, a, b)
        out[f"settle_true_s_{i}"] = settling_time(t, e_true, a, b)
        out[f"rms_log_m_{i}"] = rms(t, e_log, a + 5.0, b)
        out[f"rms_true_m_{i}"] = rms(t, e_true, a + 5.0, b)
    if len(windows) >= 2:
        out["rms_cycle2_log_m"] = out["rms_log_m_2"]
        out["rms_cycle2_true_m"] = out["rms_true_m_2"]
    for col, key in (("v_r", "v"), ("omega_r", "w")):
        u = log[col].to_numpy()
        for i in (1, 3):
            if i <= len(windows):
                a, b = windows[i - 1]
                mid = 0.5 * (a + b)
                out[f"tv_{key}_{i}"] = total_variation_rate(*_window(t, u, mid, b))
                out[f"hf_{key}_{i}"] = high_frequency_share(*_window(t, u, mid, b),
                                                            HF_CUTOFF_HZ)
    dt = np.diff(t)
    out["max_abs_v_r"] = float(np.max(np.abs(log["v_r"])))
    out["max_abs_omega_r"] = float(np.max(np.abs(log["omega_r"])))
    out["max_abs_dv_r"] = float(np.max(np.abs(np.diff(log["v_r"].to_numpy())) / dt))
    out["max_abs_domega_r"] = float(np.max(np.abs(np.diff(log["omega_r"].to_numpy())) / dt))
    drift = result.odometry_drift()
    out["odometry_drift_end_m"] = float(drift[-1])
    out["odometry_drift_max_m"] = float(drift.max())
    return out
