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


def _calibrate(root, profile, after: str, capfd, plot: bool = False) -> tuple[dict, str, str]:
    capfd.readouterr()
    assert main(["calibrate", str(root / "before.png"), "--camera", str(profile),
                 "--after", str(root / f"{after}.png"), "-o", str(root / f"{after}.json"),
                 *([] if plot else ["--no-plot"])]) == 0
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
    motion, _, err = _calibrate(root, small_profile, "still", capfd, plot=True)
    assert (root / "still.residuals.png").stat().st_size > 0  # its summary lists the motion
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


def _video(path, pictures) -> None:
    """H.264 (near-lossless) of RGB ``pictures`` at 30 fps."""
    import av

    height, width = pictures[0].shape[:2]
    with av.open(str(path), "w") as out:
        stream = out.add_stream("libx264", rate=30)
        stream.width, stream.height, stream.pix_fmt = width, height, "yuv420p"
        stream.options = {"preset": "ultrafast", "crf": "4"}
        for k, picture in enumerate(pictures):
            frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(picture), format="rgb24")
            frame.pts = k
            for packet in stream.encode(frame):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)


def test_a_video_s_first_and_last_lit_frames(grids, small_profile, tmp_path, capfd):
    """Lights on over the grid, the dark run, the lights on again after the camera was
    knocked: --after-last measures the knock from one video."""
    root, camera, turned = grids
    before = cv2.imread(str(root / "before.png"))[:, :, ::-1]
    after = cv2.imread(str(root / "after.png"))[:, :, ::-1]
    dark = np.full_like(before, 4)
    _video(tmp_path / "session.mp4", [before] * 4 + [dark] * 6 + [after] * 4)
    capfd.readouterr()
    assert main(["calibrate", str(tmp_path / "session.mp4"), "--camera", str(small_profile),
                 "--after-last", "-o", str(tmp_path / "c.json"), "--no-plot", "--quiet"]) == 0
    data = json.loads((tmp_path / "c.json").read_text())
    motion = data["camera_motion"]
    assert data["fit"]["source"]["frames"] == [0, 1, 2, 3]
    assert motion["after"]["frames"] == [10, 11, 12, 13]
    # the video's compression adds its own noise to the pose fits: 0.05 mrad (0.07 px) allowed
    assert motion["rotation_mrad"] == pytest.approx(1000 * ANGLE, abs=0.05)
    assert motion["significant"] is True
    # one lit run only: refused, nothing written
    _video(tmp_path / "once.mp4", [before] * 4 + [dark] * 4)
    capfd.readouterr()
    assert main(["calibrate", str(tmp_path / "once.mp4"), "--camera", str(small_profile),
                 "--after-last", "-o", str(tmp_path / "d.json"), "--no-plot", "--quiet"]) == 2
    assert "one run of lit frames" in capfd.readouterr().err
    assert not (tmp_path / "d.json").exists()
