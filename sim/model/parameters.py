"""Model parameters c1..c6 of eq. (2) and the distance ``d`` of eq. (1).

The nominal set is the paper's eq. (30), itself a rounded identified Pioneer 3-DX set (Martins et
al.: 0.2604, 0.2509, -0.000499, 0.9965, 0.00263, 1.0768).  The paper does not give ``d``; 0.15 m
is our choice in the usual 0.10-0.20 m range (docs/simulator.md), kept away from zero: the input
matrix has determinant d / (c1 c2).
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass, replace

import numpy as np

from vass_base.errors import InputError

PARAMETER_NAMES = ("c1", "c2", "c3", "c4", "c5", "c6")


@dataclass(frozen=True)
class ModelParameters:
    """Parameters of the SSMR model, eq. (1)-(2).

    Attributes
    ----------
    c1, c2 : float
        Inertia-like terms (s); c1/c4 and c2/c6 are the velocity loops' time constants.
    c3, c5 : float
        Coupling terms (c3: s/rad^2 * m, c5: s/m * rad...; both small).
    c4, c6 : float
        Damping terms (dimensionless): static gains are 1/c4 and 1/c6.
    d : float
        Distance from the point the unicycle equations hold at (no lateral slip) to the
        controlled point, m.  Must not be zero.
    """

    c1: float = 0.27
    c2: float = 0.25
    c3: float = -0.0005
    c4: float = 1.0
    c5: float = 0.003
    c6: float = 1.1
    d: float = 0.15

    def __post_init__(self) -> None:
        for name in ("c1", "c2", "c4", "c6"):
            if not getattr(self, name) > 0:
                raise InputError(f"model parameter {name} must be > 0 (got {getattr(self, name)})")
        if not abs(self.d) >= 1e-3:
            raise InputError(f"d = {self.d} m makes the input matrix singular (its determinant is "
                             "d/(c1 c2)); use a distance of at least 0.001 m, e.g. 0.15")

    def vector(self) -> np.ndarray:
        """c1..c6 as a (6,) array."""
        return np.array([getattr(self, n) for n in PARAMETER_NAMES], dtype=float)

    def scaled(self, factors: np.ndarray | tuple[float, ...]) -> ModelParameters:
        """A copy with c1..c6 multiplied by ``factors`` (d unchanged)."""
        f = np.asarray(factors, dtype=float)
        return replace(self, **{n: float(getattr(self, n) * f[i])
                                for i, n in enumerate(PARAMETER_NAMES)})

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


NOMINAL = ModelParameters()


def box_corners(bound: float = 0.2) -> np.ndarray:
    """All 64 corners of the +-``bound`` box as (64, 6) multiplicative factors."""
    return np.array(list(itertools.product((1 - bound, 1 + bound), repeat=6)))


def steady_circle_mismatch(factors: np.ndarray, nominal: ModelParameters = NOMINAL,
                           speed: float = 0.25, yaw_rate: float = 0.25) -> np.ndarray:
    """How far the nominal linearisation is from the true plant, for parameter factors.

    On a steady circle (v, omega constant) the nominal linearisation, eq. (23), commands the
    nominal steady inputs.  With the true parameters the plant then accelerates by
    ``a_v = ((c3 - c03) w^2 - (c4 - c04) v) / c1`` and
    ``a_w = (-(c5 - c05) v w - (c6 - c06) w) / c2``; their norm (m/s^2, rad/s^2 with the
    rad/s^2 term taken at the arm d) is the residual the controller has to reject.

    Parameters
    ----------
    factors : (M, 6) array
        Multiplicative factors on c1..c6.
    speed, yaw_rate : float
        The circle's speed (m/s) and yaw rate (rad/s); the paper's circle is 0.25 and 0.25.

    Returns
    -------
    (M,) array of residual accelerations of the controlled point, m/s^2.
    """
    c0 = nominal.vector()
    c = np.atleast_2d(factors) * c0
    dc = c - c0
    a_v = (dc[:, 2] * yaw_rate**2 - dc[:, 3] * speed) / c[:, 0]
    a_w = (-dc[:, 4] * speed * yaw_rate - dc[:, 5] * yaw_rate) / c[:, 1]
    return np.hypot(a_v, nominal.d * a_w)


def worst_case_corner(bound: float = 0.2, nominal: ModelParameters = NOMINAL) -> np.ndarray:
    """The corner of the +-``bound`` box that maximises the linearisation's mismatch.

    Ranked by :func:`steady_circle_mismatch`; ties (the residual depends on |c4 - c04|, not its
    sign) are broken first by the input-gain error |c01/c1 - 1| + |c02/c2 - 1| (eq. 27's
    gamma-hat, larger is worse), then in favour of +bound on c4 and c6: a robot that delivers
    less speed than commanded, the usual direction of degradation (load, battery, carpet).
    Fixed before any closed-loop result was looked at.

    Returns
    -------
    (6,) array of factors on c1..c6.
    """
    corners = box_corners(bound)
    mismatch = np.round(steady_circle_mismatch(corners, nominal), 12)
    gain_error = np.abs(1 / corners[:, 0] - 1) + np.abs(1 / corners[:, 1] - 1)
    prefer_weak = corners[:, 3] + corners[:, 5]
    order = np.lexsort((-prefer_weak, -gain_error, -mismatch))
    return corners[order[0]]


def draw_in_box(rng: np.random.Generator, n: int, bound: float = 0.2) -> np.ndarray:
    """``n`` sets of factors on c1..c6, each uniform in [1 - bound, 1 + bound], (n, 6)."""
    return rng.uniform(1 - bound, 1 + bound, size=(n, 6))
