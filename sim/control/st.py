"""Super-twisting (ST) on s = lambda e + de/dt (eq. 32), through the linearisation.

With d^2e/dt^2 = nu + delta (delta: what the nominal linearisation misses),
nu = -lambda de/dt - k1 |s|^(1/2) sign(s) - k2 z, dz/dt = sign(s) gives the standard
super-twisting loop ds/dt = -k1 |s|^(1/2) sign(s) - k2 int sign(s) + delta, which reaches s = 0
in finite time if |d delta/dt| <= C with k2 > C and k1 large enough (Levant's choice
k1 = 1.5 sqrt(C), k2 = 1.1 C); then e decays as exp(-lambda t).

Default gains (the paper gives none): lambda = 1 rad/s, the same 1 s time constant as the PID's
triple pole, so that both have the same nominal bandwidth; C = 0.5 m/s^3 bounds the rate of change
of the cycle-2 residual (about 0.07 m/s^2 at the worst corner, turning at 0.25 rad/s, i.e.
0.02 m/s^3) with a margin for the transients and the sensors, giving k1 = 1.06, k2 = 0.55.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from sim.control.base import TrackingController
from vass_base.errors import InputError


def signed_power(x: np.ndarray, a: float) -> np.ndarray:
    """|x|^a sign(x), the paper's eq. (11) notation."""
    return np.copysign(np.abs(x) ** a, x)


@dataclass(frozen=True)
class SuperTwistingController(TrackingController):
    """Gains of ST (super-twisting).

    Parameters
    ----------
    lam
        The sliding surface's lambda (1/s).
    k1
        Gain of the square-root term (m^1/2 / s^3/2).
    k2
        Gain of the integral term (m/s^3).
    """

    lam: float = 1.0
    k1: float = 1.5 * math.sqrt(0.5)
    k2: float = 1.1 * 0.5

    name = "st"

    def __post_init__(self) -> None:
        for key, value in asdict(self).items():
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"ST gain {key} must be > 0 (got {value}); ST needs positive "
                                 "lambda, k1 and k2")
        # as 0-d arrays: numpy converts a Python float on every use
        object.__setattr__(self, "_gains", tuple(np.array(x) for x in (self.lam, -self.lam,
                                                                      self.k1, self.k2)))

    def gains(self) -> dict[str, float]:
        return asdict(self)

    def step(self, z: np.ndarray, e: np.ndarray, de: np.ndarray,
             derivs: np.ndarray | None = None) -> tuple[np.ndarray, Callable[[], np.ndarray]]:
        """nu, and dz/dt as a function (a loop holding its integrator does not need it)."""
        lam, neg_lam, k1, k2 = self._gains
        s = e * lam + de
        nu = de * neg_lam - k1 * signed_power(s, 0.5) - k2 * z[0]
        return nu, lambda: np.sign(s)[None]
