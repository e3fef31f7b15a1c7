"""Chattering of a command signal: how much it moves, and how much of it is fast.

The one definition of both numbers, used by ``alignment.json`` (:func:`chattering`) and by the
simulator's run metrics and Monte Carlo tables (:mod:`sim.metrics`, :mod:`sim.montecarlo`), so
that the published "v_r power above 5 Hz" (docs/results.md) and the report's
``power_share_above_cutoff`` are the same measurement.  Both are per second of signal, so runs
of different lengths compare:

- total variation per second, ``sum |u[k+1] - u[k]| / (t[-1] - t[0])`` (units/s): a smooth
  command that changes by the same amount scores the same whatever its sampling; a chattering
  one piles up variation at every sample;
- the share of the signal's power above a cut-off frequency (5 Hz by default: the robot's
  motion lives below ~1 Hz on the paper's 25 s circle, motor and sampling effects above): the
  periodogram of the linearly detrended, Hann-windowed signal over the whole window, the power
  above the cut-off over the power of every bin but the zero-frequency one.  The detrending keeps
  a slow ramp (a speed change within the window) from counting as power, and the single window
  over the whole span resolves the circle's 0.04 Hz from the chattering's 5-50 Hz.

Samples that are not finite are dropped; irregular stamps (a real robot's log) are resampled
onto their median step first.  Pure numpy.  It lives in the base package because both the
simulator and vass's metrics use it, and ``vass`` may not import ``sim`` (nor ``sim`` ``vass``)
outside the commands; :mod:`vass.metrics` re-exports it (docs/architecture.md).
"""

from __future__ import annotations

import numpy as np

#: Default cut-off of the high-frequency share (Hz).
CHATTERING_CUTOFF_HZ = 5.0
#: Residual of the straight-line fit, relative to the signal, below which a signal is a straight
#: line (its detrended "power" is rounding: ~1e-16 relative per sample, a thousand times less).
STRAIGHT_LINE_TOLERANCE = 1e-13
#: Fewest samples for a power share (a shorter window resolves nothing above the cut-off).
MIN_SAMPLES = 16


def total_variation_rate(t: np.ndarray, u: np.ndarray) -> float | np.ndarray:
    """Total variation of ``u`` per second of ``t`` (units of ``u`` per s).

    Parameters
    ----------
    t
        (N,) sample times (s), increasing.
    u
        (N,) signal, or (N, M) for M signals on the same times (one result each); non-finite
        samples of a 1-D signal are dropped.

    Returns
    -------
    float or ndarray
        ``sum |diff(u)| / (t[-1] - t[0])``; NaN with fewer than two samples or no time span.
    """
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    if u.ndim == 2:
        if len(u) < 2 or not t[-1] > t[0]:
            return np.full(u.shape[1], np.nan)
        if np.isfinite(u).all():
            return np.abs(np.diff(u, axis=0)).sum(axis=0) / (t[-1] - t[0])
        return np.array([total_variation_rate(t, column) for column in u.T])
    ok = np.isfinite(u) & np.isfinite(t)
    t, u = t[ok], u[ok]
    if len(u) < 2 or not t[-1] > t[0]:
        return float("nan")
    return float(np.sum(np.abs(np.diff(u))) / (t[-1] - t[0]))


def high_frequency_share(t: np.ndarray, u: np.ndarray,
                         cutoff_hz: float = CHATTERING_CUTOFF_HZ) -> float:
    """Share (0..1) of the detrended power of ``u`` above ``cutoff_hz`` (see the module's notes).

    Parameters
    ----------
    t
        (N,) sample times (s), increasing.
    u
        (N,) signal.
    cutoff_hz
        Cut-off frequency (Hz).

    Returns
    -------
    float
        The share; 0 for a signal that is a straight line; NaN with fewer than 16 samples or a
        sampling rate not above twice the cut-off.
    """
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    ok = np.isfinite(u) & np.isfinite(t)
    t, u = t[ok], u[ok]
    if len(u) < MIN_SAMPLES:
        return float("nan")
    step = float(np.median(np.diff(t)))
    if not 1.0 / step > 2.0 * cutoff_hz:
        return float("nan")
    if np.ptp(np.diff(t)) > 0.01 * step:  # irregular stamps: onto a regular grid
        grid = np.arange(t[0], t[-1], step)
        u, t = np.interp(grid, t, u), grid
    rel = t - t[0]
    residual = u - np.polyval(np.polyfit(rel, u, 1), rel)
    if np.max(np.abs(residual)) <= STRAIGHT_LINE_TOLERANCE * max(np.max(np.abs(u)), 1e-300):
        return 0.0  # a straight line: what is left is rounding, not power
    power = np.abs(np.fft.rfft(residual * np.hanning(len(u)))) ** 2
    freq = np.fft.rfftfreq(len(u), step)
    total = power[1:].sum()
    return float(power[freq > cutoff_hz].sum() / total) if total > 0 else 0.0


def chattering(t: np.ndarray, u: np.ndarray, cutoff_hz: float = CHATTERING_CUTOFF_HZ
               ) -> dict[str, float]:
    """``total_variation_per_s`` and ``power_share_above_cutoff`` of a command ``u(t)``.

    Parameters
    ----------
    t
        (N,) sample times (s).
    u
        (N,) the command.
    cutoff_hz
        Cut-off of the power share (Hz).
    """
    return {"total_variation_per_s": total_variation_rate(t, u),
            "power_share_above_cutoff": high_frequency_share(t, u, cutoff_hz),
            "cutoff_hz": float(cutoff_hz)}
