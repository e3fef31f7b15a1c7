"""The camera model: projection, its inverse, planes at any height, OpenCV agreement, files."""

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from calib import Calibration, Camera, Intrinsics, LensDistortion, Pose
from calib.profiles import BUILTIN_CAMERAS, DEFAULT_CAMERA, load_intrinsics
from vass_base import InputError

LENS_DIR = Path(__file__).resolve().parents[1] / "data" / "lens"  # HERO5 profiles, SOURCES.txt
GOPRO = BUILTIN_CAMERAS[DEFAULT_CAMERA]


def _tilted_camera(intrinsics=GOPRO):
    pose = Pose.looking_down(3.0, tilt=np.radians(2.0), tilt_azimuth=0.7, yaw=np.radians(8.0),
                             centre=(0.3, -0.1))
    return Camera(intrinsics, pose)


def _pixels_across_image(intr, n=41):
    u, v = np.meshgrid(np.linspace(0, intr.width - 1, n), np.linspace(0, intr.height - 1, n))
    return np.stack([u.ravel(), v.ravel()], axis=1)


@pytest.mark.parametrize("distortion", [
    LensDistortion("fisheye", GOPRO.distortion.coefficients),
    LensDistortion("radtan", (-0.12, 0.03, 4e-4, -2e-4, -0.004)),
    LensDistortion("radtan", (-0.2, 0.05, 1e-4, 3e-4, 0.01, 0.02, 0.001, 0.003)),
    LensDistortion("none"),
])
def test_pixel_to_plane_to_pixel_round_trip_is_exact(distortion):
    intr = Intrinsics(2704, 1520, 1465.6, 1462.9, 1353.5, 760.2, distortion=distortion)
    camera = _tilted_camera(intr)
    uv = _pixels_across_image(intr)
    for height in (0.0, 0.3):
        xyz = camera.to_plane(uv, height)
        assert np.allclose(xyz[:, 2], height, atol=1e-12)
        back = camera.project(xyz)
        assert np.abs(back - uv).max() < 1e-6


def test_projection_matches_opencv_fisheye_and_standard_models():
    camera = _tilted_camera()
    rng = np.random.default_rng(1)
    xyz = np.column_stack([rng.uniform(-2.2, 2.8, 500), rng.uniform(-1.4, 1.3, 500),
                           rng.uniform(0, 0.4, 500)])
    rvec, _ = cv2.Rodrigues(camera.pose.rotation)
    ours = camera.project(xyz)
    theirs, _ = cv2.fisheye.projectPoints(xyz.reshape(-1, 1, 3), rvec, camera.pose.translation,
                                          GOPRO.matrix, np.array(GOPRO.distortion.coefficients))
    assert np.abs(ours - theirs.reshape(-1, 2)).max() < 1e-6

    coeffs = (-0.12, 0.03, 4e-4, -2e-4, -0.004)
    radtan = _tilted_camera(Intrinsics(2704, 1520, 1465.6, 1462.9, 1353.5, 760.2,
                                       distortion=LensDistortion("radtan", coeffs)))
    theirs, _ = cv2.projectPoints(xyz, rvec, radtan.pose.translation,
                                  radtan.intrinsics.matrix, np.array(coeffs))
    assert np.abs(radtan.project(xyz) - theirs.reshape(-1, 2)).max() < 1e-6


def test_pose_looking_down_reports_height_tilt_and_yaw():
    pose = Pose.looking_down(2.9, tilt=np.radians(3.0), tilt_azimuth=1.1, yaw=np.radians(-20),
                             centre=(0.5, 0.25))
    assert pose.height == pytest.approx(2.9)
    assert np.allclose(pose.position, [0.5, 0.25, 2.9])
    assert pose.tilt == pytest.approx(np.radians(3.0))
    straight = Pose.looking_down(3.0, yaw=np.radians(-20))
    assert straight.yaw == pytest.approx(np.radians(-20))
    # A nadir camera with zero yaw sees floor +x to the right and floor +y up the image.
    camera = Camera(Intrinsics(100, 100, 100, 100, 50, 50), Pose.looking_down(3.0))
    uv = camera.project(np.array([[0.0, 0, 0], [0.3, 0, 0], [0, 0.3, 0]]))
    assert uv[1, 0] > uv[0, 0] and abs(uv[1, 1] - uv[0, 1]) < 1e-9
    assert uv[2, 1] < uv[0, 1] and abs(uv[2, 0] - uv[0, 0]) < 1e-9


def test_parallax_at_marker_height_is_the_height_ratio():
    # From 3 m, a point 0.3 m above the floor seen at a pixel lies 10 % closer to the nadir than
    # the floor point at the same pixel: a floor-only mapping is ~11 % wrong in scale.
    camera = Camera(GOPRO, Pose.looking_down(3.0))
    uv = camera.project(np.array([[1.0, 0.5, 0.0]]))
    on_floor = camera.to_plane(uv, 0.0)[0, :2]
    on_marker = camera.to_plane(uv, 0.3)[0, :2]
    assert np.allclose(on_marker, on_floor * 0.9, atol=1e-9)
    assert np.linalg.norm(on_floor) / np.linalg.norm(on_marker) - 1 == pytest.approx(1 / 9)


def test_rolling_shutter_and_exposure_delay():
    assert GOPRO.rolling_shutter_delay(0.0) == 0.0
    assert GOPRO.rolling_shutter_delay(GOPRO.height / 2) == pytest.approx(GOPRO.readout_time / 2)
    assert GOPRO.capture_delay(760.0) == pytest.approx(GOPRO.readout_time * 760 / 1520
                                                        + GOPRO.exposure_time / 2)


def test_calibration_file_round_trip(tmp_path):
    calibration = Calibration(_tilted_camera(), grid_spacing=0.2,
                              fit={"rms_px": 0.1, "n_points": 300})
    path = calibration.save(tmp_path / "calib.json")
    loaded = Calibration.load(path)
    assert loaded.fit == calibration.fit and loaded.grid_spacing == 0.2
    uv = _pixels_across_image(GOPRO, 9)
    assert np.allclose(loaded.to_floor(uv, 0.3), calibration.to_floor(uv, 0.3), atol=1e-12)
    xy = loaded.to_floor(uv)
    assert np.abs(loaded.to_pixel(xy) - uv).max() < 1e-6
    data = json.loads(path.read_text())
    assert data["camera_height_m"] == pytest.approx(3.0)
    assert data["image_size"] == [2704, 1520]


@pytest.mark.parametrize("content, fragment", [
    ("{not json", "not valid JSON"),
    ('{"kind": "something-else", "schema_version": 1}', "not a vass calibration"),
    ('{"kind": "vass-calibration", "schema_version": 1}', "malformed"),
])
def test_bad_calibration_files_say_what_is_wrong(tmp_path, content, fragment):
    path = tmp_path / "calib.json"
    path.write_text(content)
    with pytest.raises(InputError, match=fragment):
        Calibration.load(path)
    with pytest.raises(InputError, match="does not exist"):
        Calibration.load(tmp_path / "missing.json")


def test_gyroflow_profile_as_it_comes_gives_the_builtin_numbers():
    intr = load_intrinsics(LENS_DIR / "GoPro_HERO5_Black_Linear_NO-EIS_16by9.json")
    assert (intr.width, intr.height) == (2704, 1520)
    assert np.allclose(intr.matrix, GOPRO.matrix)
    assert intr.distortion == GOPRO.distortion
    # 33.37 ms equals the frame period: a placeholder, replaced by the default read-out.
    assert intr.readout_time == pytest.approx(GOPRO.readout_time)
    with pytest.raises(InputError, match="unknown camera"):
        load_intrinsics("no-such-camera")


def test_atomic_outputs_get_ordinary_permissions(tmp_path):
    import os

    from vass_base.atomic import write_text_atomic

    path = write_text_atomic("x", tmp_path / "out.txt")
    mask = os.umask(0)
    os.umask(mask)
    assert (path.stat().st_mode & 0o777) == (0o666 & ~mask)


def test_calibration_file_as_camera_keeps_its_model_name(tmp_path):
    path = Calibration(_tilted_camera()).save(tmp_path / "calib.json")
    assert load_intrinsics(path).name == DEFAULT_CAMERA
