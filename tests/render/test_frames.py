"""Frame composition: noise statistics, determinism, the 4:2:0 planes, static distractors."""

import numpy as np
import pytest

from sim.render.dark_room import DarkRoom, SecondLight, render_background
from sim.render.frames import FrameComposer, LedEvents
from sim.render.grid import GridScene
from sim.render.led import LedModel
from sim.render.noise import SCALE, NoiseBank
from sim.render.placement import crop_camera
from sim.render.timing import VideoClock
from sim.render.truth import LedPath
from sim.render.yuv import rgb_to_ycbcr, transfer, ycbcr_to_rgb

FLOOR = GridScene()


def _parked(xyz) -> LedPath:
    xyz = np.asarray(xyz, float)
    return LedPath(t=np.array([0.0, 100.0]), led=np.array([xyz, xyz]), pose=np.zeros((2, 3)))


@pytest.fixture(scope="module")
def crop(gopro_camera):
    # a 256 x 256 window near the image centre (whole-image rays, a fraction of the cost)
    return crop_camera(gopro_camera, 1224, 632, 256, 256)


def _composer(camera, room, path, seed=0):
    background = render_background(camera, room, FLOOR)
    return FrameComposer(camera, background, room, LedModel(), path, VideoClock(), LedEvents(),
                         seed)


def test_background_noise_has_the_sensor_model_sigma_and_is_fresh_each_frame(crop):
    far_away = _parked((10.0, 10.0, 0.3))  # no LED in this window
    composer = _composer(crop, DarkRoom(), far_away)
    bg = composer.background
    frames = [composer.compose(n)[:256].astype(float) - bg.y for n in range(4)]
    residual = np.stack(frames)
    # rounding to integers adds a uniform error of variance 1/12 to the Gaussian noise
    expected = np.sqrt(np.mean(bg.sigma_y**2) + 1 / 12)
    assert residual.std() == pytest.approx(expected, rel=0.02)  # 2.6e5 samples: 0.3 % error
    assert abs(residual.mean()) < 0.02
    # the sigma map is the sensor's shot and read noise carried into Y' code values: derived
    # here independently, per channel, by finite differences of the encoding chain
    room = DarkRoom()
    pixels = bg.linear.reshape(-1, 3)[::997].astype(float)
    step = 1e-7
    slopes = []
    for channel in range(3):
        up, down = pixels.copy(), pixels.copy()
        up[:, channel] += step
        down[:, channel] -= step
        slopes.append((rgb_to_ycbcr(transfer(up))[0] - rgb_to_ycbcr(transfer(down))[0])
                      / (2 * step))
    sigma_linear = np.sqrt(np.maximum(pixels, 0) * room.full_well
                           + room.read_noise**2) / room.full_well
    derived = np.sqrt(np.sum((np.array(slopes).T * sigma_linear) ** 2, axis=1))
    np.testing.assert_allclose(bg.sigma_y.reshape(-1)[::997], derived, rtol=1e-3)
    # consecutive frames are independent draws: correlation within 3 / sqrt(65536) of zero
    for a, b in zip(frames[:-1], frames[1:], strict=True):
        assert abs(np.corrcoef(a.ravel(), b.ravel())[0, 1]) < 0.012
    # the same frame twice is the same frame
    assert np.array_equal(composer.compose(2), composer.compose(2))


def test_noise_fields_are_unit_gaussian_and_taken_in_turn():
    rng = np.random.default_rng(5)
    bank = NoiseBank.draw(200, 300, rng, banks=4, pad=64)
    windows = [bank.window(n, np.random.default_rng(n)).astype(float) / SCALE for n in range(8)]
    values = np.stack(windows[:4])
    # truncation at 127 / 32 = 3.97 sigma removes 7e-5 of the variance; int8 rounding adds
    # 1 / (12 * 32^2) = 8e-5: both far below the 0.3 % sampling error of 2.4e5 samples
    assert values.std() == pytest.approx(1.0, rel=0.01)
    assert abs(values.mean()) < 0.01
    assert np.abs(values).max() <= 127 / SCALE
    for a, b in zip(windows[:-1], windows[1:], strict=True):  # never the same field twice
        assert abs(np.corrcoef(a.ravel(), b.ravel())[0, 1]) < 0.02


def test_noise_free_frames_are_the_background_but_for_the_led(crop, gopro_camera):
    centre = crop.to_plane(np.array([[128.0, 128.0]]), 0.3)[0]
    composer = _composer(crop, DarkRoom(noise=False), _parked(centre))
    frame = composer.compose(0)
    bg_y = np.clip(np.rint(composer.background.y), 0, 255)
    y = frame[:256].astype(float)
    changed = np.argwhere(y != bg_y)
    assert y.max() >= 234  # the LED saturates
    # only the LED's neighbourhood (core and halo, < 28 px) changes
    assert np.abs(changed - 128).max() < 30


def test_white_is_neutral_and_a_coloured_light_shows_in_chroma(crop):
    y, cb, cr = rgb_to_ycbcr(np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]))
    assert np.allclose(y, [235, 16]) and np.allclose(cb, 128) and np.allclose(cr, 128)
    rgb = np.random.default_rng(0).uniform(0, 1, (50, 3))
    assert np.allclose(ycbcr_to_rgb(*rgb_to_ycbcr(rgb)), rgb, atol=1e-12)
    here = crop.to_plane(np.array([[64.0, 64.0]]), 0.05)[0]
    blue = SecondLight(x=here[0], y=here[1], z=0.05)
    room = DarkRoom(noise=False, second_light=blue)
    bg = render_background(crop, room, FLOOR)
    assert bg.cb[32, 32] > 150  # the blue status light, at half resolution
    assert abs(bg.cb[100, 100] - 128) < 2  # the grey floor
    assert transfer(np.array([2.0]))[0] == pytest.approx(1.0, abs=1e-12)  # the sensor clips
