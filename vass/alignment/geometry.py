"""Planar rigid and similarity transforms, and the LED's lever arm.

Conventions: a transform maps the log's frame into the camera's floor frame,
``q = T + s R(phi) p``; the LED sits at ``p + R(theta) l`` for a robot at ``p`` with heading
``theta`` and lever arm ``l`` (m, robot frame).  Because planar rotations commute,
``R(phi) R(theta) l = R(theta) R(phi) l``, so for a known time mapping the camera position is
linear in ``(T, s cos phi, s sin phi, R(phi) l)`` -- which gives a closed-form first fit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vass.geometry import rotate, rotation_matrices, weighted_rigid_fit, wrap_angle

__all__ = ["Similarity2D", "fit_linear", "fit_rigid_known_lever", "led_positions", "rotate",
           "rotation_matrices", "wrap_angle"]


@dataclass(frozen=True)
class Similarity2D:
    """``q = translation + scale * R(rotation) p`` (log frame -> camera floor frame).

    Parameters
    ----------
    rotation
        Angle (rad).
    translation
        (2,) offset (m).
    scale
        Log units to metres (1 for a rigid SE(2) transform).
    """

    rotation: float
    translation: np.ndarray
    scale: float = 1.0

    def apply(self, xy: np.ndarray) -> np.ndarray:
        """Map log-frame points (N, 2) into the camera frame."""
        return self.translation + self.scale * rotate(self.rotation, np.asarray(xy, dtype=float))

    def apply_heading(self, theta: np.ndarray) -> np.ndarray:
        """Map log-frame headings (rad) into the camera frame (unwrapped, not wrapped)."""
        return np.asarray(theta, dtype=float) + self.rotation

    def inverse_vector(self, dxy: np.ndarray) -> np.ndarray:
        """A camera-frame displacement expressed in the log's frame and units."""
        return rotate(-self.rotation, np.asarray(dxy, dtype=float)) / self.scale


def led_positions(xy: np.ndarray, theta: np.ndarray | None, lever_arm: np.ndarray,
                  scale: float = 1.0) -> np.ndarray:
    """LED positions in the log frame, ``s p + R(theta) l`` (the lever arm is in metres).

    Parameters
    ----------
    xy
        (N, 2) reference-point positions (log units).
    theta
        (N,) headings (rad), or None when the log has none (then the lever arm must be zero).
    lever_arm
        (2,) LED offset in the robot frame (m).
    scale
        Log units to metres.
    """
    out = scale * np.asarray(xy, dtype=float)
    if theta is not None and np.any(lever_arm):
        arm = np.broadcast_to(np.asarray(lever_arm, dtype=float), out.shape)
        out = out + rotate(np.asarray(theta, dtype=float), arm)
    return out


def fit_linear(camera_xy: np.ndarray, log_xy: np.ndarray, theta: np.ndarray | None,
               weights: np.ndarray | None = None, *, with_scale: bool = False,
               with_lever: bool = True) -> tuple[Similarity2D, np.ndarray, np.ndarray]:
    """Closed-form fit of ``c = T + s R(phi) p + R(phi) R(theta) l`` at a fixed time mapping.

    Solves the linear problem in ``(T, a = s cos phi, b = s sin phi, m = R(phi) l)``; for a rigid
    fit (``with_scale`` false) the rotation is then re-solved with ``s = 1`` by a one-variable
    Procrustes step, alternating with ``T, m`` twice (enough to start the non-linear fit).

    Parameters
    ----------
    camera_xy, log_xy
        (N, 2) matched positions (camera m, log units).
    theta
        (N,) log headings (rad); required when ``with_lever``.
    weights
        (N,) non-negative weights (default: equal).

    Returns
    -------
    transform, lever_arm, residuals
        The transform, the lever arm in the robot frame (m), and the (N, 2) residuals (m).
    """
    c = np.asarray(camera_xy, dtype=float)
    p = np.asarray(log_xy, dtype=float)
    n = len(c)
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=float)
    with_lever = with_lever and theta is not None
    ct, st = (np.cos(theta), np.sin(theta)) if with_lever else (None, None)

    def solve(columns_x: list[np.ndarray], columns_y: list[np.ndarray], rx: np.ndarray,
              ry: np.ndarray) -> np.ndarray:
        # weighted normal equations: a few unknowns and thousands of rows, well conditioned
        # (positions of order metres, unit columns), so this is as exact as an SVD and ~50x
        # faster -- it runs a hundred times for the spatial curve
        ax = np.stack(columns_x, axis=1)
        ay = np.stack(columns_y, axis=1)
        normal = (ax * w[:, None]).T @ ax + (ay * w[:, None]).T @ ay
        rhs = (ax * w[:, None]).T @ rx + (ay * w[:, None]).T @ ry
        return np.linalg.solve(normal, rhs)

    one, zero = np.ones(n), np.zeros(n)
    # unknowns: tx, ty, a, b, mx, my
    cx = [one, zero, p[:, 0], -p[:, 1]]
    cy = [zero, one, p[:, 1], p[:, 0]]
    if with_lever:
        cx += [ct, -st]
        cy += [st, ct]
    sol = solve(cx, cy, c[:, 0], c[:, 1])
    t = sol[:2]
    phi = float(np.arctan2(sol[3], sol[2]))
    scale = float(np.hypot(sol[2], sol[3]))
    m = sol[4:6] if with_lever else np.zeros(2)
    if not with_scale:
        scale = 1.0
        for _ in range(2):
            # rotation of p onto (c - T - R(theta) m): weighted 2-D Procrustes angle
            target = c - t - (rotate(theta, np.broadcast_to(m, c.shape)) if with_lever else 0.0)
            pc = p - np.average(p, axis=0, weights=w)
            tc = target - np.average(target, axis=0, weights=w)
            cross = np.sum(w * (pc[:, 0] * tc[:, 1] - pc[:, 1] * tc[:, 0]))
            dot = np.sum(w * (pc[:, 0] * tc[:, 0] + pc[:, 1] * tc[:, 1]))
            phi = float(np.arctan2(cross, dot))
            rp = rotate(phi, p)
            cx = [one, zero] + ([ct, -st] if with_lever else [])
            cy = [zero, one] + ([st, ct] if with_lever else [])
            sol = solve(cx, cy, c[:, 0] - rp[:, 0], c[:, 1] - rp[:, 1])
            t = sol[:2]
            m = sol[2:4] if with_lever else np.zeros(2)
    transform = Similarity2D(phi, np.asarray(t, dtype=float), scale)
    lever = rotate(-phi, np.asarray(m, dtype=float))
    model = transform.apply(p)
    if with_lever:
        model = model + rotate(theta, np.broadcast_to(np.asarray(m, dtype=float), c.shape))
    return transform, lever, c - model


def fit_rigid_known_lever(camera_xy: np.ndarray, led_log: np.ndarray,
                          weights: np.ndarray | None = None) -> Similarity2D:
    """Weighted 2-D Procrustes (rotation and translation, unit scale) of ``led_log`` onto
    ``camera_xy`` -- the lever arm and scale already applied to ``led_log`` (metres)."""
    fit = weighted_rigid_fit(led_log, camera_xy, weights)
    return Similarity2D(fit.angle, fit.translation, 1.0)
