"""The robot's command limits (paper, section V-A), applied to the commands it receives.

|v_r| <= 0.7 m/s, |omega_r| <= 360 deg/s, |dv_r/dt| <= 0.2 m/s^2, |domega_r/dt| <= 360 deg/s^2.
The rate limit is applied first, against the previous command, then the magnitude limit; since
the previous command is inside the magnitude bounds, clipping never undoes the rate limit.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from vass_base.errors import InputError


@dataclass(frozen=True)
class CommandLimits:
    """Magnitude and rate limits on the commands [v_r, omega_r].

    Parameters
    ----------
    v_max
        Largest speed command (m/s).
    omega_max
        Largest yaw-rate command (rad/s).
    accel_max
        Largest rate of change of the speed command (m/s^2).
    alpha_max
        Largest rate of change of the yaw-rate command (rad/s^2).
    """

    v_max: float = 0.7
    omega_max: float = math.radians(360.0)
    accel_max: float = 0.2
    alpha_max: float = math.radians(360.0)

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not value > 0:
                raise InputError(f"limit {name} must be > 0 (got {value})")

    def magnitude(self) -> np.ndarray:
        return np.array([[self.v_max], [self.omega_max]])

    def rate(self) -> np.ndarray:
        return np.array([[self.accel_max], [self.alpha_max]])


def limit_bounds(limits: CommandLimits, sample_time: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The largest change per sample and the lower and upper magnitude bounds, each (2, 1)."""
    magnitude = limits.magnitude()
    return limits.rate() * sample_time, -magnitude, magnitude


def apply_limits(u_raw: np.ndarray, u_prev: np.ndarray, sample_time: float,
                 limits: CommandLimits,
                 bounds: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
                 out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Rate- then magnitude-limit commands.

    Parameters
    ----------
    u_raw : (2, N) array
        Commands [v_r, omega_r] the controller asks for.
    u_prev : (2, N) array
        Commands sent at the previous sample.
    sample_time : float
        Control period, s.
    bounds : the output of :func:`limit_bounds`, optional
        Precomputed by a loop.
    out : (2, N) array, optional
        Where to write the commands sent (not ``u_raw`` itself).

    Returns
    -------
    u : (2, N) array
        Commands sent.
    limited : (N,) bool array
        True where any limit changed a command (the anti-windup signal).
    """
    step, low, high = bounds if bounds is not None else limit_bounds(limits, sample_time)
    # each clip as max then min (what np.clip does, without its Python-level overhead)
    u = np.maximum(u_raw, u_prev - step, out=out)
    np.minimum(u, u_prev + step, out=u)
    np.maximum(u, low, out=u)
    np.minimum(u, high, out=u)
    changed = u != u_raw
    return u, changed[0] | changed[1]
