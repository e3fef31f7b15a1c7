"""LED detection: dark level and threshold, connected components, sub-pixel centres.

Functions on arrays (no I/O, no state): :func:`frame_levels` gives a frame's dark level,
threshold and saturation level; :func:`find_spots_in_window` and :func:`find_spots` list the
light spots of a window or of the whole frame as :class:`Spot` objects.
"""

from vass.detection.centroid import (
           CENTROID_METHODS,
           Spot,
           SpotPixels,
           gaussian_fit,
           measure,
           weighted_centroid,
)
from vass.detection.spots import (
           DetectionConfig,
           FrameLevels,
           find_spots,
           find_spots_around,
           find_spots_in_window,
           frame_levels,
)
from vass.detection.threshold import DarkLevel, auto_threshold, dark_level

__all__ = ["CENTROID_METHODS", "DarkLevel", "DetectionConfig", "FrameLevels", "Spot",
           "SpotPixels", "auto_threshold", "dark_level", "find_spots", "find_spots_around",
           "find_spots_in_window",
           "frame_levels", "gaussian_fit", "measure", "weighted_centroid"]
