"""Planar rotations and the one weighted 2-D rigid fit of the tree (Procrustes, unit scale).

Here, in the geometry package below ``vass``, so that the calibration's accuracy check
(:mod:`calib.grid.accuracy`) and every room of ``vass`` (through :mod:`vass.geometry`: the
markers' poses, the alignment's first guess, the identity metrics, the tags' lattice) fit with
the same function.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def rotation_matrices(angle: np.ndarray | float) -> np.ndarray:
    """Rotation matrices for ``angle`` (rad): shape ``angle.shape + (2, 2)``."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([np.stack([c, -s], axis=-1), np.stack([s, c], axis=-1)], axis=-2)


def rotate(angle: np.ndarray | float, xy: np.ndarray) -> np.ndarray:
    """Rotate points ``xy`` (..., 2) by ``angle`` (rad, scalar or one per point)."""
    c, s = np.cos(angle), np.sin(angle)
    x, y = xy[..., 0], xy[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)


@dataclass(frozen=True)
class RigidFit:
    """``target ~ translation + R(angle) source``: the weighted least-squares rigid motion.

    Parameters
    ----------
    angle
        Rotation (rad).
    translation
        (2,) translation (m, or the points' unit).
    source_centred
        (N, 2) the source points minus their weighted mean (what the angle's variance is
        computed from: ``var(angle) = 1 / sum w |source_centred|^2`` for per-point variances
        ``1 / w``).
    source_mean, target_mean
        (2,) the weighted means.
    """

    angle: float
    translation: np.ndarray
    source_centred: np.ndarray
    source_mean: np.ndarray
    target_mean: np.ndarray


def weighted_rigid_fit(source: np.ndarray, target: np.ndarray,
                       weights: np.ndarray | None = None) -> RigidFit:
    """The rotation and translation that bring ``source`` onto ``target`` in weighted least
    squares, in closed form: on the centred points the angle is
    ``atan2(sum w s' x t', sum w s' . t')`` and the translation ``t_mean - R s_mean``.

    Parameters
    ----------
    source, target
        (N, 2) corresponding points, N >= 2 (one point leaves the angle free).
    weights
        (N,) weights (e.g. ``1 / sigma^2``); None: all 1.

    Returns
    -------
    RigidFit
    """
    s = np.asarray(source, dtype=float)
    t = np.asarray(target, dtype=float)
    w = np.ones(len(s)) if weights is None else np.asarray(weights, dtype=float)
    s_mean = (w[:, None] * s).sum(axis=0) / w.sum()
    t_mean = (w[:, None] * t).sum(axis=0) / w.sum()
    sc, tc = s - s_mean, t - t_mean
    cross = np.sum(w * (sc[:, 0] * tc[:, 1] - sc[:, 1] * tc[:, 0]))
    dot = np.sum(w * (sc[:, 0] * tc[:, 0] + sc[:, 1] * tc[:, 1]))
    angle = float(np.arctan2(cross, dot))
    return RigidFit(angle, t_mean - rotate(angle, s_mean), sc, s_mean, t_mean)
