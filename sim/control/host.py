"""Higher-order super-twisting (HOST), eq. (9)-(15), for any relative degree r.

    u = kP v0 - kI int d_r V1 dt                                            (9)

with Hong's homogeneous controller v0 = u_r built by induction (eq. 10),

    u_0 = 0,
    u_i = -l_i ceil( ceil(s^(i-1))^b - ceil(u_(i-1))^b )^( p_(i+1) / (p_i b) ),  b = beta_(i-1),

its Lyapunov function V0 = sum W_i (eq. 12-13) and d_r V1 of eq. (15).  ceil(x)^a is
|x|^a sign(x) (eq. 11).  The weights are p_i = 1 + (i - 1) kappa, kappa = -1/(r + 1), the weight of
s^(i-1) being p_i (i = 1..r) and that of u being p_(r+1).

Where this departs from the print, and why:

- Eq. (10) prints the exponent p_i / (p_(i-1) beta_(i-1)) with p_0 = 1 - kappa.  With that index
  r = 1 gives u = -l1 ceil(s)^(2/3), not the super-twisting ceil(s)^(1/2), and the paper's own
  beta formula (beta_i = (beta0 + 1) / p_(i+1) - 1) is not the condition that makes the W_i of
  eq. (13) homogeneous of one degree.  With the index shifted by one (above) both hold: r = 1 is
  exactly super-twisting (k1 = kP l1, k2 = kI (beta0 + 1)^(beta0/(beta0 + 1))) and
  (beta_(i-1) + 1) p_i = beta0 + 1 for every W_i.
- The paper's r = 2 gains beta0 = 0.5, beta1 = 4 do not follow its formulas (beta0 = p2 = 2/3,
  beta1 = (beta0 + 1)/p2 - 1 = 1.5); the ``paper`` preset uses the printed numbers, the
  ``formula`` preset the formulas.
- Eq. (15) prints V0^(1/(beta_(r-1) + 1)) in the denominator.  d_r V1 = V0^(lambda - 1) d_r V0
  for V1 = V0^lambda / lambda (eq. 14), and the paper itself states 1 - lambda =
  beta_(r-1) / (beta_(r-1) + 1); with that exponent the integrand is homogeneous of degree 0 (as
  sign(s) is in super-twisting) and r = 1 gives super-twisting exactly.  The printed exponent
  gives |s|^(beta0 - 1) for r = 1 instead, so the code uses beta_(r-1) / (beta_(r-1) + 1).
  (Eq. 14's lambda = 2/(2r - 1) agrees with neither and is not used.)
- The paper states kP > 1 and uses kP = 0.5; the presets use 0.5, as printed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from sim.control.base import TrackingController
from vass_base.errors import InputError

_TINY = np.array(1e-300)


def weights(r: int) -> np.ndarray:
    """p_1..p_(r+1) = 1 + (i - 1) kappa, kappa = -1/(r + 1)."""
    kappa = -1.0 / (r + 1)
    return 1.0 + np.arange(r + 1) * kappa


def formula_betas(r: int) -> tuple[float, ...]:
    """beta_0 = p_2 and beta_i = (beta_0 + 1)/p_(i+1) - 1 (the homogeneity condition)."""
    p = weights(r)
    b0 = p[1] if r >= 1 else 1.0
    # p[i] is p_(i+1), the weight of s^(i)
    return tuple([float(b0)] + [float((b0 + 1) / p[i] - 1) for i in range(1, r)])


def host_constants(l: tuple[float, ...], beta: tuple[float, ...],
                   p: np.ndarray | None = None) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
    """The constants of :func:`host_terms`, per level i = 1..r: beta_(i-1), 1/(beta_(i-1) + 1),
    the exponent of u_i and -l_i; and the exponent beta_(r-1)/(beta_(r-1) + 1) of eq. (15).

    As 0-d arrays (numpy converts a Python float on every use, which at one robot costs as much
    as the operation itself); a controller computes them once.
    """
    r = len(l)
    if p is None:
        p = weights(r)
    levels = []
    for i in range(1, r + 1):
        b = beta[i - 1]
        exponent = p[1] / p[0] if i == 1 else p[i] / (p[i - 1] * b)
        levels.append(tuple(np.array(x) for x in (b, 1.0 / (b + 1), exponent, -l[i - 1])))
    b = beta[r - 1]
    return tuple(levels), np.array(b / (b + 1))


def host_feedback(derivs: np.ndarray | list, l: tuple[float, ...], beta: tuple[float, ...],
                  p: np.ndarray | None = None, constants: tuple | None = None
                  ) -> tuple[np.ndarray, Callable[[], np.ndarray]]:
    """Hong's feedback v0 = u_r, and the integrand d_r V1 as a function to call when needed.

    The integrand reuses the feedback's intermediate values; it is deferred because a loop whose
    integrator is held (anti-windup) does not need it.  Parameters as :func:`host_terms`.
    """
    r = len(derivs)
    levels, exponent_v = constants if constants is not None else host_constants(l, beta, p)
    # one np.abs for all when the derivatives come as one array
    abs_derivs = np.abs(derivs) if isinstance(derivs, np.ndarray) else [np.abs(x) for x in derivs]
    # i = 1, where u_0 = 0
    s0, abs_s = derivs[0], abs_derivs[0]
    b, inv_b1, exponent, neg_l = levels[0]
    u_i = np.copysign(abs_s ** exponent, s0)
    np.multiply(u_i, neg_l, u_i)
    gap = None
    terms = []  # per level i >= 2: s_i, |s_i|, |s_i|^b, |u|, |u|^b, ceil(u)^b
    for i in range(2, r + 1):
        b, inv_b1, exponent, neg_l = levels[i - 1]
        si, abs_si = derivs[i - 1], abs_derivs[i - 1]
        abs_u = np.abs(u_i)
        abs_si_b, abs_u_b = abs_si ** b, abs_u ** b
        u_b = np.copysign(abs_u_b, u_i)
        gap = np.copysign(abs_si_b, si) - u_b
        terms.append((si, abs_si, abs_si_b, abs_u, abs_u_b, u_b))
        u_i = np.copysign(np.abs(gap) ** exponent, gap)
        np.multiply(u_i, neg_l, u_i)

    def integrand() -> np.ndarray:
        # V0 = sum of W_i: W_1 = |s|^(b0+1)/(b0+1), gap_1 = ceil(s)^b0, and for i >= 2
        # W_i = (|s_i|^(b+1) + b |u|^(b+1)) / (b+1) - s_i ceil(u)^b, gap_i = ceil(s_i)^b - ceil(u)^b
        b, inv_b1 = levels[0][:2]
        abs_s_b = abs_s ** b
        lyap = abs_s * abs_s_b * inv_b1
        last_gap = np.copysign(abs_s_b, s0) if gap is None else gap
        for level, term in zip(levels[1:], terms, strict=True):
            b, inv_b1 = level[:2]
            si, abs_si, abs_si_b, abs_u, abs_u_b, u_b = term
            lyap = lyap + ((abs_si * abs_si_b + b * abs_u * abs_u_b) * inv_b1 - si * u_b)
        return last_gap / np.maximum(lyap, _TINY) ** exponent_v

    return u_i, integrand


def host_terms(derivs: np.ndarray | list, l: tuple[float, ...],
               beta: tuple[float, ...], p: np.ndarray | None = None,
               constants: tuple | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Hong's feedback v0 = u_r and the integrand d_r V1 for derivatives s, s', ..., s^(r-1).

    Parameters
    ----------
    derivs : sequence of r arrays (any common shape), or one array (r, ...)
        s and its first r - 1 derivatives.
    l : r positive gains l_1..l_r.
    beta : r positive exponents beta_0..beta_(r-1).
    p : the weights of :func:`weights` (computed if not given).
    constants : the output of :func:`host_constants` for these gains (computed if not given).

    Returns
    -------
    v0, dV : arrays of the derivatives' shape.
    """
    v0, integrand = host_feedback(derivs, l, beta, p, constants)
    return v0, integrand()


@dataclass(frozen=True)
class HostController(TrackingController):
    """HOST gains for relative degree r (2 for the SSMR).

    Parameters
    ----------
    kp, ki
        Proportional and integral gains kP, kI.
    l
        The observer's gains l_1..l_r.
    beta
        The high-order sliding surface's coefficients beta_0..beta_(r-1).
    preset_name
        The gain preset these came from (``paper``, ``formula``), for the run's meta.json.
    """

    kp: float = 0.5
    ki: float = 0.01
    l: tuple[float, ...] = (0.8, 1.5)
    beta: tuple[float, ...] = (0.5, 4.0)
    preset_name: str = field(default="paper", compare=False)

    name = "host"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.kp) and self.kp > 0):
            raise InputError(f"HOST gain kP must be > 0 (got {self.kp})")
        if not (math.isfinite(self.ki) and self.ki >= 0):
            raise InputError(f"HOST gain kI must be >= 0 (got {self.ki})")
        if len(self.l) != len(self.beta) or len(self.l) < 1:
            raise InputError(f"HOST needs as many gains l ({len(self.l)}) as exponents beta "
                             f"({len(self.beta)}), one per derivative of s")
        for name, values in (("l", self.l), ("beta", self.beta)):
            if not all(math.isfinite(x) and x > 0 for x in values):
                raise InputError(f"HOST gains {name} must all be > 0 (got {list(values)})")
        object.__setattr__(self, "_p", weights(len(self.l)))
        object.__setattr__(self, "_constants", host_constants(self.l, self.beta, self._p))
        object.__setattr__(self, "_kp", np.array(self.kp))
        object.__setattr__(self, "_ki", np.array(self.ki))

    @property
    def order(self) -> int:
        return len(self.l)

    @classmethod
    def preset(cls, name: str = "paper", **overrides: float) -> HostController:
        """``paper``: the printed gains; ``formula``: the printed kP, kI, l with betas from the
        paper's formulas (2/3, 1.5 for r = 2)."""
        base = cls()
        if name == "formula":
            base = replace(base, beta=formula_betas(2), preset_name="formula")
        elif name != "paper":
            raise InputError(f"unknown HOST preset {name!r}; choose 'paper' or 'formula'")
        if overrides:
            base = replace(base, **{k: (tuple(v) if isinstance(v, list) else v)
                                    for k, v in overrides.items()})
        return base

    def gains(self) -> dict:
        g = asdict(self)
        g["l"], g["beta"] = list(self.l), list(self.beta)
        g["preset"] = g.pop("preset_name")
        g["weights_p"] = weights(self.order).tolist()
        g["formula_betas"] = list(formula_betas(self.order))
        return g

    def step(self, z: np.ndarray, e: np.ndarray, de: np.ndarray,
             derivs: np.ndarray | None = None) -> tuple[np.ndarray, Callable[[], np.ndarray]]:
        """nu, and dz/dt as a function (see :func:`host_feedback`).  ``derivs``: e and de as
        one array (2, 2, N), if the caller has them so (one np.abs for both)."""
        v0, integrand = host_feedback((e, de) if derivs is None else derivs, self.l, self.beta,
                                      self._p, self._constants)
        return v0 * self._kp - self._ki * z[0], lambda: integrand()[None]
