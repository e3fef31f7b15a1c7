"""The result of a run: the robot's log, the truth, and the run's metadata (docs/design.md)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

LOG_COLUMNS = ("t", "x", "y", "theta", "v", "omega", "v_r", "omega_r", "x_r", "y_r")
TRUTH_COLUMNS = ("t", "x", "y", "theta", "led_x", "led_y", "led_z")


@dataclass
class SimulationResult:
    """One simulated run.

    Attributes
    ----------
    log : DataFrame
        What the robot logs at the control rate, robot clock: ``t, x, y, theta`` as the controller
        saw them (odometry unless feedback is truth), measured ``v, omega``, commanded ``v_r,
        omega_r`` (after the limits: what the robot received), the reference ``x_r, y_r``; extra
        columns ``phase`` (1, 2, 3), ``e1, e2`` (the controller's error), ``de1, de2`` (its
        differentiator's estimate), ``v_r_raw, omega_r_raw`` (before the limits), ``limited``
        (1 where a limit acted and the integrators were held), ``z1, z2`` (integrator states).
    truth : DataFrame
        The true state at 1 kHz: ``t, x, y, theta, led_x, led_y, led_z``; extra ``v, omega,
        phase``.  ``x, y`` are the same body point as the log's.
    meta : dict
        The ``meta.json`` content.
    """

    log: pd.DataFrame
    truth: pd.DataFrame
    meta: dict = field(default_factory=dict)

    @property
    def controller(self) -> str:
        return str(self.meta.get("controller", "?"))

    def truth_at_log_times(self) -> pd.DataFrame:
        """The truth sampled at the log's instants (exact: they lie on the 1 kHz grid)."""
        t = self.truth["t"].to_numpy()
        idx = np.searchsorted(t, self.log["t"].to_numpy() - 1e-9)
        return self.truth.iloc[idx].reset_index(drop=True)

    def odometry_drift(self) -> np.ndarray:
        """Distance between the logged and the true position at the log's instants, m."""
        tr = self.truth_at_log_times()
        return np.hypot(self.log["x"].to_numpy() - tr["x"].to_numpy(),
                        self.log["y"].to_numpy() - tr["y"].to_numpy())


def build_frames(raw, robot: int, scenario, led_offset: tuple[float, float],
                 led_height: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The log and truth DataFrames of robot ``robot`` of a :class:`sim.loop.RawRun`."""
    rec = raw.record
    t = raw.t
    ref_pos, _, _ = scenario.reference_at(t)
    log = pd.DataFrame({
        "t": t,
        "x": rec["xy"][:, 0, robot], "y": rec["xy"][:, 1, robot],
        "theta": rec["theta"][:, robot],
        "v": rec["v"][:, robot], "omega": rec["omega"][:, robot],
        "v_r": rec["u"][:, 0, robot], "omega_r": rec["u"][:, 1, robot],
        "x_r": ref_pos[:, 0], "y_r": ref_pos[:, 1],
        "phase": raw.phase.astype(int) + 1,
        "e1": rec["e"][:, 0, robot], "e2": rec["e"][:, 1, robot],
        "de1": rec["de"][:, 0, robot], "de2": rec["de"][:, 1, robot],
        "v_r_raw": rec["u_raw"][:, 0, robot], "omega_r_raw": rec["u_raw"][:, 1, robot],
        "limited": rec["limited"][:, robot].astype(int),
        "z1": rec["z"][:, 0, robot], "z2": rec["z"][:, 1, robot],
    })
    tt = raw.truth_t
    th = raw.truth["theta"][:, robot]
    x = raw.truth["xy"][:, 0, robot]
    y = raw.truth["xy"][:, 1, robot]
    c, s = np.cos(th), np.sin(th)
    dx, dy = led_offset
    truth = pd.DataFrame({
        "t": tt, "x": x, "y": y, "theta": th,
        "led_x": x + c * dx - s * dy, "led_y": y + s * dx + c * dy,
        "led_z": np.full(len(tt), float(led_height)),
        "v": raw.truth["vw"][:, 0, robot], "omega": raw.truth["vw"][:, 1, robot],
        "phase": scenario.phase_index(tt).astype(int) + 1,
    })
    return log, truth
