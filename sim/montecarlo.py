"""Monte Carlo: many robots with cycle-2 parameters drawn over the uncertainty box, one batch.

Every robot runs the same scenario and controller; its cycle-2 parameters are drawn independently,
each c_i uniform in [1 - bound, 1 + bound] c_0i (seeded), and its sensors have their own noise.
The robots are stepped together by :func:`sim.loop.run_batch` (one numpy step for all of them),
in chunks of ``batch_size`` to bound memory (the record keeps only the signals the metrics use,
in float32: about 0.25 GB per 1000 robots for the paper's run).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from calib.marker import LED_HEIGHT_M
from sim.api import build_config
from sim.control import make_controller
from sim.limits import CommandLimits
from sim.loop import run_batch
from sim.meta import build_meta
from sim.metrics import SETTLE_HOLD_S, SETTLE_TOL_M, settling_time
from sim.model.parameters import PARAMETER_NAMES, draw_in_box
from sim.scenario import make_scenario, with_duration
from sim.sensors import SensorModel
from vass_base.chattering import total_variation_rate
from vass_base.errors import InputError


@dataclass
class MonteCarloResult:
    """A Monte Carlo batch.

    Attributes
    ----------
    table
        Per-run metrics, one row per robot (``run``, the drawn factors ``f_*``, the metrics).
    meta
        The batch's metadata (controller, scenario, ``monte_carlo``: runs, bound, chunks).
    """

    table: pd.DataFrame
    meta: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """Median, 5th and 95th percentile and worst value of each metric."""
        out = {}
        for col in self.table.columns:
            if col.startswith("f_") or col == "run":
                continue
            data = self.table[col].to_numpy(dtype=float)
            finite = data[np.isfinite(data)]
            out[col] = {"median": float(np.median(finite)) if len(finite) else math.nan,
                        "p05": float(np.percentile(finite, 5)) if len(finite) else math.nan,
                        "p95": float(np.percentile(finite, 95)) if len(finite) else math.nan,
                        "max": float(finite.max()) if len(finite) else math.nan,
                        "never_settled": int(len(data) - len(finite))}
        return out


def _rms_over(errors: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """RMS over the selected time rows, per robot; NaN when no row is selected (a run that
    ends before the window starts)."""
    if not rows.any():
        return np.full(errors.shape[1], math.nan)
    return np.sqrt(np.mean(errors[rows] ** 2, axis=0))


def batch_metrics(raw, scenario) -> pd.DataFrame:
    """Per-robot metrics of a :class:`sim.loop.RawRun` (the same definitions as
    :func:`sim.metrics.run_metrics`)."""
    t = raw.t
    ref, _, _ = scenario.reference_at(t)
    rec = raw.record
    e_log = np.hypot(rec["e"][:, 0].astype(float), rec["e"][:, 1].astype(float))  # (K, N)
    true_xy = rec["true_xy"].astype(float)
    e_true = np.hypot(true_xy[:, 0] - ref[:, 0:1], true_xy[:, 1] - ref[:, 1:2])
    drift = np.hypot(*(rec["xy"].astype(float) - true_xy).transpose(1, 0, 2))
    phases = [(p.start_s, p.end_s) for p in scenario.phases]
    n = e_log.shape[1]
    cols: dict[str, np.ndarray] = {}
    for i, (a, b) in enumerate(phases, start=1):
        cols[f"settle_log_s_{i}"] = np.array([settling_time(t, e_log[:, j], a, b, SETTLE_TOL_M,
                                                            SETTLE_HOLD_S) for j in range(n)])
        sel = (t >= a + 5.0 - 1e-9) & (t < b - 1e-9)
        cols[f"rms_log_m_{i}"] = _rms_over(e_log, sel)
        cols[f"rms_true_m_{i}"] = _rms_over(e_true, sel)
    if len(phases) >= 2:
        cols["rms_cycle2_log_m"] = cols["rms_log_m_2"]
        cols["rms_cycle2_true_m"] = cols["rms_true_m_2"]
    u = rec["u"].astype(float)
    for i in (1, 3):
        if i <= len(phases):
            a, b = phases[i - 1]
            sel = (t >= 0.5 * (a + b) - 1e-9) & (t < b - 1e-9)
            if sel.sum() < 2:  # a run shorter than the phase: no settled half to measure
                cols[f"tv_v_{i}"] = cols[f"tv_w_{i}"] = np.full(n, math.nan)
                continue
            cols[f"tv_v_{i}"] = total_variation_rate(t[sel], u[sel, 0])
            cols[f"tv_w_{i}"] = total_variation_rate(t[sel], u[sel, 1])
    cols["odometry_drift_end_m"] = drift[-1]
    cols["odometry_drift_max_m"] = drift.max(axis=0)
    return pd.DataFrame(cols)


@dataclass(frozen=True)
class MonteCarloChunk:
    """One chunk of a Monte Carlo batch: everything a process needs to step it on its own.

    The chunks of a batch and their seeds are fixed by (``seed``, ``n``, ``batch_size``) alone,
    so a chunk gives the same runs whichever process or machine steps it.

    Parameters
    ----------
    controller, preset, gains, scenario, seed, bound, duration
        As given to :func:`run_monte_carlo`.
    config
        The keywords of :func:`sim.api.build_config` (noise, feedback and the loop's options).
    factors
        (m, 6) cycle-2 parameter factors of the chunk's robots.
    chunk_seed
        Seed of the chunk's sensor noise.
    """

    controller: str
    preset: str
    gains: dict
    scenario: str
    seed: int
    bound: float
    duration: float | None
    config: dict
    factors: np.ndarray
    chunk_seed: int


def plan_monte_carlo(controller: str, n: int, *, seed: int = 0, scenario: str = "paper",
                     duration: float | None = None, noise: str = "default",
                     feedback: str = "odometry", preset: str = "paper",
                     gains: dict | None = None, bound: float = 0.2, batch_size: int = 1000,
                     **options) -> list[MonteCarloChunk]:
    """The chunks of :func:`run_monte_carlo` (parameters drawn, chunk seeds drawn in order),
    to be stepped by :func:`run_chunk` in any process, in any order."""
    if int(n) != n or n < 1:
        raise InputError(f"a Monte Carlo batch needs a positive number of runs (got {n})")
    if int(batch_size) != batch_size or batch_size < 1:
        raise InputError(f"batch size must be a positive integer (got {batch_size})")
    n, batch_size = int(n), int(batch_size)
    make_controller(controller, preset, **(gains or {}))  # bad gains fail here, before any work
    config = {"noise": noise, "feedback": feedback, **options}
    build_config(**config)
    rng = np.random.default_rng(seed)
    factors = draw_in_box(rng, n, bound)  # (n, 6)
    return [MonteCarloChunk(controller=controller, preset=preset, gains=dict(gains or {}),
                            scenario=scenario, seed=seed, bound=bound, duration=duration,
                            config=config, factors=factors[start:start + batch_size],
                            chunk_seed=int(rng.integers(2**31)))
            for start in range(0, n, batch_size)]


def _chunk_world(chunk: MonteCarloChunk):
    ctrl = make_controller(chunk.controller, chunk.preset, **chunk.gains)
    scen = make_scenario(chunk.scenario, "none", chunk.seed, chunk.bound)
    if chunk.duration is not None:
        scen = with_duration(scen, float(chunk.duration))
    return ctrl, scen, build_config(**chunk.config)


def run_chunk(chunk: MonteCarloChunk, progress: bool = False) -> pd.DataFrame:
    """Step one chunk's robots together; their per-run metrics (one row per robot)."""
    ctrl, scen, config = _chunk_world(chunk)
    m = len(chunk.factors)
    phase_factors = np.ones((len(scen.phases), 6, m))
    if len(scen.phases) >= 2:
        phase_factors[1] = chunk.factors.T
    raw = run_batch(ctrl, scen, config, n=m, phase_factors=phase_factors,
                    seed=chunk.chunk_seed, record_truth=False, dtype=np.float32,
                    progress=progress, full_record=False)
    return batch_metrics(raw, scen)


def run_monte_carlo(controller: str, n: int, *, seed: int = 0, scenario: str = "paper",
                    duration: float | None = None, noise: str = "default",
                    feedback: str = "odometry", preset: str = "paper",
                    gains: dict | None = None, bound: float = 0.2, batch_size: int = 1000,
                    progress: bool = False, map_chunks=None, d: float | None = None,
                    delay_s: float | None = None, sensors: SensorModel | None = None,
                    limits: CommandLimits | None = None, lipschitz: float | None = None,
                    slip_gradient: float = 0.05, anti_windup: bool = True,
                    error_derivative: str = "measured", sample_time_s: float = 0.01,
                    substeps: int = 10) -> MonteCarloResult:
    """``n`` runs with cycle-2 parameters drawn uniformly in the +-``bound`` box.

    Parameters
    ----------
    controller : {"host", "st", "pid"}
    n : int
        Number of runs (robots).
    seed : int
        Seeds the parameter draw and the sensor noise.
    scenario, duration, noise, feedback, preset, gains
        As for :func:`sim.simulate`.
    bound : float
        Half-width of the box of cycle-2 parameter factors (0.2: +-20 %).
    batch_size : int
        Robots stepped together (memory bound); the whole batch when n <= batch_size.  The
        runs depend on (seed, n, batch_size), not on where the chunks are stepped.
    progress : bool
        Progress bar on stderr (stepping in this process only).
    map_chunks : callable, optional
        ``map_chunks(run_chunk, chunks) -> list of DataFrames`` in the chunks' order, to step
        the chunks elsewhere (e.g. on Dask workers); default: one after the other here.
    d, delay_s, sensors, limits, lipschitz, slip_gradient, anti_windup, error_derivative
        As for :func:`sim.simulate`.
    sample_time_s, substeps
        As for :func:`sim.simulate`.
    """
    chunks = plan_monte_carlo(controller, n, seed=seed, scenario=scenario, duration=duration,
                              noise=noise, feedback=feedback, preset=preset, gains=gains,
                              bound=bound, batch_size=batch_size, d=d, delay_s=delay_s,
                              sensors=sensors, limits=limits, lipschitz=lipschitz,
                              slip_gradient=slip_gradient, anti_windup=anti_windup,
                              error_derivative=error_derivative, sample_time_s=sample_time_s,
                              substeps=substeps)
    if map_chunks is None:
        frames = [run_chunk(chunk, progress=progress) for chunk in chunks]
    else:
        frames = list(map_chunks(run_chunk, chunks))
    table = pd.concat(frames, ignore_index=True)
    factors = np.concatenate([chunk.factors for chunk in chunks])
    for i, name in enumerate(PARAMETER_NAMES):
        table.insert(i, f"f_{name}", factors[:, i])
    table.insert(0, "run", np.arange(int(n)))
    ctrl, scen, config = _chunk_world(chunks[0])
    meta = build_meta(ctrl, scen, config, seed=seed, noise=noise, led_offset=(0.0, 0.0),
                      led_height=LED_HEIGHT_M)
    meta["monte_carlo"] = {"runs": int(n), "bound": bound, "batch_size": int(batch_size),
                           "chunks": len(chunks),
                           "draw": "each c_i uniform in [1 - bound, 1 + bound] c_0i in cycle 2; "
                                   "independent sensor noise per run"}
    return MonteCarloResult(table, meta)


def monte_carlo_summary(result: MonteCarloResult, controller: str, *,
                        gains: dict | None = None, **options) -> dict:
    """The distribution of a Monte Carlo batch next to the worst corner of the box.

    Parameters
    ----------
    result
        The batch (:func:`run_monte_carlo`).
    controller
        Its controller (``host``, ``st``, ``pid``).
    gains
        Its gains, as given to :func:`run_monte_carlo`.
    **options
        The other options given to :func:`run_monte_carlo` (scenario, duration, noise, ...):
        the worst-corner run is simulated with them.

    Returns
    -------
    dict
        ``controller``, ``runs``, ``distribution`` (:meth:`MonteCarloResult.summary`),
        ``worst_corner_run`` (the metrics of one run at the box's worst corner) and ``meta``.
    """
    from sim.api import simulate
    from sim.metrics import run_metrics

    fixed = simulate(controller, gains=gains, perturbation="worst-corner", **options)
    return {"controller": controller, "runs": int(len(result.table)),
            "distribution": result.summary(), "worst_corner_run": run_metrics(fixed),
            "meta": result.meta}
