"""Detection: dark level and threshold, spots in a window and in the frame, sub-pixel centres."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import erf

from vass.detection import (
    DetectionConfig,
    auto_threshold,
    dark_level,
    find_spots,
    find_spots_in_window,
    frame_levels,
)
from vass.detection.threshold import DarkLevel, grouped_quantiles, robust_level


def _pixel_gaussian(shape, centre, sigma, amplitude):
    """A Gaussian spot integrated over each pixel's square (what a sensor records), peak
    ``amplitude`` for an unpixelated spot.  Its pixel-centre centroid is exactly ``centre``: the
    box filter's spectrum vanishes at every non-zero integer frequency."""
    h, w = shape
    u = np.arange(w)
    v = np.arange(h)

    def integrated(x, c):
        s = sigma * np.sqrt(2.0)
        return 0.5 * (erf((x + 0.5 - c) / s) - erf((x - 0.5 - c) / s))

    return amplitude * 2 * np.pi * sigma ** 2 * np.outer(integrated(v, centre[1]),
                                                         integrated(u, centre[0]))


def _srgb_encode(linear):
    linear = np.clip(linear, 0.0, 1.0)
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)


def _frame(spots=(), shape=(240, 320), background=16.0, noise=1.5, seed=0, clip=255,
           srgb=False):
    """A full-range 8-bit frame.  Light is in DN of 255; with ``srgb`` it is written through
    the sRGB curve, as a camera does (then ``background`` is a code value)."""
    rng = np.random.default_rng(seed)
    light = np.zeros(shape)
    for centre, sigma, amplitude in spots:
        light += _pixel_gaussian(shape, centre, sigma, amplitude)
    if srgb:
        floor = float(np.interp(background / 255, _srgb_encode(np.linspace(0, 1, 4097)),
                                np.linspace(0, 1, 4097)))
        image = 255.0 * _srgb_encode(floor + light / 255.0)
    else:
        image = background + light
    if noise:
        image = image + rng.normal(0.0, noise, shape)
    return np.clip(np.round(image), 0, clip).astype(np.uint8)


def test_grouped_quantiles_recover_the_noise_of_integer_samples():
    rng = np.random.default_rng(0)
    for sigma, tolerance in ((0.8, 0.12), (1.2, 0.10), (1.5, 0.10), (2.0, 0.03), (3.5, 0.03)):
        for mean in (30.0, 30.3, 30.5):
            values = np.round(mean + rng.normal(0.0, sigma, 200_000)).astype(np.int64)
            level, spread = robust_level(values)
            # Rounding adds 1/12 DN^2 of variance; a plain integer MAD is off by up to 30 %.
            # Interpolating inside a code assumes a flat density across it, which is coarse
            # when the noise spans one or two codes: measured within 7 % for 0.8-1.5 DN
            # (depending on where the mean falls in its code), 2 % from 2 DN on.
            assert spread == pytest.approx(np.sqrt(sigma ** 2 + 1 / 12), rel=tolerance)
            assert level == pytest.approx(mean, abs=0.03)
    values = np.array([3, 1, 2, 2, 9])
    # Sorted 1 2 2 3 9: the median is 2.5 samples in; code 2 ([1.5, 2.5)) holds samples 2 and
    # 3, so 1.5 samples into its two: 1.5 + 0.75.
    assert grouped_quantiles(values, (0.5,))[0] == pytest.approx(2.25)


def test_dark_level_ignores_bright_spots_and_matches_the_full_frame():
    spots = [((40.0 + 25 * k, 60.0 + 13 * k), 2.0, 250.0) for k in range(10)]
    image = _frame(spots, shape=(360, 640), noise=1.5)
    dark = dark_level(image, stride=16)
    # Background pixels are round(16 + N(0, 1.5)); 20 of the 880 samples may fall on spots.
    # The median of 880 samples scatters by 1.25 sigma / sqrt(880) = 0.06 DN; the spread by
    # ~3 %.
    assert dark.level == pytest.approx(16.0, abs=0.2)
    assert dark.noise == pytest.approx(np.sqrt(1.5 ** 2 + 1 / 12), rel=0.12)
    assert dark.samples == len(range(8, 360, 16)) * len(range(8, 640, 16))


def test_threshold_is_k_sigma_above_the_dark_level_with_a_floor():
    assert auto_threshold(DarkLevel(16.0, 3.0, 100), k_sigma=6, min_contrast=12) == 34.0
    # Compression can flatten the noise to nothing: the floor keeps ringing out.
    assert auto_threshold(DarkLevel(16.0, 0.29, 100), k_sigma=6, min_contrast=12) == 28.0
    levels = frame_levels(_frame(), DetectionConfig(threshold=50.0))
    assert levels.threshold == 50.0 and levels.saturation == 254.0
    assert frame_levels(_frame(), DetectionConfig(), full_range=False).saturation == 234.0


@pytest.mark.parametrize("method", ["weighted", "gaussian", "bandpass"])
@pytest.mark.parametrize("amplitude", [200.0, 2000.0])  # unsaturated, and clipped at 255
@pytest.mark.parametrize("plain", [True, False])  # linear weights / the default core in sRGB
def test_centre_is_unbiased_at_any_subpixel_position(method, amplitude, plain):
    config = (DetectionConfig(method=method, transfer="linear", core_fraction=0.0) if plain
              else DetectionConfig(method=method))
    errors = []
    for du in np.linspace(0, 1, 7, endpoint=False):
        for dv in np.linspace(0, 1, 7, endpoint=False):
            centre = (150.0 + du, 100.0 + dv)
            image = _frame([(centre, 1.3, amplitude)], noise=0.0, srgb=not plain)
            levels = frame_levels(image, config)
            spots, _ = find_spots_in_window(image, levels, config, (120, 70, 180, 130))
            assert len(spots) == 1
            errors.append((spots[0].u - centre[0], spots[0].v - centre[1]))
            if amplitude > 255:
                assert spots[0].saturated > 0
    errors = np.abs(np.array(errors))
    # Noise-free but quantised to integers: rounding (+-0.5 DN, 0.29 DN RMS per pixel) moves
    # the centroid by ~0.29 sqrt(sum (x - c)^2) / flux ~ 0.002 px; 0.01 px is 5 times that,
    # the bound for weights linear in the light.  Measured exceptions, both pixel locking (a
    # non-linear function of a sampled profile is no longer band-limited, so its samples
    # alias): an 8x saturated spot of sigma 1.3 px has a flat top with sharp edges (up to
    # 0.024 px for linear weights; the fit leaves the clipped pixels out), and the default's
    # 10 % core cut reshapes the profile (0.016 px unsaturated, 0.019 px saturated).  The
    # band-pass centre on the same spots: 0.009 and 0.007 px unsaturated, 0.015 px saturated
    # through the sRGB curve (what a camera writes), but 0.040 px on the flat-topped saturated
    # spot in linear code values: its sharp edges survive the 1 px smoothing and lock.
    bound = 0.01
    if method == "weighted" and amplitude > 255:
        bound = 0.03
    elif method == "bandpass" and amplitude > 255 and plain:
        bound = 0.05
    elif not plain:
        bound = 0.02
    assert errors.max() < bound


@pytest.mark.parametrize("method", ["weighted", "gaussian", "bandpass"])
def test_predicted_centre_noise_matches_the_scatter(method):
    config = DetectionConfig(method=method)
    centre = (160.4, 120.7)
    estimates, sigmas = [], []
    for seed in range(300):
        image = _frame([(centre, 1.5, 120.0)], noise=2.0, seed=seed)
        levels = frame_levels(image, config)
        spots, _ = find_spots_in_window(image, levels, config, (130, 90, 190, 150))
        estimates.append((spots[0].u, spots[0].v))
        sigmas.append((spots[0].sigma_u, spots[0].sigma_v))
    scatter = np.std(np.array(estimates), axis=0)
    predicted = np.mean(np.array(sigmas), axis=0)
    bias = np.abs(np.mean(estimates, axis=0) - centre)
    # The standard deviation of a standard deviation from 300 samples is 1/sqrt(600) = 4 %;
    # the predicted noise (white pixel noise through the estimator) must agree within 20 %.
    assert np.all(np.abs(scatter / predicted - 1) < 0.2), (scatter, predicted)
    if method == "bandpass":
        # Clipping the band-passed noise at zero is not linear: a deterministic offset of
        # 0.004-0.005 px here (a quarter of the noise), within the noise-free bound above.
        assert np.all(bias < 0.01), bias
    else:
        assert np.all(bias < 4 * scatter / np.sqrt(300))


def test_full_frame_search_finds_every_spot_brightest_first():
    spots = [((50.3, 40.2), 1.5, 90.0), ((250.8, 200.1), 2.0, 240.0), ((160.0, 120.0), 1.2, 60.0)]
    image = _frame(spots, noise=1.5)
    config = DetectionConfig()
    found, lit = find_spots(image, frame_levels(image, config), config)
    assert not lit and len(found) == 3
    assert [round(s.u) for s in found] == [251, 50, 160]  # by flux: 2.0 px spot first
    for spot in found:
        truth = min(spots, key=lambda s: np.hypot(s[0][0] - spot.u, s[0][1] - spot.v))[0]
        assert np.hypot(spot.u - truth[0], spot.v - truth[1]) < 0.1


def test_single_hot_pixels_are_not_spots():
    image = _frame(noise=1.0)
    image[50, 60] = 200
    image[100, 100] = 180
    config = DetectionConfig()
    found, _ = find_spots(image, frame_levels(image, config), config)
    assert found == []


def test_a_lit_frame_is_reported_not_searched():
    config = DetectionConfig()
    lit_room = _frame(background=120.0, noise=8.0)  # lights on: the floor is bright
    assert frame_levels(lit_room, config).lit
    assert find_spots(lit_room, frame_levels(lit_room, config), config) == ([], True)
    lamp = _frame(noise=1.0)
    lamp[:, :100] = 200  # a lit third of the frame: the median is still dark, not the 95th
    levels = frame_levels(lamp, config)
    assert levels.dark.level < 20 and levels.lit
    assert find_spots(lamp, levels, config) == ([], True)
    patch = _frame(noise=1.0)
    patch[:, :20] = 200  # 8 % of the frame lit (> 5 %): too many bright pixels for lights
    assert find_spots(patch, frame_levels(patch, config), config) == ([], True)
    assert not frame_levels(_frame(noise=1.5), config).lit


def test_window_reports_spots_cut_by_its_edge_and_spots_clipped_by_the_image():
    image = _frame([((150.0, 100.0), 2.0, 200.0), ((1.0, 120.0), 2.0, 200.0)], noise=1.0)
    config = DetectionConfig()
    levels = frame_levels(image, config)
    inside, cut = find_spots_in_window(image, levels, config, (120, 70, 180, 130))
    assert len(inside) == 1 and not cut and not inside[0].clipped
    _, cut = find_spots_in_window(image, levels, config, (150, 70, 200, 130))
    assert cut
    edge, cut = find_spots_in_window(image, levels, config, (0, 100, 30, 140))
    assert len(edge) == 1 and not cut and edge[0].clipped


def test_motion_blurred_streak_centre_is_its_middle():
    # A spot moving 6 px during the exposure (0.25 m/s at 2 mm/px over 33 ms is ~4 px).
    start, end = np.array([140.2, 101.3]), np.array([146.0, 103.9])
    image = np.full((240, 320), 16.0)
    for f in (np.arange(24) + 0.5) / 24:
        image += _pixel_gaussian(image.shape, start + f * (end - start), 1.4, 400.0) / 24
    image = np.clip(np.round(image), 0, 255).astype(np.uint8)
    middle = (start + end) / 2
    for method in ("weighted", "gaussian", "bandpass"):
        config = DetectionConfig(method=method)
        spots, _ = find_spots_in_window(image, frame_levels(image, config), config,
                                        (110, 70, 180, 140))
        # Both estimators are symmetric and the streak is point-symmetric about its middle;
        # quantisation noise as in the sub-pixel test (0.01 px).
        assert np.hypot(spots[0].u - middle[0], spots[0].v - middle[1]) < 0.01, method


def test_bandpass_keeps_the_core_centre_where_its_window_would_see_another_light_or_the_edge():
    config = DetectionConfig(method="bandpass")
    alone = _frame([((150.3, 100.6), 1.5, 200.0)], noise=1.0)
    spots, _ = find_spots_in_window(alone, frame_levels(alone, config), config,
                                    (120, 70, 180, 130))
    assert spots[0].method == "bandpass"
    # a second light 10 px away: inside the 2 x 7 px the band-pass reaches
    pair = _frame([((150.3, 100.6), 1.5, 200.0), ((160.3, 100.6), 1.5, 120.0)], noise=1.0)
    spots, _ = find_spots_in_window(pair, frame_levels(pair, config), config,
                                    (120, 70, 190, 130))
    assert [s.method for s in spots] == ["weighted", "weighted"]
    # 12 px from the image's edge: the 21 px window would leave the frame
    edge = _frame([((12.4, 100.6), 1.5, 200.0)], noise=1.0)
    spots, _ = find_spots_in_window(edge, frame_levels(edge, config), config, (0, 70, 40, 130))
    assert spots[0].method == "weighted"
    assert np.hypot(spots[0].u - 12.4, spots[0].v - 100.6) < 0.1
