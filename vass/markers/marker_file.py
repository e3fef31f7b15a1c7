"""``marker.json`` (docs/design.md, "Files"): the reader lives in :mod:`vass_base.marker_file`.

The parser is pure standard library, and both the tracker (``vass``) and the renderer (``sim``,
which may not import ``vass``) read marker files, so it sits in the shared base package; this
module keeps the names ``vass.markers`` has always offered.
"""

from vass_base.marker_file import (
    COLOURS,
    MAX_LIGHT_HEIGHT_M,
    MIN_LIGHT_SPACING_M,
    SIZES,
    Light,
    MarkerSet,
    RobotMarker,
    marker_set_from_dict,
    marker_set_to_dict,
    read_marker_file,
)

__all__ = ["COLOURS", "MAX_LIGHT_HEIGHT_M", "MIN_LIGHT_SPACING_M", "SIZES", "Light",
           "MarkerSet", "RobotMarker", "marker_set_from_dict", "marker_set_to_dict",
           "read_marker_file"]
