"""The marker file checked against the measured spacing (vass.markers.spacing_check), on
synthetic measurements made by the exact central projection it inverts to first order."""

from __future__ import annotations

import numpy as np
import pytest

from vass.markers.spacing_check import SIGNIFICANCE, check_pair, describe_mismatch

#: Camera centre (m, floor frame): 3 m up, off the origin as the default camera is.
CAMERA = np.array([-0.1, -0.1, 3.0])
#: Per-light noise per axis (m): the tracker's at quarter size (0.2 mm).
NOISE = 2e-4
#: The systematic floors the tracker passes at quarter size (m per light; relative scale).
BIAS, SCALE = 2e-4, 0.0


def _measured(true_heights, declared_heights, *, spacing=0.25, seed=0, frames=400,
              across=True):
    """Two lights driven across the view (or round the nadir: ``across`` False), each seen
    where its ray meets the plane of its declared height, plus noise; (T, 2) twice."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, frames)
    if across:  # a straight pass along x through the view, heading along x
        centre = np.stack([-1.5 + 3.0 * t, np.full(frames, 0.3)], axis=1)
        heading = np.zeros(frames)
    else:  # a circle about the nadir, heading tangential
        a = 2 * np.pi * t
        centre = CAMERA[:2] + 1.0 * np.stack([np.cos(a), np.sin(a)], axis=1)
        heading = a + np.pi / 2
    u = np.stack([np.cos(heading), np.sin(heading)], axis=1)
    out = []
    for sign, h_true, h_file in zip((1, -1), true_heights, declared_heights, strict=True):
        p = centre + sign * spacing / 2 * u
        s = (CAMERA[2] - h_file) / (CAMERA[2] - h_true)
        seen = CAMERA[:2] + s * (p - CAMERA[:2])
        out.append(seen + rng.normal(0.0, NOISE, seen.shape))
    return out


def _check(xy, declared=0.25, heights=(0.30, 0.30)):
    return check_pair(*xy, declared, heights, CAMERA, centroid_bias_m=BIAS, scale_sigma=SCALE)


def test_a_right_marker_file_agrees_on_every_noise_draw():
    # 5 sigma: a false alarm on fewer than one in a million draws; 30 draws must all agree
    for seed in range(30):
        check = _check(_measured((0.30, 0.30), (0.30, 0.30), seed=seed))
        assert check.agrees is True, check


def test_a_spacing_typed_wrong_is_found_with_both_readings():
    check = _check(_measured((0.30, 0.30), (0.30, 0.30)), declared=0.27)
    assert check.agrees is False
    # the mean of 400 frames of 0.28 mm noise is good to ~0.02 mm: 0.1 mm is five of those
    assert check.measured_m == pytest.approx(0.25, abs=1e-4)
    text = describe_mismatch("alpha", check)
    assert "0.2700 m" in text and "either the spacing" in text


def test_a_common_height_error_gives_the_height_that_explains_it():
    check = _check(_measured((0.30, 0.30), (0.331, 0.331)), heights=(0.331, 0.331))
    assert check.agrees is False
    # a's sigma is the 0.28 mm bias floor: (3 - 0.3) m x 0.28 / 250 = 3 mm of height; 2 of them
    assert check.height_if_spacing_right_m == pytest.approx(0.30, abs=0.006)


def test_one_light_at_another_height_shows_in_the_parallax_slope():
    check = _check(_measured((0.30, 0.30), (0.331, 0.30)), heights=(0.331, 0.30))
    assert check.agrees is False
    assert abs(check.slope) > SIGNIFICANCE * check.slope_sigma
    # the file says light 0 is 31 mm higher than it is: it is 31 mm lower, relative to light 1;
    # the first-order model and the noise leave ~1 mm
    assert check.relative_height_error_m == pytest.approx(-0.031, abs=0.002)
    assert "light 0 sat 31 mm lower" in describe_mismatch("alpha", check)


def test_round_the_nadir_the_slope_cannot_be_measured_and_says_so():
    """A robot circling the nadir keeps its axis across the nadir's direction (g ~ 0): a
    relative height error is not observable in the slope, and its sigma says so -- larger than
    the 1.1 % slope of a light 31 mm off, where the straight pass pins it to ~0.03 %."""
    around = _check(_measured((0.30, 0.30), (0.30, 0.30), across=False))
    across = _check(_measured((0.30, 0.30), (0.30, 0.30)))
    assert around.agrees is True
    assert around.slope_sigma > 0.011
    assert across.slope_sigma < 0.001


def test_too_few_frames_give_no_verdict():
    xy = _measured((0.30, 0.30), (0.30, 0.30), frames=10)
    assert _check(xy).agrees is None
