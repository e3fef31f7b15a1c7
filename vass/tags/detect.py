"""AprilTag 36h11 detection: OpenCV's ArUco detector, then our own checks of what it read.

Corners: ``CORNER_REFINE_APRILTAG`` (the AprilTag quad fit).  Measured on rendered tags
(``benchmarks/bench_tags.py``, floor tags 15 cm at 3 m, no noise, 4 x 4 samples per pixel, at
full and half size): its corners sit :data:`APRILTAG_CORNER_BIAS_PX` = +0.43 px off in u and
in v, the same at both sizes, with a scatter of 0.16 px about that; ``CORNER_REFINE_SUBPIX``
is unbiased but scatters 0.26 px (full size) to 0.5 px (half), ``CORNER_REFINE_CONTOUR``
0.7 px, no refinement 0.6 px.  So the quad fit is taken and its constant offset removed.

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

from vass_base.errors import InputError

#: Offset of ``CORNER_REFINE_APRILTAG``'s corners (px, in u and v; see the module).
APRILTAG_CORNER_BIAS_PX = 0.43
#: Most data bits a detection may differ from its id's code by.
MAX_HAMMING = 2
#: A cell nearer the threshold than this (fraction of the tag's contrast) is an erasure.
MIN_DECISION_MARGIN = 0.15
#: Most ``2 errors + erasures`` of a trusted detection: 36h11's distance 11 needs < 11.
MAX_ERROR_BUDGET = 6
#: Standard deviation of one refined corner coordinate (px), measured as above on rendered
#: tags with sensor noise and H.264 (0.16 px without); the pose's weights.
CORNER_SIGMA_PX = 0.2
TAG_CELLS = 8

_FAMILY_DICTIONARIES = {"tag36h11": cv2.aruco.DICT_APRILTAG_36h11}


@dataclass(frozen=True)
class Detection:
    """One tag found in a frame.

    Attributes
    ----------
    id
        The id OpenCV decoded.
    corners : (4, 2) array
        Top-left, top-right, bottom-right, bottom-left (distorted px), bias removed.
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


class TagDetector:
    """Detects a family's tags in grey frames.

    Parameters
    ----------
    family
        The tag family (``tag36h11``).
    """

    def __init__(self, family: str = "tag36h11") -> None:
        if family not in _FAMILY_DICTIONARIES:
            raise InputError(f"tag family {family!r} is not one vass detects; use "
                             f"{', '.join(_FAMILY_DICTIONARIES)}")
        self.dictionary = cv2.aruco.getPredefinedDictionary(_FAMILY_DICTIONARIES[family])
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_APRILTAG
        self.detector = cv2.aruco.ArucoDetector(self.dictionary, params)
        self._codes: dict[int, np.ndarray] = {}

    def code(self, tag_id: int) -> np.ndarray:
        """The (8, 8) cells of ``tag_id`` (True: white), row 0 at the tag's top."""
        if tag_id not in self._codes:
            image = self.dictionary.generateImageMarker(int(tag_id), TAG_CELLS, borderBits=1)
            self._codes[tag_id] = image > 127
        return self._codes[tag_id]

    def detect(self, gray: np.ndarray,
               windows: list[tuple[int, int, int, int]] | None = None) -> list[Detection]:
        """Every tag OpenCV finds in ``gray`` (uint8 (H, W)), with its bit checks.

        Parameters
        ----------
        gray
            The frame.
        windows
            Search only these ``(u0, v0, u1, v1)`` boxes (px; their corners are moved to
            multiples of 4 so that the detector's decimated grid is the full frame's); a tag
            found in two boxes is kept once.  None: the whole frame.
        """
        quads: list[tuple[np.ndarray, int]] = []
        if windows is None:
            quads = self._quads(gray, 0, 0)
        else:
            height, width = gray.shape
            for u0, v0, u1, v1 in windows:
                u0, v0 = max(int(u0) // 4 * 4, 0), max(int(v0) // 4 * 4, 0)
                u1, v1 = min(int(u1), width), min(int(v1), height)
                if u1 - u0 < 16 or v1 - v0 < 16:
                    continue
                crop = np.ascontiguousarray(gray[v0:v1, u0:u1])
                seen = {tag_id for _, tag_id in quads}
                quads += [q for q in self._quads(crop, u0, v0) if q[1] not in seen]
        out = []
        for uv, tag_id in quads:
            hamming, margin, contrast, uncertain = self._read_bits(gray, uv, int(tag_id))
            out.append(Detection(int(tag_id), uv - APRILTAG_CORNER_BIAS_PX, hamming, margin,
                                 contrast, uncertain))
        return out

    def _quads(self, gray: np.ndarray, u0: int, v0: int) -> list[tuple[np.ndarray, int]]:
        corners, ids, _ = self.detector.detectMarkers(gray)
        if ids is None:
            return []
        return [(quad.reshape(4, 2).astype(float) + [u0, v0], int(tag_id))
                for quad, tag_id in zip(corners, ids.ravel(), strict=True)]

    def _read_bits(self, gray: np.ndarray, uv: np.ndarray, tag_id: int
                   ) -> tuple[int, float, float, int]:
        """Errors against the id's code (cells that disagree, not counting erasures), the
        least decision margin, the contrast and the erasures of the cells sampled through the
        corners (the raw quad corners, in OpenCV's pixel convention)."""
        half = TAG_CELLS / 2.0
        square = np.array([[-half, -half], [half, -half], [half, half], [-half, half]],
                          np.float32)
        h = cv2.getPerspectiveTransform(square, uv.astype(np.float32))
        # 3 x 3 points per cell, the inner half of each cell (its edges blur into neighbours)
        sub = (np.arange(3) - 1) * 0.25
        centres = np.arange(TAG_CELLS) - half + 0.5
        cy, cx, sy, sx = np.meshgrid(centres, centres, sub, sub, indexing="ij")
        pts = np.stack([(cx + sx).ravel(), (cy + sy).ravel()], axis=1).astype(np.float32)
        img = cv2.perspectiveTransform(pts[None], h)[0]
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
