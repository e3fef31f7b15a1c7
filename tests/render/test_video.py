"""Full-size footage: stream facts, the truth's exactness, and what a tracker can get from it."""

import json
from fractions import Fraction

import av
import cv2
import numpy as np
import pytest

from calib import Calibration
from sim.render.dark_room import render_background
from sim.render.led import LedModel
from sim.render.truth import read_truth


def test_stream_is_gopro_like_h264_read_back_by_pyav_and_opencv(noisy_clip):
    video = noisy_clip["result"].video
    frames = noisy_clip["result"].frames
    assert frames == 17  # 0.6 s of 30000/1001 fps: frames 0..16 end within it
    with av.open(str(video)) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264"
        assert stream.codec_context.profile == "High"
        assert (stream.width, stream.height) == (2704, 1520)
        assert stream.average_rate == Fraction(30000, 1001)
        assert stream.codec_context.pix_fmt == "yuv420p"
        times = [f.pts * f.time_base for f in container.decode(video=0)]
    assert len(times) == frames
    assert times == [Fraction(1001, 30000) * n for n in range(frames)]  # exact timestamps
    capture = cv2.VideoCapture(str(video))
    try:
        assert capture.isOpened()
        assert int(capture.get(cv2.CAP_PROP_FRAME_WIDTH)) == 2704
        assert int(capture.get(cv2.CAP_PROP_FRAME_HEIGHT)) == 1520
        assert capture.get(cv2.CAP_PROP_FPS) == pytest.approx(30000 / 1001, abs=1e-6)
        assert int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) == frames
        decoded = 0
        while True:
            ok, image = capture.read()
            if not ok:
                break
            assert image.shape == (1520, 2704, 3)
            decoded += 1
        assert decoded == frames
    finally:
        capture.release()


def test_side_files_record_the_truth_and_the_options(noisy_clip, gopro_camera):
    folder = noisy_clip["dir"]
    record = json.loads((folder / "render.json").read_text())
    assert record["fps"] == "30000/1001"
    assert record["frames"] == noisy_clip["result"].frames
    assert record["clock_offset_s"] == noisy_clip["options"].clock.offset
    size_bits = 8 * (folder / "video.mp4").stat().st_size
    assert record["bitrate_bps"] == pytest.approx(size_bits * 30000 / 1001 / record["frames"])
    assert record["options"]["encoder"]["maxrate"] == 60_000_000
    calibration = Calibration.load(folder / "camera.json")
    assert calibration.fit is None and calibration.grid_spacing is None
    assert np.allclose(calibration.camera.pose.rotation, gopro_camera.pose.rotation)
    assert calibration.intrinsics.exposure_time == pytest.approx(1001 / 30000)
    truth = noisy_clip["truth"]
    assert list(truth.columns[:5]) == ["frame", "t", "u", "v", "visible"]
    assert truth.visible.all()
    # camera.json maps the LED's true position at its capture time onto truth_px's pixel
    uv = calibration.to_pixel(truth[["led_x", "led_y", "led_z"]].to_numpy())
    assert np.abs(uv - truth[["u", "v"]].to_numpy()).max() < 1e-6
    grid = cv2.imread(str(folder / "grid.png"))
    assert grid.shape == (1520, 2704, 3)


def test_truth_is_the_rows_own_mid_exposure_fixed_point(quiet_clip, circle_run):
    truth = quiet_clip["truth"]
    calibration = Calibration.load(quiet_clip["dir"] / "camera.json")
    intr = calibration.intrinsics
    clock = quiet_clip["options"].clock
    frame_time = truth.frame.to_numpy() * 1001 / 30000
    # t is the frame's time plus the delay to mid-exposure of the row the LED is on ...
    assert np.abs(truth.t - frame_time - intr.capture_delay(truth.v.to_numpy())).max() < 1e-9
    # ... and the LED at that instant (robot time = video time - offset) projects to (u, v)
    path = read_truth(circle_run)
    robot_t = truth.t.to_numpy() - clock.offset
    assert np.abs(truth.robot_t - robot_t).max() < 1e-9
    uv = calibration.to_pixel(path.led_at(robot_t))
    assert np.abs(uv - truth[["u", "v"]].to_numpy()).max() < 1e-6


def _locking_bias(model: LedModel, distance: float, threshold: float) -> float:
    """Worst centroid bias of a still, saturated spot from sampling alone ("pixel locking").

    An independent model of the core: a Gaussian of the LED's sigma and peak at ``distance``,
    integrated over each pixel by 24 x 24 point samples (not the renderer's error functions),
    clipped at full well, weighted as the test's centroid does, at 8 x 8 sub-pixel phases.
    """
    sigma = float(model.spot_sigma(1465.57, distance))
    peak = model.brightness * (1 - model.bloom_fraction) * (3.0 / distance) ** 2
    sub = (np.arange(24) + 0.5) / 24 - 0.5
    half = int(4 * sigma) + 3
    px = np.arange(-half, half + 1)
    xs = (px[:, None] + sub[None, :]).ravel()
    worst = 0.0
    for du in np.linspace(0, 0.5, 8):
        for dv in np.linspace(0, 0.5, 8):
            gx = np.exp(-0.5 * ((xs - du) / sigma) ** 2).reshape(len(px), -1).mean(axis=1)
            gy = np.exp(-0.5 * ((xs - dv) / sigma) ** 2).reshape(len(px), -1).mean(axis=1)
            value = np.minimum(peak * gy[:, None] * gx[None, :], 1.0)
            weight = np.maximum(value - threshold, 0.0)
            cu = (weight.sum(axis=0) * px).sum() / weight.sum()
            cv = (weight.sum(axis=1) * px).sum() / weight.sum()
            worst = max(worst, abs(cu - du), abs(cv - dv))
    return worst


def test_noise_free_centroid_lies_within_0_05_px_of_the_truth(quiet_clip):
    errors = np.abs(quiet_clip["errors"])
    # Error budget of the brightness-weighted centre against the truth, noise-free:
    # - the truth itself: exact fixed point, < 1e-6 px (test above), and the centroid of a
    #   uniformly moving spot under a rolling shutter is that point (test_led);
    # - pixel locking of the clipped core, computed here independently of the renderer;
    #   a still spot at its worst sub-pixel phase is the bound (smearing along the motion
    #   only averages phases), ~0.035 px for the default 10 mm LED;
    # - 8-bit quantisation: +-0.5 code on ~20 core pixels, < 1e-3 px;
    # - H.264: 60 Mbit/s buys a noise-free frame QP ~10, which moved the spot's centre by
    #   < 0.01 px (pre- against post-codec centroids, measured while building the renderer).
    locking = _locking_bias(LedModel(), distance=2.75, threshold=0.1)
    assert locking < 0.04
    assert errors.max() < min(0.05, locking + 0.01)


def test_default_noise_and_compression_keep_the_median_centroid_error_under_0_3_px(noisy_clip):
    radial = np.hypot(*noisy_clip["errors"].T)
    # the bound is 0.3 px; the default scene is far from it: shot noise on a ~20 px core
    # of ~0.5 full well moves its centre by ~0.01-0.05 px, so a third of the bound is asserted
    assert np.median(radial) < 0.1


def test_frames_look_like_a_dark_room(noisy_clip, quiet_clip, gopro_camera):
    y = noisy_clip["luma"][10].astype(float)
    # video-range black is 16: the dim floor sits a few codes above it
    assert 16 < np.median(y) < 30
    # the noise the decoder gives back is the sensor model's (noisy minus noise-free footage of
    # the same scene; + 1/12 for rounding), thinned by H.264: an I-frame (0; GOP 15) keeps it
    # nearly whole, a predicted frame (10) keeps at least 70 % (measured 0.94 and 0.79)
    options = noisy_clip["options"]
    sigma = render_background(gopro_camera, options.room, options.floor).sigma_y
    window = (slice(200, 300), slice(200, 300))
    expected = np.sqrt(np.mean(sigma[window] ** 2) + 1 / 12)
    for frame, lowest in ((0, 0.9), (10, 0.7)):
        noise = (noisy_clip["luma"][frame][window].astype(float)
                 - quiet_clip["luma"][frame][window])
        assert lowest < noise.std() / expected < 1.05, frame
    # the LED saturates (235 is video-range white) over a small core only
    assert y.max() >= 234
    assert (y > 200).sum() < 200
