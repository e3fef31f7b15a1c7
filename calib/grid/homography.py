"""Plane-to-image homographies: normalised DLT, application, robust refit.

In undistorted (pinhole) pixel coordinates the image of the floor lattice is exactly a
homography of the integer lattice, which is what the indexing relies on.
"""

from __future__ import annotations

import numpy as np


def _normaliser(points: np.ndarray) -> np.ndarray:
    centre = points.mean(axis=0)
    spread = np.sqrt(np.mean(np.sum((points - centre) ** 2, axis=1)))
    scale = np.sqrt(2.0) / max(spread, 1e-12)
    return np.array([[scale, 0.0, -scale * centre[0]], [0.0, scale, -scale * centre[1]],
                     [0.0, 0.0, 1.0]])


def fit_homography(source: np.ndarray, target: np.ndarray,
                   weights: np.ndarray | None = None) -> np.ndarray:
    """3x3 homography H with ``target ~ H source`` by the normalised (weighted) DLT.

    Parameters
    ----------
    source, target : (N, 2) arrays, N >= 4
    weights : (N,) array, optional
        Non-negative weight of each correspondence.
    """
    source = np.asarray(source, dtype=float)
    target = np.asarray(target, dtype=float)
    ts, tt = _normaliser(source), _normaliser(target)
    s = apply_homography(ts, source)
    t = apply_homography(tt, target)
    n = len(s)
    ones, zeros = np.ones(n), np.zeros(n)
    rows_u = np.column_stack([s[:, 0], s[:, 1], ones, zeros, zeros, zeros,
                              -t[:, 0] * s[:, 0], -t[:, 0] * s[:, 1], -t[:, 0]])
    rows_v = np.column_stack([zeros, zeros, zeros, s[:, 0], s[:, 1], ones,
                              -t[:, 1] * s[:, 0], -t[:, 1] * s[:, 1], -t[:, 1]])
    a = np.vstack([rows_u, rows_v])
    if weights is not None:
        w = np.sqrt(np.asarray(weights, dtype=float))
        a = a * np.concatenate([w, w])[:, None]
    _, _, vt = np.linalg.svd(a, full_matrices=False)
    h = vt[-1].reshape(3, 3)
    h = np.linalg.inv(tt) @ h @ ts
    return h / h[2, 2]


def fit_affine(source: np.ndarray, target: np.ndarray,
               weights: np.ndarray | None = None) -> np.ndarray:
    """3x3 affine map A (last row 0, 0, 1) with ``target ~ A source`` by (weighted) least squares.

    Parameters
    ----------
    source, target : (N, 2) arrays, N >= 3, not all on one line
    weights : (N,) array, optional
        Non-negative weight of each correspondence.
    """
    source = np.asarray(source, dtype=float)
    target = np.asarray(target, dtype=float)
    design = np.column_stack([source, np.ones(len(source))])
    if weights is not None:
        w = np.sqrt(np.asarray(weights, dtype=float))[:, None]
        design, target = design * w, target * w
    solution, *_ = np.linalg.lstsq(design, target, rcond=None)
    return np.vstack([solution.T, [0.0, 0.0, 1.0]])


def apply_homography(h: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Map (N, 2) points through the 3x3 homography ``h``."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    p = points @ h[:, :2].T + h[:, 2]
    return p[:, :2] / p[:, 2:3]


def fit_homography_robust(source: np.ndarray, target: np.ndarray, scale: float,
                          iterations: int = 5, affine: bool = False
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Homography by iteratively reweighted DLT with Tukey's biweight.

    Parameters
    ----------
    scale
        Residual (target units) beyond which a correspondence gets no weight.
    iterations
        Reweighting passes.
    affine
        Fit an affine map instead (no perspective terms), for a patch too small to determine
        them.

    Returns
    -------
    h : (3, 3) array
    residuals : (N,) array
        Distance of each target from its prediction.
    """
    fit = fit_affine if affine else fit_homography
    fewest = 3 if affine else 4
    h = fit(source, target)
    for _ in range(iterations):
        residuals = np.linalg.norm(apply_homography(h, source) - target, axis=1)
        weights = np.clip(1.0 - (residuals / scale) ** 2, 0.0, None) ** 2
        if np.count_nonzero(weights) < fewest:
            break
        h = fit(source, target, weights)
    residuals = np.linalg.norm(apply_homography(h, source) - target, axis=1)
    return h, residuals
