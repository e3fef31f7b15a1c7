"""Sub-pixel centre of a light spot from background-subtracted intensities.

Two estimators of the same quantity, the centre of the light (the mid-exposure position of a
motion-blurred LED, docs/design.md, "Conventions"):

- :func:`weighted_centroid` — the light-weighted mean of the pixel centres of the spot's core: the
  spot's pixels in linear light (:mod:`vass.detection.transfer`) minus the local background and
  a cut at a fraction of the peak, so the glare halo and the floor under it do not weigh.
  Unbiased for any point-symmetric profile, including one whose core is clipped at saturation
  (clipping a symmetric profile keeps it symmetric) and a straight blur streak; its noise
  follows in closed form.  Pixel locking of a clipped core leaves a few hundredths of a pixel.
- :func:`gaussian_fit` — a least-squares fit of an elliptical Gaussian to the unsaturated pixels
  in linear light, weighted by their noise (saturated ones carry only a lower bound, so they are
  left out).  Optimal for a Gaussian spot and white noise, biased when the profile is not
  Gaussian (a long streak, a glare halo, a defocused disc).

``benchmarks/bench_track.py`` and ``tests/detection/test_detection.py`` measure both on blurred,
saturated and compressed spots.  The default centre is the band-pass one of
:mod:`vass.detection.bandpass`, which starts from the weighted centroid (``docs/tracking.md``).

Pixel convention: OpenCV's, the centre of the top-left pixel is (0, 0).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

CENTROID_METHODS = ("weighted", "gaussian", "bandpass")


@dataclass(frozen=True)
class Spot:
    """A measured light spot.

    Attributes
    ----------
    u, v
        Centre (px, full-frame coordinates).
    flux
        Background-subtracted sum of the spot's pixels (DN px).
    peak
        Brightest pixel above the background (DN).
    area
        Pixels above the detection threshold.
    saturated
        Pixels at or above the saturation level.
    background
        Local background level (DN).
    sigma_u, sigma_v
        Standard deviation of the centre from the pixel noise (px).
    radius
        RMS radius of the light about its centre (px).
    method
        The estimator that gave the centre.
    clipped
        True if the spot's pixels touch the image border (part of it may be outside).
    """

    u: float
    v: float
    flux: float
    peak: float
    area: int
    saturated: int
    background: float
    sigma_u: float
    sigma_v: float
    radius: float
    method: str = "weighted"
    clipped: bool = False


@dataclass(frozen=True)
class SpotPixels:
    """The pixels of one spot, ready for an estimator.

    Attributes
    ----------
    u, v
        Pixel-centre coordinates (px, full frame), 1-D.
    light
        Linear light minus the local background's (fraction of white), 1-D.
    noise
        Standard deviation of each ``light`` value (fraction of white), 1-D.
    saturated
        True where the raw luma is at the saturation level.
    cut
        Light level (above the background) below which a pixel does not weigh in the weighted
        centroid: the spot's core is what is measured, not its glare halo or the floor under it.
    area
        Pixels above the detection threshold.
    background
        Local background level (DN, code value).
    peak
        Brightest raw luma above the background (DN).
    """

    u: np.ndarray
    v: np.ndarray
    light: np.ndarray
    noise: np.ndarray
    saturated: np.ndarray
    cut: float
    area: int
    background: float
    peak: float


def weighted_centroid(pixels: SpotPixels) -> Spot:
    """Intensity-weighted centre of a spot's core, in linear light.

    With weights ``w_i = max(L_i - cut, 0)`` (``L`` the light above the local background) the
    centre is ``c = sum(w_i x_i) / F``, ``F = sum(w_i)``.  Any function of the intensity keeps
    the centre of a point-symmetric spot (still, or uniformly smeared, also under a rolling
    shutter), so the cut costs no bias; it keeps the halo and the floor out.  Independent pixel
    noise ``s_i`` gives ``var(c) = sum over weighing, unsaturated pixels of s_i^2 (x_i - c)^2 /
    F^2`` per axis (a saturated pixel is clipped, not noisy).

    Parameters
    ----------
    pixels
        The spot's pixels (see :class:`SpotPixels`).

    Returns
    -------
    Spot
    """
    w = np.clip(pixels.light - pixels.cut, 0.0, None)
    flux = float(w.sum())
    if not flux > 0:
        raise ValueError("a spot needs light above its cut")
    cu = float(np.dot(w, pixels.u) / flux)
    cv = float(np.dot(w, pixels.v) / flux)
    du = pixels.u - cu
    dv = pixels.v - cv
    noisy = (w > 0) & ~pixels.saturated
    s2 = pixels.noise[noisy] ** 2
    sigma_u = float(np.sqrt(np.sum(s2 * du[noisy] ** 2)) / flux)
    sigma_v = float(np.sqrt(np.sum(s2 * dv[noisy] ** 2)) / flux)
    radius = float(np.sqrt(np.dot(w, du * du + dv * dv) / flux))
    return Spot(u=cu, v=cv, flux=float(np.clip(pixels.light, 0.0, None).sum()),
                peak=pixels.peak, area=pixels.area, saturated=int(pixels.saturated.sum()),
                background=pixels.background, sigma_u=sigma_u, sigma_v=sigma_v,
                radius=max(radius, 0.5), method="weighted")


def gaussian_fit(pixels: SpotPixels) -> Spot:
    """Centre of an elliptical Gaussian fitted to the spot's unsaturated pixels.

    Model: ``A exp(-(a du^2 + 2 b du dv + c dv^2) / 2)`` on the background-subtracted values,
    parameters ``(A, u0, v0, a, b, c)`` (the quadratic form is the inverse covariance), solved by
    Levenberg-Marquardt from the weighted centroid.  Falls back to the weighted centroid when the
    fit does not converge or leaves the spot.

    Parameters
    ----------
    pixels
        The spot's pixels (see :class:`SpotPixels`).

    Returns
    -------
    Spot
        ``sigma_u, sigma_v`` from the fit's covariance (noise of the background).
    """
    from scipy.optimize import least_squares  # heavy import, only when fitting

    start = weighted_centroid(pixels)
    free = ~pixels.saturated & (pixels.noise > 0)
    u, v, y = pixels.u[free], pixels.v[free], pixels.light[free]
    weight = 1.0 / pixels.noise[free]
    if len(y) < 8:
        return start
    r2 = max(start.radius ** 2, 0.25)
    p0 = np.array([max(float(pixels.light.max()), 1e-6), start.u, start.v,
                   1 / r2, 0.0, 1 / r2])

    def residual(p: np.ndarray) -> np.ndarray:
        du, dv = u - p[1], v - p[2]
        model = p[0] * np.exp(-0.5 * (p[3] * du * du + 2 * p[4] * du * dv + p[5] * dv * dv))
        return (model - y) * weight

    def jacobian(p: np.ndarray) -> np.ndarray:
        du, dv = u - p[1], v - p[2]
        g = np.exp(-0.5 * (p[3] * du * du + 2 * p[4] * du * dv + p[5] * dv * dv))
        ag = p[0] * g
        return np.stack([g, ag * (p[3] * du + p[4] * dv), ag * (p[4] * du + p[5] * dv),
                         -0.5 * ag * du * du, -ag * du * dv, -0.5 * ag * dv * dv],
                        axis=1) * weight[:, None]

    try:
        fit = least_squares(residual, p0, jac=jacobian, method="lm", max_nfev=60)
    except (ValueError, np.linalg.LinAlgError):
        return start
    p = fit.x
    positive_definite = p[3] > 0 and p[5] > 0 and p[3] * p[5] > p[4] ** 2
    moved = np.hypot(p[1] - start.u, p[2] - start.v)
    if not (fit.success and positive_definite and moved < max(2 * start.radius, 1.0)):
        return start
    try:  # residuals are in units of each pixel's noise: the covariance is (J^T J)^-1
        cov = np.linalg.inv(fit.jac.T @ fit.jac)
        sigma_u, sigma_v = float(np.sqrt(cov[1, 1])), float(np.sqrt(cov[2, 2]))
    except np.linalg.LinAlgError:
        sigma_u, sigma_v = start.sigma_u, start.sigma_v
    return replace(start, u=float(p[1]), v=float(p[2]), sigma_u=sigma_u, sigma_v=sigma_v,
                   method="gaussian")


def measure(pixels: SpotPixels, method: str = "weighted") -> Spot:
    """The spot's centre by ``method`` (``"weighted"`` or ``"gaussian"``).

    ``"bandpass"`` needs the frame around the spot, not only its pixels: here it gives the
    weighted centroid, which :func:`vass.detection.spots.find_spots_in_window` then refines
    (:mod:`vass.detection.bandpass`).

    Parameters
    ----------
    pixels
        The spot's pixels (:class:`SpotPixels`).
    method
        ``"weighted"``, ``"gaussian"`` or ``"bandpass"`` (see above).
    """
    if method in ("weighted", "bandpass"):
        return weighted_centroid(pixels)
    if method == "gaussian":
        return gaussian_fit(pixels)
    raise ValueError(f"unknown centroid method {method!r}; use one of {CENTROID_METHODS}")
