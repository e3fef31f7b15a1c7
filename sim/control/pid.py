"""PID on e1 = x - x_r and e2 = y - y_r, through the same linearisation.

nu = -kp e - ki int e - kd de/dt; with the nominal linearisation d^2e/dt^2 = nu, the closed loop
is s^3 + kd s^2 + kp s + ki.  Default gains (the paper gives none) place a critically damped triple
pole at -1 rad/s (kd = 3, kp = 3, ki = 1): the same 1 s time constant as ST's sliding surface,
no overshoot from the poles themselves, and integral action to remove a constant residual.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from sim.control.base import TrackingController
from vass_base.errors import InputError


@dataclass(frozen=True)
class PidController(TrackingController):
    """Gains of PID.

    Parameters
    ----------
    kp
        Proportional gain (1/s^2).
    ki
        Integral gain (1/s^3).
    kd
        Derivative gain (1/s).
    """

    kp: float = 3.0
    ki: float = 1.0
    kd: float = 3.0

    name = "pid"

    def __post_init__(self) -> None:
        for key, value in asdict(self).items():
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"PID gain {key} must be >= 0 (got {value})")
        if self.kp * self.kd <= self.ki:
            raise InputError(f"PID gains kp={self.kp}, ki={self.ki}, kd={self.kd} give an "
                             "unstable loop (Hurwitz needs kp*kd > ki); raise kp or kd")
        # as 0-d arrays: numpy converts a Python float on every use
        object.__setattr__(self, "_gains", tuple(np.array(x) for x in (-self.kp, self.ki,
                                                                      self.kd)))

    def gains(self) -> dict[str, float]:
        return asdict(self)

    def integrand(self, z: np.ndarray, e: np.ndarray, de: np.ndarray) -> np.ndarray:
        return e[None]

    def step(self, z: np.ndarray, e: np.ndarray, de: np.ndarray,
             derivs: np.ndarray | None = None) -> tuple[np.ndarray, Callable[[], np.ndarray]]:
        """nu, and dz/dt as a function (the interface of the other controllers)."""
        neg_kp, ki, kd = self._gains
        return e * neg_kp - ki * z[0] - kd * de, lambda: e[None]
