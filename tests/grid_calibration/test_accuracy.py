"""Issue 4's must-show list, on full-size grids rendered through known cameras.

Set-ups (``grid_setups.setups``): the default lab camera (GoPro profile, 3 m, 1.5 deg tilt);
a unit 1 % / 10 px off the profile looking straight down from 2.5 m; the other unit tilted 5 deg
from 3.5 m with the robot and a cable on the grid; the profile's camera from 3.2 m with a mat
hiding 30 % of the view of a grid that does not fill it.  Every image has the renderer's noise,
lamps, vignetting and floor texture.

Bounds are the issue's: to_floor's metric error after removing only the floor frame's origin
and yaw <= 0.5 mm RMS on the floor and <= 1 mm RMS on the plane 0.3 m up, reprojection RMS
<= 0.3 px.  The plane 0.3 m up needs the camera height, which a near-nadir view ties to the
focal length: the height is given as measured to 1 cm (the truth +- 1 cm, both signs).
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from helpers.grid_setups import (
    LED_HEIGHT,
    lattice_floor_points,
    lattice_map_is_rotation,
    match_to_truth,
    setups,
)

from calib.grid.accuracy import accuracy_against_camera
from calib.grid.undistort import undistort_pixels

pytestmark = pytest.mark.slow
NAMES = list(setups())


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("height_error", [+0.01, -0.01])
def test_metric_accuracy_with_the_camera_height_measured_to_1cm(rendered, calibrated, name,
                                                                 height_error):
    camera, scene, _ = rendered[name]
    result = calibrated[name, height_error]
    stats = result.calibration.fit
    acc = accuracy_against_camera(result.calibration, camera, lattice_floor_points(scene),
                                  plane_height=LED_HEIGHT)
    assert stats["rms_px"] <= 0.3  # issue 4
    assert acc.floor_rms <= 0.5e-3  # issue 4
    assert acc.plane_rms <= 1.0e-3  # issue 4
    assert acc.n_points > 150


@pytest.mark.parametrize("name", NAMES)
def test_grid_alone_floor_accuracy_and_honest_plane_error(rendered, calibrated, name):
    """Without the height: the floor is as good, and on the plane 0.3 m up the fit either
    meets the bound or says it cannot, and its predicted error is the size of the real one."""
    camera, scene, _ = rendered[name]
    result = calibrated[name, None]
    stats = result.calibration.fit
    acc = accuracy_against_camera(result.calibration, camera, lattice_floor_points(scene),
                                  plane_height=LED_HEIGHT)
    assert stats["rms_px"] <= 0.3
    assert acc.floor_rms <= 0.5e-3
    predicted = stats["predicted_error_mm"]["plane_rms"] / 1000
    warned = any("camera height to 1 cm" in w for w in stats["warnings"])
    assert warned == (predicted > 1e-3)
    if not warned:
        assert acc.plane_rms <= 1e-3
    # The actual error is one draw of what the covariance describes (dominated by one
    # direction, focal length with height): within 3 sigma, 99.7 %.
    assert acc.plane_rms <= 3 * predicted


def test_near_nadir_unit_shows_the_focal_length_height_coupling(rendered, calibrated):
    """The unit 1 % off the profile straight down from 2.5 m: the grid alone cannot tell its
    focal length from its height, the fit says so and the error it leaves is real; the height
    measured to 1 cm removes it (previous test)."""
    camera, scene, _ = rendered["nadir-low"]
    result = calibrated["nadir-low", None]
    stats = result.calibration.fit
    acc = accuracy_against_camera(result.calibration, camera, lattice_floor_points(scene),
                                  plane_height=LED_HEIGHT)
    assert abs(stats["focal_height_correlation"]) > 0.99
    assert any("cannot separate the focal length" in w for w in stats["warnings"])
    assert acc.plane_rms > 1e-3, "without the height the error at 0.3 m is over the bound"
    assert stats["uncertainties"]["camera_height_m"] > 0.01


@pytest.mark.parametrize("name", NAMES)
def test_every_intersection_is_indexed_and_sub_pixel(rendered, calibrated, name):
    camera, scene, _ = rendered[name]
    det = calibrated[name, None].detection
    true_idx, true_uv, matched = match_to_truth(det.indices, det.uv, camera, scene)
    assert matched.all()
    assert lattice_map_is_rotation(det.indices, true_idx)
    error = np.linalg.norm(det.uv - true_uv, axis=1)
    # measured 0.0055-0.0073 px RMS over these four set-ups; see test_detection for the bound
    assert np.sqrt(np.mean(error ** 2)) < 0.02
    assert np.percentile(error, 99) < 0.06


def test_a_floor_homography_is_11_percent_off_at_the_led_height_the_calibration_is_not(
        rendered, calibrated):
    """The parallax check by hand: a pixel of the LED 0.3 m up, sent to the floor by the floor
    homography, lands H / (H - h) = 3 / 2.7 = 1.111 times as far from the camera's foot; the
    calibration intersects the ray with the LED's plane and gets the scale right."""
    camera, scene, _ = rendered["default"]
    result = calibrated["default", +0.01]
    cal = result.calibration
    det = result.detection
    # The floor homography, as a floor-only calibration would make it: undistorted pixels of
    # the intersections -> their floor positions in the calibration's frame.
    floor_xy = cal.to_floor(det.uv, 0.0)
    homography, _ = cv2.findHomography(undistort_pixels(cal.intrinsics, det.uv), floor_xy)
    # A 1 m circle of LED positions at 0.3 m around the camera's foot, seen by the true camera.
    foot = camera.pose.position[:2]
    angle = np.linspace(0, 2 * np.pi, 72, endpoint=False)
    led = np.column_stack([foot[0] + np.cos(angle), foot[1] + np.sin(angle),
                           np.full(len(angle), LED_HEIGHT)])
    uv = camera.project(led)
    q = cv2.perspectiveTransform(undistort_pixels(cal.intrinsics, uv).reshape(-1, 1, 2),
                                 homography).reshape(-1, 2)
    by_calibration = cal.to_floor(uv, LED_HEIGHT)

    def radius(points):
        centre = points.mean(axis=0)
        return float(np.mean(np.linalg.norm(points - centre, axis=1)))

    expected = camera.pose.height / (camera.pose.height - LED_HEIGHT)
    # the homography's own fit error is micrometres: its scale is the geometry's to 0.1 %
    assert abs(radius(q) / 1.0 - expected) < 2e-3
    assert expected > 1.10
    # the calibration: 1 mm RMS bound at 0.3 m over a 1 m radius is 0.1 %
    assert abs(radius(by_calibration) - 1.0) < 1e-3
