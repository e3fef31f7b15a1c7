"""Lattice indexing: give each candidate crossing its integer grid index.

Works in undistorted pixel coordinates (the camera profile's lens removed), where the floor
lattice is a homography of Z^2.  From a seed crossing near the image centre whose four
neighbours are where the dominant lattice vectors put them, the lattice grows ring by ring:
a homography fitted (robustly) to the crossings indexed so far predicts the sites around them,
and the nearest candidate within a fraction of a cell is taken.  Candidates off the lattice
(robot corners, cable crossings) are never predicted, so they are never taken.  A last pass
predicts every site in the image, which bridges occluded parts of the grid.

Index convention after :func:`orient_lattice`: ``i`` grows along the grid-line family closest
to the image's +u direction, ``j`` along the other family towards the top of the image; seen
from above the floor this is a right-handed (x, y) frame with z up.  Index (0, 0) is the
bottom-left corner (smallest i, smallest j) of the detected lattice's bounding box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from calib.grid.homography import apply_homography, fit_homography_robust
from vass_base.errors import InputError

# Largest distance (fraction of a cell) between a predicted site and the candidate taken.
MATCH_TOLERANCE = 0.3


@dataclass(frozen=True)
class Lattice:
    """Indexed crossings.

    Attributes
    ----------
    indices : (M, 2) int array
        Lattice index (i, j) of each crossing.
    points : (M, 2) array
        Their coarse positions (undistorted px).
    candidates : (M,) int array
        Row of each crossing in the candidate array given to :func:`index_lattice`.
    homography : (3, 3) array
        Lattice index -> undistorted px.
    cell_px : float
        Median cell size (undistorted px).
    residual_px : float
        RMS distance of the crossings from the homography (undistorted px).
    """

    indices: np.ndarray
    points: np.ndarray
    candidates: np.ndarray
    homography: np.ndarray
    cell_px: float
    residual_px: float


def lattice_basis(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two dominant lattice vectors (px) from nearest-neighbour displacements.

    Each point's four nearest neighbours are, for a lattice point, its grid neighbours; their
    displacement directions (modulo 180 deg) cluster on the two line families.
    """
    if len(points) < 5:
        raise InputError("too few grid crossings found to recognise a lattice")
    tree = cKDTree(points)
    _, neighbours = tree.query(points, k=5)
    displacement = (points[neighbours[:, 1:]] - points[:, None, :]).reshape(-1, 2)
    angle = np.mod(np.arctan2(displacement[:, 1], displacement[:, 0]), np.pi)
    length = np.hypot(displacement[:, 0], displacement[:, 1])
    bins = 180
    hist, _ = np.histogram(angle, bins=bins, range=(0, np.pi))
    kernel = np.exp(-0.5 * (np.arange(-6, 7) / 2.0) ** 2)
    smooth = np.convolve(np.concatenate([hist[-6:], hist, hist[:6]]), kernel, mode="same")[6:-6]
    first = int(np.argmax(smooth))
    distance = np.abs(((np.arange(bins) - first + bins / 2) % bins) - bins / 2)
    second = int(np.argmax(np.where(distance > 25, smooth, -1)))
    vectors = []
    for peak in (first, second):
        centre = (peak + 0.5) * np.pi / bins
        delta = np.abs(np.mod(angle - centre + np.pi / 2, np.pi) - np.pi / 2)
        near = delta < np.radians(8)
        if not np.any(near):
            raise InputError("could not find two families of grid lines in the image")
        size = float(np.median(length[near]))
        vectors.append(size * np.array([np.cos(centre), np.sin(centre)]))
    return vectors[0], vectors[1]


def _find_seed(points: np.ndarray, tree: cKDTree, a: np.ndarray, b: np.ndarray,
               centre: np.ndarray, tolerance: float) -> list[tuple[int, tuple[int, int]]]:
    order = np.argsort(np.linalg.norm(points - centre, axis=1))
    steps = ((1, 0), (-1, 0), (0, 1), (0, -1))
    for index in order[:200]:
        found = [(int(index), (0, 0))]
        for di, dj in steps:
            predicted = points[index] + di * a + dj * b
            dist, nearest = tree.query(predicted)
            if dist > tolerance:
                break
            found.append((int(nearest), (di, dj)))
        else:
            return found
    raise InputError("no part of the image shows a regular grid of crossing tape lines; "
                     "check that the lit floor grid is in view")


def index_lattice(points: np.ndarray, image_box: tuple[float, float, float, float],
                  max_iterations: int = 200) -> Lattice:
    """Index candidate crossings on one projective lattice.

    Parameters
    ----------
    points : (N, 2) array
        Candidate crossings in undistorted pixel coordinates.
    image_box
        (u_min, v_min, u_max, v_max) of the image in the same coordinates; sites predicted
        outside it are not searched.

    Returns
    -------
    Lattice
        Indices as found (seed at (0, 0)); see :func:`orient_lattice` for the convention.
    """
    points = np.asarray(points, dtype=float)
    a, b = lattice_basis(points)
    cell = float(min(np.linalg.norm(a), np.linalg.norm(b)))
    tree = cKDTree(points)
    box = np.asarray(image_box, dtype=float)
    centre = 0.5 * (box[:2] + box[2:])
    seed = _find_seed(points, tree, a, b, centre, MATCH_TOLERANCE * cell)
    assigned: dict[tuple[int, int], int] = {ij: k for k, ij in seed}
    used = {k for k, _ in seed}
    grow_radius = 2
    for iteration in range(max_iterations):
        keys = np.array(list(assigned.keys()), dtype=float)
        values = points[list(assigned.values())]
        h, _ = fit_homography_robust(keys, values, scale=MATCH_TOLERANCE * cell)
        final = iteration > 0 and grow_radius == 0
        if final:
            lo, hi = keys.min(axis=0) - 40, keys.max(axis=0) + 40
            ii, jj = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1))
            sites = np.column_stack([ii.ravel(), jj.ravel()])
        else:
            offsets = np.array([(di, dj) for di in range(-grow_radius, grow_radius + 1)
                                for dj in range(-grow_radius, grow_radius + 1)], dtype=float)
            sites = np.unique((keys[:, None, :] + offsets[None]).reshape(-1, 2), axis=0)
        taken = {tuple(k) for k in keys.astype(int)}
        sites = np.array([s for s in sites if (int(s[0]), int(s[1])) not in taken]).reshape(-1, 2)
        added = 0
        if len(sites):
            predicted = apply_homography(h, sites)
            local_cell = np.minimum(
                np.linalg.norm(apply_homography(h, sites + [1, 0]) - predicted, axis=1),
                np.linalg.norm(apply_homography(h, sites + [0, 1]) - predicted, axis=1))
            inside = (np.all(np.isfinite(predicted), axis=1)
                      & (predicted[:, 0] >= box[0]) & (predicted[:, 1] >= box[1])
                      & (predicted[:, 0] <= box[2]) & (predicted[:, 1] <= box[3])
                      & (local_cell > 0.25 * cell) & (local_cell < 4 * cell))
            sites, predicted, local_cell = sites[inside], predicted[inside], local_cell[inside]
            if len(sites):
                dist, nearest = tree.query(predicted)
                ok = dist < MATCH_TOLERANCE * local_cell
                best: dict[int, tuple[float, tuple[int, int]]] = {}
                for site, d, k in zip(sites[ok], dist[ok], nearest[ok], strict=True):
                    k = int(k)
                    if k in used:
                        continue
                    if k not in best or d < best[k][0]:
                        best[k] = (float(d), (int(site[0]), int(site[1])))
                for k, (_, site) in best.items():
                    assigned[site] = k
                    used.add(k)
                    added += 1
        if final:
            break
        if added == 0:
            grow_radius = 0  # converged: one last pass over the whole image
    keys = np.array(list(assigned.keys()), dtype=int)
    cand = np.array(list(assigned.values()), dtype=int)
    h, residuals = fit_homography_robust(keys.astype(float), points[cand],
                                         scale=MATCH_TOLERANCE * cell)
    good = residuals < 0.5 * MATCH_TOLERANCE * cell
    keys, cand = keys[good], cand[good]
    h, residuals = fit_homography_robust(keys.astype(float), points[cand],
                                         scale=MATCH_TOLERANCE * cell)
    return Lattice(indices=keys, points=points[cand], candidates=cand, homography=h,
                   cell_px=_median_cell(h, keys),
                   residual_px=float(np.sqrt(np.mean(residuals ** 2))))


def _median_cell(h: np.ndarray, keys: np.ndarray) -> float:
    sites = keys.astype(float)
    base = apply_homography(h, sites)
    step_i = np.linalg.norm(apply_homography(h, sites + [1, 0]) - base, axis=1)
    step_j = np.linalg.norm(apply_homography(h, sites + [0, 1]) - base, axis=1)
    return float(np.median(np.concatenate([step_i, step_j])))


def orient_lattice(lattice: Lattice) -> Lattice:
    """Re-index so that i runs towards image +u, j towards the top of the image (-v), and the
    smallest i and j of the detected crossings are 0 (see module docs)."""
    keys = lattice.indices.astype(float)
    centre = np.round(np.median(keys, axis=0))
    h = lattice.homography
    base = apply_homography(h, centre[None])[0]
    e_i = apply_homography(h, (centre + [1, 0])[None])[0] - base
    e_j = apply_homography(h, (centre + [0, 1])[None])[0] - base
    options = [(e_i, np.array([1, 0])), (-e_i, np.array([-1, 0])),
               (e_j, np.array([0, 1])), (-e_j, np.array([0, -1]))]
    x_pick = max(range(4), key=lambda k: options[k][0][0])
    others = [k for k in range(4) if k // 2 != x_pick // 2]
    y_pick = max(others, key=lambda k: -options[k][0][1])
    t = np.vstack([options[x_pick][1], options[y_pick][1]])
    indices = lattice.indices @ t.T
    shift = indices.min(axis=0)
    indices = indices - shift
    # new = T old - shift  =>  old = T^-1 (new + shift)
    t_inv = np.linalg.inv(t)
    m = np.eye(3)
    m[:2, :2] = t_inv
    m[:2, 2] = t_inv @ shift
    return Lattice(indices=indices.astype(int), points=lattice.points,
                   candidates=lattice.candidates, homography=h @ m,
                   cell_px=lattice.cell_px, residual_px=lattice.residual_px)
