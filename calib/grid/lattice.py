"""Lattice indexing: give each candidate crossing its integer grid index.

Works in undistorted pixel coordinates (the camera profile's lens removed), where the floor
lattice is a homography of Z^2.  The seed is the crossing nearest the image centre whose whole
3x3 neighbourhood is there and regular: its eight neighbours where the dominant lattice vectors
put them and all nine on one affine map to 6 % of a cell.  Next to an object standing on
the grid (a robot) a crossing is hidden and the candidate found there lies on the object's edge,
a fifth of a cell or so off; a seed taking it would fit a skewed map and grow a wrong lattice,
so such neighbourhoods are passed over.  From the seed the lattice grows ring by ring: a map
fitted (robustly) to the crossings indexed so far predicts the sites around them, and the
nearest candidate within a fraction of a cell is taken.  The map is affine while the indexed
patch spans fewer than :data:`MIN_PERSPECTIVE_SPAN` cells either way (its perspective terms
would be fitted to the candidates' noise and extrapolated), a homography after.  Candidates off
the lattice (robot corners, cable crossings) are never predicted, so they are never taken.  A
last pass predicts every site in the image, which bridges occluded parts of the grid.

Index convention after :func:`orient_lattice`: ``i`` grows along the grid-line family closest
to the image's +u direction, ``j`` along the other family towards the top of the image; seen
from above the floor this is a right-handed (x, y) frame with z up.  Index (0, 0) is the
bottom-left corner (smallest i, smallest j) of the detected lattice's bounding box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from calib.grid.homography import apply_homography, fit_affine, fit_homography_robust
from vass_base.errors import InputError

# Largest distance (fraction of a cell) between a predicted site and the candidate taken.
MATCH_TOLERANCE = 0.3
# Largest distance (fraction of a cell) of a seed block's crossing from the block's affine fit.
# The coarse candidates lie on a pixel grid ~700 px across (~20-25 coarse px per cell at 3 m),
# and perspective bends a 3x3 block by far less: on the rendered 2.7k grids the clean blocks'
# largest residual is 0.023 cell in the median and 0.034 at the 95th percentile.  A candidate
# on the edge of an object hiding its crossing is 0.1-0.3 cell off (and drags the fit with it).
SEED_TOLERANCE = 0.06
# The indexed patch must span this many cells along both index directions before the map
# predicting new sites gets perspective terms.  From the 3x3 seed (candidates within +-2 px) the
# first ring reaches 3 cells out: there a homography of the nine errs by 11 px in the median
# and 18 px at the 95th percentile on the default camera's ~97 px cells, an affine map by 5 and
# 7 px (perspective itself bends it by 3 px).
MIN_PERSPECTIVE_SPAN = 4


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


def _seed_block(points: np.ndarray, tree: cKDTree, index: int, a: np.ndarray, b: np.ndarray,
                tolerance: float) -> np.ndarray | None:
    """Candidate rows of the 3x3 block of sites around candidate ``index`` (in the order of
    :data:`_BLOCK`), or None where a site has no candidate within ``tolerance`` (px)."""
    rows = np.full(len(_BLOCK), -1, dtype=int)
    rows[4] = index
    # The four direct neighbours from the global lattice vectors, then the diagonals from the
    # local ones those neighbours give (perspective makes the cell vary across the image).
    for k in (1, 3, 5, 7):
        di, dj = _BLOCK[k]
        dist, nearest = tree.query(points[index] + di * a + dj * b)
        if dist > tolerance:
            return None
        rows[k] = nearest
    local_a = 0.5 * (points[rows[5]] - points[rows[3]])
    local_b = 0.5 * (points[rows[7]] - points[rows[1]])
    for k in (0, 2, 6, 8):
        di, dj = _BLOCK[k]
        dist, nearest = tree.query(points[index] + di * local_a + dj * local_b)
        if dist > tolerance:
            return None
        rows[k] = nearest
    if len(set(rows.tolist())) < len(_BLOCK):
        return None
    return rows


# The seed block's sites (i, j), row by row; its centre is entry 4.
_BLOCK = np.array([(di, dj) for dj in (-1, 0, 1) for di in (-1, 0, 1)])


def _find_seed(points: np.ndarray, tree: cKDTree, a: np.ndarray, b: np.ndarray,
               centre: np.ndarray, tolerance: float) -> list[tuple[int, tuple[int, int]]]:
    """The complete, regular 3x3 block nearest ``centre`` as (candidate row, site) pairs.

    Regular: every crossing within :data:`SEED_TOLERANCE` cells of the block's affine fit.  If
    no block is (a noisy image, or cells of only a few coarse pixels), the most regular one.
    """
    order = np.argsort(np.linalg.norm(points - centre, axis=1))
    keys = _BLOCK.astype(float)
    best: tuple[float, np.ndarray] | None = None
    for index in order:
        rows = _seed_block(points, tree, int(index), a, b, tolerance)
        if rows is None:
            continue
        values = points[rows]
        affine = fit_affine(keys, values)
        residual = np.linalg.norm(apply_homography(affine, keys) - values, axis=1)
        cell = min(np.linalg.norm(affine[:2, 0]), np.linalg.norm(affine[:2, 1]))
        irregularity = float(residual.max() / cell)
        if best is None or irregularity < best[0]:
            best = (irregularity, rows)
        if irregularity < SEED_TOLERANCE:
            break
    if best is None:
        raise InputError("no part of the image shows a regular grid of crossing tape lines; "
                         "check that the lit floor grid is in view")
    return [(int(k), (int(i), int(j))) for k, (i, j) in zip(best[1], _BLOCK, strict=True)]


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
        span = keys.max(axis=0) - keys.min(axis=0)
        h, _ = fit_homography_robust(keys, values, scale=MATCH_TOLERANCE * cell,
                                     affine=bool(np.any(span < MIN_PERSPECTIVE_SPAN)))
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
