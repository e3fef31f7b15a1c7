"""The colour of a light, from the chroma of its halo.

A bright LED saturates every colour channel in its core, so the core is white in the video
whatever the LED's colour; the colour lives where the light is no longer clipped: the core's
edge and the glare halo around it.  :func:`halo_chroma` measures the chroma planes (Cb, Cr;
4:2:0, so one sample per 2 x 2 pixels) in a ring around the core, minus the local
background's chroma (the floor's own tint, the chroma of the room's light), weighted by how much
light above the background each sample holds.  The result's direction in the Cb-Cr plane is
the light's hue; its length relative to the ring's luma excess is its saturation, near zero for
a white light.

:func:`colour_of` names the hue among the colours a marker file uses, with the directions a
pure red, green or blue light gives in BT.709 Y'CbCr (a camera's colour filters leak a little
into the other channels, which turns the direction by a few degrees and shortens it, not more).

Units: code values of the 8-bit scale (a 10-bit video's values are divided by 4), pixels of the
luma plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: BT.709 luma weights.
_KR, _KB = 0.2126, 0.0722
#: Below this saturation (chroma length / luma excess in the ring) a light is white: a white
#: LED's halo is grey to within the noise (<0.05 measured on rendered 2.7K footage), a coloured
#: one's edge has 0.3-0.9.
WHITE_SATURATION = 0.15
#: Largest angle (rad) between a halo's hue and a colour's direction for the colour to be
#: named: half-way to the nearest other primary (red-blue 96 deg apart, red-green 150, blue-green
#: 114 in BT.709), less a margin.
MAX_HUE_ANGLE = math.radians(40.0)


def _primary_direction(rgb: tuple[float, float, float]) -> np.ndarray:
    r, g, b = rgb
    y = _KR * r + (1 - _KR - _KB) * g + _KB * b
    d = np.array([(b - y) / (2 * (1 - _KB)), (r - y) / (2 * (1 - _KR))])
    return d / np.linalg.norm(d)


#: Unit (Cb, Cr) directions of the coloured lights of a marker file.
HUE_DIRECTIONS = {"red": _primary_direction((1.0, 0.0, 0.0)),
                  "green": _primary_direction((0.0, 1.0, 0.0)),
                  "blue": _primary_direction((0.0, 0.0, 1.0))}


@dataclass(frozen=True)
class HaloChroma:
    """The mean chroma of a light's halo.

    Attributes
    ----------
    cb, cr
        Weighted mean chroma in the ring minus the background's (code values, 8-bit scale).
    excess
        Weighted mean luma above the background in the ring (code values).
    samples
        Chroma samples in the ring.
    """

    cb: float
    cr: float
    excess: float
    samples: int

    @property
    def saturation(self) -> float:
        """Chroma length over luma excess (0 for grey; NaN when the ring holds no light)."""
        return math.hypot(self.cb, self.cr) / self.excess if self.excess > 0 else math.nan

    @property
    def hue(self) -> float:
        """Angle (rad) of the chroma in the Cb-Cr plane (Cb along 0)."""
        return math.atan2(self.cr, self.cb)


def halo_chroma(luma: np.ndarray, cb: np.ndarray, cr: np.ndarray, u: float, v: float,
                core_radius: float, width: float = 6.0, scale: float = 1.0) -> HaloChroma | None:
    """Measure the chroma in a ring around a light's core.

    Parameters
    ----------
    luma
        (H, W) luma plane.
    cb, cr
        Chroma planes, (H / 2, W / 2) for 4:2:0 (other subsamplings by their shapes).
    u, v
        The light's centre (px, luma plane).
    core_radius
        Radius of the clipped core (px): the ring starts half a pixel beyond it.
    width
        Width of the ring (px).
    scale
        Divisor that brings code values to the 8-bit scale (4 for 10-bit video).

    Returns
    -------
    HaloChroma or None
        None when the ring falls off the image.
    """
    height, width_px = luma.shape
    fy = height / cb.shape[0]
    fx = width_px / cb.shape[1]
    inner = core_radius + 0.5
    outer = inner + width
    # background: a ring beyond the halo's bright part
    bg_inner, bg_outer = outer + 4.0, outer + 10.0
    i0 = int(math.floor((v - bg_outer) / fy))
    i1 = int(math.ceil((v + bg_outer) / fy)) + 1
    j0 = int(math.floor((u - bg_outer) / fx))
    j1 = int(math.ceil((u + bg_outer) / fx)) + 1
    if i0 < 0 or j0 < 0 or i1 > cb.shape[0] or j1 > cb.shape[1]:
        return None
    ci = np.arange(i0, i1)
    cj = np.arange(j0, j1)
    # a chroma sample's centre in luma pixels (the 2 x 2 block's centre)
    yc = (ci + 0.5) * fy - 0.5
    xc = (cj + 0.5) * fx - 0.5
    r = np.hypot(xc[None, :] - u, yc[:, None] - v)
    cb_win = cb[i0:i1, j0:j1].astype(float) / scale
    cr_win = cr[i0:i1, j0:j1].astype(float) / scale
    block_y, block_x = int(round(fy)), int(round(fx))
    y_win = luma[i0 * block_y:i1 * block_y, j0 * block_x:j1 * block_x].astype(float) / scale
    y_win = y_win.reshape(i1 - i0, block_y, j1 - j0, block_x).mean(axis=(1, 3))
    ring = (r >= inner) & (r < outer)
    background = (r >= bg_inner) & (r < bg_outer)
    if not ring.any() or not background.any():
        return None
    cb0, cr0, y0 = np.median(np.stack([cb_win[background], cr_win[background],
                                       y_win[background]]), axis=1).tolist()
    excess = np.maximum(y_win[ring] - y0, 0.0)
    total = float(excess.sum())
    if total <= 0:
        return HaloChroma(0.0, 0.0, 0.0, int(ring.sum()))
    weights = excess / total
    return HaloChroma(cb=float(np.sum(weights * (cb_win[ring] - cb0))),
                      cr=float(np.sum(weights * (cr_win[ring] - cr0))),
                      excess=float(np.sum(weights * excess)), samples=int(ring.sum()))


def colour_of(chroma: HaloChroma | None, colours: tuple[str, ...]) -> str | None:
    """The colour the halo shows: ``white`` when ``colours`` (the marker file's) has it, else
    the primary (``red``, ``green`` or ``blue``) its hue is near.

    A saturated hue near a primary is that primary's whether or not ``colours`` has it: a
    green light is not an unknown one to a file of red and blue lights (it is another robot's
    light, and never one of the file's).  Returns None when it cannot be told: no halo
    measured, a hue far from every primary, or a weak colour where no white light is expected.
    """
    if chroma is None or not chroma.excess > 0:
        return None
    saturation = chroma.saturation
    if saturation < WHITE_SATURATION:
        return "white" if "white" in colours else None
    hue = np.array([chroma.cb, chroma.cr]) / math.hypot(chroma.cb, chroma.cr)
    best, best_angle = None, MAX_HUE_ANGLE
    for name, direction in HUE_DIRECTIONS.items():
        angle = math.acos(float(np.clip(hue @ direction, -1.0, 1.0)))
        if angle < best_angle:
            best, best_angle = name, angle
    return best
