"""A tag's corners from its four outer edges, each located to a fraction of a pixel along its
whole length.

The black square's border meets the white margin along four straight edges.  From rough
corners (OpenCV's quad search, or a pose predicted from the frames before), each edge is
sampled every pixel over its middle 76 % (away from the corners, where two edges blur into
each other); at each sample the image is read along the edge's normal and the edge placed at
the centroid of the profile's rise from black to white (re-centred :data:`ITERATIONS` times).
A line is fitted to those points (total least squares, points beyond four robust sigmas
dropped) and the corners are where neighbouring lines meet.

Why not OpenCV's refinements: measured on rendered 2.7K tags (``benchmarks/bench_tags.py``:
a 10 cm tag 0.3 m up at 3 m, 54 px, moving at 0.2 m/s under 1/120 s exposure, sensor noise,
H.264), the AprilTag quad fit (``CORNER_REFINE_APRILTAG``) puts corners 0.45 px off in u and v
with a scatter of 0.25 px and turns the tag by 3.0 mrad RMS in the image; these edges are
unbiased (under 0.01 px) with 0.15 px of scatter and turn it by 0.86 mrad RMS (static 15 cm
floor tags: 0.1 px and 0.3 to 0.5 mrad).  The quad fit segments the image at whole pixels and
fits its lines to those; here every pixel along the edge contributes its sub-pixel rise.  It
is also some twenty times faster than running the quad fit in a crop.

The rise's centroid sits where the blurred edge's code values are half-way only if the
transfer from light to code value is linear; the sRGB curve moves every edge of a tag by the
same amount outwards or inwards, which changes its apparent size by a few hundredths of a
pixel, not its centre nor its turn.
"""

from __future__ import annotations

import numpy as np

#: Re-centring passes of each edge sample (each moves it by at most the reach).
ITERATIONS = 2
#: Largest half-width of a profile (whole px); a tag's one-cell border and margin bound it too.
MAX_REACH_PX = 3
#: A profile's half-width as a part of the tag's cell (the profile must stay within the black
#: border inside and the white margin outside, one cell each).
REACH_PER_CELL = 0.5
#: Middle part of each edge that is sampled (fractions of its length from its first corner).
EDGE_SPAN = (0.12, 0.88)
#: A point this many robust sigmas off its line is dropped from the line's fit.
OUTLIER_SIGMAS = 4.0


def edge_reach(quad: np.ndarray, cells: int = 8) -> int:
    """Half-width (whole px) of the profiles for a tag of ``cells`` cells whose corners are
    ``quad`` (4, 2): half its smallest cell, rounded, 1 to :data:`MAX_REACH_PX`."""
    sides = np.linalg.norm(quad - np.roll(quad, 1, axis=0), axis=1)
    return int(np.clip(np.round(REACH_PER_CELL * float(np.min(sides)) / cells), 1,
                       MAX_REACH_PX))


def refine_corners(gray: np.ndarray, quad: np.ndarray, cells: int = 8,
                   passes: int = 2) -> np.ndarray | None:
    """The corners of the dark square whose rough corners are ``quad``.

    Parameters
    ----------
    gray
        The image (H, W), any numeric type; a light margin around a dark square.
    quad : (4, 2) array
        Rough corners (px, OpenCV's convention: pixel centres at integers) in order around
        the square (either sense), within about the reach (:func:`edge_reach`) of the truth.
    cells
        Cells across the square (the tag's 8), which bound the profiles' reach.
    passes
        Times the whole fit is run, each from the corners of the one before.

    Returns
    -------
    (4, 2) array or None
        The refined corners, in the order of ``quad``; None if an edge could not be located
        (off the image, no rise from dark to light) or two lines do not meet.
    """
    quad = np.asarray(quad, dtype=float).reshape(4, 2)
    for _ in range(passes):
        reach = edge_reach(quad, cells)
        pad = (ITERATIONS + 1) * reach + 2
        u0 = int(np.floor(quad[:, 0].min())) - pad
        v0 = int(np.floor(quad[:, 1].min())) - pad
        u1 = int(np.ceil(quad[:, 0].max())) + pad + 1
        v1 = int(np.ceil(quad[:, 1].max())) + pad + 1
        if u0 < 0 or v0 < 0 or u1 > gray.shape[1] or v1 > gray.shape[0]:
            return None
        crop = np.asarray(gray[v0:v1, u0:u1], dtype=np.float64)
        local = quad - [u0, v0]
        lines = [_edge_line(crop, local, i, reach) for i in range(4)]
        if any(line is None for line in lines):
            return None
        corners = _meet((np.array([c for c, _ in lines]), np.array([d for _, d in lines])))
        if corners is None:
            return None
        quad = corners + [u0, v0]
    return quad


def _edge_line(image: np.ndarray, quad: np.ndarray, i: int, reach: int
               ) -> tuple[np.ndarray, np.ndarray] | None:
    """The line (a point, a unit direction) of edge ``i`` (corner i to corner i + 1).

    The profiles run along the image's rows for an edge nearer vertical, along its columns
    otherwise, through whole pixels only: the centroid of a profile's differences is then the
    point where a step of the profile's end levels would hold the same light as the pixels
    (the area under a blurred edge is the edge's place, whatever the blur), with no
    interpolation to lock it to the pixel grid.
    """
    a, b = quad[i], quad[(i + 1) % 4]
    along = b - a
    length = float(np.hypot(*along))
    if length < 4.0:
        return None
    normal = np.array([along[1], -along[0]]) / length
    if np.dot(0.5 * (a + b) - quad.mean(axis=0), normal) < 0:
        normal = -normal  # outwards: dark inside, light outside
    axis = 0 if abs(along[1]) > abs(along[0]) else 1  # 0: profiles along rows (u)
    other = 1 - axis
    lo, hi = sorted((a[other] + EDGE_SPAN[0] * along[other],
                     a[other] + EDGE_SPAN[1] * along[other]))
    steps = np.arange(int(np.ceil(lo)), int(np.floor(hi)) + 1)
    if len(steps) < 4:
        return None
    # where the current line crosses each row (column), and which way is outwards along it
    crossing = a[axis] + (steps - a[other]) * along[axis] / along[other]
    sign = 1 if normal[axis] > 0 else -1
    ks = np.arange(-reach, reach + 1)
    place = crossing.copy()
    for _ in range(ITERATIONS):
        centre = np.rint(place).astype(int)
        idx = centre[:, None] + sign * ks[None, :]
        limit = image.shape[1 - axis]
        if idx.min() < 0 or idx.max() >= limit:
            return None
        values = image[steps[:, None], idx] if axis == 0 else image[idx, steps[:, None]]
        rise = np.diff(values, axis=1)
        total = rise.sum(axis=1)
        found = total > 0
        mids = 0.5 * (ks[1:] + ks[:-1])
        offset = np.where(found, (rise * mids).sum(axis=1) / np.where(found, total, 1.0), 0.0)
        place = centre + sign * np.clip(offset, -reach, reach)
    if found.sum() < 4:
        return None
    points = np.zeros((len(steps), 2))
    points[:, axis], points[:, other] = place, steps
    return _line_fit(points[found])


def _line_fit(points: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Total least squares line through ``points`` (N, 2), far points dropped once."""
    keep = np.ones(len(points), bool)
    for _ in range(2):
        centre = points[keep].mean(axis=0)
        d = points[keep] - centre
        sxx, syy, sxy = np.sum(d[:, 0] ** 2), np.sum(d[:, 1] ** 2), np.sum(d[:, 0] * d[:, 1])
        angle = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
        direction = np.array([np.cos(angle), np.sin(angle)])
        off = np.abs((points - centre) @ np.array([-direction[1], direction[0]]))
        scale = 1.4826 * float(np.median(off[keep])) + 1e-3
        keep = off <= OUTLIER_SIGMAS * scale
        if keep.sum() < 4:
            return None
    return centre, direction


def _meet(lines: tuple[np.ndarray, np.ndarray]) -> np.ndarray | None:
    """Corner i where edge i - 1's line crosses edge i's; None if two are nearly parallel."""
    centre, direction = lines
    p, d = np.roll(centre, 1, axis=0), np.roll(direction, 1, axis=0)
    q, e = centre, direction
    det = -d[:, 0] * e[:, 1] + d[:, 1] * e[:, 0]
    if np.any(np.abs(det) < 0.1):  # within ~6 deg of parallel: not a quad's corner
        return None
    r = q - p
    s = (-r[:, 0] * e[:, 1] + r[:, 1] * e[:, 0]) / det
    return p + s[:, None] * d
