"""The detector's own checks on drawn tags (no renderer): a clean tag is trusted with its
corners where they are drawn; a tag with data cells painted over, which OpenCV may still
decode (it corrects up to 3 bits), is not trusted."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from vass.tags.detect import MAX_HAMMING, TagDetector

CELL = 12  # px per cell
MARGIN = 3 * CELL


def _drawn(tag_id: int, flips: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A white page with tag ``tag_id`` (8 cells of CELL px), ``flips`` data cells inverted,
    blurred in light and written through the sRGB curve as a camera would; and its black
    square's true corners (px, OpenCV's centre-of-pixel convention)."""
    detector = TagDetector()
    cells = detector.code(tag_id).copy()
    data = [(r, c) for r in range(1, 7) for c in range(1, 7)]
    for r, c in data[:flips * 5:5]:  # spread over the tag
        cells[r, c] = ~cells[r, c]
    # in light (white paper 0.8, black ink 0.006), blurred, then the sRGB curve to 8 bits
    tag = np.kron(np.where(cells, 0.8, 0.006), np.ones((CELL, CELL)))
    light = np.full((8 * CELL + 2 * MARGIN,) * 2, 0.8)
    light[MARGIN:MARGIN + 8 * CELL, MARGIN:MARGIN + 8 * CELL] = tag
    light = cv2.GaussianBlur(light, (0, 0), 1.0)
    page = np.rint(255.0 * (1.055 * light ** (1 / 2.4) - 0.055)).astype(np.uint8)
    lo, hi = MARGIN - 0.5, MARGIN + 8 * CELL - 0.5
    return page, np.array([[lo, lo], [hi, lo], [hi, hi], [lo, hi]])


def test_a_clean_tag_is_trusted_and_its_corners_are_where_drawn():
    page, truth = _drawn(7)
    found = TagDetector().detect(page)
    assert [d.id for d in found] == [7]
    det = found[0]
    assert det.trusted and det.hamming == 0 and det.uncertain == 0
    assert det.margin > 0.3
    # the corners from the tag's edges: within a tenth of a pixel on this sharp, pixel-aligned
    # drawing (the AprilTag quad fit was 0.43 px off)
    assert np.abs(det.corners - truth).max() < 0.1


@pytest.mark.parametrize("flips", [1, MAX_HAMMING])
def test_a_cell_or_two_painted_over_is_still_the_tag(flips):
    page, _ = _drawn(7, flips)
    [det] = TagDetector().detect(page)
    assert det.id == 7 and det.hamming == flips and det.trusted


def test_three_cells_painted_over_are_decoded_by_opencv_but_not_trusted():
    """OpenCV corrects up to 3 bits and reports id 7; three errors are beyond MAX_HAMMING."""
    page, _ = _drawn(7, MAX_HAMMING + 1)
    [det] = TagDetector().detect(page)
    assert det.id == 7 and det.hamming == MAX_HAMMING + 1
    assert not det.trusted
