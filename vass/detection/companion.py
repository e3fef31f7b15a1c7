"""The centre of a light with another light a few pixels beside it (a robot's status LED).

A companion light close enough to share the marker light's thresholded blob (or its band-pass
disc) pulls the measured centre towards it by up to half their distance.  The two are told
apart by their cores: at half the spot's peak above its background the blob splits into one
component per light.  The marker light's centre is then measured in a disc about its own core
whose radius is half the distance to the nearest other core: symmetric about the light (so a
round spot's truncated wings cost no bias) and holding little of the companion's light.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np

from vass.detection.centroid import Spot

#: Shares of the spot's peak (above its background) at which cores are sought, highest first:
#: a round spot's core is one component at any level; two lights a few pixels apart dip between
#: them, by less the closer and dimmer the companion (a companion of 0.8 of the peak with a
#: saddle at 0.65 of it, 4 px away at quarter size): the first level that splits is used.
CORE_LEVELS = (0.8, 0.7, 0.6, 0.5, 0.4)
#: Closest two cores may be to count as two lights (px): nearer, a noisy plateau's pieces.
MIN_SEPARATION_PX = 2.0
#: A core split off must rise this many noise sigmas above the level that split it (a piece
#: a code over the level is a noisy plateau's, not a light's).  Measured on the two-robot
#: scene at half size with a blue companion 5 px from the red light (blue is 7 % of luma, so
#: its core barely clears the level): 1 sigma loses it in most frames (0.30 px median error
#: instead of 0.14), 0.5 keeps it.
MIN_DIP_SIGMA = 0.5
#: Light below this share of the core's peak does not weigh in the centre (the companion's
#: wings reach into the disc; the light's own wings are symmetric and cost no bias).
WEIGHT_CUT = 0.25
#: Smallest disc radius about a core (px): below this the sampled light is a pixel or two.
MIN_DISC_PX = 1.5


@dataclass(frozen=True)
class SplitCentre:
    """A light's centre measured with its neighbours' cores left out.

    Attributes
    ----------
    spot
        The spot with the new centre (``method`` suffixed ``+split``).
    neighbours
        Offsets (du, dv, px) from the light's centre of the other cores in the window, and
        their share of the light's core flux.
    """

    spot: Spot
    neighbours: tuple[tuple[float, float, float], ...]


def split_centre(luma: np.ndarray, spot: Spot, *, reach: float, saturation: float,
                 near: np.ndarray | None = None, noise: float = 0.0) -> SplitCentre | None:
    """The centre of ``spot``'s light with any other core within ``reach`` px left out.

    Parameters
    ----------
    luma
        (H, W) luma of the frame.
    spot
        The light as detected (its centre may be pulled by a neighbour).
    reach
        Half-size of the window searched for other cores (px).
    saturation
        Luma of a clipped pixel (DN).
    near
        (u, v) the light is expected at (px; the motion model's prediction); the core nearest
        it is the light's.  None: the brightest core.
    noise
        Standard deviation of a pixel's luma (DN): another core must rise
        :data:`MIN_DIP_SIGMA` of it above the level that split it off (the dip between two
        lights is real; a noisy plateau's pieces are not lights).

    Returns
    -------
    SplitCentre or None
        None when the window holds a single core (nothing to leave out), or at the frame edge.
    """
    height, width = luma.shape
    r = int(np.ceil(reach))
    iu, iv = int(round(spot.u)), int(round(spot.v))
    u0, v0, u1, v1 = iu - r, iv - r, iu + r + 1, iv + r + 1
    if u0 < 0 or v0 < 0 or u1 > width or v1 > height:
        return None
    window = luma[v0:v1, u0:u1].astype(np.float64)
    background = float(spot.background)
    top = min(float(window.max()), float(saturation)) - background
    if not top > 0:
        return None
    light = np.clip(window - background, 0.0, None)
    cores = _cores(light, top, (u0, v0), near, MIN_DIP_SIGMA * noise)
    if cores is None:
        return None
    centres, flux, mine, others, distances = cores
    radius = max(0.5 * float(distances.min()), MIN_DISC_PX)
    uu, vv = np.meshgrid(np.arange(u0, u1, dtype=np.float64), np.arange(v0, v1, dtype=np.float64))
    cu, cv = centres[mine]
    for _ in range(3):
        disc = np.hypot(uu - cu, vv - cv) <= radius
        weight = np.clip(light[disc] - WEIGHT_CUT * top, 0.0, None)
        total = weight.sum()
        if not total > 0:
            return None
        cu, cv = float((uu[disc] * weight).sum() / total), float((vv[disc] * weight).sum() / total)
    neighbours = tuple((float(centres[k][0] - cu), float(centres[k][1] - cv),
                        float(flux[k] / flux[mine])) for k in others)
    return SplitCentre(replace(spot, u=cu, v=cv, method=spot.method + "+split"), neighbours)


def _cores(light: np.ndarray, top: float, origin: tuple[int, int], near: np.ndarray | None,
           rise: float) -> tuple[np.ndarray, np.ndarray, int, list[int], np.ndarray] | None:
    """The light cores of a window at the highest of :data:`CORE_LEVELS` that splits it:
    centres (px, frame), fluxes, the index of the light's own core, the others' indices and
    their distances from it (px); None when there is one core at every level."""
    for level in CORE_LEVELS:
        mask = (light >= level * top).astype(np.uint8)
        count, labels, _, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if count <= 2:
            continue
        centres = centroids + np.array(origin, dtype=np.float64)
        flux = np.array([light[labels == k].sum() for k in range(count)])
        peaks = np.array([light[labels == k].max() for k in range(count)])
        indices = list(range(1, count))
        if near is not None:
            mine = min(indices, key=lambda k: float(np.hypot(*(centres[k] - near))))
        else:
            mine = max(indices, key=lambda k: flux[k])
        others = [k for k in indices if k != mine
                  and np.hypot(*(centres[k] - centres[mine])) >= MIN_SEPARATION_PX
                  and peaks[k] >= level * top + rise]
        if not others:
            continue
        distances = np.array([np.hypot(*(centres[k] - centres[mine])) for k in others])
        return centres, flux, mine, others, distances
    return None
