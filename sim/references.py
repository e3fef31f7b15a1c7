"""Reference trajectories: C^2-smooth paths of the controlled point, as functions of time.

Each reference gives position, velocity and acceleration (m, m/s, m/s^2) at an array of times,
as (K, 2) arrays.  The paper's circle and the figure-eight have closed-form derivatives; the
rounded square (the quartic x^4 + y^4 = a^4, smooth everywhere) is differentiated by central
differences of its closed-form position (step 1e-4 s, error below 1e-8 m/s^2 for these rates).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vass_base.errors import InputError


def _check(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"reference {name} must be a positive number (got {value})")


@dataclass(frozen=True)
class Circle:
    """x = cx + R cos(phi + s w t), y = cy + R sin(phi + s w t), s = -1 when clockwise: the
    paper's reference (R = 1 m, w = 0.25 rad/s, phi = 0, counter-clockwise).

    ``phase`` (rad, the angle at t = 0) and ``clockwise`` place a second robot's circle in a
    scene (:mod:`sim.scene`) so that it meets the first at chosen times.

    Parameters
    ----------
    radius
        R (m).
    rate
        w (rad/s).
    centre
        (cx, cy) (m).
    phase
        phi, the angle at t = 0 (rad).
    clockwise
        Run the circle clockwise (s = -1).
    """

    radius: float = 1.0
    rate: float = 0.25
    centre: tuple[float, float] = (0.0, 0.0)
    phase: float = 0.0
    clockwise: bool = False

    def __post_init__(self) -> None:
        _check("radius", self.radius)
        _check("rate", self.rate)
        if not math.isfinite(self.phase):
            raise InputError(f"reference phase must be a finite angle (got {self.phase})")

    @property
    def period(self) -> float:
        return 2 * math.pi / self.rate

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        sense = -1.0 if self.clockwise else 1.0
        a = self.phase + sense * self.rate * np.asarray(t, dtype=float)
        c, s = np.cos(a), np.sin(a)
        r, w = self.radius, self.rate
        pos = np.stack((self.centre[0] + r * c, self.centre[1] + r * s), axis=-1)
        vel = np.stack((-sense * r * w * s, sense * r * w * c), axis=-1)
        acc = np.stack((-r * w * w * c, -r * w * w * s), axis=-1)
        return pos, vel, acc


@dataclass(frozen=True)
class FigureEight:
    """Lemniscate of Gerono: x = cx + a sin(w t), y = cy + (a/2) sin(2 w t).

    Parameters
    ----------
    size
        a (m).
    rate
        w (rad/s).
    centre
        (cx, cy) (m).
    """

    size: float = 1.0
    rate: float = 0.2
    centre: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        _check("size", self.size)
        _check("rate", self.rate)

    @property
    def period(self) -> float:
        return 2 * math.pi / self.rate

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, w = self.size, self.rate
        p = w * np.asarray(t, dtype=float)
        pos = np.stack((self.centre[0] + a * np.sin(p), self.centre[1] + 0.5 * a * np.sin(2 * p)),
                       axis=-1)
        vel = np.stack((a * w * np.cos(p), a * w * np.cos(2 * p)), axis=-1)
        acc = np.stack((-a * w * w * np.sin(p), -2 * a * w * w * np.sin(2 * p)), axis=-1)
        return pos, vel, acc


@dataclass(frozen=True)
class RoundedSquare:
    """The quartic x^4 + y^4 = a^4 (a square with smoothly rounded corners), polar angle w t.

    Parameters
    ----------
    half_side
        a (m).
    rate
        w (rad/s).
    centre
        The square's centre (m).
    """

    half_side: float = 1.0
    rate: float = 0.2
    centre: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        _check("half_side", self.half_side)
        _check("rate", self.rate)

    @property
    def period(self) -> float:
        return 2 * math.pi / self.rate

    def position(self, t: np.ndarray) -> np.ndarray:
        p = self.rate * np.asarray(t, dtype=float)
        c, s = np.cos(p), np.sin(p)
        r = self.half_side / (c**4 + s**4) ** 0.25
        return np.stack((self.centre[0] + r * c, self.centre[1] + r * s), axis=-1)

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float)
        h = 1e-4
        p0, pp, pm = self.position(t), self.position(t + h), self.position(t - h)
        return p0, (pp - pm) / (2 * h), (pp - 2 * p0 + pm) / (h * h)


Reference = Circle | FigureEight | RoundedSquare
