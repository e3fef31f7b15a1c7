"""Feedback linearisation with the full 2x2 input matrix (docs/simulator.md).

Eq. (20) gives, for the controlled point P = C + d e^(i theta) (complex notation z = x + i y),

    d^2 z/dt^2 = e^(i theta) [(a + v_r/c1 - d w^2) + i (v w + d (b + omega_r/c2))],
    a = (c3 w^2 - c4 v)/c1,  b = -(c5 v w + c6 w)/c2,

which is F + G(theta) [v_r, omega_r] with G = [[cos/c1, -d sin/c2], [sin/c1, d cos/c2]]: both
inputs act on both coordinates.  Eq. (21)/(23) and the appendix write it as two decoupled
channels (v_r in s1 only, omega_r in s2 only); that is not what eq. (20) says, so here both inputs
come from inverting G, built from the nominal parameters:

    v_r / c1 + i d omega_r / c2 = e^(-i theta) (nu + a_ref) - (a - d w^2) - i (v w + d b),

where nu = nu1 + i nu2 is the controllers' virtual input (the wanted d^2 e/dt^2) and a_ref the
reference's acceleration.  det G = d / (c1 c2), hence d != 0.
"""

from __future__ import annotations

import numpy as np

from sim.model.frame import heading_axes
from sim.model.parameters import ModelParameters


class Linearisation:
    """The inverse of eq. (20) for the parameters ``p`` and N robots, its constants computed and
    its work arrays allocated once.

    The nominal model's own accelerations, in the robot's frame, are
    radial: a - d w^2 = (c3/c1 - d) w^2 - (c4/c1) v, and
    lateral: v w + d b = ((1 - d c5/c2) v - d c6/c2) w.
    """

    def __init__(self, p: ModelParameters, n: int) -> None:
        # scalars as 0-d arrays: numpy converts a Python float on every use
        self.radial_w2 = np.array(p.c3 / p.c1 - p.d)
        self.radial_v = np.array(p.c4 / p.c1)
        self.lateral_v = np.array(1.0 - p.d * p.c5 / p.c2)
        self.lateral_1 = np.array(p.d * p.c6 / p.c2)
        self.scale = np.repeat([[p.c1], [p.c2 / p.d]], n, axis=1)  # [c1, c2 / d]
        self._wanted = np.empty((2, n))
        self._wanted_by_axis = self._wanted[None]
        self._parts = np.empty((2, 2, n))
        self._part0, self._part1 = self._parts[:, 0], self._parts[:, 1]
        self._own = np.empty((2, n))  # [radial, lateral]
        self._radial, self._lateral = self._own
        self._term = np.empty(n)

    def inputs(self, nu: np.ndarray, ref_acc: np.ndarray, axes: np.ndarray, v: np.ndarray,
               w: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """[v_r, omega_r] (2, N) for the wanted d^2e/dt^2 ``nu``; see :func:`linearising_inputs`.

        ``axes`` is :func:`sim.model.frame.heading_axes` of the measured heading; ``out`` where
        to write the inputs.
        """
        np.add(nu, ref_acc, self._wanted)
        # e^(-i theta) (nu + a_ref) = R(theta)^T (nu + a_ref), world to body, see sim.model.frame
        np.multiply(axes, self._wanted_by_axis, self._parts)
        out = np.add(self._part0, self._part1, out)
        own, radial, lateral = self._own, self._radial, self._lateral
        np.multiply(w, self.radial_w2, radial)
        np.multiply(radial, w, radial)
        np.subtract(radial, np.multiply(self.radial_v, v, self._term), radial)
        np.multiply(v, self.lateral_v, lateral)
        np.subtract(lateral, self.lateral_1, lateral)
        np.multiply(lateral, w, lateral)
        np.subtract(out, own, out)
        return np.multiply(out, self.scale, out)


def linearising_inputs(nu: np.ndarray, ref_acc: np.ndarray, theta: np.ndarray,
                       v: np.ndarray, w: np.ndarray, p: ModelParameters,
                       axes: np.ndarray | None = None) -> np.ndarray:
    """Inputs [v_r, omega_r] that make d^2 e/dt^2 = nu for the model with parameters ``p``.

    Parameters
    ----------
    nu : (2, N) array
        Wanted second derivative of the tracking error, m/s^2.
    ref_acc : (2, 1) array
        The reference's acceleration, m/s^2.
    theta, v, w : (N,) arrays
        Heading (rad), speed (m/s) and yaw rate (rad/s) as measured.
    p : ModelParameters
        The nominal parameters the controller believes.
    axes : :func:`sim.model.frame.heading_axes` of theta, if already computed.

    Returns
    -------
    (2, N) array of [v_r (m/s), omega_r (rad/s)].
    """
    if axes is None:
        axes = heading_axes(theta)
    return Linearisation(p, nu.shape[-1]).inputs(nu, ref_acc, axes, v, w)


def error_acceleration(u: np.ndarray, theta: np.ndarray, v: np.ndarray, w: np.ndarray,
                       ref_acc: np.ndarray, p: ModelParameters) -> np.ndarray:
    """d^2 e/dt^2 (2, N) produced by inputs u (2, N) under the model with parameters ``p``.

    The forward model of eq. (20), written with the 2x2 matrix (independent of the complex
    inverse above, so the two can check each other).
    """
    c, s = np.cos(theta), np.sin(theta)
    a = (p.c3 * w * w - p.c4 * v + u[0]) / p.c1
    b = (-p.c5 * v * w - p.c6 * w + u[1]) / p.c2
    ddx = a * c - v * w * s - p.d * b * s - p.d * w * w * c - ref_acc[0]
    ddy = a * s + v * w * c + p.d * b * c - p.d * w * w * s - ref_acc[1]
    return np.stack((ddx, ddy))
