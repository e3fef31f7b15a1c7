"""``vass calibrate``: images and videos in, calib.json and the figure out; bad input refused
with one line, exit status 2 and no calib.json."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import av
import cv2
import numpy as np
import pytest
from helpers.grid_setups import LED_HEIGHT, lattice_floor_points

from calib import Calibration
from calib.grid.accuracy import accuracy_against_camera
from sim.render import render_grid_linear
from sim.render.sensor import add_sensor_noise, srgb_encode
from vass.cli.main import main
from vass.grid_calibration import pick_lit_frames

FULL_SIZE = (1520, 2704)
LIT_FRAMES = [3, 4, 5, 6, 7]


def _calibrate(capsys, *args):
    code = main(["calibrate", *map(str, args)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _assert_refused(code, err, output: Path, words: str):
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vass: error: "), err
    assert words in lines[0], lines[0]
    assert "Traceback" not in err
    assert not output.exists()
    assert not list(output.parent.glob("*.json"))


# -- images ---------------------------------------------------------------------------------

def test_image_to_calib_json_and_figure(capsys, tmp_path, small_grid, small_grid_png,
                                        small_profile):
    camera, scene, _ = small_grid
    out = tmp_path / "calib.json"
    code, stdout, _ = _calibrate(capsys, small_grid_png, "--camera", small_profile, "-o", out,
                                 "--camera-height", camera.pose.height)
    assert code == 0
    assert "intersections" in stdout and "calib.residuals.png" in stdout
    cal = Calibration.load(out)
    fit = cal.fit
    for key in ("rms_px", "max_px", "rms_mm", "max_mm", "n_points", "n_rejected", "refined",
                "warnings", "uncertainties"):
        assert key in fit
    assert cal.grid_spacing == 0.2
    assert fit["source"]["kind"] == "image"
    acc = accuracy_against_camera(cal, camera, lattice_floor_points(scene), LED_HEIGHT)
    # A 960x720 window holds ~70 intersections: the floor bound still holds.
    assert acc.floor_rms < 0.5e-3
    png = cv2.imread(str(tmp_path / "calib.residuals.png"))
    # 16 x 20.5 in at 100 dpi: the fit above, the tape's straightness below
    assert png is not None and png.shape[:2] == (2050, 1600)


def test_no_plot_and_origin_choice(capsys, tmp_path, small_grid_png, small_profile):
    out = tmp_path / "a.json"
    assert _calibrate(capsys, small_grid_png, "--camera", small_profile, "-o", out,
                      "--no-plot", "--quiet")[0] == 0
    assert not (tmp_path / "a.png").exists()
    out_c = tmp_path / "b.json"
    assert _calibrate(capsys, small_grid_png, "--camera", small_profile, "-o", out_c,
                      "--no-plot", "--origin", "centre", "--quiet")[0] == 0
    a, b = Calibration.load(out), Calibration.load(out_c)
    assert b.fit["floor_frame"]["origin"] == "centre"
    # Same camera, frames differing by a lattice translation only: a pixel's floor positions
    # differ by a whole number of cells (to the fit's own precision, micrometres).
    uv = np.array([[480.0, 360.0], [100.0, 650.0]])
    shift = (a.to_floor(uv) - b.to_floor(uv)) / 0.2
    assert np.allclose(shift, np.round(shift), atol=1e-3)
    assert np.allclose(shift[0], shift[1], atol=1e-3)


def test_blank_image_is_refused(capsys, tmp_path):
    path = tmp_path / "blank.png"
    cv2.imwrite(str(path), np.full(FULL_SIZE, 12, np.uint8))
    out = tmp_path / "out" / "calib.json"
    code, _, err = _calibrate(capsys, path, "-o", out)
    _assert_refused(code, err, out, "blank")


def test_saturated_image_is_refused(capsys, tmp_path):
    image = np.full(FULL_SIZE, 255, np.uint8)
    image[::97] = 90
    image[:, ::97] = 90
    path = tmp_path / "white.png"
    cv2.imwrite(str(path), image)
    out = tmp_path / "out" / "calib.json"
    code, _, err = _calibrate(capsys, path, "-o", out)
    _assert_refused(code, err, out, "saturated")


def test_floor_without_grid_is_refused(capsys, tmp_path):
    rng = np.random.default_rng(4)
    texture = cv2.GaussianBlur(rng.normal(0, 1, FULL_SIZE).astype(np.float32), (0, 0), 25)
    floor = 110 + 25 * texture / texture.std() + rng.normal(0, 2.0, FULL_SIZE)
    path = tmp_path / "floor.png"
    cv2.imwrite(str(path), np.clip(floor, 0, 255).astype(np.uint8))
    out = tmp_path / "out" / "calib.json"
    code, _, err = _calibrate(capsys, path, "-o", out)
    assert "no " in err and ("grid" in err or "tape" in err)
    _assert_refused(code, err, out, "no ")


def test_image_of_another_size_than_the_camera_is_refused(capsys, tmp_path, small_grid_png):
    out = tmp_path / "out" / "calib.json"
    code, _, err = _calibrate(capsys, small_grid_png, "-o", out)
    _assert_refused(code, err, out, "960x720")


def test_spacing_in_centimetres_is_refused(capsys, tmp_path, small_grid_png, small_profile):
    out = tmp_path / "out" / "calib.json"
    code, _, err = _calibrate(capsys, small_grid_png, "--camera", small_profile, "-o", out,
                              "--spacing", "20")
    _assert_refused(code, err, out, "spacing")


def test_spacing_that_does_not_match_the_measured_height_is_refused(capsys, tmp_path, small_grid,
                                                                    small_grid_png,
                                                                    small_profile):
    camera, _, _ = small_grid
    out = tmp_path / "out" / "calib.json"
    code, _, err = _calibrate(capsys, small_grid_png, "--camera", small_profile, "-o", out,
                              "--spacing", "0.25", "--camera-height", camera.pose.height)
    _assert_refused(code, err, out, "spacing 0.25 m does not match")


def test_missing_and_unreadable_files_are_refused(capsys, tmp_path):
    out = tmp_path / "out" / "calib.json"
    code, _, err = _calibrate(capsys, tmp_path / "nothing.png", "-o", out)
    _assert_refused(code, err, out, "does not exist")
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not an image at all")
    code, _, err = _calibrate(capsys, junk, "-o", out)
    _assert_refused(code, err, out, "cannot read")


def test_errors_are_one_line_from_the_real_command(tmp_path):
    path = tmp_path / "blank.png"
    cv2.imwrite(str(path), np.zeros(FULL_SIZE, np.uint8))
    result = subprocess.run([sys.executable, "-m", "vass.cli.main", "calibrate", str(path),
                             "-o", str(tmp_path / "calib.json")], capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 2
    assert result.stderr.startswith("vass: error: ") and result.stderr.count("\n") == 1
    assert not (tmp_path / "calib.json").exists()


# -- videos ---------------------------------------------------------------------------------

def _encode(frames: list[np.ndarray], path: Path) -> Path:
    with av.open(str(path), "w") as container:
        stream = container.add_stream("libx264", rate=30)
        stream.width, stream.height = frames[0].shape[1], frames[0].shape[0]
        stream.pix_fmt = "yuv420p"
        stream.options = {"crf": "8", "preset": "ultrafast"}
        for rgb in frames:
            for packet in stream.encode(av.VideoFrame.from_ndarray(rgb, format="rgb24")):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    return path


@pytest.fixture(scope="module")
def grid_video(tmp_path_factory, small_grid):
    """3 dark frames (the LED only), 5 lit frames of the grid with fresh sensor noise each,
    2 dark frames; H.264 at high quality."""
    camera, scene, _ = small_grid
    linear = render_grid_linear(camera, scene)
    rng = np.random.default_rng(21)
    lit = [srgb_encode(add_sensor_noise(linear, rng, scene.full_well, scene.read_noise))
           for _ in LIT_FRAMES]
    dark = []
    for _ in range(5):
        frame = add_sensor_noise(np.full(linear.shape, 0.002, np.float32), rng, 4000.0, 2.5)
        frame[300:306, 400:406] = 0.9  # the LED
        dark.append(srgb_encode(frame))
    frames = dark[:3] + lit + dark[3:]
    folder = tmp_path_factory.mktemp("video")
    return {"path": _encode(frames, folder / "grid.mp4"), "linear": linear, "lit": lit,
            "dark": _encode(dark, folder / "dark.mp4")}


def test_video_lit_frames_are_found_and_averaged(capsys, tmp_path, grid_video, small_grid,
                                                 small_profile):
    camera, scene, _ = small_grid
    out = tmp_path / "calib.json"
    code, stdout, _ = _calibrate(capsys, grid_video["path"], "--camera", small_profile, "-o",
                                 out, "--camera-height", camera.pose.height)
    assert code == 0
    assert "5 lit frames averaged" in stdout
    cal = Calibration.load(out)
    assert cal.fit["source"]["frames"] == LIT_FRAMES
    acc = accuracy_against_camera(cal, camera, lattice_floor_points(scene), LED_HEIGHT)
    assert acc.floor_rms < 0.5e-3  # issue 4's floor bound, through H.264


def test_averaging_lowers_the_noise(grid_video):
    lit = pick_lit_frames(grid_video["path"])
    one = pick_lit_frames(grid_video["path"], frame=LIT_FRAMES[0])
    assert one.frames == [LIT_FRAMES[0]]
    clean = srgb_encode(grid_video["linear"]).mean(axis=2).astype(np.float32) / 255
    # the codec's luma vs our mean of RGB differ by a smooth offset: compare the noise only
    def noise(image):
        diff = image - clean
        return float(np.std(diff - cv2.GaussianBlur(diff, (0, 0), 8)))
    # 5 frames of independent noise: 1/sqrt(5) = 0.45 of one frame's; H.264 leaves part of
    # its quantisation common to all frames of a static scene, so allow 0.75.
    assert noise(lit.image) < 0.75 * noise(one.image)


def test_chosen_frame_and_frame_beyond_the_end(capsys, tmp_path, grid_video, small_profile):
    out = tmp_path / "calib.json"
    code, stdout, _ = _calibrate(capsys, grid_video["path"], "--camera", small_profile, "-o",
                                 out, "--frame", 5, "--no-plot")
    assert code == 0 and json.loads(out.read_text())["fit"]["source"]["frames"] == [5]
    out2 = tmp_path / "out" / "calib.json"
    code, _, err = _calibrate(capsys, grid_video["path"], "--camera", small_profile, "-o",
                              out2, "--frame", 99)
    _assert_refused(code, err, out2, "beyond its end")


def test_video_without_a_lit_frame_is_refused(capsys, tmp_path, grid_video, small_profile):
    out = tmp_path / "out" / "calib.json"
    code, _, err = _calibrate(capsys, grid_video["dark"], "--camera", small_profile, "-o", out)
    _assert_refused(code, err, out, "no lit frame")
