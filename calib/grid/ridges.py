"""Tape lines as ridges: Hessian eigenvalues, tape polarity and width, crossing response.

A tape line of width ``w`` is a ridge in the image: across it the grey level has a narrow
bump (bright tape on a dark floor) or dip (dark tape).  At the Gaussian scale ``sigma = w / 2``
the scale-normalised second derivative across a box profile is largest (Lindeberg's
normalisation with gamma = 1: ``sigma^2 I''`` peaks at ``w / (2 sigma) = 1``), which gives the
tape's width without knowing the camera's height.  Where two tapes cross both eigenvalues of
the Hessian have the ridge's sign, which no single line, edge or flat area produces: the
smaller of the two in magnitude is the crossing response.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vass_base.errors import InputError

# Candidate Gaussian scales (px of the image they are applied to): tapes 2-16 px wide there.
RIDGE_SCALES = (0.8, 1.1, 1.6, 2.3, 3.2, 4.5, 6.4, 9.0)


@dataclass(frozen=True)
class TapeAppearance:
    """How the tape looks in the (downsampled) image.

    Attributes
    ----------
    polarity
        +1 for tape brighter than the floor, -1 for darker.
    sigma
        Gaussian scale (px of the analysed image) at which the ridge response peaks.
    width
        Estimated tape width (px of the analysed image), ``2 sigma``.
    strength
        98th percentile of the scale-normalised ridge response (contrast units).
    """

    polarity: int
    sigma: float
    width: float
    strength: float


def hessian_eigenvalues(image: np.ndarray, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Scale-normalised Hessian eigenvalues ``l1 <= l2`` of ``image`` at Gaussian scale ``sigma``.

    Returns
    -------
    l1, l2 : (H, W) float32 arrays
        ``sigma^2`` times the eigenvalues of the Hessian of the smoothed image.
    """
    smooth = cv2.GaussianBlur(image, (0, 0), sigma)
    # The 3x3 Sobel kernels are 4x the derivative they estimate ([1, 2, 1] smoothing across
    # for the second derivatives, two central differences of 2 px for the mixed one); the
    # three must share one scale or the eigenvalues of a diagonal ridge come out wrong.
    quarter = np.float32(0.25)
    ixx = cv2.Sobel(smooth, cv2.CV_32F, 2, 0, ksize=3) * quarter
    iyy = cv2.Sobel(smooth, cv2.CV_32F, 0, 2, ksize=3) * quarter
    ixy = cv2.Sobel(smooth, cv2.CV_32F, 1, 1, ksize=3) * quarter
    half_trace = 0.5 * (ixx + iyy)
    root = np.sqrt((0.5 * (ixx - iyy)) ** 2 + ixy * ixy)
    scale = np.float32(sigma * sigma)
    return (half_trace - root) * scale, (half_trace + root) * scale


def ridge_strength(l1: np.ndarray, l2: np.ndarray, polarity: int) -> np.ndarray:
    """Ridge response (>= 0) of the given polarity from Hessian eigenvalues."""
    return np.maximum(-l1, 0.0) if polarity > 0 else np.maximum(l2, 0.0)


def crossing_strength(l1: np.ndarray, l2: np.ndarray, polarity: int) -> np.ndarray:
    """Crossing response (>= 0): both eigenvalues of the ridge's sign, the weaker one's size."""
    return np.maximum(-l2, 0.0) if polarity > 0 else np.maximum(l1, 0.0)


def estimate_tape_appearance(normalised: np.ndarray,
                             scales: tuple[float, ...] = RIDGE_SCALES) -> TapeAppearance:
    """Polarity and width of the tape from the scale and sign of the strongest ridges.

    Parameters
    ----------
    normalised
        Contrast-normalised grey image (see :func:`calib.grid.image.normalise_contrast`).
    scales
        Gaussian scales to try (px).

    Notes
    -----
    The edges of a tape produce second-derivative lobes of both signs, but only the tape's own
    sign has the strong central lobe, so the polarity with the larger high-percentile response
    is the tape's.  The floor between tapes (several tape widths wide) responds only at scales
    far above the tape's, where the floor-gap ridge is weaker than the tape at its own scale
    (the normalised response of a box of width ``w`` peaks at the same height for any ``w``,
    but the gaps are interrupted every cell by the crossing tapes).
    """
    best: TapeAppearance | None = None
    min_side = min(normalised.shape)
    for sigma in scales:
        if 8 * sigma > min_side:
            break
        l1, l2 = hessian_eigenvalues(normalised, sigma)
        for polarity in (1, -1):
            response = ridge_strength(l1, l2, polarity)
            strength = float(np.percentile(response[::2, ::2], 98))
            if best is None or strength > best.strength:
                best = TapeAppearance(polarity, sigma, 2.0 * sigma, strength)
    if best is None:
        raise InputError("the image is too small to look for a floor grid")
    return best


def refine_tape_scale(normalised: np.ndarray, appearance: TapeAppearance) -> TapeAppearance:
    """Interpolate the response peak between scales (parabola in log-scale) for the width."""
    ratio = 1.25
    sigmas = appearance.sigma * np.array([1 / ratio, 1.0, ratio])
    values = []
    for sigma in sigmas:
        l1, l2 = hessian_eigenvalues(normalised, float(sigma))
        values.append(float(np.percentile(ridge_strength(l1, l2, appearance.polarity)[::2, ::2],
                                          98)))
    a, b, c = values
    denom = a - 2 * b + c
    offset = 0.5 * (a - c) / denom if denom < 0 else 0.0
    sigma = float(appearance.sigma * ratio ** np.clip(offset, -1.0, 1.0))
    return TapeAppearance(appearance.polarity, sigma, 2.0 * sigma, max(values))
