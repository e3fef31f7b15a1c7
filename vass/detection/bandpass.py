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

from collections.abc import Sequence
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
    return bandpass_centres(luma, [(u, v)], noise, saturation, [radius], smoothing,
                            iterations, tolerance)[0]


def bandpass_centres(luma: np.ndarray, starts: Sequence[tuple[float, float]], noise: float,
                     saturation: float, radii: Sequence[int], smoothing: float = 1.0,
                     iterations: int = 20, tolerance: float = 1e-4
                     ) -> list[BandpassCentre | None]:
    """:func:`bandpass_centre` of several spots of one frame at once (all the lights of a
    frame): the re-centring of the spots with the same radius runs as one array operation per
    step, each spot stopping at its own step; the same numbers as one call per spot (every
    sum is over the same pixels in the same order).

    Parameters
    ----------
    luma
        (H, W) luma of the frame (code values).
    starts
        Each spot's first estimate ``(u, v)`` (px).
    noise, saturation, smoothing, iterations, tolerance
        As :func:`bandpass_centre`, shared by the spots.
    radii
        Each spot's disc radius (px), as :func:`bandpass_centre`'s ``radius``.

    Returns
    -------
    list of BandpassCentre or None
        One per spot, in the order given (None as :func:`bandpass_centre`).
    """
    out: list[BandpassCentre | None] = [None] * len(starts)
    by_radius: dict[int, list[int]] = {}
    for i, radius in enumerate(radii):
        by_radius.setdefault(int(radius), []).append(i)
    for radius, members in by_radius.items():
        found = _centres_of_one_radius(luma, [starts[i] for i in members], noise, saturation,
                                       radius, smoothing, iterations, tolerance)
        for i, centre in zip(members, found, strict=True):
            out[i] = centre
    return out


def _centres_of_one_radius(luma: np.ndarray, starts: list[tuple[float, float]], noise: float,
                           saturation: float, radius: int, smoothing: float, iterations: int,
                           tolerance: float) -> list[BandpassCentre | None]:
    """:func:`bandpass_centres` of spots sharing one radius (one window size)."""
    half = 3 * radius
    height, width = luma.shape
    out: list[BandpassCentre | None] = [None] * len(starts)
    inside, rounded = [], []
    for i, (u, v) in enumerate(starts):
        iu, iv = int(round(u)), int(round(v))
        if not (iu - half < 0 or iv - half < 0 or iu + half >= width or iv + half >= height):
            inside.append(i)
            rounded.append((iu, iv))
    if not inside:
        return out
    raw = np.stack([luma[iv - half:iv + half + 1, iu - half:iu + half + 1]
                    for iu, iv in rounded])
    # one OpenCV call per window: its multi-channel Gaussian rounds differently
    filtered = np.stack([np.maximum(bandpass_filter(window, radius, smoothing), 0.0)
                         for window in raw])
    start = np.array([(u - (iu - half), v - (iv - half)) for (u, v), (iu, iv)
                      in zip((starts[i] for i in inside), rounded, strict=True)])
    centre, disc, flux, lit = _recentre(filtered, start, radius, iterations, tolerance)
    good = lit & ~(np.hypot(centre[:, 0] - start[:, 0], centre[:, 1] - start[:, 1]) > radius)
    if not good.any():
        return out
    keep = np.flatnonzero(good)
    sigmas = _centre_sigmas(raw[keep], filtered[keep], [disc[j] for j in keep.tolist()],
                            centre[keep], flux[keep], noise, saturation, radius, smoothing)
    for j, sigma in zip(keep.tolist(), sigmas.tolist(), strict=True):
        iu, iv = rounded[j]
        cu, cv = centre[j].tolist()
        out[inside[j]] = BandpassCentre(u=cu + iu - half, v=cv + iv - half,
                                        sigma_u=sigma[0], sigma_v=sigma[1])
    return out


#: The last step's disc of one spot: its box in the window ``(r0, r1, c0, c1)`` and its
#: weights there.
_Disc = tuple[tuple[int, int, int, int], np.ndarray]


def _recentre(filtered: np.ndarray, start: np.ndarray, radius: int, iterations: int,
              tolerance: float) -> tuple[np.ndarray, list[_Disc | None], np.ndarray, np.ndarray]:
    """The disc centroids of (N, S, S) band-passed windows, re-centred from ``start`` ((N, 2)
    u, v, window px) until each one's step is below ``tolerance`` (px).

    Returns the centres, each one's last disc and flux (the sigmas' derivative), and whether
    each kept some flux.
    """
    n, size = filtered.shape[0], filtered.shape[1]
    centre = start.copy()
    discs: list[_Disc | None] = [None] * n
    flux = np.zeros(n)
    lit = np.ones(n, bool)
    active = np.arange(n)
    span = 2 * radius + 5  # the side of the disc's box away from the window's edge
    offsets = np.arange(span)
    for _ in range(max(1, iterations)):
        c = centre[active]
        # the disc's weights vanish beyond radius + 0.5 of the centre: sum over its box only
        lo = np.maximum(0, np.floor(c - radius - 1.5).astype(np.int64))
        hi = np.minimum(size, np.ceil(c + radius + 1.5).astype(np.int64) + 1)
        if ((hi - lo) == span).all():  # no box cut by its window's edge: one array operation
            cols, rows = lo[:, :1] + offsets, lo[:, 1:] + offsets
            sums, masks = _disc_sums(filtered[active[:, None, None], rows[:, :, None],
                                              cols[:, None, :]], cols, rows, c, radius)
        else:
            sums, masks = np.empty((len(active), 3)), []
            for j, k in enumerate(active.tolist()):
                (c0, r0), (c1, r1) = lo[j].tolist(), hi[j].tolist()
                one, mask = _disc_sums(filtered[k, r0:r1, c0:c1][None], np.arange(c0, c1)[None],
                                       np.arange(r0, r1)[None], c[j:j + 1], radius)
                sums[j] = one[0]
                masks.append(mask[0])
        for j, (k, (c0, r0), (c1, r1)) in enumerate(zip(active.tolist(), lo.tolist(),
                                                          hi.tolist(), strict=True)):
            discs[k] = ((r0, r1, c0, c1), masks[j])
        total = sums[:, 0]
        ok = total > 0
        flux[active] = total
        if not ok.all():
            lit[active[~ok]] = False
            sums[~ok, 0] = 1.0  # no step from a disc without flux: it is dropped
        moved = sums[:, 1:] / sums[:, :1]
        step = np.hypot(moved[:, 0] - c[:, 0], moved[:, 1] - c[:, 1])
        centre[active[ok]] = moved[ok]
        active = active[ok & ~(step < tolerance)]
        if not len(active):
            break
    return centre, discs, flux, lit


def _disc_sums(box: np.ndarray, columns: np.ndarray, rows: np.ndarray, centre: np.ndarray,
               radius: int) -> tuple[np.ndarray, np.ndarray]:
    """Flux and first moments ((M, 3): sum w, sum w u, sum w v) of (M, h, w) boxes of the
    band-passed windows in the soft disc about ``centre`` ((M, 2) u, v), and the disc's
    weights ((M, h, w)); ``columns`` (M, w) and ``rows`` (M, h) are the boxes' pixel
    coordinates in their windows."""
    bx = columns.astype(np.float64)[:, None, :]
    by = rows.astype(np.float64)[:, :, None]
    mask = np.clip(radius + 0.5 - np.hypot(bx - centre[:, None, :1], by - centre[:, None, 1:]),
                   0.0, 1.0)
    weights = box * mask
    return np.column_stack([weights.sum(axis=(1, 2)), (weights * bx).sum(axis=(1, 2)),
                            (weights * by).sum(axis=(1, 2))]), mask


def _centre_sigmas(raw: np.ndarray, filtered: np.ndarray, discs: list[_Disc],
                   centre: np.ndarray, flux: np.ndarray, noise: float, saturation: float,
                   radius: int, smoothing: float) -> np.ndarray:
    """(N, 2) standard deviations (px) of the centres ``centre`` ((N, 2) u, v, window px) from
    the pixel noise, by linear propagation through the last step's disc (with ``flux``; see
    module docs)."""
    xx, yy = _pixel_grid(raw.shape[1])
    mask = np.zeros(filtered.shape, dtype=np.float64)
    for j, ((r0, r1, c0, c1), weights) in enumerate(discs):
        mask[j, r0:r1, c0:c1] = weights
    active = (mask * (filtered > 0)).astype(np.float32)
    pixel_noise = np.where(raw >= saturation, 0.0, noise)
    scale = flux.astype(np.float32)[:, None, None]
    weighted = [active * (xx - centre[:, None, None, 0]).astype(np.float32) / scale,
                active * (yy - centre[:, None, None, 1]).astype(np.float32) / scale]
    # the band-pass is symmetric and the disc lies far inside the window: its adjoint is the
    # same filter
    gradient = np.stack([np.stack([bandpass_filter(w[j], radius, smoothing) for w in weighted])
                         for j in range(len(raw))])
    return np.sqrt(np.sum((gradient * pixel_noise[:, None]) ** 2, axis=(2, 3)))
