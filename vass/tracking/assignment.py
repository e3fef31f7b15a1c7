"""The least-cost assignment of a frame's lights to its spots, without importing SciPy when the
answer is plain.

A frame with a marker file holds a handful of lights, each with one or two spots in its gate:
the assignment of least total cost is then found by listing the few matchings of allowed pairs.
SciPy's ``linear_sum_assignment`` (the general solver; importing SciPy's optimiser costs
~0.4 s of CPU, more on a loaded machine) is used only when that list would be long, or when the
best matching is not clearly better than the next one (near ties, where which one a solver
returns depends on its rounding): the answer is then SciPy's, as before.

A forbidden pair costs ``forbidden`` (far above any allowed cost): the least total cost first
takes as many allowed pairs as it can, then the least sum of their costs.
"""

from __future__ import annotations

import numpy as np

#: Most partial matchings listed before handing the problem to SciPy.
MAX_MATCHINGS = 5000
#: Least margin (cost units) by which the best matching must beat the next for it to be
#: taken without SciPy: SciPy works on totals holding ``forbidden`` (1e12: its rounding is
#: ~1e-4), so a closer call is left to it.
CLEAR_MARGIN = 1e-2


def least_cost_assignment(cost: np.ndarray, forbidden: float) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of the assignment of least total cost, as
    ``scipy.optimize.linear_sum_assignment(cost)`` (rows in increasing order; every row of a
    wide matrix, every column of a tall one).

    Parameters
    ----------
    cost
        (R, C) costs; entries at or above ``forbidden`` are forbidden pairs.
    forbidden
        The cost of a forbidden pair.

    Returns
    -------
    rows, cols : ndarray
        The assigned pairs.  Where the result is clear without SciPy, the pairs a forbidden
        entry would fill are listed as SciPy lists them only for the allowed ones; a caller
        drops pairs at ``forbidden`` cost either way.
    """
    plain = _plain_assignment(cost, forbidden)
    if plain is not None:
        return plain
    from scipy.optimize import linear_sum_assignment  # ~1 s to import: only when needed

    return linear_sum_assignment(cost)


def _plain_assignment(cost: np.ndarray, forbidden: float
                      ) -> tuple[np.ndarray, np.ndarray] | None:
    """The allowed pairs of the least-cost assignment when few matchings exist and the best is
    clear (see module docs); None otherwise."""
    allowed = [np.flatnonzero(row < forbidden).tolist() for row in cost]
    best: list[tuple[int, float, list[int]]] = []  # the two best (pairs, -sum, cols per row)
    listed = 0

    def better(a: tuple[int, float], b: tuple[int, float]) -> bool:
        return a[0] > b[0] or (a[0] == b[0] and a[1] < b[1])

    def visit(row: int, taken: list[int], pairs: int, total: float) -> bool:
        nonlocal listed
        listed += 1
        if listed > MAX_MATCHINGS:
            return False
        if row == len(allowed):
            entry = (pairs, total, list(taken))
            if not best or better(entry[:2], best[0][:2]):
                best.insert(0, entry)
            elif len(best) < 2 or better(entry[:2], best[1][:2]):
                best.insert(1, entry)
            del best[2:]
            return True
        for col in allowed[row]:
            if col not in taken:
                taken.append(col)
                if not visit(row + 1, taken, pairs + 1, total + float(cost[row, col])):
                    return False
                taken.pop()
        taken.append(-1)  # the row left without an allowed spot
        ok = visit(row + 1, taken, pairs, total)
        taken.pop()
        return ok

    if not visit(0, [], 0, 0.0) or not best:
        return None
    if len(best) > 1 and best[1][0] == best[0][0] and best[1][1] - best[0][1] < CLEAR_MARGIN:
        return None
    cols = best[0][2]
    rows = [r for r, c in enumerate(cols) if c >= 0]
    return np.array(rows, dtype=np.int64), np.array([cols[r] for r in rows], dtype=np.int64)
