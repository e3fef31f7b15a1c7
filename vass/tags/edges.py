"""A tag's corners from its edges, each located to a small fraction of a pixel along its
whole length.

A tag's dark-to-light edges are known from its code (:func:`tag_edges`): the black square's
four sides against the white margin, and every side between a black and a white cell.  From
rough corners (OpenCV's quad search, or the corners a pose predicted from the frames before
puts there), every edge is mapped into the image and crossed by whole rows of pixels (by
columns, for an edge nearer horizontal) over its middle part, away from its ends where other
edges blur into it.  On each crossing the edge sits at the centroid of the profile's rise from
dark to light, taken on whole pixels only (no interpolation to lock it to the pixel grid: for
a blurred step this centroid is where a sharp step would hold the same light as the pixels,
whatever the blur), in light rather than code values (:func:`linear_light`), re-centred
:data:`ITERATIONS` times.  One affine map from the image to the tag's frame is then fitted that
puts every located point on its edge's line (least squares, points beyond
:data:`OUTLIER_SIGMAS` robust sigmas dropped once), and the corners are the square's corners
through its inverse.  The whole fit runs twice, the second from the first's corners.

Measured on rendered 2.7K tags against their true corners (``benchmarks/bench_tags.py``,
"corners": a 10 cm tag 0.3 m up at 3 m, 54 px, moving at 0.2 m/s under 1/120 s exposure,
sensor noise, H.264; 60 frames): corners unbiased (under 0.01 px) with 0.03 px of scatter,
the tag's turn 0.61 mrad RMS; the AprilTag quad fit (``CORNER_REFINE_APRILTAG``) puts them
0.45 px off with 0.25 px of scatter and turns the tag by 3.0 mrad.  The four sides alone give
0.04 px and 0.73 mrad; the edges between cells lie elsewhere than the sides, so the errors a
side's points share (H.264's blocks, the pixels' phase, the same all along a side that runs
along the rows) partly average out.  The points scatter 0.064 px about the fitted tag; were
their errors independent, the turn could not be known better than 0.32 mrad
(``1 / sqrt(sum (lever x normal)^2 / sigma^2)`` over its ~295 points).

The rise's centroid is the edge's place only in light: the camera's transfer curve makes a
blurred edge lopsided and moves it towards its dark side by an amount that grows with the
blur; on code values the same tags' corners scatter 0.1 px and turn by a further 0.3 mrad
(the edges between cells have their dark sides unevenly about the tag's centre).
"""

from __future__ import annotations

import math

import numpy as np

#: Re-centring passes of each edge sample (each moves it by at most the reach).
ITERATIONS = 2
#: Largest half-width of a profile (whole px); a tag's one-cell border and margin bound it too.
MAX_REACH_PX = 3
#: A profile's half-width as a part of the tag's cell (the profile must stay within the black
#: border inside and the white margin outside, one cell each).
REACH_PER_CELL = 0.5
#: Middle part of each side of the square that is sampled (fractions of its length).
EDGE_SPAN = (0.12, 0.88)
#: Middle part of each edge between two cells that is sampled (its ends meet other edges).
INTERIOR_SPAN = (0.25, 0.75)
#: Largest half-width of the profiles of edges between cells (whole px): a profile across a
#: turned edge also runs along it, towards the cell's end.
INTERIOR_REACH_PX = 2
#: A point this many robust sigmas off its line is dropped from the line's fit.
OUTLIER_SIGMAS = 4.0


def _srgb_table() -> np.ndarray:
    value = np.arange(256) / 255.0
    return np.where(value <= 0.04045, value / 12.92, ((value + 0.055) / 1.055) ** 2.4)


_SRGB_TABLE = _srgb_table()


def linear_light(codes: np.ndarray) -> np.ndarray:
    """Relative light (0 to 1) of 8-bit code values through the sRGB curve (BT.709 video's
    is close to it).  A blurred edge is symmetric in light, not in code values: measured on
    the benchmark's moving tags, locating the edges on code values put the tags' sides 0.1 px
    (scatter) to 0.3 mrad (turn) off with the blur, on light 0.03 px and 0.05 mrad."""
    codes = np.asarray(codes)
    if codes.dtype == np.uint8:
        return _SRGB_TABLE[codes]
    value = codes.astype(np.float64) / 255.0
    return np.where(value <= 0.04045, value / 12.92, ((value + 0.055) / 1.055) ** 2.4)


def edge_reach(quad: np.ndarray, cells: int = 8) -> int:
    """Half-width (whole px) of the profiles for a tag of ``cells`` cells whose corners are
    ``quad`` (4, 2): half its smallest cell, rounded, 1 to :data:`MAX_REACH_PX`."""
    (a, b), (c, d), (e, f), (g, h) = np.asarray(quad, dtype=float).tolist()
    side = min(math.hypot(c - a, d - b), math.hypot(e - c, f - d), math.hypot(g - e, h - f),
               math.hypot(a - g, b - h))
    return int(min(max(round(REACH_PER_CELL * side / cells), 1), MAX_REACH_PX))


def tag_edges(code: np.ndarray | None, cells: int = 8
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The dark-to-light edges of a tag in its own frame (cells, centre 0, x right, y down
    the printed tag): the square's four sides and, given ``code`` ((cells, cells) bool, True
    white), every side between two cells of different colour.

    Returns
    -------
    start, end : (S, 2) arrays
        Each edge's ends.
    normal : (S, 2) array
        Its unit normal from dark to light.
    interior : (S,) bool array
        Whether it lies between two cells (False: a side of the square).
    """
    h = cells / 2.0
    start = [[-h, -h], [h, -h], [h, h], [-h, h]]
    end = [[h, -h], [h, h], [-h, h], [-h, -h]]
    normal = [[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]
    if code is not None:
        code = np.asarray(code, bool)
        rows, cols = np.nonzero(code[:, :-1] != code[:, 1:])  # between (r, c) and (r, c + 1)
        for r, c in zip(rows, cols, strict=True):
            x = c + 1 - h
            start.append([x, r - h])
            end.append([x, r + 1 - h])
            normal.append([1.0, 0.0] if code[r, c + 1] else [-1.0, 0.0])
        rows, cols = np.nonzero(code[:-1, :] != code[1:, :])  # between (r, c) and (r + 1, c)
        for r, c in zip(rows, cols, strict=True):
            y = r + 1 - h
            start.append([c - h, y])
            end.append([c + 1 - h, y])
            normal.append([0.0, 1.0] if code[r + 1, c] else [0.0, -1.0])
    interior = np.arange(len(start)) >= 4
    return np.array(start), np.array(end), np.array(normal), interior


def refine_corners(gray: np.ndarray, quad: np.ndarray, code: np.ndarray | None = None,
                   cells: int = 8, passes: int = 2, edges: tuple | None = None
                   ) -> np.ndarray | None:
    """The corners of the tag whose rough corners are ``quad``, from its edges.

    Parameters
    ----------
    gray
        The image (H, W), any numeric type; a light margin around a dark square.
    quad : (4, 2) array
        Rough corners (px, OpenCV's convention: pixel centres at integers): top-left,
        top-right, bottom-right, bottom-left of the printed tag, within about the reach
        (:func:`edge_reach`) of the truth.
    code
        The tag's cells ((cells, cells) bool, True white; row 0 at the top) to use the edges
        between its cells too; None: the square's four sides only.
    cells
        Cells across the square (the tag's 8), which bound the profiles' reach.
    passes
        Times the whole fit is run, each from the corners of the one before.
    edges
        :func:`tag_edges` of ``code`` if already at hand (it is then not recomputed).

    Returns
    -------
    (4, 2) array or None
        The refined corners, in the order of ``quad``; None if the edges could not be
        located (off the image, no rise from dark to light) or do not fix the corners.
    """
    quad = np.asarray(quad, dtype=float).reshape(4, 2)
    edges = tag_edges(code, cells) if edges is None else edges
    h = cells / 2.0
    square = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
    for _ in range(passes):
        reach = edge_reach(quad, cells)
        pad = (ITERATIONS + 1) * reach + 2
        u0 = int(np.floor(quad[:, 0].min())) - pad
        v0 = int(np.floor(quad[:, 1].min())) - pad
        u1 = int(np.ceil(quad[:, 0].max())) + pad + 1
        v1 = int(np.ceil(quad[:, 1].max())) + pad + 1
        if u0 < 0 or v0 < 0 or u1 > gray.shape[1] or v1 > gray.shape[0]:
            return None
        crop = linear_light(gray[v0:v1, u0:u1])
        to_image = _homography(square, quad - [u0, v0])
        if to_image is None:
            return None
        located = _locate(crop, to_image, edges, reach)
        if located is None:
            return None
        to_tag = _fit_homography(*located)
        if to_tag is None:
            return None
        try:
            back = np.linalg.inv(to_tag)
        except np.linalg.LinAlgError:
            return None
        quad = _apply(back, square) + [u0, v0]
        if not np.all(np.isfinite(quad)):
            return None
    return quad


def _homography(src: np.ndarray, dst: np.ndarray) -> np.ndarray | None:
    """The homography taking the four points ``src`` to ``dst``."""
    import cv2

    try:
        return cv2.getPerspectiveTransform(src.astype(np.float32), dst.astype(np.float32)
                                           ).astype(float)
    except cv2.error:
        return None


def _apply(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    homogeneous = np.column_stack([points, np.ones(len(points))]) @ matrix.T
    return homogeneous[:, :2] / homogeneous[:, 2:3]


def _locate(image: np.ndarray, to_image: np.ndarray, edges, reach: int):
    """Every edge's crossings of whole rows (columns, for edges nearer horizontal) in the
    image: the points (N, 2, px) and, for each, its edge's line in the tag's frame (normal
    (N, 2) and offset (N,): normal . X = offset)."""
    start, end, normal, interior = edges
    n = len(start)
    mid = 0.5 * (start + end)
    mapped = _apply(to_image, np.concatenate([start, end, mid, mid + 0.25 * normal]))
    a, b = mapped[:n], mapped[n:2 * n]
    light = mapped[3 * n:] - mapped[2 * n:3 * n]  # towards the light side, in the image
    span_lo = np.where(interior, INTERIOR_SPAN[0], EDGE_SPAN[0])
    span_hi = np.where(interior, INTERIOR_SPAN[1], EDGE_SPAN[1])
    along = b - a
    axis = (np.abs(along[:, 0]) >= np.abs(along[:, 1])).astype(int)  # 0: profiles along u
    other = 1 - axis
    rows = np.arange(len(a))
    a_other, d_other = a[rows, other], along[rows, other]
    lo = a_other + np.minimum(span_lo * d_other, span_hi * d_other)
    hi = a_other + np.maximum(span_lo * d_other, span_hi * d_other)
    first, last = np.ceil(lo).astype(int), np.floor(hi).astype(int)
    count = np.clip(last - first + 1, 0, None)
    if count.sum() < 8:
        return None
    seg = np.repeat(rows, count)
    step = first[seg] + (np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count))
    ax = axis[seg]
    crossing = a[seg, ax] + (step - a_other[seg]) * along[seg, ax] / d_other[seg]
    # which way is dark to light along the profile: the image normal of the edge
    sign = np.where(light[rows, axis] > 0, 1, -1)[seg]
    seg_reach = np.where(interior, min(reach, INTERIOR_REACH_PX), reach)[seg]
    ks = np.arange(-reach, reach + 1)
    clipped = np.clip(ks[None, :], -seg_reach[:, None], seg_reach[:, None])
    mids = 0.5 * (ks[1:] + ks[:-1])
    place = crossing
    height, width = image.shape
    flat = image.ravel()
    along_u = (ax == 0)[:, None]  # profile along a row: step is its row, idx its columns
    step_row = (step * width)[:, None]
    step_col = step[:, None]
    # a profile along a row (column) runs over columns (rows): the bounds of each
    limit = np.where(ax == 0, width, height)[:, None]
    if step.min() < 0 or np.any(step[:, None] >= np.where(ax == 0, height, width)[:, None]):
        return None
    for _ in range(ITERATIONS):
        centre = np.rint(place).astype(int)
        idx = centre[:, None] + sign[:, None] * clipped
        if idx.min() < 0 or np.any(idx >= limit):
            return None
        values = flat[np.where(along_u, step_row + idx, idx * width + step_col)]
        rise = np.diff(values, axis=1)
        total = rise.sum(axis=1)
        found = total > 0
        offset = np.where(found, (rise * mids).sum(axis=1) / np.where(found, total, 1.0), 0.0)
        place = centre + sign * np.clip(offset, -seg_reach, seg_reach)
    points = np.where(ax[:, None] == 0, np.column_stack([place, step]),
                      np.column_stack([step, place]))
    line_normal = normal[seg]
    line_offset = np.sum(normal * start, axis=1)[seg]
    outer = ~interior[seg]
    # the square's four sides must each be found: they alone fix the corners
    if np.any(np.bincount(seg[found & outer], minlength=4)[:4] < 4):
        return None
    return points[found], line_normal[found], line_offset[found]


def _fit_homography(points: np.ndarray, normal: np.ndarray, offset: np.ndarray
                    ) -> np.ndarray | None:
    """The affine map from the image to the tag's frame that puts every located point on its
    edge's line (least squares, points beyond :data:`OUTLIER_SIGMAS` robust sigmas dropped
    once), as a 3 x 3 matrix.  Affine, not projective: over one tag the perspective of a
    camera looking down is far below the edges' noise, and its two terms would only add
    noise to the corners."""
    centre = points.mean(axis=0)
    scale = float(np.sqrt(np.mean(np.sum((points - centre) ** 2, axis=1)))) or 1.0
    norm = np.array([[1.0 / scale, 0.0, -centre[0] / scale],
                     [0.0, 1.0 / scale, -centre[1] / scale], [0.0, 0.0, 1.0]])
    q = (points - centre) / scale
    rows = np.column_stack([normal[:, :1] * q, normal[:, 0], normal[:, 1:] * q, normal[:, 1]])
    solution = _solve(rows, offset)
    if solution is None:
        return None
    residual = np.abs(rows @ solution - offset)
    keep = residual <= OUTLIER_SIGMAS * (1.4826 * float(np.median(residual)) + 1e-6)
    if keep.sum() < 8:
        return None
    if not keep.all():
        solution = _solve(rows[keep], offset[keep])
        if solution is None:
            return None
    return np.vstack([solution.reshape(2, 3), [0.0, 0.0, 1.0]]) @ norm


def _solve(rows: np.ndarray, offset: np.ndarray) -> np.ndarray | None:
    """Least squares of ``rows @ x = offset`` (normal equations: 6 unknowns)."""
    try:
        return np.linalg.solve(rows.T @ rows, rows.T @ offset)
    except np.linalg.LinAlgError:
        return None
