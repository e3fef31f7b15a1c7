"""Objects standing on the grid beside the image centre (where the lattice is seeded).

A lab films its grid with whatever stands on the floor.  The two-robot scene's ``grid.png``
(two P3-AT bodies near the centre, one below the other) once gave "only 0 intersections": the
crossing nearest the centre had a neighbour hidden by a body, the candidate found on the body's
edge (a T of tape and edge, ~0.17 cell from the hidden crossing) was taken as that neighbour,
and the homography of the five-point seed extrapolated it into a wrong lattice.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers.grid_setups import (
    GOPRO,
    LED_HEIGHT,
    lattice_floor_points,
    lattice_map_is_rotation,
    match_to_truth,
)

from calib import Camera
from calib.grid import FitConfig, calibrate_image
from calib.grid.accuracy import accuracy_against_camera
from calib.grid.homography import apply_homography
from calib.grid.lattice import index_lattice
from sim.render import GridScene, RobotBox, default_camera, render_grid_image
from sim.render.placement import scaled_intrinsics

# Lattice index -> undistorted px of the default camera's grid (3 m, 1.5 deg tilt, 2.7k), as
# the detector fitted it: cells of ~97 px, the image centre on the crossing (0, 0).
_LATTICE = np.array([[96.0, 4.7, 1352.0], [6.1, -98.2, 760.0], [-8.6e-4, -1.5e-3, 1.0]])
_IMAGE_BOX = (0.0, 0.0, 2704.0, 1520.0)
# Where the hidden crossing's tape line meets an object's edge closer than this (cells), the
# crossing detector answers there (the T of tape and edge).
_EDGE_REACH = 0.3


def _candidates_beside_a_box(box: tuple[float, float, float, float], seed: int,
                             noise_px: float = 2.0):
    """Candidate crossings of a lattice with an object (a box in lattice coordinates) hiding
    the crossings inside it: the visible crossings, a candidate on the edge for every hidden
    crossing within :data:`_EDGE_REACH` of it, and the box's corners; each within
    ``noise_px`` (uniform, the coarse stage's 4 px pixel grid) of where it is.

    Returns the points (undistorted px), each one's true lattice index (the hidden crossing's
    for an edge candidate, NaN for a corner) and whether it is a visible crossing.
    """
    ii, jj = np.meshgrid(np.arange(-13, 14), np.arange(-8, 9))
    sites = np.column_stack([ii.ravel(), jj.ravel()]).astype(float)
    i0, j0, i1, j1 = box
    hidden = ((sites[:, 0] > i0) & (sites[:, 0] < i1) & (sites[:, 1] > j0)
              & (sites[:, 1] < j1))
    edge, origin = [], []
    for i, j in sites[hidden]:
        for distance, on_edge in ((i - i0, (i0, j)), (i1 - i, (i1, j)), (j - j0, (i, j0)),
                                  (j1 - j, (i, j1))):
            if distance < _EDGE_REACH:
                edge.append(on_edge)
                origin.append((i, j))
    corners = [(i0, j0), (i0, j1), (i1, j0), (i1, j1)]
    where = np.vstack([sites[~hidden], edge, corners])
    truth = np.vstack([sites[~hidden], origin, np.full((4, 2), np.nan)])
    visible = np.arange(len(where)) < np.count_nonzero(~hidden)
    rng = np.random.default_rng(seed)
    points = apply_homography(_LATTICE, where) + rng.uniform(-noise_px, noise_px, where.shape)
    inside = ((points[:, 0] > 0) & (points[:, 0] < _IMAGE_BOX[2]) & (points[:, 1] > 0)
              & (points[:, 1] < _IMAGE_BOX[3]))
    return points[inside], truth[inside], visible[inside]


# Boxes of about a robot's size in cells beside the centre crossing, hiding its right-hand
# neighbour (0.15-0.2 cell inside the box's left edge), reaching up or down.
BOXES = [(0.83, -0.7, 3.4, 1.8), (0.83, -1.8, 3.4, 0.7), (0.8, -0.75, 3.5, 2.2),
         (0.85, -2.2, 3.3, 0.8)]


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("box", BOXES)
def test_lattice_is_indexed_right_beside_an_object_at_the_centre(box, seed):
    points, truth, visible = _candidates_beside_a_box(box, seed)
    lattice = index_lattice(points, _IMAGE_BOX)
    true = truth[lattice.candidates]
    assert not np.any(np.isnan(true[:, 0])), "an object's corner was taken as a crossing"
    # One integer affine map (a symmetry of the lattice and a shift) takes every index found
    # to the true one.
    design = np.column_stack([lattice.indices, np.ones(len(true))])
    solution, *_ = np.linalg.lstsq(design, true, rcond=None)
    assert np.allclose(design @ solution, true, atol=1e-6)
    assert np.allclose(solution, np.round(solution), atol=1e-6)
    # The old seed of five lost the lattice on 2 of these 12 (taking corners and edges) and
    # missed 3-9 visible crossings on the others; measured now: at most 2 missed, on the image
    # border (their predicted site falls just outside it).
    assert np.count_nonzero(visible[lattice.candidates]) >= np.count_nonzero(visible) - 2


@pytest.fixture(scope="module")
def two_robot_grid():
    """The two-robot scene's grid.png at half resolution (1352x760; the coarse stage then
    sees the same 676 px image as at 2.7k): the default camera, alpha's and beta's bodies at
    their start poses (``vass simulate --scene two-robots``)."""
    full = default_camera()
    camera = Camera(scaled_intrinsics(full.intrinsics, 2), full.pose)
    bodies = (RobotBox(x=0.05, y=0.0, theta=0.0),
              RobotBox(x=-0.134, y=-0.893, theta=0.371))
    scene = replace(GridScene(), robot=bodies[0])
    return camera, scene, render_grid_image(camera, scene, extra_robots=bodies[1:])


def test_two_robots_near_the_centre_calibrate_as_accurately_as_an_open_grid(two_robot_grid):
    camera, scene, image = two_robot_grid
    result = calibrate_image(image, scaled_intrinsics(GOPRO, 2), scene.spacing,
                             fit=FitConfig(camera_height=camera.pose.height + 0.01))
    det = result.detection
    true_idx, true_uv, matched = match_to_truth(det.indices, det.uv, camera, scene)
    assert matched.all()
    assert lattice_map_is_rotation(det.indices, true_idx)
    assert len(det.indices) > 350  # measured 401 (the full image's 412 at 2.7k)
    error = np.linalg.norm(det.uv - true_uv, axis=1)
    # measured 0.0155 px RMS, 0.041 px at the 99th percentile (half-size pixels); the bounds
    # of the full-size set-ups in test_accuracy
    assert np.sqrt(np.mean(error ** 2)) < 0.02
    assert np.percentile(error, 99) < 0.06
    acc = accuracy_against_camera(result.calibration, camera, lattice_floor_points(scene),
                                  plane_height=LED_HEIGHT)
    # issue 4's bounds; measured 0.013 px, 0.007 mm, 0.59 mm
    assert result.calibration.fit["rms_px"] <= 0.3
    assert acc.floor_rms <= 0.5e-3
    assert acc.plane_rms <= 1.0e-3
