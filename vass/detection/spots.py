"""Find light spots in a frame: threshold, connected components, sub-pixel centres.

Two entry points share one measurement:

- :func:`find_spots_in_window` — the per-frame path while the LED is tracked: a small window
  around the predicted position (a few thousand pixels), so per-frame work stays tiny next to the
  decoder's.
- :func:`find_spots` — the full frame, for acquisition and re-acquisition: OpenCV thresholds the
  whole frame (one pass, ~0.2 ms at 2.7K) and lists the bright pixels; these are grouped into
  coarse cells and each group is then measured as a window.  A frame with more bright pixels than
  a dark room can have (lights on, a lit grid) yields no spot and says so.

Each connected component above the threshold becomes a :class:`~vass.detection.centroid.Spot`:
its pixels plus a margin of its wings (the dilated component, other components excluded), minus
the local background (median of a ring around it), give the sub-pixel centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import cv2
import numpy as np

from vass.detection.bandpass import bandpass_centre
from vass.detection.centroid import CENTROID_METHODS, Spot, SpotPixels, measure
from vass.detection.companion import split_centre
from vass.detection.threshold import DarkLevel, auto_threshold, dark_level, robust_level
from vass.detection.transfer import TRANSFERS, light_table
from vass_base.errors import InputError

_CELL = 64  # px, grouping cell of the full-frame search


#: Largest luma code of any video the tracker reads (16-bit); a threshold must lie below.
MAX_LUMA_CODE = 65535.0

@dataclass(frozen=True)
class DetectionConfig:
    """How light spots are found and measured.

    Parameters
    ----------
    threshold
        Fixed luma threshold (DN); None sets it from each frame's dark level.
    k_sigma, min_contrast
        Automatic threshold: dark level + max(k_sigma x noise, min_contrast) (DN, 8-bit scale;
        see :func:`~vass.detection.threshold.auto_threshold`).
    min_area
        Fewest pixels above the threshold for a spot: a single hot pixel is noise.
    max_area
        Most pixels above the threshold for a spot (a lit region is not an LED).
    margin
        Pixels of the spot's wings, below the threshold, included around it in the centroid
        (the wings of a Gaussian spot hold ~threshold/peak of its light; leaving them out on one
        side only, as pixelation does, biases the centre).
    method
        Centre estimator: ``"bandpass"`` (default: Crocker-Grier on code values, refining the
        weighted centre, :mod:`vass.detection.bandpass`), ``"weighted"`` or ``"gaussian"``.
        Measured on the renderer's 2.7K footage of the three demo runs: 0.022-0.025 px RMS
        against the weighted centroid's 0.030 (``docs/tracking.md``).
    transfer
        How code values map to light for the centre: ``"srgb"`` (default; the renderer's and,
        near enough, a camera's tone curve) or ``"linear"``.
    core_fraction
        The weighted centroid counts light above this fraction of the spot's peak (above the
        local background): 0.1 keeps the glare halo (~4 % of a saturated core's level) and the
        lit floor out, and costs no bias for a symmetric spot.
    saturation
        Luma at and above which a pixel is clipped (DN); None: one code below the format's
        white, 254 for full-range 8-bit video and 234 for limited-range ("TV", 16-235) video,
        the usual H.264 (the encoder's rounding scatters clipped pixels by a code).
    dark_stride
        Subsampling stride of the dark-level statistics (px).
    max_bright_fraction
        Fraction of the frame above the threshold beyond which the frame is not dark (lights on)
        and no spot is reported.
    max_dark_level
        Brightness of the background's upper envelope (its 95th percentile), as a fraction of
        the range from black to white, beyond which the frame is not dark (lights on, or a
        twentieth of the view lit: the LED no longer stands out of the floor).
    bandpass_radius, bandpass_smoothing
        ``"bandpass"``: disc radius and background box half-size (px; at least twice the spot's
        RMS radius is used), smoothing Gaussian (px).  Crocker and Grier's usual values for a
        feature of 15 px, trackpy's ``diameter=15, noise_size=1``.
    """

    threshold: float | None = None
    k_sigma: float = 6.0
    min_contrast: float = 12.0
    min_area: int = 2
    max_area: int = 20000
    margin: int = 3
    method: str = "bandpass"
    transfer: str = "srgb"
    core_fraction: float = 0.1
    saturation: float | None = None
    dark_stride: int = 16
    max_bright_fraction: float = 0.05
    max_dark_level: float = 0.25
    bandpass_radius: int = 7
    bandpass_smoothing: float = 1.0

    def __post_init__(self) -> None:
        if self.threshold is not None and not (math.isfinite(self.threshold)
                                               and 0 < self.threshold < MAX_LUMA_CODE):
            raise InputError(f"threshold {self.threshold} is not a luma code: give a number "
                             f"between 0 and the video's white (255 for 8-bit video), or none "
                             "to set it from each frame")
        if self.method not in CENTROID_METHODS:
            raise InputError(f"unknown centroid method {self.method!r}; use one of "
                             f"{', '.join(CENTROID_METHODS)}")
        if self.transfer not in TRANSFERS:
            raise InputError(f"unknown transfer {self.transfer!r}; use one of "
                             f"{', '.join(TRANSFERS)}")
        if not 0.0 <= self.core_fraction < 1.0:
            raise InputError("core_fraction must be in [0, 1)")
        if self.min_area < 1 or self.max_area < self.min_area:
            raise InputError("need 1 <= min_area <= max_area")
        if self.margin < 0:
            raise InputError("margin must be >= 0 px")
        if self.bandpass_radius < 2 or not self.bandpass_smoothing > 0:
            raise InputError("need bandpass_radius >= 2 px and bandpass_smoothing > 0 px")


@dataclass(frozen=True)
class FrameLevels:
    """The brightness levels detection used on one frame.

    Attributes
    ----------
    dark
        The frame's dark level and noise.
    threshold
        Luma above which a pixel is bright (DN): the extent of a spot.
    seed
        Luma a spot's brightest pixel must exceed (DN): hysteresis, so that the background's
        own fluctuations just over the threshold (the rim of a soft reflection, a bright
        stretch of tape) are not spots.  One noise margin above the threshold.
    saturation
        Luma at which a pixel is clipped (DN).
    lit
        True if the frame is not a dark-room frame (its dark level is too high).
    light
        Lookup tables (linear light, its slope) per code value
        (:func:`~vass.detection.transfer.light_table`).
    """

    dark: DarkLevel
    threshold: float
    saturation: float
    lit: bool = False
    seed: float | None = None
    light: tuple[np.ndarray, np.ndarray] | None = None


def frame_levels(luma: np.ndarray, config: DetectionConfig, luma_max: int = 255,
                 full_range: bool = True) -> FrameLevels:
    """Dark level, threshold and saturation level of one frame.

    Parameters
    ----------
    luma
        (H, W) integer luma.
    config
        Detection settings.
    luma_max
        Largest code value of the format (255 for 8-bit video).
    full_range
        False for limited-range luma (white at 235 of 255).
    """
    dark = dark_level(luma, config.dark_stride)
    scale = (luma_max + 1) / 256.0
    if config.threshold is not None:
        threshold = seed = float(config.threshold)
    else:
        threshold = auto_threshold(dark, config.k_sigma, config.min_contrast * scale)
        seed = threshold + max(config.k_sigma * dark.noise, config.min_contrast * scale)
    white = luma_max if full_range else 235 * scale
    black = 0.0 if full_range else 16 * scale
    saturation = float(config.saturation) if config.saturation is not None else white - scale
    envelope = dark.upper if dark.upper is not None else dark.level
    lit = (envelope - black) > config.max_dark_level * (white - black)
    return FrameLevels(dark=dark, threshold=threshold, saturation=saturation, lit=lit,
                       seed=seed, light=light_table(config.transfer, full_range, luma_max))


def find_spots_in_window(luma: np.ndarray, levels: FrameLevels, config: DetectionConfig,
                         box: tuple[int, int, int, int]) -> tuple[list[Spot], bool]:
    """Spots whose pixels lie in ``box`` of the frame.

    Parameters
    ----------
    luma
        (H, W) integer luma of the full frame.
    levels
        The frame's levels (:func:`frame_levels`).
    config
        Detection settings.
    box
        ``(u0, v0, u1, v1)``: columns u0..u1-1 and rows v0..v1-1 (clipped to the frame).

    Returns
    -------
    spots : list of Spot
        The spots found, brightest (largest flux) first.
    cut : bool
        True if a spot touches an edge of the box that is not the frame's edge, i.e. part of it
        may lie outside: measure it again with a larger box.
    """
    height, width = luma.shape
    u0, v0, u1, v1 = (max(0, box[0]), max(0, box[1]), min(width, box[2]), min(height, box[3]))
    if u1 - u0 < 1 or v1 - v0 < 1:
        return [], False
    region = luma[v0:v1, u0:u1]
    bright = np.greater(region, levels.threshold).view(np.uint8)
    if not bright.any():
        return [], False
    count, labels, stats, _ = cv2.connectedComponentsWithStats(bright, connectivity=8)
    areas = stats[:, cv2.CC_STAT_AREA]
    keep = (areas >= config.min_area) & (areas <= config.max_area)
    keep[0] = False  # the background
    if levels.seed is not None and levels.seed > levels.threshold:
        # Only components holding a pixel above the seed level (hysteresis), in one pass.
        seeded = np.zeros(count, bool)
        seeded[labels[region > levels.seed]] = True
        keep &= seeded
    spots: list[Spot] = []
    cut = False
    rh, rw = region.shape
    for k in np.flatnonzero(keep).tolist():
        x, y, w, h, area = stats[k].tolist()
        left, top, right, bottom = x == 0, y == 0, x + w == rw, y + h == rh
        cut |= (left and u0 > 0) or (top and v0 > 0) or (right and u1 < width) \
            or (bottom and v1 < height)
        clipped = (left and u0 == 0) or (top and v0 == 0) or (right and u1 == width) \
            or (bottom and v1 == height)
        pixels = _spot_pixels(region, labels, k, (x, y, w, h), area, levels, config, (u0, v0))
        if pixels is not None:
            spot = measure(pixels, config.method)
            if config.method == "bandpass" and not clipped:
                spot = _refine_bandpass(spot, luma, levels, config)
            if not clipped:
                spot = _apart_from_neighbours(spot, luma, levels, config)
            spots.append(replace(spot, clipped=True) if clipped else spot)
    spots.sort(key=lambda s: -s.flux)
    return spots, cut


def find_spots_around(luma: np.ndarray, levels: FrameLevels, config: DetectionConfig,
                      box: tuple[int, int, int, int]) -> tuple[list[Spot], bool]:
    """Spots in ``box``, a spot that runs out of it measured again with room around it.

    Parameters
    ----------
    luma, levels, config
        As :func:`find_spots_in_window`.
    box
        ``(u0, v0, u1, v1)``, a search window around a prediction.

    Returns
    -------
    spots : list of Spot
        The spots found, brightest first.
    cut : bool
        True if a spot still runs out of the wider window (search the whole frame).
    """
    spots, cut = find_spots_in_window(luma, levels, config, box)
    if not cut:
        return spots, False
    half = (box[2] - box[0]) // 2 + 2 * max(box[2] - box[0], 32)
    cu, cv = (box[0] + box[2]) // 2, (box[1] + box[3]) // 2
    return find_spots_in_window(luma, levels, config, (cu - half, cv - half, cu + half,
                                                       cv + half))


def find_spots(luma: np.ndarray, levels: FrameLevels, config: DetectionConfig,
               scratch: np.ndarray | None = None) -> tuple[list[Spot], bool]:
    """Spots anywhere in the frame.

    Parameters
    ----------
    luma
        (H, W) integer luma.
    levels
        The frame's levels (:func:`frame_levels`).
    config
        Detection settings.
    scratch
        Optional (H, W) uint8 buffer for the thresholded frame, reused between calls to save an
        allocation per frame.

    Returns
    -------
    spots : list of Spot
        Brightest (largest flux) first.
    lit : bool
        True when the frame is not dark (its dark level is too high, or more than
        ``max_bright_fraction`` of it is above the threshold); then no spot is returned.
    """
    if levels.lit:
        return [], True
    height, width = luma.shape
    if scratch is None or scratch.shape != luma.shape:
        scratch = np.empty(luma.shape, np.uint8)
    threshold = levels.threshold
    if luma.dtype != np.uint8:  # OpenCV thresholds 16-bit luma too, as float
        np.greater(luma, threshold, out=scratch.view(bool))
    else:
        # THRESH_BINARY keeps pixels strictly above the threshold; integer luma, so floor it.
        cv2.threshold(luma, float(np.floor(threshold)), 1, cv2.THRESH_BINARY, dst=scratch)
    points = cv2.findNonZero(scratch)
    if points is None:
        return [], False
    if len(points) > config.max_bright_fraction * luma.size:
        return [], True
    points = points.reshape(-1, 2)
    cells_u = -(-width // _CELL)
    cells_v = -(-height // _CELL)
    occupied = np.zeros((cells_v, cells_u), np.uint8)
    occupied[points[:, 1] // _CELL, points[:, 0] // _CELL] = 1
    count, _, stats, _ = cv2.connectedComponentsWithStats(occupied, connectivity=8)
    spots: list[Spot] = []
    for k in range(1, count):
        x, y, w, h, _ = (int(s) for s in stats[k])
        # One cell of slack on each side holds the margin and the background ring.
        box = ((x - 1) * _CELL, (y - 1) * _CELL, (x + w + 1) * _CELL, (y + h + 1) * _CELL)
        found, _ = find_spots_in_window(luma, levels, config, box)
        spots.extend(found)
    spots.sort(key=lambda s: -s.flux)
    return spots, False


def _refine_bandpass(spot: Spot, luma: np.ndarray, levels: FrameLevels,
                     config: DetectionConfig) -> Spot:
    """The band-pass centre in place of the weighted one; the weighted one where it cannot be
    had (another light within its reach, the frame's edge)."""
    # the disc must hold the spot's light (a blur streak is longer than a still spot)
    radius = max(config.bandpass_radius, int(np.ceil(2.0 * spot.radius)))
    if _other_light_near(luma, spot, levels, config, 2 * radius):
        return spot  # its light would enter the box mean or the disc: keep the core's centre
    refined = bandpass_centre(luma, spot.u, spot.v, levels.dark.noise, levels.saturation,
                              radius=radius, smoothing=config.bandpass_smoothing)
    if refined is None:
        return spot
    return replace(spot, u=refined.u, v=refined.v, sigma_u=refined.sigma_u,
                   sigma_v=refined.sigma_v, method="bandpass")


def _apart_from_neighbours(spot: Spot, luma: np.ndarray, levels: FrameLevels,
                           config: DetectionConfig) -> Spot:
    """The spot's centre with the core of a light beside it left out (a status LED a few
    pixels away, :mod:`vass.detection.companion`); the spot as measured when it is alone."""
    reach = max(float(config.bandpass_radius), 3.0 * spot.radius)
    split = split_centre(luma, spot, reach=reach, saturation=levels.saturation,
                         near=np.array([spot.u, spot.v]), noise=levels.dark.noise)
    return spot if split is None else split.spot


def _other_light_near(luma: np.ndarray, spot: Spot, levels: FrameLevels,
                      config: DetectionConfig, reach: int) -> bool:
    """True if another bright component lies within ``reach`` px (a square) of the spot."""
    height, width = luma.shape
    iu, iv = int(round(spot.u)), int(round(spot.v))
    window = luma[max(0, iv - reach):min(height, iv + reach + 1),
                  max(0, iu - reach):min(width, iu + reach + 1)]
    bright = np.greater(window, levels.threshold).view(np.uint8)
    count, _, stats, _ = cv2.connectedComponentsWithStats(bright, connectivity=8)
    return int(np.sum(stats[1:, cv2.CC_STAT_AREA] >= config.min_area)) > 1


def _spot_pixels(region: np.ndarray, labels: np.ndarray, k: int, bbox: tuple[int, int, int, int],
                 area: int, levels: FrameLevels, config: DetectionConfig,
                 origin: tuple[int, int]) -> SpotPixels | None:
    """Pixels of component ``k`` and its wings, background-subtracted; ``origin`` is the
    region's top-left pixel in the frame."""
    x, y, w, h = bbox
    m = config.margin
    ring = 2  # px of background ring outside the margin
    rh, rw = region.shape
    x0, y0 = max(0, x - m - ring), max(0, y - m - ring)
    x1, y1 = min(rw, x + w + m + ring), min(rh, y + h + m + ring)
    crop = region[y0:y1, x0:x1]
    crop_labels = labels[y0:y1, x0:x1]
    own = (crop_labels == k).view(np.uint8)
    others = np.any((crop_labels != k) & (crop_labels > 0))
    if m > 0:
        kernel = np.ones((2 * m + 1, 2 * m + 1), np.uint8)
        spot_mask = cv2.dilate(own, kernel).view(bool)
        any_mask = cv2.dilate((crop_labels > 0).view(np.uint8), kernel).view(bool) if others \
            else spot_mask
    else:
        spot_mask = own.view(bool)
        any_mask = crop_labels > 0
    if others:  # the light of other components is not this spot's
        spot_mask &= (crop_labels == k) | (crop_labels == 0)
    background_pixels = crop[~any_mask]
    if background_pixels.size >= 8:
        background, spread = robust_level(background_pixels)
        noise = max(levels.dark.noise, spread)
    else:
        background, noise = levels.dark.level, levels.dark.noise
    vv, uu = np.nonzero(spot_mask)
    raw = crop[vv, uu]
    peak = float(raw.max())
    if levels.seed is not None and not peak > levels.seed:
        return None
    light_of, slope = levels.light
    code = int(np.clip(round(background), 0, len(light_of) - 1))
    light = light_of[raw] - light_of[code]
    top = float(light.max())
    if not top > 0:
        return None
    return SpotPixels(u=(uu + x0 + origin[0]).astype(np.float64),
                      v=(vv + y0 + origin[1]).astype(np.float64),
                      light=light, noise=noise * slope[raw], saturated=raw >= levels.saturation,
                      cut=config.core_fraction * top, area=area, background=background,
                      peak=peak - background)
