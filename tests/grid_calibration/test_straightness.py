"""Where the tape is not straight (vass.grid_calibration.straightness): straight lines through a
distorting lens are straight after undistortion; a line laid 2 mm off in its middle shows 2 mm
there, in its own line only; and the calibration figure draws it."""

from __future__ import annotations

import numpy as np
import pytest

from calib.camera import Camera
from calib.pose import Pose
from calib.profiles import load_intrinsics
from vass.grid_calibration.straightness import tape_straightness

SPACING = 0.20


def _camera():
    intrinsics = load_intrinsics("gopro-hero5-linear-2.7k")
    tilt = np.radians(4.0)
    down = np.diag([1.0, -1.0, -1.0])
    turn = np.array([[1, 0, 0], [0, np.cos(tilt), -np.sin(tilt)], [0, np.sin(tilt), np.cos(tilt)]])
    rotation = turn @ down
    return Camera(intrinsics, Pose(rotation, -rotation @ np.array([0.1, -0.05, 3.0])))


def _grid(bend_mm=0.0):
    xs, ys = np.arange(-10, 11) * SPACING, np.arange(-5, 6) * SPACING
    floor = np.array([[x, y, 0.0] for x in xs for y in ys])
    # the line x = 0.40 m laid bent: its middle 2 mm off along +x, its ends on the chalk line
    on = np.isclose(floor[:, 0], 0.40)
    floor[on, 0] += 1e-3 * bend_mm * (1 - (floor[on, 1] / floor[on, 1].max()) ** 2)
    return floor


def test_straight_tape_through_a_distorting_lens_is_straight_after_undistortion():
    camera = _camera()
    floor = _grid()
    uv = camera.project(floor)
    # the lens bends the lines in the image by pixels at the edges ...
    lines = tape_straightness(camera.intrinsics, uv, np.round(floor / SPACING) * SPACING,
                              SPACING)
    assert len(lines) == 21 + 11
    assert max(line.max_mm for line in lines) < 1e-6


def test_a_bent_line_shows_its_bend_in_mm_and_no_other_line_does():
    camera = _camera()
    floor = _grid(bend_mm=2.0)
    lines = tape_straightness(camera.intrinsics, camera.project(floor),
                              np.round(floor / SPACING) * SPACING, SPACING)
    bent = [line for line in lines if line.family == "x" and np.isclose(line.coordinate, 0.4)]
    assert len(bent) == 1
    # 2 (1 - s^2) mm at s = -1, -0.8, ..., 1: the straight line through it is its mean,
    # 2 (1 - 0.4) = 1.2 mm, so the ends depart by 1.2 mm and the middle by 0.8 mm; mm are
    # read with one scale per line, which a 4 degree tilt varies by ~2 % along it
    departure = np.abs(bent[0].residual_mm)
    assert departure[0] == pytest.approx(1.2, rel=0.05)
    assert departure[-1] == pytest.approx(1.2, rel=0.05)
    assert departure[len(departure) // 2] == pytest.approx(0.8, rel=0.05)
    others = [line.max_mm for line in lines if line is not bent[0] and line.family == "x"]
    assert max(others) < 1e-6
    # the crossing lines each carry the one displaced point: 2 mm * (1 - (y/ymax)^2) at most,
    # spread by the fit over ~20 points
    crossing = [line.max_mm for line in lines if line.family == "y"]
    assert max(crossing) < 2.0


def _rendered_lines(hand_laid):
    from helpers.grid_setups import small_camera

    from calib.grid import calibrate_image
    from sim.render import GridScene, render_grid_image
    from sim.render.grid import HandLaidTape

    camera = small_camera()
    scene = GridScene(hand_laid=HandLaidTape(seed=1) if hand_laid else None)
    image = render_grid_image(camera, scene)
    grid = calibrate_image(image, camera.intrinsics, scene.spacing)
    fit = grid.fit
    lines = tape_straightness(fit.camera.intrinsics, fit.uv[fit.inliers],
                              fit.floor_points[fit.inliers], scene.spacing)
    return grid, image, lines


def test_hand_laid_tape_departs_from_straight_where_straight_tape_does_not(tmp_path):
    from vass.grid_calibration.figure import plot_calibration

    _, _, straight = _rendered_lines(False)
    grid, image, laid = _rendered_lines(True)
    rms = lambda lines: float(np.sqrt(np.mean(np.concatenate(  # noqa: E731
        [line.residual_mm for line in lines]) ** 2)))
    # hand-laid: lines off by 0.8 mm and wiggling by 0.8 mm (sim.render.preset); straight
    # tape leaves the intersections' own noise (a few hundredths of a pixel at 960x720,
    # ~0.1 mm)
    assert rms(laid) > 2 * rms(straight)
    assert rms(laid) > 0.3
    out = plot_calibration(grid, image, tmp_path / "calib.residuals.png")
    assert out.stat().st_size > 10_000
