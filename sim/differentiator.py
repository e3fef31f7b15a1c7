"""Levant's robust exact differentiator (first order), sampled.

The paper (section III-B) prints it without its dots and with ``sign(z1 - z0)`` in the second
equation; Levant's differentiator (Levant 1998, Automatica 34(3)) is

    dz0/dt = -lambda1 L^(1/2) |z0 - f|^(1/2) sign(z0 - f) + z1,
    dz1/dt = -lambda0 L sign(z0 - f),

with z0 -> f and z1 -> df/dt in finite time when |d^2f/dt^2| <= L.  The paper's
epsilon2 = 1.5 and epsilon1 = 1.1 are Levant's lambda1 and lambda0.  Here it runs where a real
controller runs it, at the control sample time, discretised by explicit Euler; its accuracy is
then of the order of lambda0 L T on a clean signal and sqrt(L * noise) on a noisy one (Levant
2003, Int. J. Control 76(9/10)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vass_base.errors import InputError


@dataclass(frozen=True)
class LevantDifferentiator:
    """Gains of the differentiator.

    Attributes
    ----------
    lipschitz : float or None
        L, the bound on the second derivative of the differentiated signal (units of f / s^2).
        None: chosen by the user of the differentiator (the loop takes 1.5 times the largest
        acceleration of the reference it differentiates).
    lambda1, lambda0 : float
        The paper's epsilon2 and epsilon1 (1.5, 1.1).
    """

    lipschitz: float | None = None
    lambda1: float = 1.5
    lambda0: float = 1.1

    def __post_init__(self) -> None:
        for name in ("lipschitz", "lambda1", "lambda0"):
            if getattr(self, name) is None:
                continue
            if not getattr(self, name) > 0:
                raise InputError(f"differentiator {name} must be > 0 (got {getattr(self, name)})")

    def step(self, z0: np.ndarray, z1: np.ndarray, f: np.ndarray,
             dt: float) -> tuple[np.ndarray, np.ndarray]:
        """One Euler step; returns the new (z0, z1).  Arrays of any shape, element-wise."""
        err = z0 - f
        sign = np.sign(err)
        z0_new = z0 + dt * (z1 - self.lambda1 * math.sqrt(self.lipschitz)
                            * np.sqrt(np.abs(err)) * sign)
        z1_new = z1 - dt * self.lambda0 * self.lipschitz * sign
        return z0_new, z1_new


def differentiate(signal: np.ndarray, dt: float,
                  differentiator: LevantDifferentiator | None = None,
                  initial_derivative: float = 0.0) -> np.ndarray:
    """Run the differentiator over a sampled signal; returns the derivative estimates z1.

    The same Euler step as :meth:`LevantDifferentiator.step`, operation for operation, on Python
    floats one channel at a time: a recursion over time cannot be vectorised, and on a few
    channels numpy's per-call cost would dominate (bit-identical results; tested).

    Parameters
    ----------
    signal : (K, ...) array of finite values sampled every ``dt`` seconds.
    """
    diff = differentiator or LevantDifferentiator()
    values = np.asarray(signal, dtype=float)
    channels = values.reshape(len(values), -1).T
    gain1 = diff.lambda1 * math.sqrt(diff.lipschitz)
    gain0 = dt * diff.lambda0 * diff.lipschitz
    sqrt = math.sqrt
    out = np.empty(channels.shape)
    for j, channel in enumerate(channels.tolist()):
        z0, z1 = channel[0], float(initial_derivative)
        estimates = []
        for f in channel:
            err = z0 - f
            sign = 1.0 if err > 0.0 else (-1.0 if err < 0.0 else 0.0)
            z0 = z0 + dt * (z1 - gain1 * sqrt(abs(err)) * sign)
            z1 = z1 - gain0 * sign
            estimates.append(z1)
        out[j] = estimates
    return out.T.reshape(values.shape)
