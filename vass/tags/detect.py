"""AprilTag 36h11 detection: OpenCV's ArUco detector, then our own checks of what it read.

Two stages.  OpenCV's quad search without refinement (``CORNER_REFINE_NONE``, fast: the
AprilTag quad fit, ``CORNER_REFINE_APRILTAG``, takes seconds on a 2.7K frame) finds the
candidates and their ids, on the frame shrunk by half if asked; then each candidate's corners
come from its edges, located along their whole length (:mod:`vass.tags.edges`: unbiased,
0.03 px of scatter and 0.6 mrad of turn on a moving 54 px tag, against 0.45 px of bias,
0.25 px and 3.0 mrad for the AprilTag quad fit).  While tracking, the candidates are the
corners predicted from the frames before (:meth:`TagDetector.detect_near`) and the id is
the predicted one, checked by its bits as below.

What a detection must pass before it can become a pose (a misread id must never be one):

- **bits**: the 8 x 8 cells are sampled through the corners' homography (the inner half of
  each cell) and thresholded half-way between the border's black and the white cells; each
  cell's **decision margin** is its distance from that threshold as a fraction of the
  contrast.  A cell within :data:`MIN_DECISION_MARGIN` of the threshold is an erasure (a coin
  toss), any other cell that disagrees with the id's code an error.  36h11's codes are at
  least 11 bits apart, so a word with ``e`` errors and ``r`` erasures decodes to one id only if
  ``2 e + r < 11``; a detection is trusted when ``2 e + r <=`` :data:`MAX_ERROR_BUDGET` (6),
  with at most :data:`MAX_HAMMING` errors (OpenCV itself corrects up to 3);
- **size and height** (in :mod:`vass.tags.pose`): the corners met with the tag's plane give
  its edge, which must be the file's size within :data:`vass.tags.pose.SIZE_TOLERANCE`.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vass.tags.edges import refine_corners, tag_edges
from vass_base.errors import InputError

#: Most data bits a detection may differ from its id's code by.
MAX_HAMMING = 2
#: A cell nearer the threshold than this (fraction of the tag's contrast) is an erasure.
MIN_DECISION_MARGIN = 0.15
#: Most ``2 errors + erasures`` of a trusted detection: 36h11's distance 11 needs < 11.
MAX_ERROR_BUDGET = 6
#: Standard deviation of one refined corner coordinate (px): 0.03 px measured on the moving
#: 54 px robot tags of rendered 2.7K footage with sensor noise and H.264 (the same on the
#: still floor tags); the pose's weights.
CORNER_SIGMA_PX = 0.03
TAG_CELLS = 8
#: Farthest (fraction of its edge) a refined tag's centre may lie from its candidate's.
MAX_REFINE_SHIFT = 0.25

_FAMILY_DICTIONARIES = {"tag36h11": cv2.aruco.DICT_APRILTAG_36h11}


@dataclass(frozen=True)
class Detection:
    """One tag found in a frame.

    Attributes
    ----------
    id
        The id OpenCV decoded.
    corners : (4, 2) array
        Top-left, top-right, bottom-right, bottom-left (distorted px).
    hamming
        Data bits that differ from the id's code.
    margin
        Decision margin (fraction of the contrast) of the least certain data cell.
    uncertain
        Cells (border and data) within :data:`MIN_DECISION_MARGIN` of the threshold.
    contrast
        White minus black (code values).
    """

    id: int
    corners: np.ndarray
    hamming: int
    margin: float
    contrast: float
    uncertain: int = 0

    @property
    def trusted(self) -> bool:
        """Whether its bits are read well enough to take its id (see the module)."""
        return (self.contrast > 0 and self.hamming <= MAX_HAMMING
                and 2 * self.hamming + self.uncertain <= MAX_ERROR_BUDGET)

    @property
    def centre(self) -> np.ndarray:
        return self.corners.mean(axis=0)


def _near(refined: np.ndarray, quad: np.ndarray) -> bool:
    """Whether the refined corners' centre stayed within :data:`MAX_REFINE_SHIFT` of the
    candidate's longest edge from the candidate's centre."""
    side = float(np.max(np.hypot(*(quad - quad[[3, 0, 1, 2]]).T)))
    shift = float(np.hypot(*(refined.sum(axis=0) - quad.sum(axis=0)))) / 4.0
    return shift <= MAX_REFINE_SHIFT * side


def _cell_sample_points() -> np.ndarray:
    """3 x 3 points per cell in the tag's square (cells of 1, centre 0): the inner half of
    each cell (its edges blur into the neighbours), cell by cell, row-major."""
    half = TAG_CELLS / 2.0
    sub = (np.arange(3) - 1) * 0.25
    centres = np.arange(TAG_CELLS) - half + 0.5
    cy, cx, sy, sx = np.meshgrid(centres, centres, sub, sub, indexing="ij")
    return np.stack([(cx + sx).ravel(), (cy + sy).ravel()], axis=1).astype(np.float32)


class TagDetector:
    """Detects a family's tags in grey frames.

    Parameters
    ----------
    family
        The tag family (``tag36h11``).
    """

    def __init__(self, family: str = "tag36h11", interior_edges: bool = True) -> None:
        if family not in _FAMILY_DICTIONARIES:
            raise InputError(f"tag family {family!r} is not one vass detects; use "
                             f"{', '.join(_FAMILY_DICTIONARIES)}")
        self.dictionary = cv2.aruco.getPredefinedDictionary(_FAMILY_DICTIONARIES[family])
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_NONE
        self.finder = cv2.aruco.ArucoDetector(self.dictionary, params)
        self._cell_points = _cell_sample_points()
        self.interior_edges = interior_edges
        self._edges: dict[tuple[int, bool], tuple] = {}
        self._codes: dict[int, np.ndarray] = {}

    def code(self, tag_id: int) -> np.ndarray:
        """The (8, 8) cells of ``tag_id`` (True: white), row 0 at the tag's top."""
        if tag_id not in self._codes:
            image = self.dictionary.generateImageMarker(int(tag_id), TAG_CELLS, borderBits=1)
            self._codes[tag_id] = image > 127
        return self._codes[tag_id]

    def edges(self, tag_id: int) -> tuple:
        """The dark-to-light edges of ``tag_id`` (:func:`vass.tags.edges.tag_edges`): the
        square's sides and, unless ``interior_edges`` is off, those between its cells."""
        key = (tag_id, self.interior_edges)
        if key not in self._edges:
            self._edges[key] = tag_edges(self.code(tag_id) if self.interior_edges else None)
        return self._edges[key]

    def detect(self, gray: np.ndarray,
               windows: list[tuple[int, int, int, int]] | None = None, *,
               scale: int = 1) -> list[Detection]:
        """Every tag OpenCV finds in ``gray`` (uint8 (H, W)), with its bit checks.

        Two stages (see the module): OpenCV's fast quad search without refinement finds the
        candidates (on the frame shrunk ``scale`` times if asked), then each candidate's
        corners come from its edges at full size.

        Parameters
        ----------
        gray
            The frame.
        windows
            Search only these ``(u0, v0, u1, v1)`` boxes (px); a tag found in two boxes is
            kept once.  None: the whole frame.
        scale
            Look for candidates in the frame shrunk this many times (1 or 2; the corners are
            always refined at full size).  2 finds tags of 20 px or more, four times faster.
        """
        height, width = gray.shape
        candidates: list[tuple[np.ndarray, int]] = []
        if windows is None:
            candidates = self._candidates(gray, 0, 0, scale)
        else:
            for u0, v0, u1, v1 in windows:
                u0, v0 = max(int(u0), 0), max(int(v0), 0)
                u1, v1 = min(int(u1), width), min(int(v1), height)
                if u1 - u0 < 16 or v1 - v0 < 16:
                    continue
                seen = {tag_id for _, tag_id in candidates}
                candidates += [c for c in self._candidates(gray[v0:v1, u0:u1], u0, v0, 1)
                               if c[1] not in seen]
        return self._checked(gray, candidates)

    def detect_near(self, gray: np.ndarray, predicted: list[tuple[int, np.ndarray]]
                    ) -> list[Detection]:
        """The tags expected at ``predicted`` places: ``(id, (4, 2) corners px)`` each.

        No search: each predicted quad's edges are located around it and its bits read as
        that id's; an expected tag not found there (moved further than the edges' reach,
        hidden, or not that id) is left out or comes back untrusted.
        """
        return self._checked(gray, [(np.asarray(quad, dtype=float).reshape(4, 2), int(tag_id))
                                    for tag_id, quad in predicted])

    def _checked(self, gray: np.ndarray, candidates: list[tuple[np.ndarray, int]],
                 passes: int = 2) -> list[Detection]:
        """Each candidate's corners from its edges (``passes`` fits, each from the corners of
        the one before: one fit from a predicted quad doubled the heading's error on the
        benchmark, 1.3 against 0.54 mrad), and its bits read."""
        out = []
        for quad, tag_id in candidates:
            if not np.all(np.isfinite(quad)):
                continue
            uv = refine_corners(gray, quad, passes=passes, edges=self.edges(tag_id))
            if uv is None or not _near(uv, quad):
                continue
            hamming, margin, contrast, uncertain = self._read_bits(gray, uv, tag_id)
            out.append(Detection(tag_id, uv, hamming, margin, contrast, uncertain))
        return out

    def _candidates(self, gray: np.ndarray, u0: int, v0: int, scale: int
                    ) -> list[tuple[np.ndarray, int]]:
        """Unrefined quads (full-size px) and their ids in ``gray`` (offset ``u0, v0``)."""
        image = gray if scale == 1 else cv2.resize(gray, None, fx=1.0 / scale, fy=1.0 / scale,
                                                   interpolation=cv2.INTER_AREA)
        corners, ids, _ = self.finder.detectMarkers(np.ascontiguousarray(image))
        if ids is None:
            return []
        # INTER_AREA's pixel k covers full-size pixels scale k .. scale k + scale - 1
        return [(quad.reshape(4, 2).astype(float) * scale + 0.5 * (scale - 1) + [u0, v0],
                 int(tag_id)) for quad, tag_id in zip(corners, ids.ravel(), strict=True)]

    def _read_bits(self, gray: np.ndarray, uv: np.ndarray, tag_id: int
                   ) -> tuple[int, float, float, int]:
        """Errors against the id's code (cells that disagree, not counting erasures), the
        least decision margin, the contrast and the erasures of the cells sampled through the
        corners (OpenCV's pixel convention)."""
        half = TAG_CELLS / 2.0
        square = np.array([[-half, -half], [half, -half], [half, half], [-half, half]],
                          np.float32)
        h = cv2.getPerspectiveTransform(square, uv.astype(np.float32))
        img = cv2.perspectiveTransform(self._cell_points[None], h)[0]
        values = cv2.remap(gray, img[:, 0].reshape(1, -1), img[:, 1].reshape(1, -1),
                           cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).astype(float)
        cells = values.reshape(TAG_CELLS, TAG_CELLS, 9).mean(axis=2)
        code = self.code(tag_id)
        border = np.ones((TAG_CELLS, TAG_CELLS), bool)
        border[1:-1, 1:-1] = False
        black = float(np.median(cells[border]))
        inner = cells[1:-1, 1:-1]
        white_cells = inner[code[1:-1, 1:-1]]
        white = float(np.median(white_cells)) if white_cells.size else black
        contrast = white - black
        if contrast <= 0:
            return 36, 0.0, contrast, 64
        threshold = 0.5 * (white + black)
        margins = np.abs(cells - threshold) / contrast
        sure = margins >= MIN_DECISION_MARGIN
        wrong = (cells > threshold) != code  # the border's code is black
        hamming = int(np.sum(wrong & sure))
        uncertain = int(np.sum(~sure))
        margin = float(np.min(margins[1:-1, 1:-1]))
        return hamming, margin, contrast, uncertain
