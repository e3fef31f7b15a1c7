"""Corners from a tag's edges (:mod:`vass.tags.edges`) on tags drawn by area sampling at a
known sub-pixel pose (no renderer): rotated, blurred and noisy, the corners land within a few
hundredths of a pixel of the truth and the tag's turn within a fraction of a milliradian;
from rough corners two pixels off they converge to the same place; a predicted tag is found
(and its id checked) without a search."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from vass.tags.detect import TagDetector
from vass.tags.edges import refine_corners

SUPERSAMPLE = 8
SIZE = 160  # px, the image's side


def _drawn(tag_id: int, side: float, angle: float, centre=(80.125, 79.625), blur=0.8,
           noise=2.0, seed=0) -> tuple[np.ndarray, np.ndarray]:
    """Tag ``tag_id`` (its black square ``side`` px) turned by ``angle`` (rad) about
    ``centre`` with a white margin of one cell and a grey around it, area-sampled
    (SUPERSAMPLE^2 points per pixel) and blurred in light, written through the sRGB curve,
    noisy; and its true corners (top-left,
    top-right, bottom-right, bottom-left of the printed tag; OpenCV's pixel convention).
    The default centre puts an unturned tag's edges on the samples' own grid (a multiple of
    1/SUPERSAMPLE px from a pixel's border), where area sampling is exact; elsewhere it is
    off by up to 1/(2 SUPERSAMPLE) px for an edge along a row or column."""
    cells = TagDetector().code(tag_id)
    sub = (np.arange(SUPERSAMPLE) + 0.5) / SUPERSAMPLE - 0.5
    grid = np.arange(SIZE)
    u = (grid[None, :, None, None] + sub[None, None, None, :]).repeat(SIZE, 0)
    v = (grid[:, None, None, None] + sub[None, None, :, None])
    u, v = np.broadcast_arrays(u, v)
    c, s = np.cos(angle), np.sin(angle)
    du, dv = u - centre[0], v - centre[1]
    # tag coordinates in cells: x right, y down in the printed image, 0 at the centre
    x = (c * du + s * dv) / side * 8.0 + 4.0
    y = (-s * du + c * dv) / side * 8.0 + 4.0
    inside = (x >= 0) & (x < 8) & (y >= 0) & (y < 8)
    margin = (x >= -1) & (x < 9) & (y >= -1) & (y < 9)
    # light (0 to 1): white paper, black ink, a grey plate around the margin
    value = np.where(margin, 0.8, 0.15)
    ix, iy = np.clip(x.astype(int), 0, 7), np.clip(y.astype(int), 0, 7)
    value = np.where(inside, np.where(cells[iy, ix], 0.8, 0.006), value)
    light = value.mean(axis=(2, 3))
    if blur:
        light = cv2.GaussianBlur(light, (0, 0), blur)
    # the sRGB curve to 8-bit code values, as a camera writes them
    image = 255.0 * np.where(light <= 0.0031308, 12.92 * light,
                             1.055 * light ** (1 / 2.4) - 0.055)
    image = image + np.random.default_rng(seed).normal(0.0, noise, image.shape)
    half = side / 2.0
    square = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
    corners = square @ np.array([[c, s], [-s, c]]) + centre
    return np.clip(np.rint(image), 0, 255).astype(np.uint8), corners


def _turn(found: np.ndarray, truth: np.ndarray) -> float:
    a, b = found - found.mean(axis=0), truth - truth.mean(axis=0)
    return float(np.arctan2(np.sum(b[:, 0] * a[:, 1] - b[:, 1] * a[:, 0]), np.sum(a * b)))


@pytest.mark.parametrize("angle", [0.0, 0.3, 1.1, 2.5])
def test_corners_from_edges_are_where_the_tag_is(angle):
    """54 px tag, blur 0.8 px, noise 2 code values (contrast ~220): four corners each off by
    0.2 px (the AprilTag quad fit's scatter) would turn it by ~3 mrad; from rough corners
    1.5 px off, the edges put each corner within 0.06 px and the turn within 1 mrad (the
    noise alone moves it by ~0.4 mrad here)."""
    image, truth = _drawn(7, 54.0, angle)
    rng = np.random.default_rng(1)
    rough = truth + rng.uniform(-1.5, 1.5, truth.shape)
    found = refine_corners(image, rough)
    assert found is not None
    assert np.abs(found - truth).max() < 0.06
    assert abs(_turn(found, truth)) < 1.0e-3


def test_the_detector_finds_the_drawn_tag_with_those_corners():
    image, truth = _drawn(7, 54.0, 0.7)
    [det] = TagDetector().detect(image)
    assert det.id == 7 and det.trusted
    assert np.abs(det.corners - truth).max() < 0.06


def test_a_predicted_tag_is_found_without_a_search_and_its_id_checked():
    """detect_near takes the prediction's id and checks it: the right id is trusted; the same
    place predicted as another id gives nothing trusted (its cells' edges are not where that
    id's would be, or its bits disagree)."""
    image, truth = _drawn(7, 54.0, 0.4)
    detector = TagDetector()
    [near] = detector.detect_near(image, [(7, truth + [1.2, -0.8])])
    assert near.id == 7 and near.trusted and np.abs(near.corners - truth).max() < 0.06
    assert not any(d.trusted for d in detector.detect_near(image, [(8, truth + [1.2, -0.8])]))


def test_no_edge_no_corners():
    """A flat grey patch has no dark-to-light edges to find."""
    assert refine_corners(np.full((100, 100), 128, np.uint8),
                          np.array([[30.0, 30], [70, 30], [70, 70], [30, 70]])) is None
