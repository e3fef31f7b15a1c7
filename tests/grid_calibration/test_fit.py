"""The camera fit on exact synthetic intersections: recovery, honesty of its uncertainties,
outliers, priors, the camera-height constraint, the floor frame's origin, and its errors."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers.grid_setups import GOPRO, UNIT_A

from calib import Camera, Pose
from calib.grid import FitConfig, fit_camera, origin_index
from calib.grid.fit import default_refined
from vass_base import InputError

SPACING = 0.2


def _points(camera: Camera, noise_px: float = 0.0, seed: int = 0):
    """Lattice indices (oriented as the detector gives them) and pixels of a 20 cm grid."""
    i, j = np.meshgrid(np.arange(-16, 17), np.arange(-10, 11))
    ij = np.column_stack([i.ravel(), j.ravel()])
    uv = camera.project(np.column_stack([ij * SPACING, np.zeros(len(ij))]))
    w, h = camera.intrinsics.size
    inside = np.all(np.isfinite(uv), axis=1) & (uv[:, 0] > 5) & (uv[:, 1] > 5) \
        & (uv[:, 0] < w - 6) & (uv[:, 1] < h - 6)
    ij, uv = ij[inside], uv[inside]
    uv = uv + np.random.default_rng(seed).normal(0.0, noise_px, uv.shape)
    return ij - ij.min(axis=0), uv, ij.min(axis=0)


def _camera(intrinsics=GOPRO, height=3.0, tilt_deg=2.0, yaw_deg=8.0):
    return Camera(intrinsics, Pose.looking_down(height, np.radians(tilt_deg), 0.6,
                                                np.radians(yaw_deg), (0.05, -0.03)))


def test_exact_points_give_back_the_camera():
    truth = _camera(UNIT_A)
    ij, uv, shift = _points(truth)
    fit = fit_camera(ij, uv, SPACING, GOPRO, FitConfig(camera_height=truth.pose.height))
    cam = fit.camera
    # Exact data, and the height prior at the true height: the optimum is the truth, up to
    # the solver's tolerance (~1e-8 relative).
    assert abs(cam.intrinsics.fx - truth.intrinsics.fx) < 0.05
    assert abs(cam.intrinsics.cx - truth.intrinsics.cx) < 0.05
    assert abs(cam.pose.height - truth.pose.height) < 1e-4
    assert fit.stats["rms_px"] < 1e-3 and fit.stats["n_rejected"] == 0
    assert fit.stats["refined"] == ["pose", *default_refined(GOPRO)]
    # the floor frame's origin is the lattice point the indices call (0, 0)
    assert np.allclose(cam.to_plane(uv[:1], 0.0)[0, :2], ij[0] * SPACING, atol=1e-6)
    # and every lattice point lands where its index says, to the solver's tolerance: the
    # true camera's floor point shifted by the indices' offset from the detector's corner
    floor = np.column_stack([(ij + shift) * SPACING, np.zeros(len(ij))])
    np.testing.assert_allclose(cam.to_plane(uv, 0.0)[:, :2] + shift * SPACING,
                               floor[:, :2], atol=1e-6)


def _unit_from_the_prior(rng: np.random.Generator, config: FitConfig):
    """A unit drawn from the fit's own prior about the profile (focal lengths, centre and each
    distortion coefficient at their prior standard deviations)."""
    from calib.grid.fit import DISTORTION_NAMES, _corner_sensitivity
    from calib.lens import LensDistortion

    names = DISTORTION_NAMES[GOPRO.distortion.model]
    coeffs = tuple(c + rng.normal() * config.distortion_prior_px / _corner_sensitivity(GOPRO, n)
                   for n, c in zip(names, GOPRO.distortion.coefficients, strict=True))
    return replace(GOPRO, fx=GOPRO.fx * (1 + config.focal_prior * rng.normal()),
                   fy=GOPRO.fy * (1 + config.focal_prior * rng.normal()),
                   cx=GOPRO.cx + config.centre_prior * rng.normal(),
                   cy=GOPRO.cy + config.centre_prior * rng.normal(),
                   distortion=LensDistortion("fisheye", coeffs))


def test_reported_uncertainty_matches_the_errors_of_units_drawn_from_the_prior():
    """The covariance is what the fit claims about its own errors.  For units as different
    from the profile as the prior says they may be, and noisy intersections, the RMS error of
    the fitted height and of positions 0.3 m up must match what the fit predicted."""
    config = FitConfig()
    rng = np.random.default_rng(11)
    raised_xy = np.array([[x, y] for x in (-2.0, -1.0, 0.0, 1.0, 2.0) for y in (-1.2, 0.0, 1.2)])
    height_err, height_sigma, plane_err, plane_sigma = [], [], [], []
    for seed in range(24):
        truth = _camera(_unit_from_the_prior(rng, config), tilt_deg=2.0, yaw_deg=5.0 * seed)
        ij, uv, shift = _points(truth, noise_px=0.02, seed=seed)
        fit = fit_camera(ij, uv, SPACING, GOPRO, config)
        height_err.append(fit.camera.pose.height - truth.pose.height)
        height_sigma.append(fit.stats["uncertainties"]["camera_height_m"])
        raised_uv = truth.project(np.column_stack([raised_xy, np.full(len(raised_xy), 0.3)]))
        est = fit.camera.to_plane(raised_uv, 0.3)[:, :2] + shift * SPACING
        plane_err.append(np.mean(np.sum((est - raised_xy) ** 2, axis=1)))
        plane_sigma.append(fit.stats["predicted_error_mm"]["plane_rms"] / 1000)
    # For a linear-Gaussian model the normalised errors have unit variance, so the RMS of 24 of
    # them is sqrt(chi-square(24) / 24): inside [0.64, 1.38] with 99 % probability.  (The draws
    # are seeded: measured 0.81 for the height, 0.91 for the plane.)
    from scipy.stats import chi2

    low, high = np.sqrt(chi2.ppf([0.005, 0.995], 24) / 24)
    ratio_h = np.sqrt(np.mean((np.array(height_err) / np.array(height_sigma)) ** 2))
    assert low < ratio_h < high
    # The predicted plane error is already an RMS over points: same comparison (each draw's 15
    # points share its calibration error, so 24 degrees of freedom, not 360).
    ratio_plane = np.sqrt(np.mean(plane_err)) / np.sqrt(np.mean(np.square(plane_sigma)))
    assert low < ratio_plane < high


def test_outliers_are_rejected_and_do_not_move_the_fit():
    truth = _camera(GOPRO)
    ij, uv, _ = _points(truth, noise_px=0.01, seed=1)
    clean = fit_camera(ij, uv, SPACING, GOPRO)
    bad = uv.copy()
    picks = np.random.default_rng(2).choice(len(uv), 6, replace=False)
    bad[picks] += np.array([[1.5, -2.0], [0.8, 0.9], [-3.0, 0.2], [0.0, 1.2], [2.5, 2.5],
                            [-0.9, -1.1]])
    fit = fit_camera(ij, bad, SPACING, GOPRO)
    assert fit.stats["n_rejected"] == 6
    assert set(np.flatnonzero(~fit.inliers)) == set(picks)
    # With the six gone the data are the clean data minus six points: the fit moves by a
    # fraction of its own uncertainty (0.01 px noise: sigma_h ~ 1 mm).
    assert abs(fit.camera.pose.height - clean.camera.pose.height) < 0.5e-3


def test_measured_height_pins_the_focal_length_of_a_unit():
    """A unit 1 % off the profile, seen straight down: alone, the grid leaves the height and
    focal length uncertain together; the measured height (1 cm) removes that."""
    truth = _camera(UNIT_A, tilt_deg=0.0)
    ij, uv, _ = _points(truth, noise_px=0.01, seed=3)
    free = fit_camera(ij, uv, SPACING, GOPRO)
    held = fit_camera(ij, uv, SPACING, GOPRO,
                      FitConfig(camera_height=truth.pose.height + 0.01))
    sigma_free = free.stats["uncertainties"]["camera_height_m"]
    sigma_held = held.stats["uncertainties"]["camera_height_m"]
    assert abs(free.stats["focal_height_correlation"]) > 0.99
    assert sigma_held < sigma_free
    assert sigma_held <= 0.01 + 1e-4  # never worse than the measurement it was given
    assert abs(held.camera.pose.height - truth.pose.height) < 0.015


def test_wrong_spacing_is_caught_by_the_measured_height():
    truth = _camera(GOPRO)
    ij, uv, _ = _points(truth, noise_px=0.01)
    with pytest.raises(InputError, match="spacing 0.25 m does not match"):
        fit_camera(ij, uv, 0.25, GOPRO, FitConfig(camera_height=truth.pose.height))


def test_spacing_in_centimetres_is_caught():
    truth = _camera(GOPRO)
    ij, uv, _ = _points(truth)
    with pytest.raises(InputError, match="spacing does not match"):
        fit_camera(ij, uv, 20.0, GOPRO)


def test_refine_lists_are_checked():
    truth = _camera(GOPRO)
    ij, uv, _ = _points(truth)
    with pytest.raises(InputError, match="cannot refine p1"):
        fit_camera(ij, uv, SPACING, GOPRO, FitConfig(refine=("fx", "p1")))
    pose_only = fit_camera(ij, uv, SPACING, GOPRO, FitConfig(refine=()))
    assert pose_only.stats["refined"] == ["pose"]
    assert pose_only.stats["rms_px"] < 1e-3


def test_too_few_points_is_an_input_error():
    truth = _camera(GOPRO)
    ij, uv, _ = _points(truth)
    with pytest.raises(InputError, match="at least 8"):
        fit_camera(ij[:5], uv[:5], SPACING, GOPRO)


def test_few_points_in_a_corner_warn():
    truth = _camera(GOPRO)
    ij, uv, _ = _points(truth, noise_px=0.01)
    corner = (uv[:, 0] < 700) & (uv[:, 1] < 500)
    fit = fit_camera(ij[corner], uv[corner], SPACING, GOPRO)
    text = " ".join(fit.stats["warnings"])
    assert "covers only" in text and "intersections were used" in text


def test_large_residuals_warn():
    """A lens that is not the profile's: a different distortion leaves residuals > 0.5 px."""
    other = replace(GOPRO, distortion=type(GOPRO.distortion)("fisheye", (0.2, 0.1, 0.0, 0.0)))
    truth = _camera(other)
    ij, uv, _ = _points(truth)
    fit = fit_camera(ij, uv, SPACING, GOPRO, FitConfig(refine=("fx", "fy", "cx", "cy")))
    assert fit.stats["rms_px"] > 0.5
    assert any("over 0.5 px" in w for w in fit.stats["warnings"])


@pytest.mark.parametrize(("spec", "expected"), [
    ("bottom-left", (0, 0)), ("top-right", (4, 3)), ("bottom-right", (4, 0)),
    ("top-left", (0, 3)), ("2,1", (2, 1)), ("px:310,95", (3, 3)), ("centre", (2, 2)),
])
def test_origin_choices(spec, expected):
    ij = np.array([(i, j) for i in range(5) for j in range(4)])
    uv = np.column_stack([100.0 * ij[:, 0] + 10, 400.0 - 100.0 * ij[:, 1]])
    assert origin_index(spec, ij, uv, (420, 420)) == expected


def test_bad_origin_is_an_input_error():
    ij = np.array([(0, 0), (1, 0)])
    with pytest.raises(InputError, match="cannot read the origin"):
        origin_index("middle", ij, ij * 1.0, (10, 10))
    with pytest.raises(InputError, match="outside"):
        origin_index("px:50,3", ij, ij * 1.0, (10, 10))
