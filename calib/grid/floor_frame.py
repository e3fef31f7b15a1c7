"""Where the floor frame's origin goes: a lattice point chosen by the user or by default.

The axes are fixed by the lattice (:mod:`calib.grid.lattice`): x along the grid-line family
closest to the image's +u direction, y along the other family towards the top of the image,
z up (right-handed).  The origin is a lattice point:

- ``bottom-left`` (default), ``bottom-right``, ``top-left``, ``top-right``: the measured
  intersection furthest towards that corner of the lattice (smallest i + j for bottom-left,
  largest i - j for bottom-right, ...): the grid's own corner when the whole grid is in view,
  and always an intersection that was seen;
- ``centre``: the measured intersection nearest the image centre;
- ``I,J``: the lattice point I cells along x and J along y from the bottom-left one;
- ``px:U,V``: the measured intersection nearest pixel (U, V), e.g. a corner marked on the
  floor and read off the image.
"""

from __future__ import annotations

import re

import numpy as np

from vass_base.errors import InputError

CORNERS = ("bottom-left", "bottom-right", "top-left", "top-right")
DEFAULT_ORIGIN = "bottom-left"
_NUMBER = r"[-+]?\d+(?:\.\d*)?"


def origin_index(spec: str, indices: np.ndarray, uv: np.ndarray,
                 image_size: tuple[int, int]) -> tuple[int, int]:
    """Lattice index of the floor origin for ``spec`` (see module docs).

    Parameters
    ----------
    spec
        Origin specification.
    indices : (N, 2) int array
        Lattice indices of the measured intersections.
    uv : (N, 2) array
        Their pixels.
    image_size
        (width, height) (px).
    """
    text = str(spec).strip().lower()
    indices = np.asarray(indices, dtype=int)
    if text in CORNERS:
        return _corner(indices, text)
    if text in ("centre", "center"):
        target = 0.5 * (np.asarray(image_size, dtype=float) - 1)
        return _nearest(indices, uv, target)
    match = re.fullmatch(rf"px:\s*({_NUMBER})\s*,\s*({_NUMBER})", text)
    if match:
        target = np.array([float(match.group(1)), float(match.group(2))])
        w, h = image_size
        if not (0 <= target[0] <= w - 1 and 0 <= target[1] <= h - 1):
            raise InputError(f"the origin pixel ({target[0]:g}, {target[1]:g}) is outside the "
                             f"{w}x{h} image")
        return _nearest(indices, uv, target)
    match = re.fullmatch(r"([-+]?\d+)\s*,\s*([-+]?\d+)", text)
    if match:
        base = _corner(indices, DEFAULT_ORIGIN)
        chosen = (base[0] + int(match.group(1)), base[1] + int(match.group(2)))
        lo, hi = indices.min(axis=0), indices.max(axis=0)
        if not (lo[0] <= chosen[0] <= hi[0] and lo[1] <= chosen[1] <= hi[1]):
            raise InputError(f"the origin {spec!r} is outside the detected grid, which spans "
                             f"{hi[0] - lo[0]} x {hi[1] - lo[1]} cells from its bottom-left "
                             "corner; give I,J within it")
        return chosen
    raise InputError(f"cannot read the origin {spec!r}; use one of {', '.join(CORNERS)}, centre, "
                     "I,J (cells from the bottom-left corner) or px:U,V (the intersection "
                     "nearest that pixel)")


def _corner(indices: np.ndarray, corner: str) -> tuple[int, int]:
    vertical, horizontal = corner.split("-")
    sx = -1 if horizontal == "left" else 1
    sy = -1 if vertical == "bottom" else 1
    score = sx * indices[:, 0] + sy * indices[:, 1]
    best = indices[score == score.max()]
    # ties (a side of the grid at 45 deg): the one furthest along x, then y, in that direction
    k = np.lexsort((sy * best[:, 1], sx * best[:, 0]))[-1]
    return int(best[k, 0]), int(best[k, 1])


def _nearest(indices: np.ndarray, uv: np.ndarray, target: np.ndarray) -> tuple[int, int]:
    k = int(np.argmin(np.linalg.norm(np.asarray(uv) - target, axis=1)))
    return int(indices[k, 0]), int(indices[k, 1])
