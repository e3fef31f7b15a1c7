"""``vass calibrate BEFORE --after AFTER``: how far the camera moved, against the known motion.

The "after" grid is the same scene rendered by the same camera turned by 1 mrad about a
slanted axis through its optical centre (a knock), with other sensor noise and floor texture;
the null case is the camera unmoved, with other noise and texture.
"""

from __future__ import annotations

import json
from dataclasses import replace

import cv2
import numpy as np
import pytest

from calib import Calibration, Camera, Pose
from sim.render import render_grid_image
from vass.cli.main import main
from vass.grid_calibration.motion import plane_motion, relative_rotation

ANGLE = 1e-3  # rad
AXIS = np.array([0.6, -0.8, 0.2]) / np.linalg.norm([0.6, -0.8, 0.2])


def _turned(camera: Camera, vector: np.ndarray) -> Camera:
    """The camera turned by the rotation vector ``vector`` (rad, camera frame) about its
    optical centre."""
    turn, _ = cv2.Rodrigues(np.asarray(vector, float))
    rotation = turn @ camera.pose.rotation
    return Camera(camera.intrinsics, Pose(rotation, -rotation @ camera.pose.position))


@pytest.fixture(scope="module")
def grids(small_grid, tmp_path_factory):
    camera, scene, image = small_grid
    root = tmp_path_factory.mktemp("motion")
    turned = _turned(camera, ANGLE * AXIS)
    for name, cam, seed in (("before", camera, scene.seed), ("after", turned, 6),
                            ("still", camera, 7)):
        picture = image if name == "before" else render_grid_image(cam, replace(scene, seed=seed))
        cv2.imwrite(str(root / f"{name}.png"), picture[:, :, ::-1])
    return root, camera, turned


def _calibrate(root, profile, after: str, capfd) -> tuple[dict, str, str]:
    capfd.readouterr()
    assert main(["calibrate", str(root / "before.png"), "--camera", str(profile),
                 "--after", str(root / f"{after}.png"), "-o", str(root / f"{after}.json"),
                 "--no-plot"]) == 0
    out, err = capfd.readouterr()
    return json.loads((root / f"{after}.json").read_text())["camera_motion"], out, err


def test_a_knock_of_one_mrad_is_measured(grids, small_profile, capfd):
    root, camera, turned = grids
    motion, out, err = _calibrate(root, small_profile, "after", capfd)
    before, after = Calibration(camera=camera), Calibration(camera=turned)
    assert 1000 * np.linalg.norm(relative_rotation(before, after)) == pytest.approx(1.0)
    truth = plane_motion(before, after, 0.3)
    # The pose fits' own noise on the LED's plane is ~0.01 mm (0.005 px: hundreds of
    # sub-pixel intersections); 0.02 mrad is 0.03 px at this focal length, 5 of those sigmas.
    assert motion["rotation_mrad"] == pytest.approx(1000 * ANGLE, abs=0.02)
    direction = np.asarray(motion["rotation_vector_mrad"]) / motion["rotation_mrad"]
    assert np.degrees(np.arccos(np.clip(direction @ AXIS, -1, 1))) < 2.0
    for name, (px, mm) in truth.items():
        assert motion["image_px"][name] == pytest.approx(px, abs=0.03), name
        assert motion["led_plane_mm"][name] == pytest.approx(
            mm, abs=3 * motion["noise_mm"] + 0.01), name
    assert motion["significant"] is True
    warnings = [line for line in err.splitlines() if "camera moved" in line]
    assert len(warnings) == 1 and warnings[0].startswith("vass: warning: ")
    assert "camera motion to" in out


def test_an_unmoved_camera_is_not_reported(grids, small_profile, capfd):
    root, _, _ = grids
    motion, _, err = _calibrate(root, small_profile, "still", capfd)
    assert motion["significant"] is False
    assert motion["image_px"]["max"] < 0.03  # px: the knock above is 50 times that
    assert "camera moved" not in err


def test_an_after_grid_of_another_size_is_refused(grids, small_profile, tmp_path, capfd):
    root, _, _ = grids
    small = cv2.imread(str(root / "still.png"))[::2, ::2]
    cv2.imwrite(str(tmp_path / "half.png"), small)
    capfd.readouterr()
    assert main(["calibrate", str(root / "before.png"), "--camera", str(small_profile),
                 "--after", str(tmp_path / "half.png"), "-o", str(tmp_path / "c.json"),
                 "--no-plot"]) == 2
    err = capfd.readouterr().err
    assert err.startswith("vass: error: the --after grid half.png is 480x360")
    assert not (tmp_path / "c.json").exists()
