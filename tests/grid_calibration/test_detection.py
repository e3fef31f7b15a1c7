"""Grid detection: tape centres, sub-pixel intersections, lattice indices, polarity."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.grid_setups import lattice_map_is_rotation, match_to_truth, small_camera

from calib.grid import detect_grid
from calib.grid.intersections import crossing_peaks
from calib.grid.tape import SplineImage, sample_profiles, tape_centres
from sim.render import GridScene, grid_intersections, render_grid_image


def _tape_image(angle: float, width: float = 9.4, size: int = 160, supersample: int = 24):
    """A straight tape through the image centre, each pixel the exact fraction of its area on
    the tape to 1/supersample^2 (a box-filtered edge, as the renderer and a sensor make it)."""
    normal = np.array([-np.sin(angle), np.cos(angle)])
    centre = np.array([80.3, 79.6])
    off = (np.arange(supersample) + 0.5) / supersample - 0.5
    y, x = np.mgrid[0:size, 0:size].astype(float)
    cover = np.zeros((size, size))
    for dy in off:
        for dx in off:
            d = (x + dx - centre[0]) * normal[0] + (y + dy - centre[1]) * normal[1]
            cover += np.abs(d) < width / 2
    cover /= supersample ** 2
    return (0.25 + 0.5 * cover).astype(np.float32), centre, normal


@pytest.mark.parametrize("angle_deg", [3.0, 20.0, 37.0, 61.0, 84.0])
def test_tape_centre_is_unbiased_at_any_angle(angle_deg):
    import cv2

    angle = np.radians(angle_deg)
    image, centre, normal = _tape_image(angle)
    smooth = SplineImage(cv2.GaussianBlur(image, (0, 0), 1.0))
    along = np.array([np.cos(angle), np.sin(angle)])
    s = np.linspace(-50, 50, 101)
    # profiles start 0.4 px off the true centre line, as a coarse prediction would
    starts = centre + s[:, None] * along + 0.4 * normal
    offsets = np.arange(-12.0, 12.01, 0.5)
    profiles = sample_profiles(smooth, starts, np.tile(normal, (len(s), 1)), offsets)
    found = tape_centres(profiles, offsets, polarity=1, method="edges")
    error = found.offset + 0.4
    assert found.valid.all()
    # The supersampled coverage is exact to 1/24^2 of a pixel's area (~0.002 px on an edge).
    # Measured with 1 px smoothing: bias < 0.005 px, and a ripple of std <= 0.016 px that
    # follows the line's phase against the pixel rows (it averages out along a cell).
    # Bilinear sampling biased the centre by 0.03 px, OpenCV's remap (1/32 px positions)
    # scattered it by 0.04-0.08 px at 20-60 deg: these bounds separate the spline from both.
    assert abs(error.mean()) < 0.01
    assert error.std() < 0.025
    # the width carries both edges' ripple (in opposite senses): measured within 0.12 px
    assert np.allclose(found.width, 9.4, atol=0.15)


def test_intersections_match_the_renderers_truth(small_grid):
    camera, scene, image = small_grid
    found = detect_grid(image, camera.intrinsics)
    truth_idx, truth_uv, matched = match_to_truth(found.indices, found.uv, camera, scene)
    assert matched.all(), "every detection lies within 2 px of a true intersection"
    error = np.linalg.norm(found.uv - truth_uv, axis=1)
    # Measured 0.006-0.007 px RMS on full-size renders with noise (docs/calibration.md); the
    # remap/bilinear estimators this replaced measured 0.03-0.04 px, so 0.02 px tells them
    # apart while leaving room for another noise seed.
    assert np.sqrt(np.mean(error ** 2)) < 0.02
    assert error.max() < 0.1
    visible, _ = grid_intersections(camera, scene, margin_px=20)
    assert len(found.indices) >= 0.95 * len(visible)
    assert lattice_map_is_rotation(found.indices, truth_idx)


def test_lines_are_more_precise_than_the_crossing_blob(small_grid):
    """The design choice of the detector, measured: intersecting the tape lines beats fitting
    the crossing's own blob of brightness."""
    camera, scene, image = small_grid
    found = detect_grid(image, camera.intrinsics)
    _, truth_uv, _ = match_to_truth(found.indices, found.uv, camera, scene)
    peaks = crossing_peaks(image.mean(axis=2).astype(np.float32) / 255, found.uv,
                           found.tape_width_px, found.polarity)
    ok = np.all(np.isfinite(peaks), axis=1)
    lines = np.sqrt(np.mean(np.sum((found.uv - truth_uv) ** 2, axis=1)))
    blob = np.sqrt(np.mean(np.sum((peaks[ok] - truth_uv[ok]) ** 2, axis=1)))
    # Measured ~0.007 px against ~0.2 px; a factor 5 is far from either.
    assert lines < blob / 5


def test_orientation_convention_x_right_y_up(small_grid):
    camera, _, image = small_grid
    found = detect_grid(image, camera.intrinsics)
    order = np.lexsort((found.indices[:, 1], found.indices[:, 0]))
    idx, uv = found.indices[order], found.uv[order]
    lookup = {tuple(k): p for k, p in zip(idx, uv, strict=True)}
    steps_i = [lookup[(i + 1, j)] - lookup[(i, j)] for i, j in idx if (i + 1, j) in lookup]
    steps_j = [lookup[(i, j + 1)] - lookup[(i, j)] for i, j in idx if (i, j + 1) in lookup]
    step_i, step_j = np.mean(steps_i, axis=0), np.mean(steps_j, axis=0)
    assert step_i[0] > abs(step_i[1])  # i runs towards image +u ...
    assert -step_j[1] > abs(step_j[0])  # ... and j towards the top of the image
    assert found.indices.min(axis=0).tolist() == [0, 0]


def test_dark_tape_on_a_light_floor():
    camera = small_camera(yaw_deg=-33.0, width=800, height=640)
    scene = GridScene(floor_albedo=(0.7, 0.7, 0.68), tape_albedo=(0.06, 0.06, 0.07), seed=8)
    image = render_grid_image(camera, scene)
    found = detect_grid(image, camera.intrinsics)
    assert found.polarity == -1
    _, truth_uv, matched = match_to_truth(found.indices, found.uv, camera, scene)
    assert matched.all()
    # same bound and reason as for bright tape above
    assert np.sqrt(np.mean(np.sum((found.uv - truth_uv) ** 2, axis=1))) < 0.02
