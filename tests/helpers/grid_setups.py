"""The camera set-ups the calibration is tested on (issue 4's list), and helpers.

Every image comes from the project's renderer (:mod:`sim.render.grid`): exact box-filtered tape
edges, ceiling lamps, vignetting, floor texture, shot and read noise, sRGB 8 bits.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from calib import Camera, Pose
from calib.profiles import BUILTIN_CAMERAS, DEFAULT_CAMERA
from sim.render import Cable, GridScene, Occluder, RobotBox, default_camera
from sim.render.placement import crop_camera

GOPRO = BUILTIN_CAMERAS[DEFAULT_CAMERA]
# Units that differ from the profile by the worst case: 1 % in focal length, 10 px in
# principal point (same lens design, so the same distortion coefficients).
UNIT_A = replace(GOPRO, fx=GOPRO.fx * 1.01, fy=GOPRO.fy * 1.01, cx=GOPRO.cx + 10,
                 cy=GOPRO.cy - 10, name="unit-a")
UNIT_B = replace(GOPRO, fx=GOPRO.fx * 0.99, fy=GOPRO.fy * 0.992, cx=GOPRO.cx - 10,
                 cy=GOPRO.cy + 8, name="unit-b")
LED_HEIGHT = 0.3


def hiding_polygon(camera: Camera, fraction: float = 0.3) -> tuple[tuple[float, float], ...]:
    """A floor polygon (a mat) hiding about ``fraction`` of the image: a slanted band along the
    image's left side, extended past the border."""
    width, height = camera.intrinsics.size
    band = np.array([[-60.0, -60.0], [(fraction + 0.1) * width, -60.0],
                     [(fraction - 0.1) * width, height + 60.0], [-60.0, height + 60.0]])
    return tuple(map(tuple, camera.to_plane(band, 0.0)[:, :2]))


def _hidden_camera() -> Camera:
    return Camera(GOPRO, Pose.looking_down(3.2, np.radians(3.0), -0.8, np.radians(-60.0),
                                           (0.0, 0.0)))


def setups() -> dict[str, tuple[Camera, GridScene]]:
    """name -> (true camera, scene): height 2.5-3.5 m, tilt 0-5 deg, yaw from 4 to 125 deg,
    the profile's camera and two units off by 1 % and 10 px, a robot and a cable on the grid,
    30 % of the image hidden by a mat on a grid that does not fill the view."""
    hidden = _hidden_camera()
    return {
        "default": (default_camera(), GridScene()),
        "nadir-low": (Camera(UNIT_A, Pose.looking_down(2.5, 0.0, 0.0, np.radians(30.0),
                                                       (0.1, -0.05))), GridScene(seed=1)),
        "tilted-robot-cable": (
            Camera(UNIT_B, Pose.looking_down(3.5, np.radians(5.0), 2.0, np.radians(125.0),
                                             (-0.2, 0.1))),
            GridScene(robot=RobotBox(x=0.4, y=-0.3, theta=0.7),
                      cables=(Cable(((-2.0, 0.6), (-0.6, 0.2), (0.3, 0.9), (1.8, 0.4))),),
                      seed=2)),
        "hidden-30": (hidden, GridScene(occluders=(Occluder(hiding_polygon(hidden)),),
                                        extent=(-2.0, 2.4, -1.4, 1.6), seed=3)),
    }


def small_camera(yaw_deg: float = 17.0, width: int = 960, height: int = 720) -> Camera:
    """A window of the default camera's image (fast to render): the same rays as in the full
    image, with its own (shifted) principal point and size."""
    full = Camera(GOPRO, Pose.looking_down(3.0, np.radians(1.5), -2.0, np.radians(yaw_deg),
                                           (0.0, 0.0)))
    return crop_camera(full, 700, 380, width, height)


def lattice_floor_points(scene: GridScene) -> np.ndarray:
    """Floor (x, y) of every lattice point of the scene's taped grid (m)."""
    i, j = scene.line_indices()
    ii, jj = np.meshgrid(i, j)
    return scene.lattice_points(np.column_stack([ii.ravel(), jj.ravel()]))[:, :2]


def match_to_truth(indices: np.ndarray, uv: np.ndarray, camera: Camera, scene: GridScene,
                   tolerance_px: float = 2.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For detected intersections, the scene's lattice index and true pixel of each.

    Returns
    -------
    true_indices : (N, 2) int array
        The scene lattice point whose true image is nearest each detection.
    true_uv : (N, 2) array
        Its true pixel.
    matched : (N,) bool array
        Whether that true pixel is within ``tolerance_px`` of the detection.
    """
    i, j = scene.line_indices()
    ii, jj = np.meshgrid(i, j)
    all_idx = np.column_stack([ii.ravel(), jj.ravel()])
    all_uv = camera.project(scene.lattice_points(all_idx))
    finite = np.all(np.isfinite(all_uv), axis=1)
    all_idx, all_uv = all_idx[finite], all_uv[finite]
    d = np.linalg.norm(uv[:, None, :] - all_uv[None, :, :], axis=2)
    nearest = np.argmin(d, axis=1)
    matched = d[np.arange(len(uv)), nearest] < tolerance_px
    return all_idx[nearest], all_uv[nearest], matched


def lattice_map_is_rotation(detected: np.ndarray, true: np.ndarray) -> bool:
    """Whether one rotation by a multiple of 90 deg plus one shift maps the detected indices
    exactly onto the true ones (both frames right-handed: no reflection allowed)."""
    for a, b in ((1, 0), (0, 1), (-1, 0), (0, -1)):
        mapped = detected @ np.array([[a, -b], [b, a]]).T
        if np.array_equal(mapped + (true[0] - mapped[0]), true):
            return True
    return False
