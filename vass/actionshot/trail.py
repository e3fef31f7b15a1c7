"""What an action shot needs from the frames, gathered while they are tracked.

- The **light trail**: the maximum of every pixel over all frames (VASS's action shot).  One
  in-place ``cv2.max`` per frame on a uint8 image the size of a frame (~0.2 ms at 2.7K).
- The **stroboscopic samples**: a small patch of the frame around the LED every ``strobe_every``
  frames (an image of the LED as it was, pasted later onto the background at its place).

Memory is one frame plus a 2*``patch_radius``+1 square per sample: for a 75 s run at 29.97 fps
sampled every 30 frames, 76 patches of 49x49 px.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from vass.detection.centroid import Spot


@dataclass(frozen=True)
class StrobeSample:
    """One stroboscopic sample: a patch of a frame around the LED.

    Attributes
    ----------
    index
        Frame index.
    u0, v0
        Image position of the patch's top-left pixel (px).
    patch
        Luma of the patch (copy).
    """

    index: int
    u0: int
    v0: int
    patch: np.ndarray


@dataclass
class TrailRecorder:
    """Collects the light trail and stroboscopic samples of a video, frame by frame.

    Parameters
    ----------
    strobe_every
        Keep a patch around the LED every this many frames (0: none).
    patch_radius
        Half-size of a strobe patch (px).

    Attributes
    ----------
    trail
        Every frame's luma, maximum over the frames so far (None before the first).
    samples
        The strobe patches kept.
    frames
        Frames recorded.
    """

    strobe_every: int = 30
    patch_radius: int = 24
    trail: np.ndarray | None = None
    samples: list[StrobeSample] = field(default_factory=list)
    frames: int = 0

    def add(self, index: int, luma: np.ndarray, spot: Spot | None) -> None:
        """Take frame ``index`` (its luma) and the spot tracked in it (or None)."""
        if self.trail is None:
            self.trail = np.array(luma, dtype=luma.dtype, copy=True)
        else:
            cv2.max(self.trail, luma, dst=self.trail)
        self.frames += 1
        if spot is None or self.strobe_every <= 0 or index % self.strobe_every:
            return
        height, width = luma.shape
        r = self.patch_radius
        u0 = max(0, int(round(spot.u)) - r)
        v0 = max(0, int(round(spot.v)) - r)
        u1 = min(width, int(round(spot.u)) + r + 1)
        v1 = min(height, int(round(spot.v)) + r + 1)
        if u1 > u0 and v1 > v0:
            self.samples.append(StrobeSample(index, u0, v0, luma[v0:v1, u0:u1].copy()))
