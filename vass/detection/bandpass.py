"""Band-pass centre of a light spot: Crocker and Grier's estimator, on code values.

Crocker & Grier (1996, J. Colloid Interface Sci. 179, 298) locate particles by smoothing the
image with a Gaussian of about one pixel (to suppress pixel noise and the sampling's sharp
steps), subtracting a box mean of the feature's size (the local background, tape and floor
included), and taking the centroid of what is left in a disc around the estimate, re-centred
until it settles.  On the renderer's 2.7K footage this is ~20 % more precise than the weighted
centroid of the thresholded core (``docs/tracking.md``): the smoothing interpolates between
pixels, so the clipped core locks less to the pixel grid, and the disc is a support symmetric
about the centre, not the pixelated outline of a threshold.

The disc has a soft edge (each pixel weighs by the part of it inside radius + 0.5 px, linearly),
so the estimate moves continuously with the spot.  Its noise follows by linear propagation:
the centre is a ratio of sums of the filtered image, the filter is linear, so
``d c / d I = K (m (x - c) / F)`` with ``K`` the (symmetric) band-pass filter, ``m`` the
disc's weights where the filtered image is positive and ``F`` their total; each pixel's noise
(the frame's, in code values; none where it is clipped) enters through it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np


@dataclass(frozen=True)
class BandpassCentre:
    """A spot's band-pass centre and its standard deviation from the pixel noise.

    Attributes
    ----------
    u, v
        The centre in the full frame (px).
    sigma_u, sigma_v
        Its standard deviation from the pixel noise (px).
    """

    u: float
    v: float
    sigma_u: float
    sigma_v: float


@lru_cache(maxsize=16)
def _pixel_grid(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Column and row coordinates of a (size, size) window (read-only: shared by calls)."""
    axis = np.arange(size, dtype=np.float64)
    xx, yy = np.meshgrid(axis, axis)
    xx.flags.writeable = yy.flags.writeable = False
    return xx, yy


def bandpass_filter(window: np.ndarray, radius: int, smoothing: float) -> np.ndarray:
    """Gaussian of ``smoothing`` px minus the (2 radius + 1) box mean (linear: not clipped)."""
    window = window.astype(np.float32, copy=False)
    size = 2 * radius + 1
    return cv2.GaussianBlur(window, (0, 0), smoothing) - cv2.blur(window, (size, size))


def bandpass_centre(luma: np.ndarray, u: float, v: float, noise: float,
                    saturation: float, radius: int = 7, smoothing: float = 1.0,
                    iterations: int = 20, tolerance: float = 1e-4) -> BandpassCentre | None:
    """Refine a spot's centre from a first estimate ``(u, v)``.

    Parameters
    ----------
    luma
        (H, W) luma of the frame (code values).
    u, v
        First estimate of the centre (px), e.g. the weighted centroid.
    noise
        Standard deviation of one pixel (DN), for the centre's uncertainty.
    saturation
        Luma at which a pixel is clipped (DN): clipped pixels carry no noise.
    radius
        Radius of the disc and half-size of the background box (px); the spot, blur streak
        included, should fit inside.
    smoothing
        Standard deviation of the smoothing Gaussian (px).
    iterations, tolerance
        Re-centring stops after this many steps or when a step is below ``tolerance`` (px).

    Returns
    -------
    BandpassCentre or None
        None when the window (3 radius around the estimate) leaves the frame, nothing of the
        spot survives the band-pass, or the centre wanders off by more than ``radius``.
    """
    half = 3 * radius
    iu, iv = int(round(u)), int(round(v))
    height, width = luma.shape
    if iu - half < 0 or iv - half < 0 or iu + half >= width or iv + half >= height:
        return None
    raw = luma[iv - half:iv + half + 1, iu - half:iu + half + 1]
    filtered = np.maximum(bandpass_filter(raw, radius, smoothing), 0.0)
    xx, yy = _pixel_grid(2 * half + 1)
    start_u, start_v = cu, cv = u - (iu - half), v - (iv - half)
    size = 2 * half + 1
    for _ in range(max(1, iterations)):
        # the disc's weights vanish beyond radius + 0.5 of the centre: sum over its box only
        r0 = max(0, int(np.floor(cv - radius - 1.5)))
        r1 = min(size, int(np.ceil(cv + radius + 1.5)) + 1)
        c0 = max(0, int(np.floor(cu - radius - 1.5)))
        c1 = min(size, int(np.ceil(cu + radius + 1.5)) + 1)
        bx, by = xx[r0:r1, c0:c1], yy[r0:r1, c0:c1]
        box_mask = np.clip(radius + 0.5 - np.hypot(bx - cu, by - cv), 0.0, 1.0)
        weights = filtered[r0:r1, c0:c1] * box_mask
        flux = float(weights.sum())
        if not flux > 0:
            return None
        nu, nv = float((weights * bx).sum() / flux), float((weights * by).sum() / flux)
        step = np.hypot(nu - cu, nv - cv)
        cu, cv = nu, nv
        if step < tolerance:
            break
    if np.hypot(cu - start_u, cv - start_v) > radius:
        return None
    # the last step's mask and flux: the derivative at the fixed point
    mask = np.zeros_like(filtered, dtype=np.float64)
    mask[r0:r1, c0:c1] = box_mask
    active = (mask * (filtered > 0)).astype(np.float32)
    pixel_noise = np.where(raw >= saturation, 0.0, noise)
    sigmas = []
    for offset in (xx - cu, yy - cv):
        # the band-pass is symmetric and the disc lies far inside the window: its adjoint is
        # the same filter
        gradient = bandpass_filter(active * offset.astype(np.float32) / flux, radius, smoothing)
        sigmas.append(float(np.sqrt(np.sum((gradient * pixel_noise) ** 2))))
    return BandpassCentre(u=cu + iu - half, v=cv + iv - half, sigma_u=sigmas[0],
                          sigma_v=sigmas[1])
