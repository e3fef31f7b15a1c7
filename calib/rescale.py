"""A camera at another resolution of the same sensor mode: the camera matrix scaled.

A GoPro records the same lens geometry at several sizes (2.7K, 4K, 1080p of one mode are one
sensor read-out, resampled), so a profile calibrated at 3840x2160 applies at 2704x1520 once the
focal lengths and principal point are scaled; the distortion, a function of the normalised ray,
is unchanged.  With OpenCV's pixel convention (the centre of the top-left pixel at (0, 0)) a
resampling by s maps u to ``s (u + 1/2) - 1/2``, so the principal point takes that half-pixel
shift and the focal lengths are multiplied by s.

Another aspect (4:3 against 16:9) is a different crop of the sensor, not a scale: refused.
"""

from __future__ import annotations

from dataclasses import replace

from calib.camera import Intrinsics
from vass_base.errors import InputError

# Aspect ratios within this fraction are the same (2704x1520 is 1.7789, 3840x2160 1.7778: 0.06 %
# apart; the nearest different GoPro aspects, 16:9 and 1.9:1, are 7 % apart).
ASPECT_TOLERANCE = 0.01


def aspect(size: tuple[int, int]) -> float:
    """Width over height."""
    return float(size[0]) / float(size[1])


def same_aspect(a: tuple[int, int], b: tuple[int, int], tolerance: float = ASPECT_TOLERANCE
                ) -> bool:
    """True if two image sizes have the same aspect ratio within ``tolerance`` (a fraction)."""
    return abs(aspect(a) / aspect(b) - 1.0) <= tolerance


def rescale_intrinsics(intrinsics: Intrinsics, width: int, height: int,
                       what: str | None = None) -> Intrinsics:
    """``intrinsics`` at ``width`` x ``height`` (px), the camera matrix scaled per axis.

    The read-out and exposure times are kept (the caller replaces them with the setting's own).

    Raises
    ------
    InputError
        If the new size has another aspect ratio (a different crop of the sensor).
    """
    if (int(width), int(height)) == intrinsics.size:
        return intrinsics
    if not same_aspect(intrinsics.size, (width, height)):
        label = what or intrinsics.name
        raise InputError(f"{label} is {intrinsics.width}x{intrinsics.height} "
                         f"({aspect(intrinsics.size):.3f}:1), another aspect than "
                         f"{width}x{height} ({aspect((width, height)):.3f}:1): a different crop "
                         "of the sensor, not a scale; use a profile of this aspect")
    sx = width / intrinsics.width
    sy = height / intrinsics.height
    return replace(intrinsics, width=int(width), height=int(height),
                   fx=intrinsics.fx * sx, fy=intrinsics.fy * sy,
                   cx=sx * (intrinsics.cx + 0.5) - 0.5, cy=sy * (intrinsics.cy + 0.5) - 0.5,
                   skew=intrinsics.skew * sx)
